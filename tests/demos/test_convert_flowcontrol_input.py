"""The FlowControl converter on bad or unusual recordings: clear errors naming the file, nothing written,
the source and an existing dataset intact; robot_io's hold and clipped depth read as documented."""

import numpy as np
import pytest

from fcbt.demos.convert.flowcontrol import convert_flowcontrol
from fcbt.demos.convert.folder import ConversionError
from fcbt.demos.dataset import load_demo
from tests.demos.test_convert_flowcontrol import T_TCP_CAM, H, W, make_recording


def snapshot(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def rewrite_frame(root, index, **changes):
    path = root / f"frame_{index:06d}.npz"
    data = {
        key: value[()] if value.dtype == object else value for key, value in np.load(path, allow_pickle=True).items()
    }
    np.savez(path, **{**data, **changes})


def intrinsics(**changes):
    def breaker(root):
        values = {"fx": 30.0, "fy": 31.0, "cx": 15.5, "cy": 11.5, "width": W, "height": H, **changes}
        np.savez(root / "camera_info.npz", gripper_intrinsics=values, gripper_extrinsic_calibration=T_TCP_CAM)

    return breaker


def nan_foreground(root):
    np.savez(root / "servo_mask.npz", mask=np.zeros((6, H, W), np.int32), fg=np.array([7.0, np.nan, 7, 7, 7, 7]))


def nan_position(root):
    state = {
        "tcp_pos": np.array([0.5, np.nan, 0.3]),
        "tcp_orn": np.array([1.0, 0, 0, 0]),
        "gripper_opening_width": 0.08,
    }
    rewrite_frame(root, 2, robot_state=state)


def nan_gripper(root):
    rewrite_frame(root, 2, action={"motion": (np.zeros(3), np.array([1.0, 0, 0, 0]), np.nan)})


def huge_gap(root):
    (root / "frame_999999999.npz").write_bytes((root / "frame_000005.npz").read_bytes())


@pytest.mark.parametrize(
    "breaker, message",
    [
        (intrinsics(fx=0.0), "camera_info.npz: gripper_intrinsics fx and fy must be positive"),
        (intrinsics(fx="30"), "camera_info.npz: gripper_intrinsics fx must be a number, got str"),
        (intrinsics(width=0), "camera_info.npz: gripper_intrinsics width must be a whole number of pixels"),
        (nan_foreground, "servo_mask.npz: fg must hold whole object ids"),
        (nan_position, "frame_000002.npz: robot_state tcp_pos holds NaN or infinity"),
        (nan_gripper, "frame_000002.npz: the action's gripper command holds NaN or infinity"),
        (huge_gap, r"frames missing from the sequence: \[6, 7, 8, 9, 10\]"),
    ],
)
def test_bad_recordings_are_clear_errors_naming_the_file(tmp_path, breaker, message):
    make_recording(tmp_path / "rec")
    breaker(tmp_path / "rec")
    with pytest.raises(ConversionError, match=message):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    assert not (tmp_path / "demo").exists()


def test_a_motion_without_gripper_command_is_a_hold(tmp_path):
    make_recording(tmp_path / "rec")
    rewrite_frame(tmp_path / "rec", 4, action={"motion": (np.zeros(3), np.array([1.0, 0, 0, 0]), None)})
    convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    _, frames = load_demo(tmp_path / "demo")
    assert [f.gripper_command for f in frames] == [0, -1, -1, 1, 0, 1]


def test_depth_clipped_at_robot_ios_far_limit_is_invalid(tmp_path):
    make_recording(tmp_path / "rec")
    raw = np.load(tmp_path / "rec" / "frame_000001.npz", allow_pickle=True)["depth_gripper"].copy()
    raw[0, :4] = 2**16 - 1
    raw[0, 4] = 2**16 - 2
    rewrite_frame(tmp_path / "rec", 1, depth_gripper=raw)
    convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    depth = load_demo(tmp_path / "demo")[1][1].depth
    np.testing.assert_array_equal(depth[0, :4], 0.0)
    assert 3.99 < depth[0, 4] < 4.0


def test_the_output_may_not_be_the_recording(tmp_path, capsys):
    from fcbt.cli import main

    make_recording(tmp_path / "rec")
    before = snapshot(tmp_path / "rec")
    args = ["convert", "flowcontrol", str(tmp_path / "rec"), "--out", str(tmp_path / "rec"), "--task", "t"]
    assert main([*args, "--overwrite"]) == 2
    assert "the output is the source" in capsys.readouterr().err
    assert snapshot(tmp_path / "rec") == before


def test_overwrite_with_a_failing_recording_keeps_the_existing_dataset(tmp_path):
    make_recording(tmp_path / "rec")
    convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t")
    before = snapshot(tmp_path / "demo")
    nan_position(tmp_path / "rec")
    with pytest.raises(ConversionError):
        convert_flowcontrol(tmp_path / "rec", tmp_path / "demo", task="t", overwrite=True)
    assert snapshot(tmp_path / "demo") == before and {p.name for p in tmp_path.iterdir()} == {"rec", "demo"}
