recorder:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    bag_path: /tmp/quad-ftc-bless-fig4_real_world-juto6nkv/fig4_real_world
    roles:
    - clock
    - state_in
    - state_delayed
    - effort
    - thrust_cmd
    - thrust_applied
    - fault_state
    - reference
    - markers
    - disturbance
    expected_messages: 4000
    expected_roles:
    - clock
    - state_in
    - disturbance
    - state_delayed
    - effort
    - thrust_cmd
    - thrust_applied
    - fault_state
    log_time: stamp
    metadata_json: '{"scenario": {"name": "fig4_real_world", "duration": 20.0, "control_rate":
      200.0, "initial_state": {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0,
      "vz": 0.0, "roll": 0.0, "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw":
      0.0, "yaw_rate": 0.0}, "reference": {"x": 10.0, "y": 10.0, "z": 0.0, "yaw":
      0.0}, "faults": [{"rotor": 3, "k": 0.8, "start": 4.0, "end": null, "kind": "ramp",
      "ramp": 3.0}, {"rotor": 2, "start": 12.0, "end": 13.0, "kind": "stuck", "thrust":
      1.7}, {"rotor": 1, "k": 0.6, "start": 15.0, "end": 17.0, "kind": "intermittent",
      "period": 0.5, "duty": 0.2}], "delays": {"x": 0.25, "vx": 0.01, "y": 0.35, "vy":
      0.01, "z": 0.1, "vz": 0.01, "roll": 0.045, "roll_rate": 0.0, "pitch": 0.045,
      "pitch_rate": 0.0, "yaw": 0.005, "yaw_rate": 0.0}, "controller": {"name": "ftsmc",
      "params": {"x": {"lam": 1.0, "ki": 0.0, "switch_gain": 3.0, "boundary": 1.0,
      "integral_limit": 2.0}, "y": {"lam": 1.0, "ki": 0.0, "switch_gain": 3.0, "boundary":
      1.0, "integral_limit": 2.0}, "z": {"lam": 2.0, "ki": 0.5, "switch_gain": 4.0,
      "boundary": 1.0, "integral_limit": 2.0}, "roll": {"lam": 6.0, "ki": 4.0, "switch_gain":
      40.0, "boundary": 2.0, "integral_limit": 0.5}, "pitch": {"lam": 6.0, "ki": 4.0,
      "switch_gain": 40.0, "boundary": 2.0, "integral_limit": 0.5}, "yaw": {"lam":
      4.0, "ki": 2.0, "switch_gain": 10.0, "boundary": 1.0, "integral_limit": 0.5},
      "max_tilt": 0.4363, "switching": "sat"}}, "source": "/work/main/msg_configs/scenarios/fig4_real_world.yaml",
      "seed": 2026, "sensors": {"noise": {"x": 0.01, "vx": 0.02, "y": 0.01, "vy":
      0.02, "z": 0.005, "vz": 0.02, "roll": 0.002, "pitch": 0.002, "yaw": 0.002},
      "bias": {"z": 0.02}, "dropout": 0.02}, "disturbance": {"force": [0.2, -0.1,
      0.0], "gust": {"std": [0.15, 0.15, 0.05], "tau": 1.0}}, "plant": {"mass": 0.7,
      "inertia_z": 0.014}}, "vehicle": {"mass": 0.65, "arm_length": 0.23, "inertia_x":
      0.0075, "inertia_y": 0.0075, "inertia_z": 0.013, "rotor_inertia": 6e-05, "thrust_coeff":
      3.13e-05, "drag_coeff": 7.5e-07, "gravity": 9.81, "max_thrust": 2.54}, "realtime":
      false, "no_plant": false, "markers_every": 10}'
    compression: zstd
delay:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    health_period: 0.0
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
    sensors: '{"noise": {"x": 0.01, "vx": 0.02, "y": 0.01, "vy": 0.02, "z": 0.005,
      "vz": 0.02, "roll": 0.002, "pitch": 0.002, "yaw": 0.002}, "bias": {"z": 0.02},
      "dropout": 0.02}'
    seed: 2026
    min_subscribers:
      state_delayed: 2
fault_injector:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    health_period: 0.0
    faults: '[{"rotor": 3, "k": 0.8, "start": 4.0, "end": null, "kind": "ramp", "ramp":
      3.0}, {"rotor": 2, "start": 12.0, "end": 13.0, "kind": "stuck", "thrust": 1.7},
      {"rotor": 1, "k": 0.6, "start": 15.0, "end": 17.0, "kind": "intermittent", "period":
      0.5, "duty": 0.2}]'
    time_origin: zero
    min_subscribers:
      thrust_applied: 2
      fault_state: 1
smc_controller:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    health_period: 0.0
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
    controller: ftsmc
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
      switching: sat
    reference:
      x: 10.0
      y: 10.0
      z: 0.0
      yaw: 0.0
    control_rate: 200.0
    fallback:
      stale_after: 0.0
    wait_for_fault_state: true
    min_subscribers:
      effort: 1
      thrust_cmd: 2
plant:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    vehicle:
      mass: 0.7
      arm_length: 0.23
      inertia_x: 0.0075
      inertia_y: 0.0075
      inertia_z: 0.014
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
    step_timeout: 5.0
    markers_every: 10
    reference:
      x: 10.0
      y: 10.0
      z: 0.0
      yaw: 0.0
    disturbance: '{"force": [0.2, -0.1, 0.0], "gust": {"std": [0.15, 0.15, 0.05],
      "tau": 1.0}}'
    seed: 2026
    min_subscribers:
      clock: 1
      state_in: 2
      markers: 1
      disturbance: 1
