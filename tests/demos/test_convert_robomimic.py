import json

import h5py
import numpy as np
import pytest

from fcbt.demos.convert.folder import ConversionError
from fcbt.demos.convert.robomimic import RobomimicSource, convert_robomimic
from fcbt.demos.dataset import load_demo
from fcbt.perception.camera import CameraModel

W, H, NEAR, FAR = 16, 12, 0.05, 5.0
CAMERA = CameraModel.from_fov(np.deg2rad(75), W, H)


def make_hdf5(path, demos=2, n=4, drop=None):
    """A generated robomimic-style file (robosuite's normalised depth, OpenGL-flipped images)."""
    rng = np.random.default_rng(1)
    truth = {}
    with h5py.File(path, "w") as handle:
        data = handle.create_group("data")
        data.attrs["env_args"] = json.dumps({"env_name": "Lift", "type": 1, "env_kwargs": {}})
        for d in range(demos):
            group = data.create_group(f"demo_{d}")
            obs = group.create_group("obs")
            rgb = rng.integers(0, 256, (n, H, W, 3), dtype=np.uint8)
            metres = rng.uniform(0.2, 1.0, (n, H, W)).astype(np.float64)
            normalised = (1 - NEAR / metres) / (1 - NEAR / FAR)
            fields = {
                "robot0_eye_in_hand_image": rgb[:, ::-1],
                "robot0_eye_in_hand_depth": normalised[:, ::-1, :, None].astype(np.float32),
                "robot0_eye_in_hand_segmentation_instance": np.ones((n, H, W, 1), np.int32),
                "robot0_eef_pos": np.column_stack([np.full(n, 0.5), 0.01 * np.arange(n), np.full(n, 0.3)]),
                "robot0_eef_quat": np.tile([1.0, 0, 0, 0], (n, 1)),
                "robot0_gripper_qpos": np.tile([0.02, -0.02], (n, 1)),
            }
            for key, value in fields.items():
                if key != drop:
                    obs.create_dataset(key, data=value)
            group.create_dataset(
                "actions", data=np.column_stack([np.zeros((n, 6)), np.where(np.arange(n) >= 2, 1.0, -1.0)])
            )
            truth[d] = (rgb, metres)
    return truth


def source(**changes):
    return RobomimicSource(camera=CAMERA, depth_near_m=NEAR, depth_far_m=FAR, **changes)


def test_robomimic_file_converts_each_demo_to_an_episode(tmp_path):
    truth = make_hdf5(tmp_path / "demo.hdf5")
    info = convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", source(), task="lift the cube")
    assert info.n_episodes == 2 and info.n_frames == 8
    _, frames = load_demo(tmp_path / "out", episode=1)
    rgb, metres = truth[1]
    for i, frame in enumerate(frames):
        np.testing.assert_array_equal(frame.rgb, rgb[i])
        np.testing.assert_allclose(frame.depth, metres[i], rtol=1e-4)
        assert frame.mask.max() == 1 and abs(frame.gripper_width_m - 0.04) < 1e-6
    assert [f.gripper_command for f in frames] == [-1, -1, 1, 1]
    np.testing.assert_allclose(frames[0].action[1], -0.01, atol=1e-6)  # +y in base is -y in the flipped TCP frame


@pytest.mark.parametrize(
    "drop, message",
    [("robot0_eye_in_hand_depth", "no 'robot0_eye_in_hand_depth'"), ("robot0_eef_quat", "no 'robot0_eef_quat'")],
)
def test_missing_fields_are_clear_errors(tmp_path, drop, message):
    make_hdf5(tmp_path / "demo.hdf5", drop=drop)
    with pytest.raises(ConversionError, match=message):
        convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", source(), task="t")
    assert not (tmp_path / "out").exists()


def test_bad_files_and_settings(tmp_path):
    (tmp_path / "junk.hdf5").write_bytes(b"not hdf5")
    with pytest.raises(ConversionError, match="not an hdf5 file"):
        convert_robomimic(tmp_path / "junk.hdf5", tmp_path / "out", source(), task="t")
    with pytest.raises(ConversionError, match="no such file"):
        convert_robomimic(tmp_path / "missing.hdf5", tmp_path / "out", source(), task="t")
    make_hdf5(tmp_path / "demo.hdf5")
    with pytest.raises(ValueError, match="near"):
        convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", RobomimicSource(camera=CAMERA), task="t")
    wrong = RobomimicSource(camera=CameraModel.from_fov(1.0, 8, 6), depth_near_m=NEAR, depth_far_m=FAR)
    with pytest.raises(ConversionError, match="images are 16x12, camera is 8x6"):
        convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", wrong, task="t")


def test_convert_robomimic_from_the_command_line(tmp_path, capsys):
    from fcbt.cli import main

    make_hdf5(tmp_path / "demo.hdf5", demos=1)
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({"K": CAMERA.K.tolist(), "width": W, "height": H}))
    args = ["convert", "robomimic", str(tmp_path / "demo.hdf5"), "--out", str(tmp_path / "out"), "--task", "t"]
    assert main([*args, "--camera", str(camera), "--depth-near", str(NEAR), "--depth-far", str(FAR)]) == 0
    assert "1 episodes, 4 frames" in capsys.readouterr().out
    assert main([*args, "--camera", str(tmp_path / "none.json"), "--depth-metric"]) == 2


def edit_hdf5(path, edit):
    with h5py.File(path, "a") as handle:
        edit(handle)


