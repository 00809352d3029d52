name: hover_stuck
description: >
  A stuck rotor in hover. Hovering at the reference, rotor 4 (left) stuck at 2.1 N, above its
  hover thrust of 1.59 N, from t = 1 s; no delay. No thrusts within the rotor limits hold the
  heading, only a level hover with the heading turning is left: the case that tells a law that
  gives up yaw from one that loses the vehicle. The active FT-SMC, told the fault.
duration: 6.0
control_rate: 200.0
initial_state: {}
reference: {x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 4, kind: stuck, thrust: 2.1, start: 1.0, end: null}
delays: none
controller: aftsmc
