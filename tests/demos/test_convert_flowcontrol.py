import json

import numpy as np
import pytest

from fcbt.demos.convert.flowcontrol import RecordingLimits, convert_flowcontrol
from fcbt.demos.convert.folder import ConversionError
from fcbt.demos.convert.safe_load import LoadLimits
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
    assert main(args) == 2
    assert "exists" in capsys.readouterr().err
    missing = ["convert", "flowcontrol", str(tmp_path / "nowhere"), "--out", str(tmp_path / "d2"), "--task", "t"]
    assert main(missing) == 2
    assert "not a folder" in capsys.readouterr().err


def rewrite_frame(root, index, **changes):
    path = root / f"frame_{index:06d}.npz"
    data = {
        key: value.item() if value.dtype == object else value for key, value in np.load(path, allow_pickle=True).items()
    }
    data.update(changes)
    np.savez(path, **data)


class Calls:
    """Pickles as a call of ``function(*args)``."""

    def __init__(self, function, *args):
        self.function, self.args = function, args

    def __reduce__(self):
        return self.function, self.args


@pytest.mark.parametrize("call", ["open", "system", "eval"])
def test_a_recording_whose_pickle_would_run_code_is_refused_and_nothing_runs(tmp_path, call):
    import builtins
    import os

    make_recording(tmp_path / "rec")
    marker = tmp_path / "ran"
    evil = {
        "open": Calls(builtins.open, str(marker), "w"),
        "system": Calls(os.system, f"touch {marker}"),
        "eval": Calls(builtins.eval, f"open({str(marker)!r}, 'w')"),
    }[call]
    rewrite_frame(tmp_path / "rec", 2, action={"motion": (np.zeros(3), np.array([0, 0, 0, 1.0]), evil)})
    with pytest.raises(ConversionError, match=r"frame_000002.npz \(action\): refused the pickled global \w+\." + call):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert not marker.exists()
    assert not (tmp_path / "demo").exists()


def install_fake_robot_io(monkeypatch, marker):
    """robot_io's ``Action`` dataclass, registered under its module path; running any of its code creates ``marker``."""
    import sys
    import types
    from dataclasses import dataclass

    @dataclass
    class Action:
        target_pos: tuple
        target_orn: tuple
        gripper_action: int
        ref: str = "abs"
        path: str = "ptp"
        blocking: bool = False
        impedance: bool = False

        def __setstate__(self, state):
            marker.write_text("robot_io code ran")
            self.__dict__.update(state)

    Action.__module__, Action.__qualname__ = "robot_io.actions.actions", "Action"
    for name in ("robot_io", "robot_io.actions", "robot_io.actions.actions"):
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    sys.modules["robot_io.actions.actions"].Action = Action
    return Action


def test_robot_io_action_objects_convert_with_their_gripper_commands_and_run_nothing(tmp_path, monkeypatch):
    import importlib.util

    make_recording(tmp_path / "rec")
    marker = tmp_path / "ran"
    with monkeypatch.context() as patch:
        Action = install_fake_robot_io(patch, marker)
        for i, gripper in enumerate([1, 1, -1, -1, 1, None]):
            orn = np.array([1.0, 0, 0, 0])
            rewrite_frame(tmp_path / "rec", i, action=Action(np.zeros(3), orn, gripper, ref="rel", blocking=True))
    assert importlib.util.find_spec("robot_io") is None
    info = convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    _, frames = load_demo(tmp_path / "demo")
    assert [f.gripper_command for f in frames] == [-1, -1, 1, 1, -1, 0]
    assert info.n_frames == 6 and not marker.exists()


def test_read_frame_keeps_a_robot_io_actions_fields(tmp_path, monkeypatch):
    from fcbt.demos.convert.flowcontrol import RecordingLimits, RobotIoAction, _load_npz

    make_recording(tmp_path / "rec")
    with monkeypatch.context() as patch:
        Action = install_fake_robot_io(patch, tmp_path / "ran")
        rewrite_frame(tmp_path / "rec", 1, action=Action((0.1, 0.2, 0.3), (0, 0, 0, 1), -1, path="lin"))
    action = _load_npz(tmp_path / "rec" / "frame_000001.npz", RecordingLimits())["action"].item()
    assert isinstance(action, RobotIoAction)
    assert action.motion == ((0.1, 0.2, 0.3), (0, 0, 0, 1), -1)
    assert action.state["path"] == "lin" and action.state["ref"] == "abs"


