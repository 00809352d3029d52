name: fdi_stuck
description: >
  A stuck rotor under the effectiveness EKF: the active FT-SMC flown on it over the paper's
  10 m step, 8 s, with a random rotor of 1..4 stuck at a random thrust (0.8 to 2.2 N; hover is
  1.59 N) from a random time, at noise levels 0, 1 and 2 with the Table I delays. The EKF
  models a loss of effectiveness, not a stuck thrust: this campaign measures what it makes of
  one.
base: paper_fig4_aftsmc_ekf
set:
  duration: 8.0
  faults: [{rotor: 1, kind: stuck, thrust: 1.2, start: 2.0}]
grid:
  sensors:
    - {}
    - {noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
               pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}}
    - {noise: {x: 0.02, y: 0.02, z: 0.02, vx: 0.04, vy: 0.04, vz: 0.04, roll: 0.004,
               pitch: 0.004, yaw: 0.004, roll_rate: 0.02, pitch_rate: 0.02, yaw_rate: 0.02}}
random:
  n: 16
  seed: 24
  vary:
    faults.0.rotor: {choice: [1, 2, 3, 4]}
    faults.0.start: {uniform: [1.5, 4.0]}
    faults.0.thrust: {uniform: [0.8, 2.2]}
