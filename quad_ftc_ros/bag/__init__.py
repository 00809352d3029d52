"""Recording and reading rosbag2 (MCAP) bags."""
