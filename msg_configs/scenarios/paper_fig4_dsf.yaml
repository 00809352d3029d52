name: paper_fig4_dsf
description: Fig. 4 with DSF. The same step and rotor-1 fault as paper_fig4_ftsmc, with every
  state fed back through its Table I delay.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: table1
