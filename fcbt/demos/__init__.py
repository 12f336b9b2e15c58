"""Demonstration data: the LeRobot dataset layout, recording, inspection, keyframes, converters."""
