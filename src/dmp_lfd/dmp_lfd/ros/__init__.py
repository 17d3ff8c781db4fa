"""The ROS 2 layer: nodes, the client facade, the pipeline, wait loops. Only this subpackage
imports rclpy."""
