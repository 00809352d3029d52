"""A least-squares residual fault estimator for quad_ftc_ros (residual.py)."""
