# The inertial EKF (quad_ftc_ros/core/state_estimators/ekf.py, docs/STATE_ESTIMATION.md). Its
# noise model is that of the bundled sensor suite (docs/SCENARIOS.md, sensors.imu and
# sensors.mocap): set these to the rig's sensors.
gyro_noise: 0.005             # [rad/s] per sample
accel_noise: 0.05             # [m/s^2] per sample
gyro_bias_walk: 0.002         # [rad/s/sqrt(s)]
accel_bias_walk: 0.02         # [m/s^2/sqrt(s)]
position_noise: 0.001         # [m]
attitude_noise: 0.002         # [rad]
initial_position_std: 0.05    # [m]
initial_velocity_std: 0.1     # [m/s]
initial_attitude_std: 0.05    # [rad]
initial_gyro_bias_std: 0.02   # [rad/s]
initial_accel_bias_std: 0.2   # [m/s^2]
gate: 30.0                    # NIS of a pose (6 dof) beyond which it is rejected
history: 0.25                 # [s] the oldest a pose may be and still be fused
mocap_timeout: 0.05           # [s] no pose fused for this long: mocap_lost
imu_timeout: 0.02             # [s] no IMU sample for this long: imu_lost
lost_accel: 10.0              # [m/s^2] without an IMU sample the held estimate's position std
                              # grows as a t^2 / 2 (stale for the fallback, 0.2 m, after 0.2 s)
lost_angular_accel: 50.0      # [rad/s^2] ... its attitude std as a t^2 / 2, its rates' as a t
frozen_change: 1.0e-9         # a repeated sample is frozen once the sensor's samples have varied
                              # by more than this (a noise-free sensor at rest repeats itself)
