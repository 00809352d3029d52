"""A complementary filter of the rig's IMU and motion capture for quad_ftc_ros (filter.py)."""
