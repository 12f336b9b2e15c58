"""Perturbations in evaluations and runs: named ones only, in the report, the episode records, the episode
store's key and the run log."""

import json
from pathlib import Path

import pytest

from fcbt.cli import main
from fcbt.evaluation.episode_job import load_keyed_tree
from fcbt.evaluation.episode_key import EpisodeKey
from fcbt.evaluation.episode_store import EpisodeStore
from fcbt.evaluation.evaluate import EvalConfig, evaluate, plan_jobs, summary_table
from fcbt.evaluation.regression import check_spec, load_spec

ROOT = Path(__file__).resolve().parents[2]
GRASP = ROOT / "tasks" / "grasp.yaml"


def test_unknown_perturbations_are_refused_naming_the_known_ones():
    with pytest.raises(ValueError, match="unknown perturbation 'shove'; perturbations: moved, slip, clutter, occluder"):
        EvalConfig(perturb=("shove",))
    assert EvalConfig(perturb=("clutter", "moved")).perturb == ("moved", "clutter")


@pytest.mark.parametrize("command", ["eval", "run"])
def test_the_cli_refuses_an_unknown_perturbation_before_anything_runs(command, capsys):
    extra = ["--sim"] if command == "run" else []
    assert main([command, str(GRASP), *extra, "--perturb", "moved,shove"]) == 2
    error = capsys.readouterr().err
    assert "--perturb" in error
    assert "unknown perturbation 'shove'; perturbations: moved, slip, clutter, occluder" in error


def test_episodes_with_and_without_perturbations_have_different_keys():
    plain = EpisodeKey("t", "d", "c", "grasp", "default", "ideal", 3, 40)
    moved = EpisodeKey("t", "d", "c", "grasp", "default", "ideal", 3, 40, "moved")
    assert plain.digest != moved.digest and plain.perturb == ""


@pytest.mark.render
def test_a_perturbed_evaluation_says_so_and_keeps_its_episodes_apart(tmp_path):
    store = EpisodeStore(tmp_path / "episodes")
    config = EvalConfig(episodes=1, seed=0, max_ticks=2, perturb=("clutter",))
    report = evaluate(GRASP, config, False, store=store)
    assert report["summary"]["perturb"] == "clutter" and report["config"]["perturb"] == ("clutter",)
    assert "perturb clutter" in summary_table(report)
    (episode,) = report["episodes"]
    assert episode["perturb"] == "clutter"
    assert episode["perturbations"] and {event["kind"] for event in episode["perturbations"]} == {"clutter"}
    assert all(event["tick"] == 0 for event in episode["perturbations"])
    tree = load_keyed_tree(GRASP)
    (plain,) = plan_jobs(GRASP, tree, "default", "ideal", [0], 2)
    (perturbed,) = plan_jobs(GRASP, tree, "default", "ideal", [0], 2, ("clutter",))
    assert store.get(plain.key) is None and store.get(perturbed.key) == episode
    again = evaluate(GRASP, config, False, store=store)
    assert again["run"]["from_store"] == 1 and again["episodes"] == report["episodes"]


@pytest.mark.render
def test_a_perturbed_run_writes_its_events_to_the_log_and_the_report(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", str(GRASP), "--sim", "--seed", "4", "--max-ticks", "2", "--perturb", "clutter", "--no-live"]
    main([*args, "--out", str(out), "--video", "", "--rrd", ""])
    printed = capsys.readouterr().out
    assert "perturbation: tick 0 clutter clutter0_main" in printed
    report = json.loads((out / "report.json").read_text())
    assert report["perturb"] == "clutter" and report["perturbations"][0]["kind"] == "clutter"
    ticks = [json.loads(line) for line in (out / "run.jsonl").read_text().splitlines()]
    first = next(entry for entry in ticks if entry["event"] == "tick")
    records = [record for record in first["records"] if record["leaf"] == "perturbation"]
    assert records == [{"leaf": "perturbation", **event} for event in report["perturbations"]]


@pytest.mark.render
def test_a_spec_runs_its_episodes_with_its_perturbations(tmp_path):
    path = tmp_path / "clutter.fcbt.yaml"
    path.write_text(
        f"fcbt_spec: 1\ntree: {GRASP}\nworld: {{seeds: [4], perturb: [clutter]}}\n"
        "expect: {max_ticks: 2, success_rate: 0}\nmax_ticks_per_episode: 2\n"
    )
    result = check_spec(load_spec(path))
    (episode,) = result.episodes
    assert result.passed and episode["perturb"] == "clutter"
    assert {event["kind"] for event in episode["perturbations"]} == {"clutter"}