def test_a_motion_without_gripper_command_holds_the_gripper(tmp_path):
    make_recording(tmp_path / "rec")
    rewrite_frame(tmp_path / "rec", 1, action={"motion": (np.zeros(3), np.array([1.0, 0, 0, 0]), None), "ref": "abs"})
    rewrite_frame(tmp_path / "rec", 2, action={"ref": "abs"})
    convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    _, frames = load_demo(tmp_path / "demo")
    assert [f.gripper_command for f in frames] == [0, 0, 0, 1, 1, 1]


def test_keyframes_are_frame_numbers_carried_into_the_metadata_as_indices(tmp_path):
    from fcbt.demos.dataset import read_info

    make_recording(tmp_path / "rec", with_keep=False)
    for i in reversed(range(6)):
        (tmp_path / "rec" / f"frame_{i:06d}.npz").rename(tmp_path / "rec" / f"frame_{i + 10:06d}.npz")
    (tmp_path / "rec" / "servo_keep.json").write_text(json.dumps({"15": {}, "10": {"name": "a"}, "012": {}}))
    info = convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert info.keyframes == (0, 2, 5) == read_info(tmp_path / "demo").keyframes


def test_depth_at_robot_ios_clip_is_invalid(tmp_path):
    make_recording(tmp_path / "rec")
    depth = np.full((H, W), 1000, np.uint16)
    depth[0, :5] = 2**16 - 1
    rewrite_frame(tmp_path / "rec", 0, depth_gripper=depth)
    convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    _, frames = load_demo(tmp_path / "demo")
    assert np.all(frames[0].depth[0, :5] == 0) and np.allclose(frames[0].depth[1], 1000 / 65535 * 4, atol=1e-6)


def change_state(**changes):
    def breaker(root):
        state = {"tcp_pos": np.array([0.5, 0, 0.3]), "tcp_orn": np.array([1.0, 0, 0, 0]), "gripper_opening_width": 0.08}
        rewrite_frame(root, 1, robot_state={**state, **changes})

    return breaker


def change_intrinsics(**changes):
    def breaker(root):
        intrinsics = {"fx": 30.0, "fy": 31.0, "cx": 15.5, "cy": 11.5, "width": W, "height": H, **changes}
        np.savez(root / "camera_info.npz", gripper_intrinsics=intrinsics, gripper_extrinsic_calibration=T_TCP_CAM)

    return breaker


def change_frame(index=1, **changes):
    return lambda root: rewrite_frame(root, index, **changes)


def break_extrinsics(root):
    T = T_TCP_CAM.copy()
    T[0, 3] = np.nan
    np.savez(
        root / "camera_info.npz",
        gripper_intrinsics={"fx": 30.0, "fy": 31.0, "cx": 15.5, "cy": 11.5, "width": W, "height": H},
        gripper_extrinsic_calibration=T,
    )


def break_fg_nan(root):
    masks = np.zeros((6, H, W), np.int32)
    np.savez(root / "servo_mask.npz", mask=masks, fg=np.array([7.0, np.nan, 7, 7, 7, 7]))


def write_keep(text):
    return lambda root: (root / "servo_keep.json").write_bytes(text)


def break_far_frame(root):
    (root / "frame_000005.npz").rename(root / "frame_999999999999.npz")


def break_duplicate(root):
    (root / "frame_0000001.npz").write_bytes((root / "frame_000001.npz").read_bytes())


def break_mask_dtype(root):
    np.savez(root / "servo_mask.npz", mask=np.full((6, H, W), "a"), fg=np.zeros(6))


def break_rgb_object(root):
    rewrite_frame(root, 1, rgb_gripper={"not": "an image"})


