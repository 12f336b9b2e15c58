"""The RealSense wrist camera, built on LeRobot's ``RealSenseCamera``, against a fake device: intrinsics and
depth scale come from the device, depth is aligned to colour and in metres, colour and depth come from one
frameset, and without the SDK the camera is a clear error."""

import numpy as np
import pytest

from fcbt.hw.real.realsense_wrist import (
    CameraSdkMissingError,
    RealSenseWristCamera,
    RealSenseWristConfig,
    WristCameraError,
)
from fcbt.perception import se3
from tests.hw.real.fake_realsense import FakeRealSenseDevice

T_TCP_CAM = se3.from_rotvec([0, 0, np.pi], [0, 0.05, -0.1])


@pytest.fixture
def fake_device(monkeypatch):
    """The fake device as the SDK LeRobot's RealSense camera finds."""
    from lerobot.cameras.realsense import camera_realsense
    from lerobot.utils import import_utils

    device = FakeRealSenseDevice()
    monkeypatch.setattr(camera_realsense, "rs", device)
    monkeypatch.setitem(import_utils._require_package_cache, "pyrealsense2", True)
    return device


def test_without_the_sdk_the_camera_says_what_to_install(monkeypatch):
    from lerobot.cameras.realsense import camera_realsense

    monkeypatch.setattr(camera_realsense, "rs", None)
    with pytest.raises(CameraSdkMissingError, match=r"pyrealsense2.*pip install 'lerobot\[intelrealsense\]'"):
        RealSenseWristCamera(RealSenseWristConfig("123456"))


def test_aligned_metric_frames_and_the_camera_model_come_from_the_device(fake_device):
    config = RealSenseWristConfig("123456", width=64, height=48, fps=30, T_tcp_cam=T_TCP_CAM)
    with RealSenseWristCamera(config) as wrist:
        camera = wrist.camera
        np.testing.assert_array_equal(camera.K, [[60.5, 0, 31.2], [0, 61.0, 23.9], [0, 0, 1]])
        assert (camera.width, camera.height) == (64, 48) and wrist.depth_scale_m == 0.000125
        np.testing.assert_array_equal(camera.T_tcp_cam, T_TCP_CAM)
        for _ in range(3):
            rgb, depth = wrist.read()
            number = int(rgb[5, 5, 0])
            assert rgb.shape == (48, 64, 3) and rgb.dtype == np.uint8 and np.all(rgb == number)
            assert depth.shape == (48, 64) and depth.dtype == np.float32 and depth[0, 0] == 0.0
            # the aligned depth of the same frameset, not the unaligned 7s of the raw one
            assert depth[1, 1] == np.float32(1000 + number) * np.float32(0.000125)
    assert ("device", "123456") in fake_device.enabled
    assert ("depth", 64, 48, "z16", 30) in fake_device.enabled and ("color", 64, 48, "rgb8", 30) in fake_device.enabled
    assert fake_device.started >= 1 and fake_device.stopped == fake_device.started
    with pytest.raises(WristCameraError, match="not connected"):
        wrist.read()


def test_a_frame_of_another_size_than_the_model_is_refused(fake_device):
    wrist = RealSenseWristCamera(RealSenseWristConfig("123456", width=64, height=48))
    with wrist:
        wrist._model = type(wrist.camera)(K=wrist.camera.K, width=32, height=24)
        with pytest.raises(WristCameraError, match="do not fit the 32x24 camera"):
            wrist.read()


def test_it_drives_the_real_iiwa_observation(fake_device):
    from fcbt.hw.real.kuka_sunrise import KukaSunriseIIWA, SunriseConfig

    wrist = RealSenseWristCamera(RealSenseWristConfig("123456", width=64, height=48))
    with wrist, KukaSunriseIIWA(SunriseConfig(dry_run=True), wrist) as robot:
        observation = robot.observe()
    assert observation.frame.depth.max() > 0.1 and observation.camera.width == 64
