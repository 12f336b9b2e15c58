"""Every command's inputs checked before it starts: counts, seeds, sizes and ports bounded with the bound in
the message, options that need another refused without it, and failures that name the file or option."""

import hashlib
import shutil
import socket
from pathlib import Path

import numpy as np
import pytest

from fcbt.cli import main
from fcbt.cli.conventions import EPISODES_MAX, PORT_MAX, RECORD_EPISODES_MAX, SEED_MAX
from fcbt.demos.dataset import write_demo
from fcbt.demos.schema import ACTION, DEPTH, MASK, RGB, STATE, action_vector, state_vector
from fcbt.perception import se3
from tests.demos.test_demo_dataset import CAMERA
from tests.demos.test_upgrade import write_schema1

ROOT = Path(__file__).resolve().parents[2]
GRASP_TREE = str(ROOT / "tasks" / "grasp.yaml")
GRASP = ROOT / "datasets" / "grasp"


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["record", "grasp", "--episodes", "100000000000", "--out", "d"], ["--episodes", str(RECORD_EPISODES_MAX)]),
        (["record", "grasp", "--width", "100000", "--out", "d"], ["--width", "4096"]),
        (["record", "grasp", "--seed", "-1", "--out", "d"], ["--seed", "at least 0"]),
        (["run", GRASP_TREE, "--sim", "--seed", "-1"], ["--seed", "at least 0"]),
        (["run", GRASP_TREE, "--sim", "--seed", str(SEED_MAX + 1)], ["--seed", str(SEED_MAX)]),
        (["run", GRASP_TREE, "--sim", "--max-ticks", "10000000000"], ["--max-ticks", "1000000"]),
        (["eval", GRASP_TREE, "--episodes", str(EPISODES_MAX + 1)], ["--episodes", str(EPISODES_MAX)]),
        (["eval", GRASP_TREE, "--seed", "-3"], ["--seed", "at least 0"]),
        (["eval", GRASP_TREE, "--workers", "100000"], ["--workers", "1024"]),
        (["eval", GRASP_TREE, "--retries", "1000"], ["--retries", "100"]),
        (["sweep", "--trees", GRASP_TREE, "--seed", "-1"], ["--seed", "at least 0"]),
        (["sweep", "--trees", GRASP_TREE, "--episodes", "10000000"], ["--episodes", str(EPISODES_MAX)]),
        (["align-demo", "--seed", "-1"], ["--seed", "at least 0"]),
        (["align-demo", "--height", "99999"], ["--height", "4096"]),
        (["convert", "folder", "src", "--task", "t", "--out", "d", "--fps", "100000"], ["--fps", "1000"]),
        (
            ["convert", "robomimic", "s", "--task", "t", "--out", "d", "--camera", "c", "--depth-near", "nan"],
            ["--depth-near", "finite"],
        ),
        (["demo", "info", str(GRASP), "--episode", "-1"], ["--episode", "at least 0"]),
        (["demo", "mask", str(GRASP), "--edit", "--port", "70000"], ["--port", str(PORT_MAX)]),
        (["demo", "mask", str(GRASP), "--edit", "--port", "-1"], ["--port", "at least 0"]),
        (["demo", "mask", str(GRASP), "--edit", "--port", "http"], ["--port", "not a whole number"]),
    ],
)
def test_a_number_out_of_its_range_is_refused_with_the_option_and_its_bound(argv, says, capsys, tmp_path):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert all(part in err for part in says), err
    assert "internal error" not in err


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (
            ["record", "grasp", "--spread-yaw-deg", "30", "--out", "{w}/d"],
            "--spread-yaw-deg is used only with --spread",
        ),
        (["record", "grasp", "--spread-mm", "5", "--out", "{w}/d"], "--spread-mm is used only with --spread"),
        (["demo", "mask", str(GRASP), "--port", "9000"], "--port is used only with --edit"),
        (["demo", "mask", str(GRASP), "--episode", "1"], "--episode is used only with --edit"),
    ],
)
def test_an_option_that_needs_another_is_refused_without_it(argv, says, capsys, tmp_path):
    assert main([arg.replace("{w}", str(tmp_path)) for arg in argv]) != 0
    assert says in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing recorded


def test_an_editor_port_in_use_is_an_error_naming_the_port(tmp_path, capsys):
    shutil.copytree(GRASP, tmp_path / "grasp")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["demo", "mask", str(tmp_path / "grasp"), "--edit", "--port", str(port)]) != 0
    err = capsys.readouterr().err
    assert f"--port {port}: cannot serve on 127.0.0.1:{port}" in err and "in use" in err


def _digest(root: Path) -> dict:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in root.rglob("*") if p.is_file()
    }


def test_an_upgrade_batch_says_which_dataset_is_broken_and_upgrades_the_others(tmp_path, capsys):
    good, broken = tmp_path / "good", tmp_path / "broken"
    write_schema1(good)
    shutil.copytree(good, broken)
    data = sorted((broken / "data").glob("*/*.parquet"))[0]
    data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])
    before = _digest(broken)
    assert main(["demo", "upgrade", str(broken), str(good)]) == 2
    captured = capsys.readouterr()
    assert f"{data}: cannot read the old layout's data" in captured.err
    assert f"1 of 2 datasets not upgraded (left as they were): {broken}" in captured.err
    assert f"{good}: upgraded to the current layout" in captured.out
    assert _digest(broken) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken", "good"]


def test_masks_for_a_demo_without_depth_are_refused_naming_the_dataset(tmp_path, capsys):
    rng = np.random.default_rng(0)
    frames = [
        {
            RGB: rng.integers(0, 256, (CAMERA.height, CAMERA.width, 3), dtype=np.uint8),
            DEPTH: np.zeros((CAMERA.height, CAMERA.width), np.float32),
            MASK: np.zeros((CAMERA.height, CAMERA.width), np.uint8),
            STATE: state_vector(se3.from_rotvec([0, 0, 0], [0, 0, 0.3 + 0.01 * i]), 0.03),
            ACTION: action_vector(np.eye(4), 1.0),
            "task": "grasp",
        }
        for i in range(4)
    ]
    dataset = tmp_path / "no depth"
    write_demo(dataset, CAMERA, (), 20, [frames])
    before = _digest(dataset)
    assert main(["demo", "mask", str(dataset)]) == 2
    err = capsys.readouterr().err
    assert f"{dataset}: episode 0: 0 points with depth" in err and "internal error" not in err
    assert _digest(dataset) == before


@pytest.mark.parametrize("names", ["n" * 65, "a\nb", "a,a", "a,,b"])
def test_mask_names_are_checked_before_anything_is_proposed(tmp_path, capsys, names):
    shutil.copytree(GRASP, tmp_path / "grasp")
    before = _digest(tmp_path / "grasp")
    assert main(["demo", "mask", str(tmp_path / "grasp"), "--replace", "--names", names]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'grasp'}: --names: " in err and "internal error" not in err
    assert _digest(tmp_path / "grasp") == before
