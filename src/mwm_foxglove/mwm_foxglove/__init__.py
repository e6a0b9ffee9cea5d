"""Foxglove live view of the mwm-hil graph (plain-Python core under a thin rclpy shell)."""
