"""One thin rclpy node per file: parameters, topics, conversion, a call into the core."""
