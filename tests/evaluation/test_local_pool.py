"""The local pool's faults: an episode past its timeout is stopped, retried, then reported as an error and
not stored; an episode that raises (here: a worker that sees another tree than was planned) is an error at
once, without a retry."""

import dataclasses
from pathlib import Path

from fcbt.evaluation.episode_job import load_keyed_tree
from fcbt.evaluation.episode_store import EpisodeStore
from fcbt.evaluation.evaluate import EvalConfig, evaluate, plan_jobs, summary_table, write_report
from fcbt.evaluation.schedule import PoolConfig, run_jobs

ROOT = Path(__file__).resolve().parents[2]
GRASP = ROOT / "tasks" / "grasp.yaml"


def test_an_episode_past_its_timeout_is_retried_then_an_error_in_the_report_and_not_stored(tmp_path):
    store = EpisodeStore(tmp_path / "episodes")
    pool = PoolConfig(timeout_s=0.2, retries=1)
    report = evaluate(GRASP, EvalConfig(episodes=1, seed=7, max_ticks=3), False, pool, store)
    assert report["episodes"] == [] and len(store) == 0
    assert report["errors"] == [
        {"seed": 7, "error": "timed out: ran past its timeout of 0.2 s (after 2 attempts)", "attempts": 2}
    ]
    assert report["summary"]["episodes"] == 0 and report["summary"]["errors"] == 1
    assert report["run"]["retried"][0]["faults"] == ["timed out: ran past its timeout of 0.2 s"] * 2
    table = summary_table(report)
    assert "no episode finished" in table and "ERROR seed 7: timed out" in table and "1 ERROR" in table
    json_path, plot_path = write_report(report, tmp_path / "report.json")
    assert json_path.is_file() and plot_path.stat().st_size > 0


def test_a_worker_that_sees_another_tree_than_planned_raises_once_and_is_not_retried(tmp_path):
    (planned,) = plan_jobs(GRASP, load_keyed_tree(GRASP), "default", "ideal", [0], 3)
    elsewhere = tmp_path / "grasp.yaml"
    (tmp_path / "reactions").symlink_to(GRASP.parent / "reactions")
    text = GRASP.read_text().replace("../datasets/grasp", str(ROOT / "datasets" / "grasp"))
    elsewhere.write_text(text.replace("held: 26", "held: 25"))
    (result,) = run_jobs([dataclasses.replace(planned, tree_path=str(elsewhere))], PoolConfig(retries=3))
    assert result.episode is None and result.attempts == 1
    assert result.error.startswith("raised: WorkerMismatchError: on ")
    assert f"the tree of {elsewhere} has content hash" in result.error and "on its only attempt" in result.error
