name: fdi_realtime
description: The fault estimator on the wall clock. Hovering, rotor 3 loses 30 % of its thrust
  at t = 1 s, 3 s, flown by the active FT-SMC on the effectiveness EKF; made for
  `quad-ftc run --realtime`, where the estimator pairs each odometry with the command that
  acted (the wall-clock test and benchmarks/bench_realtime_fdi.py).
duration: 3.0
reference: {x: 0.0, y: 0.0, z: 0.0}
faults:
  - {rotor: 3, k: 0.7, start: 1.0}
controller: aftsmc
estimator: ekf
