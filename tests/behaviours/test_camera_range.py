"""The camera-range check of a tree's views: every aligning node's demo depth against a camera's range."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fcbt.behaviours.camera_range import RangeConfig, aligns_to_a_frame, range_findings
from fcbt.cli import main
from fcbt.cli.trees import load
from fcbt.hw.sensor.presets import preset

ROOT = Path(__file__).resolve().parents[2]
GRASP = ROOT / "tasks" / "grasp.yaml"


@pytest.fixture(scope="module")
def grasp():
    return load(str(GRASP), fast=True)


def aligning_nodes(tree):
    return [node for node in tree.root.walk() if aligns_to_a_frame(node.kind)]


def test_the_aligning_node_types_are_the_ones_with_a_frame_and_appearance_checks():
    assert [kind for kind in ("servo", "measure", "search", "choose_demo") if aligns_to_a_frame(kind)] == [
        "servo",
        "measure",
        "search",
        "choose_demo",
    ]
    assert not any(aligns_to_a_frame(kind) for kind in ("replay", "focus", "gripper", "sequence", "nonsense"))


def test_every_servo_view_nearer_than_the_kinect_range_is_a_located_error(grasp):
    findings = range_findings(grasp, preset("kinect_v1"))
    views = aligning_nodes(grasp)
    assert [node.kind for node in views].count("servo") >= 2
    assert [finding.problem.path for finding in findings] == [node.path for node in views]
    assert all(finding.severe for finding in findings)
    for finding, node in zip(findings, views, strict=True):
        located = f"{node.file}:{node.line}:{node.line.column}: {node.path}"
        assert str(finding).startswith(f"{located}: demo frame {node.params.frame} ")
        assert "100 % of it nearer than kinect_v1's minimum range (0.5 m)" in str(finding)


def test_cameras_that_see_the_views_have_nothing_to_say(grasp):
    assert range_findings(grasp, preset("sr300")) == []
    assert range_findings(grasp, preset("ideal")) == []


def test_a_view_partly_out_of_range_is_a_warning_with_its_share(grasp):
    start = grasp.demo.frames[0]
    depth = start.depth[start.mask == grasp.demo.object_id("cube_main")]
    limit = float(np.quantile(depth, 0.7))
    sr300 = preset("sr300")
    camera = dataclasses.replace(sr300, name="short", depth=dataclasses.replace(sr300.depth, max_range_m=limit))
    far = float(np.mean(depth > limit))
    findings = [finding for finding in range_findings(grasp, camera) if "demo frame 0 " in str(finding)]
    assert findings and not any(finding.severe for finding in findings)
    assert all("warning: demo frame 0 sees cube_main" in str(finding) for finding in findings)
    assert all(f"{100 * far:.0f} % of it farther than short's maximum range" in str(finding) for finding in findings)
    strict = range_findings(grasp, camera, RangeConfig(error_fraction=far - 0.01, warning_fraction=0.01))
    assert any(finding.severe for finding in strict if "demo frame 0 " in str(finding))


def test_the_object_checked_is_the_one_in_focus_at_the_node():
    tree = load(str(ROOT / "tasks" / "pick_and_stow.yaml"), fast=True)
    objects = {str(finding).split(" sees ")[1].split(" ")[0] for finding in range_findings(tree, preset("kinect_v1"))}
    assert objects == {"cube_main", "box_root"}


def test_validate_and_run_report_the_views_and_stop_before_anything_moves(capsys, monkeypatch):
    from fcbt.cli import runs

    monkeypatch.setattr(runs, "load", lambda path: load(path, fast=True))  # the demo's frames, without lerobot
    views = len(aligning_nodes(load(str(GRASP), fast=True)))
    assert main(["validate", str(GRASP), "--sensor", "kinect_v1"]) == 3
    error = capsys.readouterr().err
    assert error.count("nearer than kinect_v1's minimum range") == views
    assert f"{GRASP}: {views} views outside kinect_v1's depth range" in error
    assert main(["validate", str(GRASP), "--sensor", "sr300"]) == 0
    assert main(["run", str(GRASP), "--sim", "--sensor", "kinect_v1", "--no-live"]) == 3
    error = capsys.readouterr().err
    assert error.count("nearer than kinect_v1's minimum range") == views and "not run" in error


def test_a_view_aligned_without_the_live_depth_needs_no_depth_range():
    """The shape sorter aligns over its opening inside the SR300's minimum range on the colour image alone."""
    sorter = load(str(ROOT / "tasks" / "shape_sorter.yaml"), fast=True)
    colour_only = [node for node in aligning_nodes(sorter) if not node.params.live_depth]
    assert [node.params.frame for node in colour_only] == [6, 8]
    assert range_findings(sorter, preset("sr300")) == []
    paths = {finding.problem.path for finding in range_findings(sorter, preset("kinect_v1"))}
    assert paths and not paths & {node.path for node in colour_only}
    for node in colour_only:
        frame = sorter.demo.frames[node.params.frame]
        sorter_depth = frame.depth[frame.mask == sorter.demo.object_id("sorter_root")]
        assert np.median(sorter_depth) < preset("sr300").depth.min_range_m


def test_a_view_aligned_without_the_live_depth_needs_the_demo_depth():
    """A demo recorded through a camera with a minimum range has no depth over the opening: an error there."""
    sorter = load(str(ROOT / "tasks" / "shape_sorter.yaml"), fast=True)
    over_the_opening = sorter.demo.frames[6]
    sorter.demo.frames[6] = dataclasses.replace(over_the_opening, depth=np.zeros_like(over_the_opening.depth))
    findings = range_findings(sorter, preset("sr300"))
    assert len(findings) == 1 and findings[0].severe
    assert "demo frame 6 has depth on 0 % of sorter_root: aligning without the live depth needs the demo's" in str(
        findings[0]
    )
