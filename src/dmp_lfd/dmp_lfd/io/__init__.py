"""Bags and message conversions (rclpy and rosbags messages <-> numpy)."""
