name: paper_fig4_aftsmc_ekf
description: Fig. 4 with DSF flown by the active FT-SMC on the effectiveness EKF, not on the
  injector's fault state. The rotor-1 fault must be detected, isolated and estimated from the
  delayed feedback (Table I delays) and the commanded thrusts alone.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: table1
controller: aftsmc
estimator: ekf
