name: delayed_inferior
description: Table I's "inferior" column. The same step and fault with every delay twice its
  Table I value (and 10 ms on the body rates, which Table I leaves undelayed).
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays:
  x: 0.5
  vx: 0.02
  y: 0.7
  vy: 0.02
  z: 0.2
  vz: 0.02
  roll: 0.09
  roll_rate: 0.01
  pitch: 0.09
  pitch_rate: 0.01
  yaw: 0.01
  yaw_rate: 0.01
