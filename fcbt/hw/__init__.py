"""The hardware layer: the Robot interface and its safety layer, simulated (sim/) and real (real/) robots, playback."""
