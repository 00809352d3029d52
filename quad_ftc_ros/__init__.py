"""Fault-tolerant sliding mode control of a quadrotor with delayed feedback, as a ROS 2 graph."""
