recorder:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    bag_path: '/tmp/quad-ftc-bless-hover_fault_suite-s7vrcfrk/hover_fault_suite'
    roles:
    - 'clock'
    - 'state_in'
    - 'state_delayed'
    - 'effort'
    - 'thrust_cmd'
    - 'thrust_applied'
    - 'fault_state'
    - 'reference'
    - 'markers'
    - 'disturbance'
    - 'diagnostics'
    - 'fault_estimate'
    - 'fault_stuck_thrust'
    - 'imu'
    - 'mocap'
    - 'sensors_sent'
    - 'state_estimate'
    expected_messages: 1000
    expected_roles:
    - 'clock'
    - 'state_in'
    - 'sensors_sent'
    - 'state_estimate'
    - 'state_delayed'
    - 'effort'
    - 'thrust_cmd'
    - 'thrust_applied'
    - 'fault_state'
    log_time: 'stamp'
    metadata_json: '{"scenario": {"name": "hover_fault_suite", "duration": 5.0, "control_rate":
      200.0, "initial_state": {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0,
      "vz": 0.0, "roll": 0.0, "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw":
      0.0, "yaw_rate": 0.0}, "reference": {"x": 0.0, "y": 0.0, "z": 0.0, "yaw": 0.0},
      "faults": [{"rotor": 1, "k": 0.7, "start": 1.0, "end": null}], "delays": {"x":
      0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0, "vz": 0.0, "roll": 0.0, "roll_rate":
      0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw": 0.0, "yaw_rate": 0.0}, "controller":
      {"name": "ftsmc", "params": {"x": {"lam": 1.0, "ki": 0.0, "switch_gain": 3.0,
      "boundary": 1.0, "integral_limit": 2.0}, "y": {"lam": 1.0, "ki": 0.0, "switch_gain":
      3.0, "boundary": 1.0, "integral_limit": 2.0}, "z": {"lam": 2.0, "ki": 0.5, "switch_gain":
      4.0, "boundary": 1.0, "integral_limit": 2.0}, "roll": {"lam": 6.0, "ki": 4.0,
      "switch_gain": 40.0, "boundary": 2.0, "integral_limit": 0.5}, "pitch": {"lam":
      6.0, "ki": 4.0, "switch_gain": 40.0, "boundary": 2.0, "integral_limit": 0.5},
      "yaw": {"lam": 4.0, "ki": 2.0, "switch_gain": 10.0, "boundary": 1.0, "integral_limit":
      0.5}, "max_tilt": 0.4363, "switching": "sat"}}, "source": "/work/main/msg_configs/scenarios/hover_fault_suite.yaml",
      "seed": 7, "sensors": {"imu": {"rate": 1000.0, "gyro_noise": 0.005, "gyro_bias":
      [0.01, -0.01, 0.0], "accel_noise": 0.05, "accel_bias": [0.0, 0.0, 0.1]}, "mocap":
      {"rate": 100.0, "latency": 0.012, "position_noise": 0.001, "attitude_noise":
      0.002, "dropout": 0.01}}, "state_estimator": {"name": "ekf", "params": {"gyro_noise":
      0.005, "accel_noise": 0.05, "gyro_bias_walk": 0.002, "accel_bias_walk": 0.02,
      "position_noise": 0.001, "attitude_noise": 0.002, "initial_position_std": 0.05,
      "initial_velocity_std": 0.1, "initial_attitude_std": 0.05, "initial_gyro_bias_std":
      0.02, "initial_accel_bias_std": 0.2, "gate": 30.0, "history": 0.25, "mocap_timeout":
      0.05, "imu_timeout": 0.02, "lost_accel": 10.0, "lost_angular_accel": 50.0, "frozen_change":
      1e-09}}}, "vehicle": {"name": "os4", "mass": 0.65, "arm_length": 0.23, "inertia_x":
      0.0075, "inertia_y": 0.0075, "inertia_z": 0.013, "rotor_inertia": 6e-05, "thrust_coeff":
      3.13e-05, "drag_coeff": 7.5e-07, "gravity": 9.81, "max_thrust": 2.54, "rotor_x":
      [0.23, 0.0, -0.23, 0.0], "rotor_y": [0.0, -0.23, 0.0, 0.23], "rotor_z": [0.0,
      0.0, 0.0, 0.0], "rotor_spin": [-1.0, 1.0, -1.0, 1.0], "command": "newtons",
      "pwm_min": 1000.0, "pwm_max": 2000.0, "curve_cr": 0.0, "curve_wb": 0.0, "motor_time_constant":
      0.0}, "realtime": false, "no_plant": false, "markers_every": 10}'
    compression: 'zstd'
    live_port: 0
