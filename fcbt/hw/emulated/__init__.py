"""Emulators of the real devices (Sunrise iiwa, WSG-50, RealSense) backed by the simulator."""
