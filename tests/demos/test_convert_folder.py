import json

import cv2
import numpy as np
import pytest

from fcbt.demos.convert.folder import ConversionError, convert_frame_folder
from fcbt.demos.dataset import load_demo
from fcbt.perception import se3

W, H = 32, 24


def make_folder(root, n=5, masks=(0, 3), poses_format="csv"):
    """A generated recording in the documented folder layout; returns what went in."""
    rng = np.random.default_rng(0)
    for kind in ("rgb", "depth", "masks"):
        (root / kind).mkdir(parents=True)
    camera = {"K": [[30.0, 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]], "width": W, "height": H, "depth_scale": 0.0005}
    (root / "camera.json").write_text(json.dumps(camera))
    (root / "objects.json").write_text(json.dumps(["block"]))
    rows, depths, mask_images = [], [], {}
    for i in range(n):
        rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
        depth = rng.integers(500, 2000, (H, W), dtype=np.uint16)
        cv2.imwrite(str(root / "rgb" / f"{i:06d}.png"), rgb)
        cv2.imwrite(str(root / "depth" / f"{i:06d}.png"), depth)
        depths.append(depth)
        if i in masks:
            mask = np.full((H, W), i % 2 + 1, np.uint8)
            cv2.imwrite(str(root / "masks" / f"{i:06d}.png"), mask)
            mask_images[i] = mask
        rows.append(
            {
                "x": 0.5,
                "y": 0.01 * i,
                "z": 0.3,
                "qx": 1.0,
                "qy": 0.0,
                "qz": 0.0,
                "qw": 0.0,
                "gripper_width": 0.08,
                "gripper_command": 1.0 if i >= 3 else -1.0,
            }
        )
    if poses_format == "csv":
        lines = [",".join(rows[0])] + [",".join(str(v) for v in row.values()) for row in rows]
        (root / "poses.csv").write_text("\n".join(lines) + "\n")
    else:
        (root / "poses.json").write_text(json.dumps(rows))
    return depths, mask_images


@pytest.mark.parametrize("poses_format", ["csv", "json"])
def test_folder_converts_with_metric_depth_held_masks_and_relative_actions(tmp_path, poses_format):
    depths, masks = make_folder(tmp_path / "src", poses_format=poses_format)
    info = convert_frame_folder(tmp_path / "src", tmp_path / "demo", task="grasp the block", fps=10)
    assert info.n_frames == 5 and info.object_names == ("block",) and info.fps == 10
    _, frames = load_demo(tmp_path / "demo")
    for i, frame in enumerate(frames):
        np.testing.assert_allclose(frame.depth, depths[i] * 0.0005, rtol=1e-6)
        np.testing.assert_array_equal(frame.mask, masks[0] if i < 3 else masks[3])
    np.testing.assert_allclose(frames[0].action[:3], se3.invert(frames[0].T_base_tcp)[:3, :3] @ [0, 0.01, 0], atol=1e-6)
    np.testing.assert_allclose(frames[-1].action[:6], 0, atol=1e-7)
    assert [f.gripper_command for f in frames] == [-1, -1, -1, 1, 1]


def break_camera(root):
    (root / "camera.json").unlink()


def break_counts(root):
    (root / "depth" / "000004.png").unlink()


def break_image(root):
    (root / "rgb" / "000002.png").write_bytes(b"not a png")


def break_size(root):
    cv2.imwrite(str(root / "depth" / "000001.png"), np.zeros((10, 10), np.uint16))


def break_depth_type(root):
    cv2.imwrite(str(root / "depth" / "000001.png"), np.zeros((H, W), np.uint8))


def break_poses(root):
    lines = (root / "poses.csv").read_text().splitlines()
    (root / "poses.csv").write_text("\n".join(lines[:-1]) + "\n")


def break_quaternion(root):
    text = (root / "poses.csv").read_text().replace("1.0,0.0,0.0,0.0", "2.0,0.0,0.0,0.0", 1)
    (root / "poses.csv").write_text(text)


@pytest.mark.parametrize(
    "breaker, message",
    [
        (break_camera, "camera.json: missing"),
        (break_counts, "rgb/ has 5 frames, depth/ 4"),
        (break_image, "000002.png: cannot read the RGB image"),
        (break_size, "depth image is 10x10"),
        (break_depth_type, "16-bit"),
        (break_poses, "5 frames but 4 pose rows"),
        (break_quaternion, "quaternion of norm"),
    ],
)
def test_bad_inputs_are_clear_errors_and_write_nothing(tmp_path, breaker, message):
    make_folder(tmp_path / "src")
    breaker(tmp_path / "src")
    with pytest.raises(ConversionError, match=message):
        convert_frame_folder(tmp_path / "src", tmp_path / "demo", task="t")
    assert not (tmp_path / "demo").exists()


def test_convert_from_the_command_line(tmp_path, capsys):
    from fcbt.cli import main

    make_folder(tmp_path / "src")
    assert main(["convert", "folder", str(tmp_path / "src"), "--out", str(tmp_path / "demo"), "--task", "t"]) == 0
    assert "5 frames, 32x24" in capsys.readouterr().out
    assert main(["convert", "folder", str(tmp_path / "src"), "--out", str(tmp_path / "demo"), "--task", "t"]) == 2
    assert "exists" in capsys.readouterr().err


