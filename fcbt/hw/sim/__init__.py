"""Simulated robots: robosuite's iiwa with a wrist RGB-D camera, the task worlds and their scripted experts."""
