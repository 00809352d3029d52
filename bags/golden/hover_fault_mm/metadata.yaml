rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    quad_ftc_ros.complete: 'true'
    quad_ftc_ros.counts: '{"/clock": {"received": 4000, "written": 4000}, "/diagnostics":
      {"received": 21, "written": 21}, "/imu": {"received": 0, "written": 0}, "/mocap/pose":
      {"received": 0, "written": 0}, "/quad/control_effort": {"received": 4000, "written":
      4000}, "/quad/disturbance": {"received": 0, "written": 0}, "/quad/fault_estimate":
      {"received": 4000, "written": 4000}, "/quad/fault_state": {"received": 4000,
      "written": 4000}, "/quad/fault_stuck_thrust": {"received": 0, "written": 0},
      "/quad/markers": {"received": 400, "written": 400}, "/quad/odom": {"received":
      4000, "written": 4000}, "/quad/odom_delayed": {"received": 4000, "written":
      4000}, "/quad/odom_est": {"received": 0, "written": 0}, "/quad/reference": {"received":
      0, "written": 0}, "/quad/sensors_sent": {"received": 0, "written": 0}, "/quad/thrust_applied":
      {"received": 4000, "written": 4000}, "/quad/thrust_cmd": {"received": 4000,
      "written": 4000}}'
    quad_ftc_ros.failures: '[]'
    quad_ftc_ros.markers_every: '10'
    quad_ftc_ros.no_plant: 'false'
    quad_ftc_ros.realtime: 'false'
    quad_ftc_ros.scenario: '{"control_rate": 200.0, "controller": {"name": "aftsmc",
      "params": {"detection_delay": 0.005, "max_tilt": 0.4363, "min_effectiveness":
      0.1, "pitch": {"boundary": 2.0, "integral_limit": 0.5, "ki": 4.0, "lam": 6.0,
      "switch_gain": 40.0}, "roll": {"boundary": 2.0, "integral_limit": 0.5, "ki":
      4.0, "lam": 6.0, "switch_gain": 40.0}, "switching": "sat", "x": {"boundary":
      1.0, "integral_limit": 2.0, "ki": 0.0, "lam": 1.0, "switch_gain": 3.0}, "y":
      {"boundary": 1.0, "integral_limit": 2.0, "ki": 0.0, "lam": 1.0, "switch_gain":
      3.0}, "yaw": {"boundary": 1.0, "integral_limit": 0.5, "ki": 2.0, "lam": 4.0,
      "switch_gain": 10.0}, "z": {"boundary": 1.0, "integral_limit": 2.0, "ki": 0.5,
      "lam": 2.0, "switch_gain": 4.0}}}, "delays": {"pitch": 0.0, "pitch_rate": 0.0,
      "roll": 0.0, "roll_rate": 0.0, "vx": 0.0, "vy": 0.0, "vz": 0.0, "x": 0.0, "y":
      0.0, "yaw": 0.0, "yaw_rate": 0.0, "z": 0.0}, "duration": 20.0, "estimator":
      {"name": "mm", "params": {"angular_error": 0.05, "block": 0.05, "coupling_error":
      0.3, "false_alarm_rate": 0.001, "isolation_blocks": 4, "isolation_lead": 0.5,
      "kind_margin": 10.0, "kind_ratio": 4.0, "memory": 0.5, "model_error": 0.2, "noise_memory":
      2.0, "rate_noise_floor": 0.002, "release_blocks": 2, "release_level": 0.1, "velocity_noise_floor":
      0.004, "warmup": 0.5}}, "faults": [{"end": null, "k": 0.7, "rotor": 1, "start":
      1.0}], "initial_state": {"pitch": 0.0, "pitch_rate": 0.0, "roll": 0.0, "roll_rate":
      0.0, "vx": 0.0, "vy": 0.0, "vz": 0.0, "x": 0.0, "y": 0.0, "yaw": 0.0, "yaw_rate":
      0.0, "z": 0.0}, "name": "hover_fault_mm", "reference": {"x": 0.0, "y": 0.0,
      "yaw": 0.0, "z": 0.0}, "source": "/work/main/msg_configs/scenarios/hover_fault_mm.yaml"}'
    quad_ftc_ros.vehicle: '{"arm_length": 0.23, "command": "newtons", "curve_cr":
      0.0, "curve_wb": 0.0, "drag_coeff": 7.5e-07, "gravity": 9.81, "inertia_x": 0.0075,
      "inertia_y": 0.0075, "inertia_z": 0.013, "mass": 0.65, "max_thrust": 2.54, "motor_time_constant":
      0.0, "name": "os4", "pwm_max": 2000.0, "pwm_min": 1000.0, "rotor_inertia": 6e-05,
      "rotor_spin": [-1.0, 1.0, -1.0, 1.0], "rotor_x": [0.23, 0.0, -0.23, 0.0], "rotor_y":
      [0.0, -0.23, 0.0, 0.23], "rotor_z": [0.0, 0.0, 0.0, 0.0], "thrust_coeff": 3.13e-05}'
  duration:
    nanoseconds: 19995000000
  files:
  - duration:
      nanoseconds: 19995000000
    message_count: 32421
    path: hover_fault_mm.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 32421
  relative_file_paths:
  - hover_fault_mm.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 4000
    topic_metadata:
      name: /clock
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 4000
    topic_metadata:
      name: /quad/odom
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 4000
    topic_metadata:
      name: /quad/odom_delayed
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 4000
    topic_metadata:
      name: /quad/control_effort
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 4000
    topic_metadata:
      name: /quad/thrust_cmd
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 4000
    topic_metadata:
      name: /quad/thrust_applied
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 4000
    topic_metadata:
      name: /quad/fault_state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 0
    topic_metadata:
      name: /quad/reference
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 400
    topic_metadata:
      name: /quad/markers
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: visualization_msgs/msg/MarkerArray
      type_description_hash: 
        RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
  - message_count: 0
    topic_metadata:
      name: /quad/disturbance
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 21
    topic_metadata:
      name: /diagnostics
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: diagnostic_msgs/msg/DiagnosticArray
      type_description_hash: 
        RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
  - message_count: 4000
    topic_metadata:
      name: /quad/fault_estimate
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 0
    topic_metadata:
      name: /quad/fault_stuck_thrust
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 0
    topic_metadata:
      name: /imu
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 0
    topic_metadata:
      name: /mocap/pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 0
    topic_metadata:
      name: /quad/sensors_sent
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 0
    topic_metadata:
      name: /quad/odom_est
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_all
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  version: 9
