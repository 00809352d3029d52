"""State estimators: the rig's sensors (IMU, motion capture) to the 12-state feedback."""
