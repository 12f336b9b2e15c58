"""An emulated RealSense: a stand-in for the part of the RealSense SDK (``pyrealsense2``) that LeRobot's
``RealSenseCamera`` and fcbt's wrist camera use, whose framesets are the emulated world's wrist renders
through its sensor model.

``EmulatedRealSenseSdk`` offers ``pipeline``, ``config``, ``align``, ``context``, ``stream``, ``format``
and ``option``; ``installed()`` puts it where LeRobot's camera module looks for the SDK while the
emulated cell runs, so that ``RealSenseWristCamera`` runs unchanged, LeRobot's pipeline, warm-up and read
thread included. Its colour stream has the world camera's intrinsics; depth is quantised to ``z16`` units
of ``depth_scale_m`` (0 = invalid), already aligned to colour; every frameset carries the wall-clock time
in milliseconds (``get_timestamp``) of the world step it shows, as the SDK's global time domain does.
Faults (``FaultConfig``): dropped frames, a stale stream repeating its last frame, a camera that stops;
``fault_s`` is when the stream went stale or delivered its last frame.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from types import SimpleNamespace

import numpy as np

from fcbt.hw.emulated.faults import FaultConfig
from fcbt.hw.emulated.world import EmulatedWorld, WorldFrame

DEPTH_SCALE_M = 0.0001
WAIT_SLICE_S = 0.05


class _Frame:
    def __init__(self, data: np.ndarray) -> None:
        self._data = data

    def get_data(self) -> np.ndarray:
        return self._data


class EmulatedFrameset:
    """One frameset: colour (RGB8) and depth (Z16) of one world frame, its number and timestamp (ms)."""

    def __init__(self, frame: WorldFrame, depth_scale_m: float) -> None:
        self.number = frame.number
        self._color = frame.rgb
        depth_units = np.rint(np.nan_to_num(frame.depth, nan=0.0) / depth_scale_m)
        self._depth = np.clip(depth_units, 0, np.iinfo(np.uint16).max).astype(np.uint16)
        self._timestamp_ms = frame.time_s * 1e3

    def get_color_frame(self) -> _Frame:
        return _Frame(self._color)

    def get_depth_frame(self) -> _Frame:
        return _Frame(self._depth)

    def get_timestamp(self) -> float:
        return self._timestamp_ms

    def get_frame_number(self) -> int:
        return self.number


class EmulatedRealSenseSdk:
    """The SDK calls LeRobot's RealSense camera and fcbt make, answered by the emulated world's camera."""

    stream = SimpleNamespace(color="color", depth="depth")
    format = SimpleNamespace(rgb8="rgb8", z16="z16")
    option = SimpleNamespace(
        exposure="exposure",
        gain="gain",
        white_balance="white_balance",
        enable_auto_exposure="ae",
        enable_auto_white_balance="awb",
    )
    camera_info = SimpleNamespace(serial_number="serial_number", name="name")

    def __init__(
        self,
        world: EmulatedWorld,
        serial_number: str,
        faults: FaultConfig = FaultConfig(),
        depth_scale_m: float = DEPTH_SCALE_M,
    ) -> None:
        self.world, self.serial_number, self.faults, self.depth_scale_m = world, serial_number, faults, depth_scale_m
        self.delivered = 0
        self.fault_s: float | None = None
        self.enabled: list[tuple] = []
        self._rng = np.random.default_rng(faults.seed + 1)
        self._last_world_frame = 0
        self._stale: EmulatedFrameset | None = None
        sdk = self

        class Config:
            def enable_device(self, serial: str) -> None:
                sdk.enabled.append(("device", serial))

            def enable_stream(self, *args) -> None:
                sdk.enabled.append(args)

        class Pipeline:
            def __init__(self) -> None:
                self._stopped = threading.Event()

            def start(self, _config) -> SimpleNamespace:
                if ("device", sdk.serial_number) not in sdk.enabled:
                    raise RuntimeError(f"no device with serial number {sdk.enabled[-1:]} is connected")
                return sdk._profile()

            def try_wait_for_frames(self, timeout_ms: int = 5000):
                frameset = sdk._next_frameset(timeout_ms / 1e3, self._stopped)
                return frameset is not None, frameset

            def stop(self) -> None:
                self._stopped.set()

        class Align:
            def __init__(self, to_stream: str) -> None:
                if to_stream != sdk.stream.color:
                    raise ValueError("the emulated RealSense aligns to the colour stream only")

            def process(self, frameset: EmulatedFrameset) -> EmulatedFrameset:
                return frameset  # rendered depth is on the colour stream's pixel grid already

        class Context:
            def query_devices(self) -> list:
                return []

        self.config, self.pipeline, self.align, self.context = Config, Pipeline, Align, Context

    def _profile(self) -> SimpleNamespace:
        camera = self.world.config.camera
        K = camera.K
        intrinsics = SimpleNamespace(
            fx=float(K[0, 0]),
            fy=float(K[1, 1]),
            ppx=float(K[0, 2]),
            ppy=float(K[1, 2]),
            width=camera.width,
            height=camera.height,
            coeffs=[0.0] * 5,
        )
        fps = self.world.config.camera_fps
        stream = SimpleNamespace(
            fps=lambda: fps,
            width=lambda: camera.width,
            height=lambda: camera.height,
            get_intrinsics=lambda: intrinsics,
        )
        stream.as_video_stream_profile = lambda: stream
        sensor = SimpleNamespace(get_depth_scale=lambda: self.depth_scale_m)
        device = SimpleNamespace(first_depth_sensor=lambda: sensor, query_sensors=lambda: [])
        return SimpleNamespace(get_stream=lambda _name: stream, get_device=lambda: device)

    def _next_frameset(self, timeout_s: float, stopped: threading.Event) -> EmulatedFrameset | None:
        """The next frameset the camera delivers, or None when none comes in time (or the pipeline stops)."""
        faults = self.faults
        waited = 0.0
        while waited < timeout_s and not stopped.is_set():
            if faults.camera_stops_after_frames and self.delivered >= faults.camera_stops_after_frames:
                stopped.wait(min(WAIT_SLICE_S, timeout_s - waited))
                waited += WAIT_SLICE_S
                continue
            frame = self.world.wait_for_frame(self._last_world_frame, min(WAIT_SLICE_S, timeout_s - waited))
            if frame is None:
                waited += WAIT_SLICE_S
                continue
            self._last_world_frame = frame.number
            if faults.drop_frames and self._rng.random() < faults.drop_frames:
                continue
            self.delivered += 1
            if faults.camera_stops_after_frames and self.delivered >= faults.camera_stops_after_frames:
                self.fault_s = time.time()
            if faults.stale_after_frames and self.delivered >= faults.stale_after_frames:
                if self._stale is None:
                    self._stale = EmulatedFrameset(frame, self.depth_scale_m)
                    self.fault_s = time.time()
                return self._stale
            return EmulatedFrameset(frame, self.depth_scale_m)
        return None

    @contextlib.contextmanager
    def installed(self) -> Iterator[EmulatedRealSenseSdk]:
        """This emulator as the SDK LeRobot's RealSense camera module uses, while the block runs."""
        from lerobot.cameras.realsense import camera_realsense
        from lerobot.utils import import_utils

        saved_sdk = getattr(camera_realsense, "rs", None)
        saved_check = import_utils._require_package_cache.get("pyrealsense2")
        camera_realsense.rs = self
        import_utils._require_package_cache["pyrealsense2"] = True
        try:
            yield self
        finally:
            camera_realsense.rs = saved_sdk
            if saved_check is None:
                import_utils._require_package_cache.pop("pyrealsense2", None)
            else:
                import_utils._require_package_cache["pyrealsense2"] = saved_check
