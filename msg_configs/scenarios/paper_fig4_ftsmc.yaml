name: paper_fig4_ftsmc
description: Fig. 4 without DSF. Passive FT-SMC on the {10 m, 10 m} step; rotor 1 (front) loses
  25 % of its thrust at t = 2 s, mid-manoeuvre, and stays faulty; undelayed feedback.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: none
