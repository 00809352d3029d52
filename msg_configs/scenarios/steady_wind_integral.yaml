name: steady_wind_integral
description: >
  steady_wind with the remedy for a steady force: an integral on the x and y surfaces, with the
  FT-SMC's anti-windup (the integral runs only inside the boundary layer, clamped). Its cost on
  the step is in docs/REPRODUCTION.md (A steady wind).
duration: 20.0
control_rate: 200.0
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
controller:
  name: ftsmc
  params: {x: {ki: 0.2}, y: {ki: 0.2}}
faults:
  - {rotor: 1, k: 0.75, start: 2.0, end: null}
delays: none
disturbance:
  force: [0.3, 0.0, 0.0]
