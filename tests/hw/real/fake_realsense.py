"""A fake of the part of the RealSense SDK (``pyrealsense2``) that LeRobot's ``RealSenseCamera`` and fcbt's
wrist camera use, for unit tests only: a device streaming numbered framesets whose depth is only right
once aligned to the colour stream."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import numpy as np


class FakeRealSenseDevice:
    """Stands in for the ``pyrealsense2`` module: ``pipeline``, ``config``, ``align``, ``stream``, ``format``.

    Frameset n has colour value n % 256 in every pixel and, after alignment, raw depth ``1000 + n``
    units (0 in the top-left pixel, which the sensor did not measure); before alignment its depth is
    all 7s, so a reader that skips the alignment reads the wrong depth."""

    stream = SimpleNamespace(color="color", depth="depth")
    format = SimpleNamespace(rgb8="rgb8", z16="z16")

    def __init__(self, width=64, height=48, fps=30, depth_scale=0.000125, coeffs=(0.0,) * 5) -> None:
        self.width, self.height, self.fps, self.depth_scale, self.coeffs = width, height, fps, depth_scale, coeffs
        self.enabled: list[tuple] = []
        self.started = self.stopped = 0
        device = self

        class FakeConfig:
            def enable_device(self, serial):
                device.enabled.append(("device", serial))

            def enable_stream(self, *args):
                device.enabled.append(args)

        class FakePipeline:
            def __init__(self):
                self._count = 0

            def start(self, _config):
                device.started += 1
                return device._profile()

            def try_wait_for_frames(self, timeout_ms=0):
                time.sleep(1.0 / device.fps)
                self._count += 1
                return True, device._frameset(self._count, aligned=False)

            def stop(self):
                device.stopped += 1

        class FakeAlign:
            def __init__(self, to_stream):
                assert to_stream == device.stream.color

            def process(self, frameset):
                return device._frameset(frameset.number, aligned=True)

        self.config, self.pipeline, self.align = FakeConfig, FakePipeline, FakeAlign
        self.lock = threading.Lock()

    def _profile(self):
        intrinsics = SimpleNamespace(
            fx=60.5, fy=61.0, ppx=31.2, ppy=23.9, width=self.width, height=self.height, coeffs=list(self.coeffs)
        )
        stream = SimpleNamespace(
            fps=lambda: self.fps,
            width=lambda: self.width,
            height=lambda: self.height,
            get_intrinsics=lambda: intrinsics,
        )
        stream.as_video_stream_profile = lambda: stream
        sensor = SimpleNamespace(get_depth_scale=lambda: self.depth_scale)
        device = SimpleNamespace(first_depth_sensor=lambda: sensor, query_sensors=lambda: [])
        return SimpleNamespace(get_stream=lambda _name: stream, get_device=lambda: device)

    def _frameset(self, number: int, aligned: bool):
        color = np.full((self.height, self.width, 3), number % 256, np.uint8)
        depth = np.full((self.height, self.width), 1000 + number if aligned else 7, np.uint16)
        depth[0, 0] = 0
        frame = lambda data: SimpleNamespace(get_data=lambda: data)  # noqa: E731
        stamp_ms = time.time() * 1e3
        return SimpleNamespace(
            number=number,
            get_color_frame=lambda: frame(color),
            get_depth_frame=lambda: frame(depth),
            get_timestamp=lambda: stamp_ms,
        )
