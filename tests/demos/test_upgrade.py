"""``fcbt demo upgrade``: a demo in the old layout (schema 1) is refused with the command to run, and
upgraded in place to frames identical bit for bit; a failing upgrade leaves the old dataset as it was,
and upgrading again changes nothing."""

import hashlib

import numpy as np
import pytest

from fcbt.cli import main
from fcbt.demos.dataset import load_demo
from fcbt.demos.parquet_reader import load_demo_parquet
from fcbt.demos.schema import ACTION, DEPTH, MASK, RGB, STATE, DemoDatasetError, action_vector, state_vector
from fcbt.perception import se3
from tests.demos.test_demo_dataset import CAMERA

H, W = CAMERA.height, CAMERA.width


def schema1_features(object_names):
    """The features of an fcbt demo in the old layout, as schema 1 wrote them."""
    return {
        RGB: {"dtype": "image", "shape": (H, W, 3), "names": ["height", "width", "channel"]},
        DEPTH: {
            "dtype": "float32",
            "shape": (H, W),
            "names": ["height", "width"],
            "info": {
                "fcbt_schema_version": 1,
                "camera_K": CAMERA.K.tolist(),
                "camera_width": W,
                "camera_height": H,
                "T_tcp_cam": CAMERA.T_tcp_cam.tolist(),
                "object_names": list(object_names),
                "keyframes": [1, 2],
                "sensor": "d435",
                "unit": "m",
            },
        },
        MASK: {"dtype": "uint8", "shape": (H, W), "names": ["height", "width"]},
        STATE: {"dtype": "float32", "shape": (8,), "names": None},
        ACTION: {"dtype": "float32", "shape": (7,), "names": None},
    }


def write_schema1(root, episodes=2, frames=3):
    """A demo in the old layout, written with lerobot as schema 1 did, and the arrays that went in."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    rng = np.random.default_rng(3)
    dataset = LeRobotDataset.create("fcbt/old", fps=20, features=schema1_features(("block",)), root=root)
    written = []
    for _ in range(episodes):
        for _ in range(frames):
            depth = (rng.random((H, W)) * 0.5).astype(np.float32)
            depth[0, :3] = 0.0
            frame = {
                RGB: rng.integers(0, 256, (H, W, 3), dtype=np.uint8),
                DEPTH: depth,
                MASK: rng.integers(0, 2, (H, W), dtype=np.uint8),
                STATE: state_vector(se3.from_rotvec(rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.1), 0.02),
                ACTION: action_vector(se3.from_rotvec([0, 0.1, 0], [0, 0.01, 0]), -1.0),
            }
            written.append(frame)
            dataset.add_frame({**frame, "task": "grasp the block"})
        dataset.save_episode()
    dataset.finalize()
    return written


def _digest(root):
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in root.rglob("*") if p.is_file()
    }


@pytest.fixture
def old_demo(tmp_path):
    root = tmp_path / "old"
    return root, write_schema1(root)


def test_an_old_layout_is_refused_with_the_upgrade_command(old_demo, capsys):
    root, _ = old_demo
    with pytest.raises(DemoDatasetError, match=rf"old layout \(schema 1\).*`fcbt demo upgrade {root}`"):
        load_demo_parquet(root)
    assert main(["demo", "info", str(root)]) == 2
    assert "fcbt demo upgrade" in capsys.readouterr().err


def test_upgrade_keeps_every_frame_bit_for_bit_and_is_idempotent(old_demo, capsys):
    root, written = old_demo
    assert main(["demo", "upgrade", str(root)]) == 0
    assert "upgraded to the current layout" in capsys.readouterr().out
    for episode in range(2):
        info, frames = load_demo(root, episode)
        assert info.object_names == ("block",) and info.keyframes == (1, 2) and info.sensor == "d435"
        np.testing.assert_array_equal(info.camera.T_tcp_cam, CAMERA.T_tcp_cam)
        for index, (frame, original) in enumerate(zip(frames, written[3 * episode : 3 * episode + 3], strict=True)):
            np.testing.assert_array_equal(frame.rgb, original[RGB])
            assert frame.depth.tobytes() == original[DEPTH].tobytes()
            np.testing.assert_array_equal(frame.mask, original[MASK])
            np.testing.assert_array_equal(frame.action, original[ACTION].astype(float))
            assert frame.timestamp_s == pytest.approx(index / 20)
    before = _digest(root)
    assert main(["demo", "upgrade", str(root)]) == 0
    assert "already in the current layout" in capsys.readouterr().out
    assert _digest(root) == before
    assert not [p for p in root.parent.iterdir() if p.name.startswith(".old.partial")]


def test_a_failing_upgrade_leaves_the_old_dataset_as_it_was(old_demo, monkeypatch, capsys):
    import fcbt.demos.dataset_writer as writer

    root, _ = old_demo
    before = _digest(root)
    real = writer.lerobot_frame
    calls = []

    def failing(frame, metadata, time_s):
        calls.append(1)
        if len(calls) == 4:
            raise OSError("disk full (a test's stand-in)")
        return real(frame, metadata, time_s)

    monkeypatch.setattr(writer, "lerobot_frame", failing)
    assert main(["demo", "upgrade", str(root)]) != 0
    assert "disk full" in capsys.readouterr().err and len(calls) == 4
    assert _digest(root) == before
    assert sorted(p.name for p in root.parent.iterdir()) == ["old"]
