"""Running trees: the runner, what observes each tick (log, video, live view), runs in simulation."""
