name: paper_fig4_aftsmc
description: Fig. 4 with DSF (paper_fig4_dsf) flown by the active FT-SMC, which is told of the
  rotor-1 fault one control period after it acts and allocates the thrust with it.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: table1
controller: aftsmc
