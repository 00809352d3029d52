"""A control law for quad_ftc_ros that lives in its own package."""
