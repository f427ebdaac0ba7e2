# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Conversions between ROS messages and numpy arrays / plain dataclasses.

Readers accept rclpy messages and rosbags' message dataclasses alike (same field names).
"""
