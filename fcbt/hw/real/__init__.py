"""Drivers for the real KUKA iiwa (Sunrise) and the WSG-50 gripper."""
