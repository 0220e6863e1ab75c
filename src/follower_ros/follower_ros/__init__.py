"""rclpy helpers shared by every follower node: parameters from tables, the one main(), QoS,
the final stop command, quaternions. The algorithms stay in the ROS-free follower_core."""
