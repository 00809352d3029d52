"""Fault estimators: the seam (base), estimators by name (registry), the host that drives one
(host) and the built-in extended Kalman filter (ekf)."""
