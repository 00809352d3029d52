# An example X frame commanded in newtons: a 1.1 kg quadrotor with 0.18 m arms, the rotors
# in the order and spins of the schema's example (docs/SCENARIOS.md, "Vehicles"). Values are
# illustrative, not a particular airframe's.
name: example_x
mass: 1.1                               # kg
inertia: [0.011, 0.011, 0.019]          # Ixx, Iyy, Izz [kg m^2]
rotors:                                 # 0.18 m from the centre, 0.127 on each axis
  - {position: [0.127, -0.127, 0.0], spin: ccw}   # front right
  - {position: [-0.127, 0.127, 0.0], spin: ccw}   # rear left
  - {position: [0.127, 0.127, 0.0], spin: cw}     # front left
  - {position: [-0.127, -0.127, 0.0], spin: cw}   # rear right
torque_ratio: 0.016                     # reaction torque / thrust [m]
thrust:
  command: newtons
  max: 5.0                              # N per rotor
