"""A sweep's report from made-up episode results (no simulation): cells side by side with their Wilson
intervals, errors counted apart from the rates, the table and the plot."""

import json

import cv2

from fcbt.evaluation.episode_job import EpisodeJob
from fcbt.evaluation.episode_key import EpisodeKey
from fcbt.evaluation.schedule import JobResult, PoolConfig
from fcbt.evaluation.sweep import Cell, SweepSpec
from fcbt.evaluation.sweep_report import sweep_report, sweep_table, write_sweep_report


def made_up_episode(seed: int, success: bool) -> dict:
    return {
        "seed": seed, "success": success, "ticks": 40 + seed, "final_alignment_mm": 1.0 + seed,
        "true_error_mm": None, "failure": "" if success else "servo 3: alignment lost: 12 inliers", "seconds": 1.0,
    }  # fmt: skip


def results(
    tree: str, variation: str, successes: list[bool], errors: int = 0, perturb: str = "none"
) -> tuple[Cell, list[JobResult]]:
    cell = Cell(tree, "grasp", variation, "ideal", "t" * 64, "d" * 64, perturb)
    label = "" if perturb == "none" else perturb
    done = [
        JobResult(
            EpisodeJob(tree, EpisodeKey("t", "d", "c", "grasp", variation, "ideal", seed, 9, label)),
            made_up_episode(seed, ok),
            attempts=1,
        )
        for seed, ok in enumerate(successes)
    ]
    failed = [
        JobResult(
            EpisodeJob(tree, EpisodeKey("t", "d", "c", "grasp", variation, "ideal", 90 + i, 9)),
            None,
            "timed out: x",
            3,
            ["timed out: x"] * 3,
        )
        for i in range(errors)
    ]
    return cell, done + failed


def test_the_report_compares_cells_with_intervals_and_keeps_errors_apart(tmp_path):
    spec = SweepSpec(("a.yaml", "b.yaml"), variations=("default", "wide"), seeds=tuple(range(10)), max_ticks=9)
    cells = [
        results("a.yaml", "default", [True] * 9 + [False]),
        results("a.yaml", "wide", [True] * 4 + [False] * 6),
        results("b.yaml", "default", [True] * 10),
        results("b.yaml", "wide", [False] * 8, errors=2),
    ]
    report = sweep_report(spec, cells, PoolConfig(workers=2), None, 12.0)
    by_cell = {(c["tree"], c["variation"]): c for c in report["cells"]}
    assert by_cell[("a.yaml", "default")]["successes"] == 9 and by_cell[("a.yaml", "default")]["success_interval"] == [
        0.5958,
        0.9821,
    ]
    wide_b = by_cell[("b.yaml", "wide")]
    assert (wide_b["episodes"], wide_b["errors"], wide_b["success_rate"]) == (8, 2, 0.0)
    assert wide_b["failures"] == {"servo 3: alignment lost: # inliers": 8}
    assert len(report["episodes"]) == 38 and len(report["errors"]) == 2 and report["run"]["errors"] == 2
    table = sweep_table(report)
    lines = table.splitlines()
    assert lines[1].split() == ["tree", "default/ideal", "wide/ideal"]
    assert lines[2].startswith("a.yaml") and "9/10  90% [60-98]" in lines[2] and "4/10  40% [17-69]" in lines[2]
    assert "0/8   0% [0-32] +2 err" in lines[3]
    assert "ERROR b.yaml wide/ideal seed 90: timed out: x" in table
    paths = write_sweep_report(report, tmp_path / "out")
    assert json.loads(paths[0].read_text())["cells"] == report["cells"]
    assert paths[1].read_text() == table + "\n"
    image = cv2.imread(str(paths[2]))
    assert image is not None and image.shape[1] > 400 and (image < 128).any()
    assert not list((tmp_path / "out").glob(".*"))


def test_perturbation_sets_are_columns_of_their_own(tmp_path):
    spec = SweepSpec(("a.yaml",), perturbations=("none", "slip"), seeds=tuple(range(4)), max_ticks=9)
    cells = [results("a.yaml", "default", [True] * 4), results("a.yaml", "default", [True, False] * 2, perturb="slip")]
    report = sweep_report(spec, cells, PoolConfig(workers=1), None, 1.0)
    assert report["sweep"]["perturbations"] == ["none", "slip"] and spec.episodes == 8
    assert {episode["perturb"] for episode in report["episodes"]} == {"none", "slip"}
    lines = sweep_table(report).splitlines()
    assert "x 2 perturbation sets x 4 seeds" in lines[0]
    assert lines[1].split() == ["tree", "default/ideal", "default/ideal/slip"]
    assert "4/4" in lines[2] and "2/4" in lines[2]
    paths = write_sweep_report(report, tmp_path / "out")
    assert cv2.imread(str(paths[2])) is not None
