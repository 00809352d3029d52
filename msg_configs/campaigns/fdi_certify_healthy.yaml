name: fdi_certify_healthy
description: >
  False alarms, certified: fdi_certify's flight with every rotor healthy, 320 runs at each noise
  level 0 to 4, the Table I delays scaled from 0 to 2, gusts or none, and the plant's mass and
  inertias up to 20 % off the model either way.
base: hover_fault_ekf
set:
  duration: 5.0
  estimator: mm
  faults: []
  delays: table1
  disturbance: {gust: {std: [0.0, 0.0, 0.0], tau: 1.0}}
grid:
  sensors:
    - {}
    - {noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
               pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}}
    - {noise: {x: 0.02, y: 0.02, z: 0.02, vx: 0.04, vy: 0.04, vz: 0.04, roll: 0.004,
               pitch: 0.004, yaw: 0.004, roll_rate: 0.02, pitch_rate: 0.02, yaw_rate: 0.02}}
    - {noise: {x: 0.03, y: 0.03, z: 0.03, vx: 0.06, vy: 0.06, vz: 0.06, roll: 0.006,
               pitch: 0.006, yaw: 0.006, roll_rate: 0.03, pitch_rate: 0.03, yaw_rate: 0.03}}
    - {noise: {x: 0.04, y: 0.04, z: 0.04, vx: 0.08, vy: 0.08, vz: 0.08, roll: 0.008,
               pitch: 0.008, yaw: 0.008, roll_rate: 0.04, pitch_rate: 0.04, yaw_rate: 0.04}}
random:
  n: 320
  seed: 3232
  vary:
    plant.mass: {uniform: [0.52, 0.78]}        # the model: 0.65 kg, 7.5e-3, 7.5e-3, 1.3e-2 kg m^2
    plant.inertia_x: {uniform: [0.006, 0.009]}
    plant.inertia_y: {uniform: [0.006, 0.009]}
    plant.inertia_z: {uniform: [0.0104, 0.0156]}
    delays.scale: {uniform: [0.0, 2.0]}
    disturbance.gust.std: {choice: [[0.0, 0.0, 0.0], [0.2, 0.2, 0.05]]}
