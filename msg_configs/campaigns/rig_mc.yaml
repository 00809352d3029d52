name: rig_mc
description: >
  The paper's loss of effectiveness in hover (hover_fault_suite: a random rotor at a random
  time and k) flown by the active FT-SMC on the rig's sensors through the inertial EKF, 5 s,
  the suite's noise and motion-capture latency drawn from half to twice the bundled suite's,
  gyro biases up to 0.02 rad/s, a vertical accelerometer bias up to 0.2 m/s^2 and 0 to 5 %
  of the poses lost, under no sensor fault or one of: a 1 s motion-capture outage or freeze, a 0.2 s IMU
  freeze, or a 1 m/s^2 step of the vertical accelerometer's bias, each from t = 2 s.
base: hover_fault_suite
set:
  controller: aftsmc
grid:
  sensors.faults:
    - []
    - [{sensor: mocap, kind: outage, start: 2.0, end: 3.0}]
    - [{sensor: mocap, kind: freeze, start: 2.0, end: 3.0}]
    - [{sensor: imu, kind: freeze, start: 2.0, end: 2.2}]
    - [{sensor: imu, kind: bias_step, channel: accel_z, value: 1.0, start: 2.0}]
random:
  n: 200
  seed: 3501
  vary:
    faults.0.rotor: {choice: [1, 2, 3, 4]}
    faults.0.start: {uniform: [1.0, 3.0]}
    faults.0.k: {uniform: [0.6, 1.0]}
    sensors.imu.gyro_noise: {uniform: [0.0025, 0.01]}
    sensors.imu.accel_noise: {uniform: [0.025, 0.1]}
    sensors.imu.gyro_bias.0: {uniform: [-0.02, 0.02]}
    sensors.imu.gyro_bias.1: {uniform: [-0.02, 0.02]}
    sensors.imu.accel_bias.2: {uniform: [-0.2, 0.2]}
    sensors.mocap.latency: {uniform: [0.006, 0.024]}
    sensors.mocap.dropout: {uniform: [0.0, 0.05]}
    sensors.mocap.position_noise: {uniform: [0.0005, 0.002]}
    sensors.mocap.attitude_noise: {uniform: [0.001, 0.004]}