@pytest.mark.parametrize(
    "breaker, message",
    [
        (change_state(tcp_pos=np.array([np.nan, 0, 0.3])), r"frame_000001.npz: robot_state tcp_pos holds NaN"),
        (change_state(tcp_pos=["0.5", "0", "0.3"]), r"frame_000001.npz: robot_state tcp_pos must be 3 numbers"),
        (change_state(gripper_opening_width=10**400), r"must be a number, got a number too large for a float"),
        (change_state(tcp_orn=np.array([1.0, 0, 0, np.inf])), r"robot_state tcp_orn holds NaN or infinity"),
        (change_state(gripper_opening_width="wide"), r"gripper_opening_width must be a number, got str"),
        (change_state(tcp_pos=np.zeros((3, 3))), r"tcp_pos must be 3 numbers \(3,\), got float64 \(3, 3\)"),
        (change_state(tcp_pos=[[[0.0] * 1000] * 1000] * 3), r"tcp_pos must be 3 numbers \(3,\), got list"),
        (change_frame(robot_state=[1, 2, 3]), r"frame_000001.npz: robot_state needs tcp_pos .*got int64 \(3,\)"),
        (change_frame(action="close"), r"frame_000001.npz: action must be a dict with 'motion'"),
        (change_frame(action={"motion": (1, 2)}), r"action motion must be \(pos, orn, gripper\), got tuple"),
        (change_frame(action={"motion": (0, 0, "open")}), r"the action's gripper command must be a number, got str"),
        (change_frame(action={"motion": (0, 0, np.nan)}), r"the action's gripper command holds NaN"),
        (break_rgb_object, r"frame_000001.npz: rgb_gripper is dict, expected uint8"),
        (change_frame(depth_gripper=np.zeros((H, W), np.int64)), r"depth_gripper must be uint16 or float"),
        (change_intrinsics(fx="30"), r"camera_info.npz: gripper_intrinsics fx must be a number, got str"),
        (change_intrinsics(fx=0.0), r"camera_info.npz: gripper_intrinsics fx and fy must be positive"),
        (change_intrinsics(width=31.5), r"gripper_intrinsics width must be a whole number of pixels"),
        (change_intrinsics(height=10**9), r"gripper_intrinsics height must be a whole number of pixels"),
        (change_intrinsics(cx=np.nan), r"gripper_intrinsics cx holds NaN"),
        (break_extrinsics, r"camera_info.npz: gripper_extrinsic_calibration holds NaN"),
        (break_fg_nan, r"servo_mask.npz: fg must hold whole object ids"),
        (break_mask_dtype, r"servo_mask.npz: mask must be integer object ids"),
        (write_keep(b"\xff\xfe{}"), r"servo_keep.json: not UTF-8 JSON"),
        (write_keep(b'["1", "2"]'), r"servo_keep.json: must map frame numbers to keyframe info"),
        (write_keep(b'{"' + b"9" * 5000 + b'": {}}'), r"servo_keep.json: must map frame numbers to keyframe info"),
        (write_keep(b"[" * 100_000), r"servo_keep.json: not UTF-8 JSON"),
        (write_keep(b'{"first": {}}'), r"servo_keep.json: must map frame numbers to keyframe info"),
        (break_far_frame, r"rec: frames missing from the sequence: \[5, 6, 7, 8, 9\]"),
        (break_duplicate, r"rec: frame numbers given by more than one file: \[1\]"),
    ],
)
def test_malformed_recordings_are_conversion_errors_naming_the_file(tmp_path, breaker, message):
    make_recording(tmp_path / "rec")
    breaker(tmp_path / "rec")
    with pytest.raises(ConversionError, match=message):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert not (tmp_path / "demo").exists()


@pytest.mark.parametrize(
    "limits, message",
    [
        ({"max_frames": 5}, r"rec: more than 5 frame files, over the limit"),
        ({"max_recording_bytes": 10_000}, r"rec: over 10000 bytes of images and depth, the limit"),
        ({"max_keep_bytes": 10}, r"servo_keep.json: over the limit of 10 bytes"),
        ({"load": LoadLimits(max_member_bytes=1000)}, r"frame_000000.npz: rgb_gripper.npy is 2432 bytes decompressed"),
    ],
)
def test_recordings_over_a_limit_are_refused(tmp_path, limits, message):
    make_recording(tmp_path / "rec")
    with pytest.raises(ConversionError, match=message):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t", limits=RecordingLimits(**limits))
    assert not (tmp_path / "demo").exists()


def test_fps_must_be_positive(tmp_path):
    make_recording(tmp_path / "rec")
    with pytest.raises(ConversionError, match="fps must be a positive whole number, got 0"):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t", fps=0)


def test_the_command_line_reports_a_refused_recording_without_a_traceback(tmp_path, capsys):
    import os

    from fcbt.cli import main

    make_recording(tmp_path / "rec")
    marker = tmp_path / "ran"
    rewrite_frame(tmp_path / "rec", 0, robot_state=Calls(os.system, f"touch {marker}"))
    args = ["convert", "flowcontrol", str(tmp_path / "rec"), "--out", str(tmp_path / "demo"), "--task", "t"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "frame_000000.npz (robot_state): refused the pickled global posix.system" in err
    assert "Traceback" not in err and not marker.exists() and not (tmp_path / "demo").exists()
