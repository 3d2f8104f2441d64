"""The ROS 2 side of evolution: protocol (no rclpy), QoS, node processes, evaluation client, bags."""
