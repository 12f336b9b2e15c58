"""A dataset recorded with LeRobot (built here with LeRobot's own API, as its recorder writes a RealSense
with depth: colour, ``<camera>_depth`` in millimetres, the TCP pose and the opening in the state) converts
into an fcbt demo dataset that fcbt reads back: metric depth, the poses, the motions between them, the
gripper commands; and a dataset without what fcbt needs is a clear error that writes nothing."""

import json

import numpy as np
import pytest

from fcbt.demos.convert.lerobot_dataset import ConversionError, convert_lerobot
from fcbt.demos.dataset import load_demo
from fcbt.perception import se3

H, W, FRAMES = 24, 32, 6
IMAGE = ["height", "width", "channels"]


def record_with_lerobot(root, state_names=("x", "y", "z", "qx", "qy", "qz", "qw", "gripper"), depth=True):
    """A one-episode LeRobot dataset: the TCP moving 5 mm a frame along x and turning about z, the fingers
    closing from the fourth frame; depth 400 + frame mm with one invalid pixel."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    features = {
        "observation.images.wrist": {"dtype": "image", "shape": (H, W, 3), "names": IMAGE},
        "observation.state": {"dtype": "float32", "shape": (len(state_names),), "names": list(state_names)},
        "action": {"dtype": "float32", "shape": (len(state_names),), "names": list(state_names)},
    }
    if depth:
        features["observation.images.wrist_depth"] = {
            "dtype": "image",
            "shape": (H, W, 1),
            "names": IMAGE,
            "info": {"is_depth_map": True, "depth_unit": "mm"},
        }
    dataset = LeRobotDataset.create("me/lab_demo", fps=15, features=features, root=root, use_videos=False)
    poses = []
    for i in range(FRAMES):
        T_base_tcp = se3.from_rotvec([np.pi, 0.0, 0.0], [0.5 + 0.005 * i, 0.0, 0.3]) @ se3.from_rotvec([0, 0, 0.02 * i])
        poses.append(T_base_tcp)
        width = 0.08 if i < 3 else 0.08 - 0.01 * (i - 2)
        state = np.array([*T_base_tcp[:3, 3], *se3.to_quat_xyzw(T_base_tcp), width], np.float32)[: len(state_names)]
        frame = {
            "observation.images.wrist": np.full((H, W, 3), 20 * i, np.uint8),
            "observation.state": state,
            "action": state,
            "task": "pick the block",
        }
        if depth:
            depth_mm = np.full((H, W, 1), 400 + i, np.uint16)
            depth_mm[0, 0] = 0
            frame["observation.images.wrist_depth"] = depth_mm
        dataset.add_frame(frame)
    dataset.save_episode()
    dataset.finalize()
    return poses


@pytest.fixture
def camera_json(tmp_path):
    path = tmp_path / "camera.json"
    K = [[30.0, 0, 16.0], [0, 30.0, 12.0], [0, 0, 1]]
    path.write_text(json.dumps({"K": K, "width": W, "height": H}))
    return path


def test_a_lerobot_recording_converts_and_reads_back(tmp_path, camera_json):
    poses = record_with_lerobot(tmp_path / "recorded")
    info = convert_lerobot(tmp_path / "recorded", tmp_path / "demo", camera_json)
    assert info.n_frames == FRAMES and info.fps == 15
    _, frames = load_demo(tmp_path / "demo")
    for i, frame in enumerate(frames):
        np.testing.assert_allclose(frame.T_base_tcp, poses[i], atol=1e-6)
        np.testing.assert_allclose(frame.depth[1:, 1:], (400 + i) / 1000.0, rtol=1e-6)
        assert frame.depth[0, 0] == 0.0 and frame.rgb[5, 5, 0] == 20 * i
    expected_motion = se3.invert(poses[0]) @ poses[1]
    np.testing.assert_allclose(frames[0].action[:3], expected_motion[:3, 3], atol=1e-6)
    np.testing.assert_allclose(frames[0].action[3:6], se3.rotvec_of(expected_motion), atol=1e-6)
    # the fingers close from the third frame's opening to the fourth's on: closing commands from there
    assert [frame.gripper_command for frame in frames] == [0, 0, 1, 1, 1, 0]
    assert frames[0].task == "pick the block"


def test_a_recording_without_depth_or_a_tcp_pose_is_a_clear_error_and_writes_nothing(tmp_path, camera_json):
    record_with_lerobot(tmp_path / "no_depth", depth=False)
    with pytest.raises(
        ConversionError, match=r"no observation.images.wrist_depth \(its images: observation.images.wrist\)"
    ):
        convert_lerobot(tmp_path / "no_depth", tmp_path / "demo", camera_json)
    record_with_lerobot(tmp_path / "joints", state_names=("j1", "j2", "j3", "j4", "j5", "j6", "j7", "gripper"))
    with pytest.raises(ConversionError, match="the TCP pose needs x, y, z and qx, qy, qz, qw"):
        convert_lerobot(tmp_path / "joints", tmp_path / "demo", camera_json)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConversionError, match="not a LeRobot dataset"):
        convert_lerobot(tmp_path / "empty", tmp_path / "demo", camera_json)
    assert not (tmp_path / "demo").exists()


def test_convert_lerobot_from_the_command_line(tmp_path, camera_json, capsys):
    from fcbt.cli import main

    record_with_lerobot(tmp_path / "recorded")
    command = ["convert", "lerobot", str(tmp_path / "recorded"), "--out", str(tmp_path / "demo")]
    assert main([*command, "--camera", str(camera_json), "--task", "grasp"]) == 0
    assert f"{FRAMES} frames, {W}x{H}" in capsys.readouterr().out