state_estimator:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    health_period: 0.0
    vehicle:
      name: 'os4'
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
      rotor_x:
      - 0.23
      - 0.0
      - -0.23
      - 0.0
      rotor_y:
      - 0.0
      - -0.23
      - 0.0
      - 0.23
      rotor_z:
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      rotor_spin:
      - -1.0
      - 1.0
      - -1.0
      - 1.0
      command: 'newtons'
      pwm_min: 1000.0
      pwm_max: 2000.0
      curve_cr: 0.0
      curve_wb: 0.0
      motor_time_constant: 0.0
    control_rate: 200.0
    state_estimator: 'ekf'
    ekf:
      gyro_noise: 0.005
      accel_noise: 0.05
      gyro_bias_walk: 0.002
      accel_bias_walk: 0.02
      position_noise: 0.001
      attitude_noise: 0.002
      initial_position_std: 0.05
      initial_velocity_std: 0.1
      initial_attitude_std: 0.05
      initial_gyro_bias_std: 0.02
      initial_accel_bias_std: 0.2
      gate: 30.0
      history: 0.25
      mocap_timeout: 0.05
      imu_timeout: 0.02
      lost_accel: 10.0
      lost_angular_accel: 50.0
      frozen_change: 1.0e-09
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
    announced: true
    min_subscribers:
      state_estimate: 2
      diagnostics: 1
delay:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    health_period: 0.0
    delay:
      x: 0.0
      vx: 0.0
      y: 0.0
      vy: 0.0
      z: 0.0
      vz: 0.0
      roll: 0.0
      roll_rate: 0.0
      pitch: 0.0
      pitch_rate: 0.0
      yaw: 0.0
      yaw_rate: 0.0
    sensors: '{}'
    seed: 7
    feedback: 'state_estimate'
    min_subscribers:
      state_delayed: 2
fault_estimator:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    min_subscribers:
      diagnostics: 1
      fault_stuck_thrust: 1
fault_injector:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    health_period: 0.0
    faults: '[{"rotor": 1, "k": 0.7, "start": 1.0, "end": null}]'
    time_origin: 'zero'
    min_subscribers:
      thrust_applied: 2
      fault_state: 1
smc_controller:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    health_period: 0.0
    vehicle:
      name: 'os4'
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
      rotor_x:
      - 0.23
      - 0.0
      - -0.23
      - 0.0
      rotor_y:
      - 0.0
      - -0.23
      - 0.0
      - 0.23
      rotor_z:
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      rotor_spin:
      - -1.0
      - 1.0
      - -1.0
      - 1.0
      command: 'newtons'
      pwm_min: 1000.0
      pwm_max: 2000.0
      curve_cr: 0.0
      curve_wb: 0.0
      motor_time_constant: 0.0
    controller: 'ftsmc'
    ftsmc:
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
      switching: 'sat'
    reference:
      x: 0.0
      y: 0.0
      z: 0.0
      yaw: 0.0
    control_rate: 200.0
    fallback:
      stale_after: 0.0
    wait_for_fault_state: true
    estimator: 'oracle'
    min_subscribers:
      effort: 1
      thrust_cmd: 2
      diagnostics: 1
plant:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    vehicle:
      name: 'os4'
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
      rotor_x:
      - 0.23
      - 0.0
      - -0.23
      - 0.0
      rotor_y:
      - 0.0
      - -0.23
      - 0.0
      - 0.23
      rotor_z:
      - 0.0
      - 0.0
      - 0.0
      - 0.0
      rotor_spin:
      - -1.0
      - 1.0
      - -1.0
      - 1.0
      command: 'newtons'
      pwm_min: 1000.0
      pwm_max: 2000.0
      curve_cr: 0.0
      curve_wb: 0.0
      motor_time_constant: 0.0
    rotor:
      enabled: false
      motor_inertia: 6.0e-05
      torque_constant: 0.0043
      resistance: 0.67
    substeps: 5
    duration: 5.0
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
    step_timeout: 5.0
    markers_every: 10
    reference:
      x: 0.0
      y: 0.0
      z: 0.0
      yaw: 0.0
    disturbance: '{}'
    seed: 7
    sensor_suite: '{"imu": {"rate": 1000.0, "gyro_noise": 0.005, "gyro_bias": [0.01,
      -0.01, 0.0], "accel_noise": 0.05, "accel_bias": [0.0, 0.0, 0.1]}, "mocap": {"rate":
      100.0, "latency": 0.012, "position_noise": 0.001, "attitude_noise": 0.002, "dropout":
      0.01}}'
    min_subscribers:
      clock: 1
      state_in: 1
      markers: 1
      sensors_sent: 2
      imu: 2
      mocap: 2
