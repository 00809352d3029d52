# lqr: LQR on the model linearised about hover (docs/CONTROLLERS.md). Q and R are diagonal;
# Bryson's rule: weight = 1 / (acceptable value)^2, SI units (m, m/s, rad, rad/s; N, N m).
q:
  x: 0.25          # 2 m
  vx: 0.25         # 2 m/s
  y: 0.25
  vy: 0.25
  z: 100.0         # 0.1 m
  vz: 4.0          # 0.5 m/s
  roll: 25.0       # 0.2 rad
  roll_rate: 1.0   # 1 rad/s
  pitch: 25.0
  pitch_rate: 1.0
  yaw: 100.0       # 0.1 rad
  yaw_rate: 1.0
r:
  u1: 0.25         # 2 N
  u2: 1.0          # 1 N
  u3: 1.0
  u4: 400.0        # 0.05 N m
max_tilt: 0.4363   # [rad] 25 deg, limit on the commanded tilt
