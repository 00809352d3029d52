name: steady_wind
description: >
  The paper's 10 m step (Fig. 4 fault) in a steady 0.3 N wind along x. The FT-SMC has no
  integral action on x and y, so the wind leaves a position offset; steady_wind_integral flies
  the same with the remedy.
duration: 20.0
control_rate: 200.0
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: none
disturbance:
  force: [0.3, 0.0, 0.0]
