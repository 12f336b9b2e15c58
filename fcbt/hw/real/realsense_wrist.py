"""The real wrist camera: an Intel RealSense through LeRobot's ``RealSenseCamera``, depth aligned to colour.

A ``FrameSource`` for ``KukaSunriseIIWA``: ``connect()`` starts LeRobot's camera (its pipeline, warm-up
and background read thread) with the depth stream aligned to the colour stream by the RealSense SDK,
then reads the colour stream's intrinsics and the depth sensor's scale from the device, so that
``camera`` (K, image size, the given ``T_tcp_cam``) describes the aligned frames. ``read()`` gives one
colour frame and the depth frame of the same frameset, depth in float32 metres (0 = invalid);
``read_stamped()`` adds the frameset's timestamp (the SDK's, in seconds of the host's clock) and refuses a
frame older than ``max_frame_age_s`` (a stream that repeats itself or lags) as a ``WristCameraError``.

The SDK (``pyrealsense2``, LeRobot's ``intelrealsense`` extra) is imported only when a camera is made;
without it that is a ``CameraSdkMissingError`` saying what to install. Tested against a fake device
only: not yet validated on hardware. The colour stream's lens distortion is not modelled (fcbt's
camera is a pinhole; the coefficients the device reports are kept in ``distortion_coeffs``).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from fcbt.errors import FcbtError
from fcbt.perception.camera import CameraModel


class CameraSdkMissingError(FcbtError, ImportError):
    """The RealSense SDK is not installed; the message says what to install."""


class WristCameraError(FcbtError, RuntimeError):
    """The wrist camera is not connected, timed out or delivered a frame that does not fit its model."""


@dataclass(frozen=True)
class RealSenseWristConfig:
    """Which RealSense to open and how: ``serial_number`` (as ``lerobot-find-cameras realsense`` lists
    it), the colour (and aligned depth) stream's size and rate, ``T_tcp_cam`` (the hand-eye calibration:
    camera frame into TCP frame), how long ``read`` waits for a frame, LeRobot's warm-up time, and the
    oldest frame ``read`` accepts (seconds from its timestamp to now)."""

    serial_number: str
    width: int = 640
    height: int = 480
    fps: int = 30
    T_tcp_cam: np.ndarray = field(default_factory=lambda: np.eye(4))
    read_timeout_ms: int = 1000
    warmup_s: int = 1
    max_frame_age_s: float = 0.25


def realsense_sdk():
    """The ``pyrealsense2`` module LeRobot's RealSense camera uses; CameraSdkMissingError without it."""
    from lerobot.cameras.realsense import camera_realsense

    if camera_realsense.rs is None:
        raise CameraSdkMissingError(
            "the RealSense SDK (pyrealsense2) is not installed; install it with "
            "pip install 'lerobot[intelrealsense]' (or pip install pyrealsense2) to use the wrist camera"
        )
    return camera_realsense.rs


@cache
def _aligned_camera_class():
    """LeRobot's ``RealSenseCamera`` with every frameset aligned to the colour stream before it is read."""
    from lerobot.cameras.realsense import camera_realsense

    class AlignedRealSenseCamera(camera_realsense.RealSenseCamera):
        """LeRobot's RealSense camera whose depth frames are aligned to its colour frames."""

        def _read_from_hardware(self):
            frameset = super()._read_from_hardware()
            if getattr(self, "_align", None) is None:
                self._align = camera_realsense.rs.align(camera_realsense.rs.stream.color)
                self._stamps = deque(maxlen=4)
            self._reading_stamp_s = float(frameset.get_timestamp()) / 1e3
            return self._align.process(frameset)

        def _postprocess_image(self, image, depth_frame: bool = False):
            """LeRobot's processing; each colour image is remembered with its frameset's timestamp (the read
            thread processes one frameset at a time, right after reading it)."""
            processed = super()._postprocess_image(image, depth_frame)
            if not depth_frame:
                self._stamps.append((processed, self._reading_stamp_s))
            return processed

        def read_rgbd(self, timeout_ms: float) -> tuple[np.ndarray, np.ndarray, float]:
            """The next colour frame, the depth frame of the same frameset (raw depth units) and the
            frameset's timestamp in seconds."""
            if self.thread is None or not self.thread.is_alive():
                raise RuntimeError(f"{self} read thread is not running")
            self.new_frame_event.clear()
            if not self.new_frame_event.wait(timeout=timeout_ms / 1000.0):
                raise TimeoutError(f"{self}: no frame within {timeout_ms} ms")
            with self.frame_lock:
                color, depth = self.latest_color_frame, self.latest_depth_frame
                stamp = next((s for image, s in reversed(self._stamps) if image is color), None)
            if stamp is None:
                raise RuntimeError(f"{self}: the frame read has no timestamp")
            return color, depth, stamp

    return AlignedRealSenseCamera


