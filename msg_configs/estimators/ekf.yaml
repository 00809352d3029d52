# The effectiveness EKF (quad_ftc_ros/core/estimators/ekf.py, docs/ESTIMATORS.md). The noise
# model is that of noise level 1 (docs/SCENARIOS.md): 10 mrad/s on the Euler rates, 2 cm/s on
# the velocities.
process_noise: 0.5        # random-walk intensity of each k [1/sqrt(s)]
initial_std: 0.02         # std of each k at the start [1]
rate_noise: 0.01          # [rad/s]
velocity_noise: 0.02      # [m/s]
model_error: 0.5          # what the model misses in an acceleration [rad/s^2, m/s^2]
threshold: 0.12           # loss 1 - k_hat from which a rotor may be declared faulty
confidence: 0.0           # ... by this many standard deviations (0: the loss alone decides)
release: 0.05             # loss under which a declared rotor is healthy again
dwell: 0.02               # [s] a decision must hold this long before it changes
