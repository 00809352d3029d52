name: fdi_certify
description: >
  The certification of the fault estimators, on runs none was tuned on: the active FT-SMC
  flown on the estimator in hover, 5 s, under a loss of effectiveness, a ramp (its detection
  timed from when its loss reaches 0.1), an intermittent loss (0.4 s on, 0.4 s off, to the
  end) or two rotors failing at the same instant (the second, rotor 4, at k = 0.7), on a random
  rotor of 1..3 at a random time (1.5 to 2.5 s) and k (0.5 to 0.8), at noise levels 0 to 4, the
  Table I delays scaled from 0 to 2, gusts or none, and the plant's mass and inertias up to 20 %
  off the model either way. Healthy runs are fdi_certify_healthy's, stuck rotors
  fdi_certify_stuck's; every draw's seeds differ from fdi_tune's and
  fdi_tune_inertia's. Three draws of the four were flown, and their misses looked at, before
  a setting was chosen: seeds 3201 to 3203 before mm's isolation over several blocks was
  chosen on fdi_tune, 3211 to 3213 before its angular error was chosen on fdi_tune_inertia,
  3221 to 3223 before its coupling error was chosen there; these runs are a fourth draw.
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
    - [{rotor: 1, kind: intermittent, k: 0.7, period: 0.8, duty: 0.5, start: 2.0}]
    - [{rotor: 1, k: 0.7, start: 2.0}, {rotor: 4, k: 0.7, start: 2.0}]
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
  n: 330
  seed: 3231
  vary:
    faults.0.rotor: {choice: [1, 2, 3]}       # rotor 4 fails as the second of a pair
    faults.*.start: {uniform: [1.5, 2.5]}      # both rotors of a pair at one instant
    faults.0.k: {uniform: [0.5, 0.8]}
    plant.mass: {uniform: [0.52, 0.78]}        # the model: 0.65 kg, 7.5e-3, 7.5e-3, 1.3e-2 kg m^2
    plant.inertia_x: {uniform: [0.006, 0.009]}
    plant.inertia_y: {uniform: [0.006, 0.009]}
    plant.inertia_z: {uniform: [0.0104, 0.0156]}
    delays.scale: {uniform: [0.0, 2.0]}
    disturbance.gust.std: {choice: [[0.0, 0.0, 0.0], [0.2, 0.2, 0.05]]}
