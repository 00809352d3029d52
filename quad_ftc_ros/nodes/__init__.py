"""One thin rclpy node per file: parameters, publishers and subscriptions, conversion, core call."""
