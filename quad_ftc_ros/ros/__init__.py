"""The ROS side: the graph declaration, topic maps, QoS, the one conversion to messages, the
nodes and the orchestration of runs. Only here may a module import rclpy or a message
package."""
