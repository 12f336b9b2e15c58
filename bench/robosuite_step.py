"""Benchmark one control step of the robosuite iiwa backend with the wrist RGB-D camera.

A step is one robosuite control step (physics and OSC controller) plus one wrist observation: RGB and
metric depth, and optionally the segmentation pass. Prints the median and 90th percentile per
resolution. Run with the README's environment: `python bench/robosuite_step.py [--steps 100]`.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA  # noqa: E402


def time_steps(width: int, height: int, segmentation: bool, steps: int) -> np.ndarray:
    """Milliseconds of each control step + observation, after a warm-up (JIT compilation, first frames)."""
    with RobosuiteIIWA(RobosuiteConfig(width=width, height=height, segmentation=segmentation)) as robot:
        robot.reset(seed=0)
        action = np.zeros(robot.env.action_dim)
        for _ in range(5):
            robot.env.step(action)
            robot.observe()
        times = []
        for step in range(steps):
            action[1] = 0.3 * np.sin(step / 10.0)  # keep the arm (and so the image) moving
            start = time.perf_counter()
            robot.env.step(action)
            robot.observe()
            times.append((time.perf_counter() - start) * 1e3)
    return np.array(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--resolutions", default="320x240,640x480")
    args = parser.parse_args()
    print(f"{'resolution':>10s} {'segmentation':>12s} {'median ms':>10s} {'p90 ms':>8s}")
    for resolution in args.resolutions.split(","):
        width, height = (int(x) for x in resolution.split("x"))
        for segmentation in (False, True):
            times = time_steps(width, height, segmentation, args.steps)
            print(
                f"{resolution:>10s} {str(segmentation):>12s} {np.median(times):10.1f} {np.percentile(times, 90):8.1f}"
            )


if __name__ == "__main__":
    main()