class RealSenseWristCamera:
    """A ``FrameSource``: the RealSense on the wrist, read through LeRobot, depth aligned to colour."""

    def __init__(self, config: RealSenseWristConfig) -> None:
        from lerobot.cameras.configs import ColorMode
        from lerobot.cameras.realsense import RealSenseCameraConfig

        self.config = config
        self._rs = realsense_sdk()
        lerobot_config = RealSenseCameraConfig(
            serial_number_or_name=config.serial_number,
            fps=config.fps,
            width=config.width,
            height=config.height,
            color_mode=ColorMode.RGB,
            use_rgb=True,
            use_depth=True,
            warmup_s=config.warmup_s,
        )
        self._camera = _aligned_camera_class()(lerobot_config)
        self.depth_scale_m: float | None = None
        self.distortion_coeffs: tuple[float, ...] = ()
        self._model: CameraModel | None = None

    @property
    def camera(self) -> CameraModel:
        """The aligned frames' camera model, read from the device at ``connect``."""
        if self._model is None:
            raise WristCameraError(f"{self._camera}: not connected; call connect() first")
        return self._model

    def connect(self) -> None:
        """Start the camera and read its colour intrinsics and depth scale from the device."""
        self._camera.connect()
        profile = self._camera.rs_profile
        intrinsics = profile.get_stream(self._rs.stream.color).as_video_stream_profile().get_intrinsics()
        self.depth_scale_m = float(profile.get_device().first_depth_sensor().get_depth_scale())
        if not self.depth_scale_m > 0:
            raise WristCameraError(f"{self._camera}: the device reports a depth scale of {self.depth_scale_m}")
        self.distortion_coeffs = tuple(float(c) for c in intrinsics.coeffs)
        K = np.array([[intrinsics.fx, 0.0, intrinsics.ppx], [0.0, intrinsics.fy, intrinsics.ppy], [0.0, 0.0, 1.0]])
        self._model = CameraModel(
            K=K, width=int(intrinsics.width), height=int(intrinsics.height), T_tcp_cam=self.config.T_tcp_cam
        )

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """(H x W x 3 uint8 RGB, H x W float32 depth in metres, 0 = invalid), from one frameset."""
        rgb, depth, _ = self.read_stamped()
        return rgb, depth

    def read_stamped(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Colour and depth as ``read`` gives them, and the frameset's timestamp (seconds, ``time.time``'s
        clock); WristCameraError for a frame older than ``max_frame_age_s``."""
        camera = self.camera
        try:
            rgb, raw_depth, timestamp_s = self._camera.read_rgbd(self.config.read_timeout_ms)
        except (RuntimeError, TimeoutError) as error:
            raise WristCameraError(f"{self._camera}: {error}") from error
        age_s = time.time() - timestamp_s
        if age_s > self.config.max_frame_age_s:
            raise WristCameraError(
                f"{self._camera}: stale frame, taken {age_s * 1e3:.0f} ms ago (at most "
                f"{self.config.max_frame_age_s * 1e3:.0f} ms accepted)"
            )
        raw_depth = np.asarray(raw_depth)
        if raw_depth.ndim == 3:
            raw_depth = raw_depth[..., 0]
        size = (camera.height, camera.width)
        if np.shape(rgb) != (*size, 3) or raw_depth.shape != size:
            raise WristCameraError(
                f"{self._camera}: frames of {np.shape(rgb)} and {raw_depth.shape} do not fit the {camera.width}x"
                f"{camera.height} camera"
            )
        depth = raw_depth.astype(np.float32) * np.float32(self.depth_scale_m)
        return np.ascontiguousarray(rgb, dtype=np.uint8), depth, timestamp_s

    def close(self) -> None:
        """Stop the camera; idempotent."""
        if self._camera.is_connected or self._camera.thread is not None:
            self._camera.disconnect()
        self._model = None

    def __enter__(self) -> RealSenseWristCamera:
        self.connect()
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