def test_a_demo_converted_without_masks_says_how_to_make_them(tmp_path, capsys):
    from fcbt.cli import main

    make_folder(tmp_path / "src", masks=())
    (tmp_path / "src" / "objects.json").unlink()
    assert main(["convert", "folder", str(tmp_path / "src"), "--out", str(tmp_path / "demo"), "--task", "t"]) == 0
    assert f"fcbt demo mask {tmp_path / 'demo'}" in capsys.readouterr().out


def snapshot(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def break_objects_json(root):
    (root / "objects.json").write_text("{not json")


def break_objects_mapping(root):
    (root / "objects.json").write_text(json.dumps({"1": "block"}))


def break_objects_numbers(root):
    (root / "objects.json").write_text(json.dumps([1, 2]))


def set_camera(**changes):
    def breaker(root):
        camera = json.loads((root / "camera.json").read_text())
        (root / "camera.json").write_text(json.dumps({**camera, **changes}))

    return breaker


def set_pose(column, value, row=2):
    def breaker(root):
        lines = (root / "poses.csv").read_text().splitlines()
        cells = lines[row + 1].split(",")
        cells[POSE_COLUMNS.index(column)] = value
        lines[row + 1] = ",".join(cells)
        (root / "poses.csv").write_text("\n".join(lines) + "\n")

    return breaker


POSE_COLUMNS = ["x", "y", "z", "qx", "qy", "qz", "qw", "gripper_width", "gripper_command"]


@pytest.mark.parametrize(
    "breaker, message",
    [
        (break_objects_json, "objects.json: not a readable JSON file"),
        (break_objects_mapping, "objects.json: must be a JSON list of object names"),
        (break_objects_numbers, "objects.json: must be a JSON list of object names"),
        (set_camera(K=[[0.0, 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]), "focal lengths fx, fy must be positive"),
        (set_camera(K=[["30", 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]), r"K must be a \(3, 3\) array of numbers"),
        (set_camera(K=[[float("nan"), 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]), "K holds NaN"),
        (set_camera(width="32"), "width must be a whole number"),
        (set_camera(depth_scale="0.001"), "depth_scale must be a finite number"),
        (set_camera(T_tcp_cam=[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]), "T_tcp_cam must be a rigid"),
        (set_pose("x", "nan"), "poses.csv: the pose rows holds NaN"),
        (set_pose("qw", "nan"), "poses.csv: the pose rows holds NaN"),
        (set_pose("gripper_command", "inf"), "poses.csv: the pose rows holds NaN"),
    ],
)
def test_malformed_sources_are_clear_errors_naming_the_file(tmp_path, breaker, message):
    make_folder(tmp_path / "src")
    breaker(tmp_path / "src")
    with pytest.raises(ConversionError, match=message):
        convert_frame_folder(tmp_path / "src", tmp_path / "demo", task="t")
    assert not (tmp_path / "demo").exists()


def test_overwrite_with_a_failing_input_keeps_the_existing_dataset(tmp_path):
    make_folder(tmp_path / "src")
    convert_frame_folder(tmp_path / "src", tmp_path / "demo", task="t")
    before = snapshot(tmp_path / "demo")
    break_image(tmp_path / "src")
    with pytest.raises(ConversionError, match="cannot read the RGB image"):
        convert_frame_folder(tmp_path / "src", tmp_path / "demo", task="t", overwrite=True)
    assert snapshot(tmp_path / "demo") == before
    assert {p.name for p in tmp_path.iterdir()} == {"src", "demo"}


@pytest.mark.parametrize("out, message", [(".", "is the source"), ("demo", "is inside the source"), ("..", "contains")])
def test_the_output_may_not_overlap_the_source(tmp_path, out, message, capsys):
    from fcbt.cli import main

    source = tmp_path / "rec" / "src"
    make_folder(source)
    before = snapshot(tmp_path / "rec")
    args = ["convert", "folder", str(source), "--out", str(source / out), "--task", "t", "--overwrite"]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert snapshot(tmp_path / "rec") == before


def test_an_output_that_is_a_file_and_a_zero_fps_are_clear_errors(tmp_path, capsys):
    from fcbt.cli import main

    make_folder(tmp_path / "src")
    (tmp_path / "taken").write_text("keep")
    base = ["convert", "folder", str(tmp_path / "src"), "--task", "t"]
    assert main([*base, "--out", str(tmp_path / "taken"), "--overwrite"]) == 2
    assert "taken is a file, not a folder" in capsys.readouterr().err
    assert main([*base, "--out", str(tmp_path / "taken" / "demo")]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main([*base, "--out", str(tmp_path / "demo"), "--fps", "0"]) == 2  # a usage error
    assert "--fps: must be at least 1, got 0" in capsys.readouterr().err
    assert (tmp_path / "taken").read_text() == "keep" and not (tmp_path / "demo").exists()
