"""The tree commands: validate, schema, render (every tree in tasks/), and the shipped trees in robosuite."""

import html
import json
from pathlib import Path

import pytest

from fcbt.cli import main
from fcbt.tree.loader import load_tree

ROOT = Path(__file__).resolve().parents[2]
TASK_TREES = sorted((ROOT / "tasks").glob("*.yaml"))


def test_tasks_ship_trees():
    assert TASK_TREES


@pytest.mark.parametrize("path", TASK_TREES, ids=lambda p: p.stem)
def test_every_shipped_tree_validates_and_renders(path, tmp_path, capsys):
    assert main(["validate", str(path)]) == 0
    assert main(["render", str(path), "-o", str(tmp_path / "tree.svg")]) == 0
    assert main(["render", str(path), "-o", str(tmp_path / "tree.png"), "--ascii"]) == 0
    svg = html.unescape((tmp_path / "tree.svg").read_text())
    tree = load_tree(path)
    for node in tree.root.walk():
        assert node.name in svg
    assert (tmp_path / "tree.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert tree.root.name in capsys.readouterr().out


def test_validate_reports_every_file_and_exits_3(capsys):
    bad = str(ROOT / "tests" / "tree" / "bad_trees" / "bad_frame.yaml")
    assert main(["validate", str(TASK_TREES[0]), bad]) == 3
    captured = capsys.readouterr()
    assert ": ok (" in captured.out and "frame 300 outside demo (0..30)" in captured.err


def test_schema_names_every_node_type(tmp_path):
    from fcbt.tree import registry

    assert main(["schema", "--out", str(tmp_path / "schema.json")]) == 0
    schema = json.loads((tmp_path / "schema.json").read_text())
    assert set(registry.names()) <= set(schema["$defs"])
    servo = schema["$defs"]["servo"]["properties"]["servo"]
    assert servo["required"] == ["frame"] and servo["additionalProperties"] is False


def test_render_refuses_other_formats(tmp_path, capsys):
    assert main(["render", str(TASK_TREES[0]), "-o", str(tmp_path / "tree.gif")]) == 2
    assert "writes .svg or .png" in capsys.readouterr().err


@pytest.mark.render
def test_grasp_tree_succeeds_in_robosuite_in_the_demo_world(tmp_path, capsys):
    """The shipped grasp tree, run by ``fcbt run --sim`` in the world the demo was recorded in (seed 0)."""
    log, video = tmp_path / "run.jsonl", tmp_path / "run.mp4"
    args = ["run", str(ROOT / "tasks" / "grasp.yaml"), "--sim", "--seed", "0", "--log", str(log), "--video", str(video)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "outcome: success, task done" in out
    assert video.stat().st_size > 10_000
    assert json.loads(log.read_text().splitlines()[-1])["summary"]["task_success"] is True
