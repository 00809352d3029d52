"""One thin rclpy node per file (plant, delay, fault injector, controller, recorder), and what
they share: the base node, parameters, readiness gates, health lines, the spin loop."""
