# The multiple-model estimator (quad_ftc_ros/core/estimators/mm.py, docs/ESTIMATORS.md). Its
# measurement noise is estimated from the data; the floors are what it never believes below.
false_alarm_rate: 0.001     # false alarms per second of healthy flight [1/s]
block: 0.05                 # [s] one test block
warmup: 0.5                 # [s] no decision before this
noise_memory: 2.0           # [s] memory of the noise estimate
rate_noise_floor: 0.002     # [rad/s] least noise on the Euler rates fed back
velocity_noise_floor: 0.004 # [m/s] least noise on the velocities fed back
model_error: 0.2            # [rad/s^2, m/s^2] what the model misses, the same over a block
release_level: 0.1          # a declared loss is insignificant where a healthy rotor shows more this often
release_blocks: 2           # blocks in a row of an insignificant loss that release a rotor
memory: 0.5                 # [s] memory of the fit of k_hat and of the kind
kind_margin: 10.0           # chi-square a stuck thrust must fit better than a loss by
kind_ratio: 4.0             # ... and leave at most 1/kind_ratio of a loss's residual
isolation_lead: 0.5         # pair levels the first rotor's summed fit must lead the next by; 0: the first block's best
isolation_blocks: 4         # ... at most this many rejected blocks in a row, then the leader
angular_error: 0.05         # prior std of a gain on the angular accelerations the rotors make (inertias off); 0: none
coupling_error: 0.3          # prior std of a correction to each inertia coupling coefficient ((Iy - Iz) / Ix, ...); 0: none
