# RflyMAD's simulated Droneyee X450 (the vehicle of its SIL and HIL logs): quad-X, 450 mm
# diagonal, PX4 motor order. SI units; body frame base_link (FLU). Each value's source:
#   RflyMAD  - the dataset's documentation (Le et al., IJRR 2024): frame, diagonal, motor order
#              and spins, PWM normalisation sigma = (PWM - 1000) / 1000.
#   FlyEval  - FlyEval's "Quadcopter-450mm-1.5kg" model (flyeval.com), taken to stand for the
#              X450 since RflySim's documentation does not give its values: assumed.
#   logs     - measured in RflyMAD's five hover logs (motor 1 fault cases): the hover command
#              is 1266.5 us on every motor (mean from takeoff + 5 s to 0.5 s before the label).
name: rflymad_x450
mass: 1.5                               # kg, FlyEval (RflyMAD gives 2.084 kg for the real X450)
inertia: [1.745e-2, 1.745e-2, 3.175e-2] # Ixx, Iyy, Izz [kg m^2], FlyEval
rotor_inertia: 9.9e-5                   # kg m^2, FlyEval
rotors:                                 # RflyMAD / PX4 quad-X; 0.225 m from the centre (450 mm
                                        # diagonal), 0.225 / sqrt(2) on each axis
  - {position: [0.159099, -0.159099, 0.0], spin: ccw}   # motor 1 front right
  - {position: [-0.159099, 0.159099, 0.0], spin: ccw}   # motor 2 rear left
  - {position: [0.159099, 0.159099, 0.0], spin: cw}     # motor 3 front left
  - {position: [-0.159099, -0.159099, 0.0], spin: cw}   # motor 4 rear right
thrust:                                 # T = Ct (Cr sigma + wb)^2, torque Cm (Cr sigma + wb)^2
  command: pwm
  pwm_min: 1000.0                       # us, RflyMAD
  pwm_max: 2000.0                       # us, RflyMAD
  Cr: 646.53                            # rad/s per unit throttle, FlyEval
  wb: 324.68                            # rad/s, FlyEval
  Ct: 1.49e-5                           # N s^2, assumed: FlyEval's 1.105e-5 puts the logs' hover
                                        # command at 10.9 N, 26 % short of 1.5 kg; this value
                                        # puts it at 14.7 N (the weight within 0.1 %)
  Cm: 1.489e-7                          # N m s^2, FlyEval
                                        # (logs: a motor PX4 drives to pwm_min after a fault
                                        # gives ~0 N there, not this curve's 1.57 N; above it
                                        # the curve is as assumed: docs/REPRODUCTION.md)
motor_time_constant: 0.0136             # s, FlyEval
gravity: 9.81
