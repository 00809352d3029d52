name: fdi_inertia
description: >
  Loss isolation against the vehicle description's inertias: fdi_certify's loss of
  effectiveness (a random rotor of 1..3 at a random time, 1.5 to 2.5 s, and k, 0.5 to 0.8) at
  noise level 0, without gusts, the Table I delays, the plant's mass up to 20 % off the model
  either way and its three inertias scaled together from 0.8 to 1.2 of the model's; its own
  seeds (a first draw, seed 3301, was looked at before mm's angular error was chosen, a
  second, 3311, before its coupling error was: these runs are a third).
base: hover_fault_ekf
set:
  duration: 5.0
  estimator: mm
  delays: table1
grid:
  faults:
    - [{rotor: 1, k: 0.7, start: 2.0}]
  plant:                                 # the model: 7.5e-3, 7.5e-3, 1.3e-2 kg m^2
    - {inertia_x: 0.006, inertia_y: 0.006, inertia_z: 0.0104}
    - {inertia_x: 0.006375, inertia_y: 0.006375, inertia_z: 0.01105}
    - {inertia_x: 0.00675, inertia_y: 0.00675, inertia_z: 0.0117}
    - {inertia_x: 0.007125, inertia_y: 0.007125, inertia_z: 0.01235}
    - {inertia_x: 0.0075, inertia_y: 0.0075, inertia_z: 0.013}
    - {inertia_x: 0.007875, inertia_y: 0.007875, inertia_z: 0.01365}
    - {inertia_x: 0.00825, inertia_y: 0.00825, inertia_z: 0.0143}
    - {inertia_x: 0.008625, inertia_y: 0.008625, inertia_z: 0.01495}
    - {inertia_x: 0.009, inertia_y: 0.009, inertia_z: 0.0156}
random:
  n: 60
  seed: 3321
  vary:
    faults.0.rotor: {choice: [1, 2, 3]}
    faults.*.start: {uniform: [1.5, 2.5]}
    faults.0.k: {uniform: [0.5, 0.8]}
    plant.mass: {uniform: [0.52, 0.78]}        # the model: 0.65 kg
