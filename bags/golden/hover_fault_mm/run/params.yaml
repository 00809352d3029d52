recorder:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    bag_path: '/tmp/quad-ftc-bless-hover_fault_mm-g2u92vmx/hover_fault_mm'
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
    expected_messages: 4000
    expected_roles:
    - 'clock'
    - 'state_in'
    - 'state_delayed'
    - 'fault_estimate'
    - 'effort'
    - 'thrust_cmd'
    - 'thrust_applied'
    - 'fault_state'
    log_time: 'stamp'
    metadata_json: '{"scenario": {"name": "hover_fault_mm", "duration": 20.0, "control_rate":
      200.0, "initial_state": {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0,
      "vz": 0.0, "roll": 0.0, "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw":
      0.0, "yaw_rate": 0.0}, "reference": {"x": 0.0, "y": 0.0, "z": 0.0, "yaw": 0.0},
      "faults": [{"rotor": 1, "k": 0.7, "start": 1.0, "end": null}], "delays": {"x":
      0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0, "vz": 0.0, "roll": 0.0, "roll_rate":
      0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw": 0.0, "yaw_rate": 0.0}, "controller":
      {"name": "aftsmc", "params": {"x": {"lam": 1.0, "ki": 0.0, "switch_gain": 3.0,
      "boundary": 1.0, "integral_limit": 2.0}, "y": {"lam": 1.0, "ki": 0.0, "switch_gain":
      3.0, "boundary": 1.0, "integral_limit": 2.0}, "z": {"lam": 2.0, "ki": 0.5, "switch_gain":
      4.0, "boundary": 1.0, "integral_limit": 2.0}, "roll": {"lam": 6.0, "ki": 4.0,
      "switch_gain": 40.0, "boundary": 2.0, "integral_limit": 0.5}, "pitch": {"lam":
      6.0, "ki": 4.0, "switch_gain": 40.0, "boundary": 2.0, "integral_limit": 0.5},
      "yaw": {"lam": 4.0, "ki": 2.0, "switch_gain": 10.0, "boundary": 1.0, "integral_limit":
      0.5}, "max_tilt": 0.4363, "switching": "sat", "detection_delay": 0.005, "min_effectiveness":
      0.1}}, "source": "/work/main/msg_configs/scenarios/hover_fault_mm.yaml", "estimator":
      {"name": "mm", "params": {"false_alarm_rate": 0.001, "block": 0.05, "warmup":
      0.5, "noise_memory": 2.0, "rate_noise_floor": 0.002, "velocity_noise_floor":
      0.004, "model_error": 0.2, "release_level": 0.1, "release_blocks": 2, "memory":
      0.5, "kind_margin": 10.0, "kind_ratio": 4.0, "isolation_lead": 0.5, "isolation_blocks":
      4, "angular_error": 0.05, "coupling_error": 0.3}}}, "vehicle": {"name": "os4",
      "mass": 0.65, "arm_length": 0.23, "inertia_x": 0.0075, "inertia_y": 0.0075,
      "inertia_z": 0.013, "rotor_inertia": 6e-05, "thrust_coeff": 3.13e-05, "drag_coeff":
      7.5e-07, "gravity": 9.81, "max_thrust": 2.54, "rotor_x": [0.23, 0.0, -0.23,
      0.0], "rotor_y": [0.0, -0.23, 0.0, 0.23], "rotor_z": [0.0, 0.0, 0.0, 0.0], "rotor_spin":
      [-1.0, 1.0, -1.0, 1.0], "command": "newtons", "pwm_min": 1000.0, "pwm_max":
      2000.0, "curve_cr": 0.0, "curve_wb": 0.0, "motor_time_constant": 0.0}, "realtime":
      false, "no_plant": false, "markers_every": 10}'
    compression: 'zstd'
    live_port: 0
state_estimator:
  ros__parameters:
    topic_map: '/work/main/msg_configs/topics/sim.yaml'
    min_subscribers:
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
    seed: 0
    feedback: 'state_in'
    min_subscribers:
      state_delayed: 3
fault_estimator:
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
    estimator: 'mm'
    mm:
      false_alarm_rate: 0.001
      block: 0.05
      warmup: 0.5
      noise_memory: 2.0
      rate_noise_floor: 0.002
      velocity_noise_floor: 0.004
      model_error: 0.2
      release_level: 0.1
      release_blocks: 2
      memory: 0.5
      kind_margin: 10.0
      kind_ratio: 4.0
      isolation_lead: 0.5
      isolation_blocks: 4
      angular_error: 0.05
      coupling_error: 0.3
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
    wait_for_command: true
    command_lag: 1
    min_subscribers:
      fault_estimate: 2
      diagnostics: 1
      fault_stuck_thrust: 2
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
    controller: 'aftsmc'
    aftsmc:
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
      detection_delay: 0.005
      min_effectiveness: 0.1
    reference:
      x: 0.0
      y: 0.0
      z: 0.0
      yaw: 0.0
    control_rate: 200.0
    fallback:
      stale_after: 0.0
    wait_for_fault_state: true
    estimator: 'mm'
    min_subscribers:
      effort: 1
      thrust_cmd: 3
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
    step_timeout: 5.0
    markers_every: 10
    reference:
      x: 0.0
      y: 0.0
      z: 0.0
      yaw: 0.0
    disturbance: '{}'
    seed: 0
    sensor_suite: '{}'
    min_subscribers:
      clock: 1
      state_in: 2
      markers: 1
