import json

import numpy as np
import pytest

from fcbt.demos.convert.flowcontrol import convert_flowcontrol
from fcbt.demos.convert.folder import ConversionError
from fcbt.demos.dataset import load_demo
from fcbt.perception import se3

W, H = 32, 24
T_TCP_CAM = se3.make_transform(np.eye(3), [0.0, 0.05, 0.1])


def make_recording(root, n=6, with_masks=True, with_keep=True):
    """A generated recording in the layout robot_io's SimpleRecorder writes; returns the depths in metres."""
    rng = np.random.default_rng(1)
    root.mkdir(parents=True)
    intrinsics = {"fx": 30.0, "fy": 31.0, "cx": 15.5, "cy": 11.5, "width": W, "height": H}
    np.savez(root / "camera_info.npz", gripper_intrinsics=intrinsics, gripper_extrinsic_calibration=T_TCP_CAM)
    depths = []
    for i in range(n):
        depth_m = rng.uniform(0.2, 0.6, (H, W)).astype(np.float32)
        raw = (depth_m / 4.0 * (2**16 - 1)).astype(np.uint16)
        depths.append(raw.astype(np.float64) / (2**16 - 1) * 4.0)
        state = {
            "tcp_pos": np.array([0.5, 0.01 * i, 0.3]),
            "tcp_orn": np.array([1.0, 0, 0, 0]),
            "gripper_opening_width": 0.08 if i < 3 else 0.02,
        }
        action = (
            None if i == 0 else {"motion": (np.zeros(3), np.array([1.0, 0, 0, 0]), 1 if i < 3 else -1), "ref": "abs"}
        )
        np.savez_compressed(
            root / f"frame_{i:06d}.npz",
            rgb_gripper=rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
            depth_gripper=raw,
            robot_state=state,
            action=action,
            done=False,
            rew=0.0,
            info={},
        )
    if with_masks:
        masks = np.zeros((n, H, W), np.int32)
        masks[:, :, :8] = 7
        masks[:, :, 16:] = 300
        np.savez(root / "servo_mask.npz", mask=masks, fg=np.array([7] * 3 + [300] * (n - 3)))
    if with_keep:
        (root / "servo_keep.json").write_text(json.dumps({"0": {"name": "locate"}, "2": {"grip": 1}, "5": {}}))
    return depths


def test_recording_converts_with_metric_depth_foreground_masks_and_keyframes(tmp_path):
    depths = make_recording(tmp_path / "rec")
    info = convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="pick and place", fps=20)
    assert info.n_frames == 6 and info.fps == 20
    assert info.object_names == ("object_7", "object_300") and info.keyframes == (0, 2, 5)
    np.testing.assert_allclose(info.camera.K, [[30, 0, 15.5], [0, 31, 11.5], [0, 0, 1]])
    np.testing.assert_allclose(info.camera.T_tcp_cam, T_TCP_CAM)
    _, frames = load_demo(tmp_path / "demo")
    for i, frame in enumerate(frames):
        np.testing.assert_allclose(frame.depth, depths[i], atol=1e-6)
        expected = np.zeros((H, W), np.uint8)
        if i < 3:
            expected[:, :8] = 1
        else:
            expected[:, 16:] = 2
        np.testing.assert_array_equal(frame.mask, expected)
    assert [f.gripper_command for f in frames] == [0, -1, -1, 1, 1, 1]
    assert [round(f.gripper_width_m, 3) for f in frames] == [0.08, 0.08, 0.08, 0.02, 0.02, 0.02]
    np.testing.assert_allclose(frames[1].action[:3], se3.invert(frames[1].T_base_tcp)[:3, :3] @ [0, 0.01, 0], atol=1e-6)


def test_masks_and_keyframes_are_optional(tmp_path):
    make_recording(tmp_path / "rec", with_masks=False, with_keep=False)
    info = convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert info.object_names == () and info.keyframes == ()


def break_camera(root):
    (root / "camera_info.npz").unlink()


def break_intrinsics(root):
    np.savez(root / "camera_info.npz", gripper_intrinsics={"fx": 1.0}, gripper_extrinsic_calibration=np.eye(4))


def break_gap(root):
    (root / "frame_000003.npz").unlink()


def break_npz(root):
    (root / "frame_000002.npz").write_bytes(b"not an npz")


def break_size(root):
    data = dict(np.load(root / "frame_000001.npz", allow_pickle=True))
    data["depth_gripper"] = np.zeros((10, 10), np.uint16)
    np.savez(root / "frame_000001.npz", **data)


def break_state(root):
    data = dict(np.load(root / "frame_000001.npz", allow_pickle=True))
    data["robot_state"] = {"tcp_pos": [0, 0, 0]}
    np.savez(root / "frame_000001.npz", **data)


def break_mask_count(root):
    np.savez(root / "servo_mask.npz", mask=np.zeros((4, H, W), np.int32), fg=np.zeros(4))


def break_keep(root):
    (root / "servo_keep.json").write_text(json.dumps({"40": {}}))


def break_empty(root):
    for path in root.glob("frame_*.npz"):
        path.unlink()


@pytest.mark.parametrize(
    "breaker, message",
    [
        (break_camera, "camera_info.npz: missing"),
        (break_intrinsics, "gripper_intrinsics needs fx, fy, cx, cy, width, height"),
        (break_gap, r"frames missing from the sequence: \[3\]"),
        (break_npz, "frame_000002.npz: cannot read the npz file"),
        (break_size, r"frame_000001.npz: depth_gripper is \(10, 10\)"),
        (break_state, "robot_state needs tcp_pos"),
        (break_mask_count, "expected \\(6, 24, 32\\) \\(one per frame\\)"),
        (break_keep, r"keyframes outside 0..5: \[40\]"),
        (break_empty, "no frame_NNNNNN.npz files"),
    ],
)
def test_bad_recordings_are_clear_errors_and_write_nothing(tmp_path, breaker, message):
    make_recording(tmp_path / "rec")
    breaker(tmp_path / "rec")
    with pytest.raises(ConversionError, match=message):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert not (tmp_path / "demo").exists()


def test_convert_flowcontrol_from_the_command_line(tmp_path, capsys):
    from fcbt.cli import main

    make_recording(tmp_path / "rec")
    args = ["convert", "flowcontrol", str(tmp_path / "rec"), "--out", str(tmp_path / "demo"), "--task", "t"]
    assert main(args) == 0
    assert "6 frames, 32x24, objects ['object_7', 'object_300'], 3 keyframes" in capsys.readouterr().out
    assert main(args) == 1
    assert "exists" in capsys.readouterr().err
    missing = ["convert", "flowcontrol", str(tmp_path / "nowhere"), "--out", str(tmp_path / "d2"), "--task", "t"]
    assert main(missing) == 1
    assert "not a folder" in capsys.readouterr().err
