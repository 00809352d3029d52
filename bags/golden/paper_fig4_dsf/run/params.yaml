plant:
  ros__parameters:
    vehicle:
      mass: 0.65
      arm_length: 0.23
      inertia_x: 0.0075
      inertia_y: 0.0075
      inertia_z: 0.013
      rotor_inertia: 6.0e-05
      thrust_coeff: 3.13e-05
      drag_coeff: 7.5e-07
      gravity: 9.81
      max_thrust: 2.54
    rotor:
      enabled: false
      motor_inertia: 6.0e-05
      torque_constant: 0.0043
      resistance: 0.67
    substeps: 5
    duration: 20.0
    control_rate: 200.0
    initial_state:
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    realtime: false
    min_subscribers:
      odom: 2
      clock: 1
delay:
  ros__parameters:
    use_sim_time: true
    delay:
      x: 0.25
      vx: 0.01
      y: 0.35
      vy: 0.01
      z: 0.1
      vz: 0.01
      roll: 0.045
      roll_rate: 0.0
      pitch: 0.045
      pitch_rate: 0.0
      yaw: 0.005
      yaw_rate: 0.0
    min_subscribers:
      state_delayed: 2
fault_injector:
  ros__parameters:
    use_sim_time: true
    faults: '[{"rotor": 1, "k": 0.75, "start": 2.0, "end": null}]'
    min_subscribers:
      thrust_applied: 2
      fault_state: 1
smc_controller:
  ros__parameters:
    use_sim_time: true
    vehicle:
      mass: 0.65
      arm_length: 0.23
      inertia_x: 0.0075
      inertia_y: 0.0075
      inertia_z: 0.013
      rotor_inertia: 6.0e-05
      thrust_coeff: 3.13e-05
      drag_coeff: 7.5e-07
      gravity: 9.81
      max_thrust: 2.54
    controller:
      x:
        lam: 1.0
        ki: 0.0
        switch_gain: 3.0
        boundary: 1.0
        integral_limit: 2.0
      y:
        lam: 1.0
        ki: 0.0
        switch_gain: 3.0
        boundary: 1.0
        integral_limit: 2.0
      z:
        lam: 2.0
        ki: 0.5
        switch_gain: 4.0
        boundary: 1.0
        integral_limit: 2.0
      roll:
        lam: 6.0
        ki: 4.0
        switch_gain: 40.0
        boundary: 2.0
        integral_limit: 0.5
      pitch:
        lam: 6.0
        ki: 4.0
        switch_gain: 40.0
        boundary: 2.0
        integral_limit: 0.5
      yaw:
        lam: 4.0
        ki: 2.0
        switch_gain: 10.0
        boundary: 1.0
        integral_limit: 0.5
      max_tilt: 0.4363
      switching: sat
    reference:
      x: 10.0
      y: 10.0
      z: 0.0
      yaw: 0.0
    control_rate: 200.0
    min_subscribers:
      effort: 1
      thrust_cmd: 2
recorder:
  ros__parameters:
    use_sim_time: true
    bag_path: /tmp/quad-ftc-bless-paper_fig4_dsf-0sox0804/paper_fig4_dsf
    topics:
    - /clock
    - /quad/odom
    - /quad/odom_delayed
    - /quad/control_effort
    - /quad/thrust_cmd
    - /quad/thrust_applied
    - /quad/fault_state
    - /quad/reference
    types:
    - rosgraph_msgs/msg/Clock
    - nav_msgs/msg/Odometry
    - nav_msgs/msg/Odometry
    - geometry_msgs/msg/WrenchStamped
    - sensor_msgs/msg/JointState
    - sensor_msgs/msg/JointState
    - sensor_msgs/msg/JointState
    - geometry_msgs/msg/PoseStamped
    expected_messages: 4000
    expected_topics:
    - /clock
    - /quad/odom
    - /quad/odom_delayed
    - /quad/control_effort
    - /quad/thrust_cmd
    - /quad/thrust_applied
    - /quad/fault_state
    log_time: stamp
    metadata_json: '{"scenario": {"name": "paper_fig4_dsf", "duration": 20.0, "control_rate":
      200.0, "initial_state": {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0,
      "vz": 0.0, "roll": 0.0, "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw":
      0.0, "yaw_rate": 0.0}, "reference": {"x": 10.0, "y": 10.0, "z": 0.0, "yaw":
      0.0}, "faults": [{"rotor": 1, "k": 0.75, "start": 2.0, "end": null}], "delays":
      {"x": 0.25, "vx": 0.01, "y": 0.35, "vy": 0.01, "z": 0.1, "vz": 0.01, "roll":
      0.045, "roll_rate": 0.0, "pitch": 0.045, "pitch_rate": 0.0, "yaw": 0.005, "yaw_rate":
      0.0}, "source": "/work/main/msg_configs/scenarios/paper_fig4_dsf.yaml"}, "vehicle":
      {"mass": 0.65, "arm_length": 0.23, "inertia_x": 0.0075, "inertia_y": 0.0075,
      "inertia_z": 0.013, "rotor_inertia": 6e-05, "thrust_coeff": 3.13e-05, "drag_coeff":
      7.5e-07, "gravity": 9.81, "max_thrust": 2.54}, "realtime": false}'
    compression: zstd
