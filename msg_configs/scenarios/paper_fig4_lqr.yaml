name: paper_fig4_lqr
description: The Fig. 4 step and rotor-1 fault of paper_fig4_ftsmc flown by the LQR baseline
  (no integral action), undelayed feedback.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: none
controller: lqr
