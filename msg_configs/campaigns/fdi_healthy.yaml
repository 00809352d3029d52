name: fdi_healthy
description: >
  False alarms of the effectiveness EKF: the active FT-SMC flown on it over the paper's 10 m
  step, 8 s, with every rotor healthy, at noise levels 0, 0.5 and 1, the Table I delays scaled
  from 0 to 2, gusts or none, and the plant's mass 10 % off the model either way.
base: paper_fig4_aftsmc_ekf
set:
  duration: 8.0
  faults: []
  disturbance: {gust: {std: [0.0, 0.0, 0.0], tau: 1.0}}
grid:
  sensors:
    - {}
    - {noise: {x: 0.005, y: 0.005, z: 0.005, vx: 0.01, vy: 0.01, vz: 0.01, roll: 0.001,
               pitch: 0.001, yaw: 0.001, roll_rate: 0.005, pitch_rate: 0.005, yaw_rate: 0.005}}
    - {noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
               pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}}
random:
  n: 34
  seed: 23
  vary:
    plant.mass: {uniform: [0.585, 0.715]}
    delays.scale: {uniform: [0.0, 2.0]}
    disturbance.gust.std: {choice: [[0.0, 0.0, 0.0], [0.2, 0.2, 0.05]]}
