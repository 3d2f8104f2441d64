"""ROS 2 node shells over the library (with ros/, the only modules of this package that import rclpy)."""
