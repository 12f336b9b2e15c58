import json
import shutil

import numpy as np
import pytest

from fcbt.demos.dataset import load_demo, read_info
from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoDatasetError,
    action_vector,
    demo_features,
    demo_metadata,
    state_vector,
)
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

CAMERA = CameraModel.from_fov(np.deg2rad(75), 32, 24, se3.from_rotvec([0, 0, np.pi], [0, 0.05, -0.097]))


def write_fixture(root, episodes=2, frames=4, seed=0):
    """A small demo written with lerobot directly, and the arrays that went in."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from fcbt.demos.dataset_writer import lerobot_frame

    rng = np.random.default_rng(seed)
    dataset = LeRobotDataset.create("fcbt/fixture", fps=20, features=demo_features(CAMERA), root=root, use_videos=False)
    metadata = demo_metadata(CAMERA, ("block",))
    written = []
    for _ in range(episodes):
        for index in range(frames):
            T = se3.from_rotvec(rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.1)
            frame = {
                RGB: rng.integers(0, 256, (24, 32, 3), dtype=np.uint8),
                DEPTH: (rng.random((24, 32)) * 0.5).astype(np.float32),
                MASK: rng.integers(0, 2, (24, 32), dtype=np.uint8),
                STATE: state_vector(T, 0.03),
                ACTION: action_vector(se3.from_rotvec([0, 0, 0.05], [0.01, 0, 0]), 1.0),
            }
            written.append((frame, T))
            dataset.add_frame(lerobot_frame({**frame, "task": "grasp the block"}, metadata, 0.25 * index))
        dataset.save_episode()
    dataset.finalize()
    return written


def test_round_trip_is_exact_and_recovers_the_camera(tmp_path):
    root = tmp_path / "fixture"
    written = write_fixture(root)
    info, frames = load_demo(root, episode=1)
    assert info.n_episodes == 2 and info.n_frames == 8 and info.object_names == ("block",) and info.fps == 20
    np.testing.assert_array_equal(info.camera.K, CAMERA.K)
    np.testing.assert_allclose(info.camera.T_tcp_cam, CAMERA.T_tcp_cam)
    for frame, (original, T) in zip(frames, written[4:], strict=True):
        np.testing.assert_array_equal(frame.rgb, original[RGB])
        np.testing.assert_array_equal(frame.depth, original[DEPTH])
        np.testing.assert_array_equal(frame.mask, original[MASK])
        np.testing.assert_allclose(frame.T_base_tcp, T, atol=1e-6)
        assert frame.gripper_command == 1.0 and frame.task == "grasp the block"
    assert [frame.timestamp_s for frame in frames] == [0.0, 0.25, 0.5, 0.75]


def test_rgb_as_video_is_read_back_by_both_readers_with_depth_and_masks_exact(tmp_path):
    from fcbt.demos.dataset import write_demo
    from fcbt.demos.parquet_reader import load_demo_parquet

    rng = np.random.default_rng(4)
    frames = [
        {
            RGB: np.full((24, 32, 3), 30 * index, np.uint8),
            DEPTH: (rng.random((24, 32)) * 0.5).astype(np.float32),
            MASK: rng.integers(0, 2, (24, 32), dtype=np.uint8),
            STATE: state_vector(np.eye(4), 0.02),
            ACTION: np.zeros(7, np.float32),
            "task": "look",
        }
        for index in range(5)
    ]
    write_demo(tmp_path / "video", CAMERA, ("block",), 20, [frames], rgb_video=True)
    assert any((tmp_path / "video" / "videos").rglob("*.mp4"))
    for reader in (load_demo, load_demo_parquet):
        _, read = reader(tmp_path / "video")
        for frame, original in zip(read, frames, strict=True):
            np.testing.assert_array_equal(frame.depth, original[DEPTH])
            np.testing.assert_array_equal(frame.mask, original[MASK])
            assert abs(float(frame.rgb.mean()) - float(original[RGB].mean())) < 3  # lossy, but the right frame


def test_missing_and_broken_datasets_are_clear_errors(tmp_path):
    with pytest.raises(DemoDatasetError, match="no meta/info.json"):
        read_info(tmp_path / "nowhere")
    root = tmp_path / "fixture"
    write_fixture(root, episodes=1)
    with pytest.raises(DemoDatasetError, match="episode 3 outside 0..0"):
        load_demo(root, episode=3)

    info_path = root / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    broken = json.loads(json.dumps(info))
    del broken["features"][MASK]
    info_path.write_text(json.dumps(broken))
    with pytest.raises(DemoDatasetError, match="observation.mask.wrist' is missing"):
        read_info(root)
    broken = json.loads(json.dumps(info))
    broken["features"][DEPTH]["info"]["fcbt_schema_version"] = 1
    info_path.write_text(json.dumps(broken))
    with pytest.raises(DemoDatasetError, match="old layout .*`fcbt demo upgrade "):
        read_info(root)
    broken = json.loads(json.dumps(info))
    broken["features"][DEPTH]["shape"] = [10, 10, 1]
    info_path.write_text(json.dumps(broken))
    with pytest.raises(DemoDatasetError, match="shape"):
        read_info(root)
    info_path.write_text("{not json")
    with pytest.raises(DemoDatasetError, match="not valid JSON"):
        read_info(root)
    info_path.write_text(json.dumps(info))
    shutil.rmtree(root / "data")
    with pytest.raises(DemoDatasetError, match="file missing: .*data/chunk-000/file-000.parquet"):
        load_demo(root)


@pytest.mark.render
def test_recorded_grasp_demo_reads_back_with_lerobot(tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from fcbt.demos.recorder import record_demo

    root = tmp_path / "grasp"
    info = record_demo("grasp", root, seed=0, width=64, height=48, progress=lambda _: None)
    dataset = LeRobotDataset("fcbt/grasp", root=root)
    assert len(dataset) == info.n_frames > 10 and dataset.meta.total_episodes == 1
    item = dataset[0]
    assert item[DEPTH].shape == (1, 48, 64) and dataset.meta.depth_keys == [DEPTH]
    assert round(float(item[MASK].max()) * 255) == 128  # the code of id 1, the one object
    _, frames = load_demo(root)
    commands = [frame.gripper_command for frame in frames]
    assert -1.0 in commands and 1.0 in commands
    with pytest.raises(FileExistsError):
        record_demo("grasp", root, width=64, height=48)


@pytest.mark.render
def test_an_interrupted_recording_keeps_the_episodes_saved_before(tmp_path, monkeypatch):
    import dataclasses

    from fcbt.demos.recorder import record_demo
    from fcbt.hw.sim.worlds import world as worlds

    real_expert = worlds.world_named("grasp").expert
    calls = []

    def failing_on_second(robot, *args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            robot.move_tcp([0.0, 0.0, 0.0, 0.0])
            raise KeyboardInterrupt
        return real_expert(robot, *args, **kwargs)

    grasp = dataclasses.replace(worlds.world_named("grasp"), expert=failing_on_second)
    monkeypatch.setitem(worlds._WORLDS, "grasp", grasp)
    root = tmp_path / "grasp"
    with pytest.raises(KeyboardInterrupt):
        record_demo("grasp", root, episodes=3, width=64, height=48, progress=lambda _: None)
    info, frames = load_demo(root, episode=0)
    assert info.n_episodes == 1 and len(frames) == info.n_frames > 10


def frames_with_gripper(commands, positions=None):
    from fcbt.demos.schema import DemoFrame

    positions = positions if positions is not None else [[0.01 * i, 0, 0.3] for i in range(len(commands))]
    return [
        DemoFrame(
            rgb=np.zeros((2, 2, 3), np.uint8),
            depth=np.ones((2, 2), np.float32),
            mask=np.zeros((2, 2), np.uint8),
            T_base_tcp=se3.make_transform(None, p),
            gripper_width_m=0.08,
            action=np.array([0, 0, 0, 0, 0, 0, c], float),
            timestamp_s=i / 20,
            task="t",
        )
        for i, (c, p) in enumerate(zip(commands, positions, strict=True))
    ]


def test_segments_split_at_gripper_changes_and_holds_keep_the_state():
    from fcbt.demos.keyframes import segments

    frames = frames_with_gripper([-1, 0, 0, 1, 0, 0, 0, -1, 0])
    parts = segments(frames)
    assert [(p.start, p.stop, p.gripper) for p in parts] == [(0, 3, -1.0), (3, 7, 1.0), (7, 9, -1.0)]


def test_keyframes_every_nth_part_ends_and_slow_frames():
    from fcbt.demos.keyframes import keyframes

    commands = [-1] * 10 + [1] * 10
    positions = [[0.01 * i, 0, 0.3] for i in range(20)]
    positions[14] = positions[13]  # the demonstrator paused here
    chosen = keyframes(frames_with_gripper(commands, positions), every_n=4)
    assert {0, 4, 8, 9, 10, 14, 18, 19} <= set(chosen)
    assert chosen == sorted(chosen)
    with pytest.raises(ValueError, match="every_n"):
        keyframes(frames_with_gripper(commands), every_n=0)


def test_demo_info_and_show_from_the_command_line(tmp_path, capsys):
    from fcbt.cli import main

    root = tmp_path / "fixture"
    write_fixture(root, episodes=1, frames=6)
    assert main(["demo", "info", str(root)]) == 0
    text = capsys.readouterr().out
    assert "1 episodes, 6 frames at 20 fps" in text and "observation.depth.wrist: image [24, 32, 1]" in text
    sheet = tmp_path / "sheet.png"
    assert main(["demo", "show", str(root), "--out", str(sheet)]) == 0
    import cv2

    image = cv2.imread(str(sheet))
    assert image is not None and image.shape[0] >= 24 and image.shape[1] >= 64 * 4
    assert main(["demo", "info", str(tmp_path / "missing")]) == 2
    assert "no meta/info.json" in capsys.readouterr().err


@pytest.mark.render
def test_recording_is_deterministic_for_a_seed(tmp_path):
    from fcbt.demos.recorder import record_demo

    runs = []
    for name in ("first", "second"):
        record_demo("grasp", tmp_path / name, seed=4, width=48, height=36, progress=lambda _: None)
        runs.append(load_demo(tmp_path / name)[1])
    assert len(runs[0]) == len(runs[1])
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.rgb, b.rgb)
        np.testing.assert_array_equal(a.action, b.action)
