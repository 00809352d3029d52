plant:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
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
    step_timeout: 5.0
    min_subscribers:
      clock: 1
      state_in: 2
delay:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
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
    min_subscribers:
      state_delayed: 2
fault_injector:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    health_period: 0.0
    faults: '[{"rotor": 1, "k": 0.75, "start": 2.0, "end": null}]'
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
    controller: lqr
    lqr:
      q:
        x: 0.25
        vx: 0.25
        y: 0.25
        vy: 0.25
        z: 100.0
        vz: 4.0
        roll: 25.0
        roll_rate: 1.0
        pitch: 25.0
        pitch_rate: 1.0
        yaw: 100.0
        yaw_rate: 1.0
      r:
        u1: 0.25
        u2: 1.0
        u3: 1.0
        u4: 400.0
      max_tilt: 0.4363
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
recorder:
  ros__parameters:
    topic_map: /work/main/msg_configs/topics/sim.yaml
    bag_path: /tmp/quad-ftc-bless-paper_fig4_lqr-ov100sck/paper_fig4_lqr
    roles:
    - clock
    - state_in
    - state_delayed
    - effort
    - thrust_cmd
    - thrust_applied
    - fault_state
    - reference
    expected_messages: 4000
    expected_roles:
    - clock
    - state_in
    - state_delayed
    - effort
    - thrust_cmd
    - thrust_applied
    - fault_state
    log_time: stamp
    metadata_json: '{"scenario": {"name": "paper_fig4_lqr", "duration": 20.0, "control_rate":
      200.0, "initial_state": {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0,
      "vz": 0.0, "roll": 0.0, "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw":
      0.0, "yaw_rate": 0.0}, "reference": {"x": 10.0, "y": 10.0, "z": 0.0, "yaw":
      0.0}, "faults": [{"rotor": 1, "k": 0.75, "start": 2.0, "end": null}], "delays":
      {"x": 0.0, "vx": 0.0, "y": 0.0, "vy": 0.0, "z": 0.0, "vz": 0.0, "roll": 0.0,
      "roll_rate": 0.0, "pitch": 0.0, "pitch_rate": 0.0, "yaw": 0.0, "yaw_rate": 0.0},
      "controller": {"name": "lqr", "params": {"q": {"x": 0.25, "vx": 0.25, "y": 0.25,
      "vy": 0.25, "z": 100.0, "vz": 4.0, "roll": 25.0, "roll_rate": 1.0, "pitch":
      25.0, "pitch_rate": 1.0, "yaw": 100.0, "yaw_rate": 1.0}, "r": {"u1": 0.25, "u2":
      1.0, "u3": 1.0, "u4": 400.0}, "max_tilt": 0.4363}}, "source": "/work/main/msg_configs/scenarios/paper_fig4_lqr.yaml"},
      "vehicle": {"mass": 0.65, "arm_length": 0.23, "inertia_x": 0.0075, "inertia_y":
      0.0075, "inertia_z": 0.013, "rotor_inertia": 6e-05, "thrust_coeff": 3.13e-05,
      "drag_coeff": 7.5e-07, "gravity": 9.81, "max_thrust": 2.54}, "realtime": false,
      "no_plant": false}'
    compression: zstd
