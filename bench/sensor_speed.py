"""Time the camera sensor model: milliseconds per 640x480 frame for each preset, on one core's worth of work.

The frame is a textured synthetic wrist view (a near box on a far plane, mid-grey texture with dark and
bright patches; random texture, the worst case for JPEG) and the TCP moves between frames, so every effect
runs, motion blur included. OpenCV is held to one thread. Prints per preset the median and 90th percentile
of the wall-clock time and the median CPU time of the process (which other processes sharing the cores do
not inflate). Run: ``python bench/sensor_speed.py [--frames 60]``.
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np

from fcbt.hw.robot import Observation
from fcbt.hw.sensor import make_sensor, preset_names
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

WIDTH, HEIGHT = 640, 480


def frames(count: int) -> list[Observation]:
    """Observations of a still scene from a camera moving 1 mm and 0.1 deg a frame (30 Hz timestamps)."""
    rng = np.random.default_rng(0)
    rgb = rng.integers(40, 220, (HEIGHT, WIDTH, 3), dtype=np.uint8)
    rgb[:60, :80] = 3
    rgb[-60:, -80:] = 255
    depth = np.full((HEIGHT, WIDTH), 0.45, np.float32)
    depth[150:330, 250:420] = 0.3
    camera = CameraModel.from_fov(np.deg2rad(58.0), WIDTH, HEIGHT)
    poses = [se3.from_rotvec([0.0, 0.0, np.deg2rad(0.1) * i], [0.001 * i, 0.0, 0.0]) for i in range(count)]
    return [Observation(rgb, depth, camera, T, 0.05, i / 30.0) for i, T in enumerate(poses)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    args = parser.parse_args()
    observations = frames(args.frames + 5)
    cv2.setNumThreads(1)
    print(f"{'preset':>10s} {'wall median ms':>14s} {'wall p90 ms':>11s} {'CPU median ms':>13s}   (640x480)")
    for name in preset_names():
        sensor = make_sensor(name, 0)
        for obs in observations[:5]:  # warm-up: lookup tables, caches
            sensor.apply(obs)
        wall, cpu = [], []
        for obs in observations[5:]:
            start, start_cpu = time.perf_counter(), time.process_time()
            sensor.apply(obs)
            wall.append((time.perf_counter() - start) * 1e3)
            cpu.append((time.process_time() - start_cpu) * 1e3)
        print(f"{name:>10s} {np.median(wall):14.2f} {np.percentile(wall, 90):11.2f} {np.median(cpu):13.2f}")


if __name__ == "__main__":
    main()
