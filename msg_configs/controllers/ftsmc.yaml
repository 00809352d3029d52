# ftsmc: the paper's passive fault-tolerant sliding mode controller (eq. 7-12).
# Per channel: S = de + lam*e + ki*int(e); demand = lam*de + ki*e + switch_gain*sat(S/boundary).
# Units: position channels in m, attitude channels in rad.
# x, y: no integral. No steady disturbance reaches the translational channels once the
# attitude integrals absorb a fault; ki = 0.1 costs 2-4 s of settling on the 10 m step.
x:     {lam: 1.0, ki: 0.0, switch_gain: 3.0, boundary: 1.0, integral_limit: 2.0}
y:     {lam: 1.0, ki: 0.0, switch_gain: 3.0, boundary: 1.0, integral_limit: 2.0}
z:     {lam: 2.0, ki: 0.5, switch_gain: 4.0, boundary: 1.0, integral_limit: 2.0}
roll:  {lam: 6.0, ki: 4.0, switch_gain: 40.0, boundary: 2.0, integral_limit: 0.5}
pitch: {lam: 6.0, ki: 4.0, switch_gain: 40.0, boundary: 2.0, integral_limit: 0.5}
yaw:   {lam: 4.0, ki: 2.0, switch_gain: 10.0, boundary: 1.0, integral_limit: 0.5}
max_tilt: 0.4363     # [rad] 25 deg, limit on the commanded tilt
switching: sat       # sat (boundary layer, eq. 11) or sign (eq. 10)
