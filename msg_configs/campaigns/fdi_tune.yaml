name: fdi_tune
description: >
  What the multiple-model estimator's settings were chosen on (its noise floors, model error
  and release): fdi_certify's flight and fault kinds, a stuck rotor and healthy rotors among
  them, at noise levels 0 to 2, the Table I delays, and the plant's mass 10 % off the model
  either way; its own seeds.
base: hover_fault_ekf
set:
  duration: 5.0
  estimator: mm
  delays: table1
grid:
  faults:
    - [{rotor: 1, k: 1.0, start: 2.0}]
    - [{rotor: 1, k: 0.7, start: 2.0}]
    - [{rotor: 1, kind: ramp, k: 0.7, ramp: 1.0, start: 2.0}]
    - [{rotor: 1, kind: intermittent, k: 0.7, period: 0.8, duty: 0.5, start: 2.0}]
    - [{rotor: 1, k: 0.7, start: 2.0}, {rotor: 4, k: 0.7, start: 2.0}]
  sensors:
    - {}
    - {noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
               pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}}
    - {noise: {x: 0.02, y: 0.02, z: 0.02, vx: 0.04, vy: 0.04, vz: 0.04, roll: 0.004,
               pitch: 0.004, yaw: 0.004, roll_rate: 0.02, pitch_rate: 0.02, yaw_rate: 0.02}}
random:
  n: 24
  seed: 3101
  vary:
    faults.0.rotor: {choice: [1, 2, 3]}
    faults.*.start: {uniform: [1.5, 2.5]}
    plant.mass: {uniform: [0.585, 0.715]}
