# OS4 quadrotor (Bouabdallah), the vehicle of the paper's reference [1]. SI units throughout.
vehicle:
  mass: 0.65            # m  [kg]
  arm_length: 0.23      # l  [m], centre to rotor axis
  inertia_x: 7.5e-3     # Ix [kg m^2]
  inertia_y: 7.5e-3     # Iy [kg m^2]
  inertia_z: 1.3e-2     # Iz [kg m^2]
  rotor_inertia: 6.0e-5 # Jr [kg m^2], gyroscopic term
  thrust_coeff: 3.13e-5 # b  [N s^2], F_i = b * Omega_i^2
  drag_coeff: 7.5e-7    # d  [N m s^2], rotor drag torque = d * Omega_i^2
  gravity: 9.81         # g  [m/s^2]
  max_thrust: 2.54      # F_max [N] per rotor: b * (285 rad/s)^2

# Optional DC-motor model per rotor (eq. 3-4). Off: a rotor produces its command at once.
rotor:
  enabled: false
  motor_inertia: 6.0e-5     # J   [kg m^2], rotor and motor
  torque_constant: 4.3e-3   # k_m [N m/A]
  resistance: 0.67          # R   [Ohm]

# The plant's integrator: RK4 steps per control period (5: 1 kHz at 200 Hz control).
integration:
  substeps: 5