def replace(key, value):
    def edit(handle):
        del handle[key]
        handle[key] = value

    return edit


def group_instead(key):
    def edit(handle):
        del handle[key]
        handle.create_group(key)

    return edit


def nan_quaternion(handle):
    quaternions = handle["data/demo_1/obs/robot0_eef_quat"][()]
    quaternions[2] = np.nan
    replace("data/demo_1/obs/robot0_eef_quat", quaternions)(handle)


@pytest.mark.parametrize(
    "edit, message",
    [
        (replace("data/demo_0/actions", np.zeros(4)), "data/demo_0/actions is float64 \\(4,\\)"),
        (group_instead("data/demo_0/actions"), "data/demo_0/actions is a group, expected a dataset"),
        (group_instead("data/demo_1/obs/robot0_eef_pos"), "robot0_eef_pos is a group, expected a dataset"),
        (replace("data/demo_0/obs", np.zeros(3)), "data/demo_0/obs is a dataset, expected a group"),
        (replace("data/demo_0", np.zeros(3)), "data/demo_0 is a dataset, expected a group"),
        (nan_quaternion, "data/demo_1/obs/robot0_eef_quat|TCP quaternions holds NaN"),
        (replace("data/demo_0/obs/robot0_eef_quat", np.zeros((4, 4))), "quaternion of norm 0.0000"),
        (replace("data/demo_0/obs/robot0_eef_pos", np.zeros((4, 2))), r"TCP positions must be a \(4, 3\) array"),
        (replace("data/demo_0/actions", np.full((4, 7), np.inf)), "data/demo_0/actions holds NaN or infinite"),
        (replace("data/demo_0/obs/robot0_eye_in_hand_image", np.zeros((4, H, W, 3), np.float32)), "not uint8 RGB"),
        (replace("data/demo_0/obs/robot0_eye_in_hand_image", np.zeros((0, H, W, 3), np.uint8)), "has no frames"),
        (replace("data/demo_0/obs/robot0_eye_in_hand_image", np.array([b"png"] * 4)), "expected numbers"),
    ],
)
def test_malformed_files_are_clear_errors_and_write_nothing(tmp_path, edit, message):
    make_hdf5(tmp_path / "demo.hdf5")
    edit_hdf5(tmp_path / "demo.hdf5", edit)
    with pytest.raises(ConversionError, match=message):
        convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", source(), task="t")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "near, far, message",
    [(NEAR, 0.0, "0 < near < far"), (0.0, FAR, "0 < near < far"), (1.0, 1.0, "0 < near < far"), (NEAR, np.nan, "far")],
)
def test_depth_planes_must_be_finite_and_ordered(tmp_path, near, far, message):
    make_hdf5(tmp_path / "demo.hdf5")
    with pytest.raises(ConversionError, match=message):
        convert_robomimic(
            tmp_path / "demo.hdf5", tmp_path / "out", RobomimicSource(CAMERA, depth_near_m=near, depth_far_m=far), "t"
        )
    assert not (tmp_path / "out").exists()


def test_invalid_depth_values_become_invalid_depth(tmp_path):
    make_hdf5(tmp_path / "demo.hdf5", demos=1)

    def spoil(handle):
        depth = handle["data/demo_0/obs/robot0_eye_in_hand_depth"][()]
        depth[0, -1, 0, 0], depth[0, -1, 1, 0], depth[0, -1, 2, 0] = np.nan, -0.5, 1.0
        replace("data/demo_0/obs/robot0_eye_in_hand_depth", depth)(handle)

    edit_hdf5(tmp_path / "demo.hdf5", spoil)
    convert_robomimic(tmp_path / "demo.hdf5", tmp_path / "out", source(), task="t")
    _, frames = load_demo(tmp_path / "out")
    np.testing.assert_array_equal(frames[0].depth[0, :3], 0.0)  # the stored last row is the image's first
    assert (frames[0].depth[0, 3:] > 0).all() and np.isfinite(frames[0].depth).all()


def test_the_output_may_not_contain_the_source_file(tmp_path, capsys):
    from fcbt.cli import main

    make_hdf5(tmp_path / "demo.hdf5", demos=1)
    before = (tmp_path / "demo.hdf5").read_bytes()
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({"K": CAMERA.K.tolist(), "width": W, "height": H}))
    args = ["convert", "robomimic", str(tmp_path / "demo.hdf5"), "--camera", str(camera), "--depth-metric"]
    assert main([*args, "--out", str(tmp_path), "--task", "t", "--overwrite"]) == 2
    assert "contains the source" in capsys.readouterr().err
    assert (tmp_path / "demo.hdf5").read_bytes() == before


@pytest.mark.parametrize(
    "K, message",
    [
        ([["fx", 0, 7.5], [0, 10.0, 5.5], [0, 0, 1]], "camera.json: K must be a (3, 3) array of numbers"),
        ([[0.0, 0, 7.5], [0, 10.0, 5.5], [0, 0, 1]], "camera.json: the focal lengths fx, fy must be positive"),
    ],
)
def test_a_bad_camera_file_is_a_clear_error(tmp_path, capsys, K, message):
    from fcbt.cli import main

    make_hdf5(tmp_path / "demo.hdf5", demos=1)
    camera = tmp_path / "camera.json"
    camera.write_text(json.dumps({"K": K, "width": W, "height": H}))
    args = ["convert", "robomimic", str(tmp_path / "demo.hdf5"), "--out", str(tmp_path / "out"), "--task", "t"]
    assert main([*args, "--camera", str(camera), "--depth-metric"]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
