name: fdi_mc
description: >
  Fault detection and isolation in the loop: the active FT-SMC flown on the effectiveness EKF
  over the paper's 10 m step, 8 s, under a loss of effectiveness, a ramp, an intermittent loss
  or two rotors at once (the second: rotor 4 at k = 0.8), on a random rotor of 1..3 at a random
  time and effectiveness (k in [0.6, 0.95]), at noise levels 0 to 4, with the Table I delays scaled from 0 to 2, gusts or none,
  and the plant's mass 10 % off the model either way. Each run records its threshold sweep
  (alarm level, first declaration at each threshold), from which the trade-off of detection
  time against false alarms is drawn. A stuck rotor has no k: its runs are fdi_stuck's.
base: paper_fig4_aftsmc_ekf
set:
  duration: 8.0
  disturbance: {gust: {std: [0.0, 0.0, 0.0], tau: 1.0}}
grid:
  faults:
    - [{rotor: 1, k: 0.75, start: 2.0}]
    - [{rotor: 1, kind: ramp, k: 0.75, ramp: 1.0, start: 2.0}]
    - [{rotor: 1, kind: intermittent, k: 0.75, period: 1.0, duty: 0.5, start: 2.0, end: 6.0}]
    - [{rotor: 1, k: 0.75, start: 2.0}, {rotor: 4, k: 0.8, start: 2.0}]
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
  n: 40
  seed: 22
  vary:
    faults.0.rotor: {choice: [1, 2, 3]}       # rotor 4 fails as the second of a pair
    faults.*.start: {uniform: [1.5, 4.0]}      # both rotors of a pair at one instant
    faults.0.k: {uniform: [0.6, 0.95]}
    plant.mass: {uniform: [0.585, 0.715]}
    delays.scale: {uniform: [0.0, 2.0]}
    disturbance.gust.std: {choice: [[0.0, 0.0, 0.0], [0.2, 0.2, 0.05]]}
