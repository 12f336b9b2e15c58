"""The lab: lab files, the cell they describe connected, runs on it."""
