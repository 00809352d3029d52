"""Figures, tables and pages rendered from results and bags, without ROS."""
