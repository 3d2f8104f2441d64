"""ROS 2 node shells (the only modules of this package that import rclpy)."""
