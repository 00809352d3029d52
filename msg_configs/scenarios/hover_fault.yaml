name: hover_fault
description: The fault alone. Hovering at the reference, rotor 1 (front) loses 30 % of its
  thrust at t = 1 s; no manoeuvre, no delay, so the transient is the fault's (altitude dip,
  attitude peak, recovery time), for comparing laws.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.7, start: 1.0, end: null}
delays: none
