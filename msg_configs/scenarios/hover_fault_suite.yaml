name: hover_fault_suite
description: hover_fault flown on the rig's sensors. Rotor 1 loses 30 % of its thrust at
  t = 1 s, as in hover_fault, but the controller is fed the inertial EKF's estimate from a
  1 kHz IMU (noise and bias) and a 100 Hz motion capture (12 ms late, 1 % of poses lost)
  instead of the true state; the sensors are docs/SCENARIOS.md's sensor suite.
duration: 5.0
control_rate: 200.0
initial_state: {}
reference: {x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.7, start: 1.0, end: null}
delays: none
sensors:
  imu:   {rate: 1000.0, gyro_noise: 0.005, gyro_bias: [0.01, -0.01, 0.0],
          accel_noise: 0.05, accel_bias: [0.0, 0.0, 0.1]}
  mocap: {rate: 100.0, latency: 0.012, position_noise: 0.001, attitude_noise: 0.002,
          dropout: 0.01}
seed: 7
state_estimator: ekf
