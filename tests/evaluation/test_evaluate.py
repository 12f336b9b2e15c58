"""Batch evaluation: reports, tables, plots, and the same result for the same seeds."""

import json
from pathlib import Path

import cv2
import pytest

from fcbt.evaluation.evaluate import EvalConfig, evaluate, summary_table, write_report
from fcbt.evaluation.schedule import PoolConfig

ROOT = Path(__file__).resolve().parents[2]


def test_unknown_variation_and_bad_counts_are_refused():
    with pytest.raises(ValueError, match="unknown variation 'stormy'"):
        EvalConfig(variation="stormy")
    with pytest.raises(ValueError, match="at least 1"):
        EvalConfig(episodes=0)


@pytest.mark.render
def test_same_seeds_same_results_in_parallel_or_not(tmp_path):
    tree = ROOT / "tasks" / "localise.yaml"
    config = EvalConfig(episodes=2, seed=40, max_ticks=60)
    parallel = evaluate(tree, config, progress=False, pool=PoolConfig(workers=2))
    serial = evaluate(tree, config, progress=False, pool=PoolConfig(workers=1))
    keys = ("seed", "success", "ticks", "final_alignment_mm", "true_error_mm", "object_position_m")
    assert [{k: e[k] for k in keys} for e in parallel["episodes"]] == [
        {k: e[k] for k in keys} for e in serial["episodes"]
    ]
    json_path, plot_path = write_report(parallel, tmp_path / "report.json")
    report = json.loads(json_path.read_text())
    assert report["summary"]["episodes"] == 2 and [e["seed"] for e in report["episodes"]] == [40, 41]
    assert cv2.imread(str(plot_path)) is not None
    table = summary_table(report)
    assert "seeds 40..41" in table and "true error from the reference view" in table
    assert "95 % interval" in table and "2 episodes computed on local, 0 from the store" in table
    assert report["summary"]["success_interval"][0] <= report["summary"]["success_rate"] <= 1.0


def test_failures_are_grouped_without_their_numbers():
    episodes = [
        {
            "seed": s,
            "success": False,
            "failure": f"servo 5: alignment no_consensus: best hypothesis has {n} inliers",
            "alignment_trace": [{"translation_mm": 10.0}, {"translation_mm": 1.0}],
        }
        for s, n in ((1, 75), (2, 1000))
    ]
    from fcbt.evaluation.evaluate import _reason_kind

    assert _reason_kind(episodes[0]["failure"]) == _reason_kind(episodes[1]["failure"])
