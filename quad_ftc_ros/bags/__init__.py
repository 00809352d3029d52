"""rosbag2 (MCAP) bags without ROS: reading, diffing, recovering, and checking a bag's folder."""
