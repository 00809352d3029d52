# OS4 (Bouabdallah), the vehicle of the paper's reference [1] and of every paper scenario.
# SI units; body frame base_link (FLU). docs/PAPER.md gives each value's source.
name: os4
mass: 0.65                          # m [kg]
inertia: [7.5e-3, 7.5e-3, 1.3e-2]   # Ix, Iy, Iz [kg m^2]
rotor_inertia: 6.0e-5               # Jr [kg m^2], gyroscopic term
rotors:                             # plus frame as eq. 2 implies, arm l = 0.23 m; spin seen from above
  - {position: [0.23, 0.0, 0.0], spin: ccw}    # rotor 1 front
  - {position: [0.0, -0.23, 0.0], spin: cw}    # rotor 2 right
  - {position: [-0.23, 0.0, 0.0], spin: ccw}   # rotor 3 rear
  - {position: [0.0, 0.23, 0.0], spin: cw}     # rotor 4 left
thrust:
  command: newtons
  max: 2.54                         # F_max [N] per rotor: b * (285 rad/s)^2
  thrust_coeff: 3.13e-5             # b [N s^2], F_i = b * Omega_i^2
  drag_coeff: 7.5e-7                # d [N m s^2], rotor drag torque = d * Omega_i^2
gravity: 9.81                       # g [m/s^2]

# Optional DC-motor model per rotor (eq. 3-4). Off: a rotor produces its command at once.
motor_model:
  enabled: false
  motor_inertia: 6.0e-5     # J   [kg m^2], rotor and motor
  torque_constant: 4.3e-3   # k_m [N m/A]
  resistance: 0.67          # R   [Ohm]

# The plant's integrator: RK4 steps per control period (5: 1 kHz at 200 Hz control).
integration:
  substeps: 5
