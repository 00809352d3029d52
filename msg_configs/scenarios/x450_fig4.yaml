name: x450_fig4
description: The paper's Fig. 4 step on RflyMAD's X450. Its arm (0.225 m) is the OS4's (0.23 m)
  within 2 %, so the step stays {10 m, 10 m}; motor 1 (front right) loses 25 % of its thrust
  at t = 2 s, mid-manoeuvre, and stays faulty; undelayed feedback.
vehicle: rflymad_x450
duration: 20.0
control_rate: 200.0
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: none
