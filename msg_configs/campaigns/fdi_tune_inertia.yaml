name: fdi_tune_inertia
description: >
  What the multiple-model estimator's angular error was chosen on: fdi_certify's loss of
  effectiveness and ramp (a random rotor of 1..3 at a random time, 1.5 to 2.5 s, and k, 0.5
  to 0.8) at noise levels 0 to 2, the Table I delays scaled from 0 to 2, gusts or none, the
  plant's mass and each of its three inertias drawn up to 20 % off the model either way; its
  own seeds.
base: hover_fault_ekf
set:
  duration: 5.0
  estimator: mm
  delays: table1
  disturbance: {gust: {std: [0.0, 0.0, 0.0], tau: 1.0}}
grid:
  faults:
    - [{rotor: 1, k: 0.7, start: 2.0}]
    - [{rotor: 1, kind: ramp, k: 0.7, ramp: 1.0, start: 2.0}]
  sensors:
    - {}
    - {noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
               pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}}
    - {noise: {x: 0.02, y: 0.02, z: 0.02, vx: 0.04, vy: 0.04, vz: 0.04, roll: 0.004,
               pitch: 0.004, yaw: 0.004, roll_rate: 0.02, pitch_rate: 0.02, yaw_rate: 0.02}}
random:
  n: 80
  seed: 3401
  vary:
    faults.0.rotor: {choice: [1, 2, 3]}
    faults.*.start: {uniform: [1.5, 2.5]}
    faults.0.k: {uniform: [0.5, 0.8]}
    plant.mass: {uniform: [0.52, 0.78]}        # the model: 0.65 kg, 7.5e-3, 7.5e-3, 1.3e-2 kg m^2
    plant.inertia_x: {uniform: [0.006, 0.009]}
    plant.inertia_y: {uniform: [0.006, 0.009]}
    plant.inertia_z: {uniform: [0.0104, 0.0156]}
    delays.scale: {uniform: [0.0, 2.0]}
    disturbance.gust.std: {choice: [[0.0, 0.0, 0.0], [0.2, 0.2, 0.05]]}
