"""An evaluation's failed episodes: listed with the ``fcbt run`` command that replays each with a video, and
replayed into their own folders with ``--save-failures``."""

import json
import shlex
from pathlib import Path

import pytest

from fcbt.cli import main
from fcbt.cli.main import build_parser
from fcbt.evaluation.failures import failed_episodes, failures_table

ROOT = Path(__file__).resolve().parents[2]
GRASP = ROOT / "tasks" / "grasp.yaml"


def _report(sensor="ideal", perturb=()):
    config = {"variation": "wide", "max_ticks": 40, "sensor": sensor, "perturb": perturb}
    episodes = [
        {"seed": 7, "success": False, "outcome": "failure", "failure": "align: no consensus"},
        {"seed": 5, "success": True, "outcome": "success", "failure": ""},
        {"seed": 6, "success": False, "outcome": "success", "failure": "the world says not done"},
    ]
    errors = [{"seed": 4, "error": "the worker died"}]
    return {"summary": {"tree": "my tasks/grasp.yaml"}, "config": config, "episodes": episodes, "errors": errors}


def test_every_failed_episode_has_a_command_that_fcbt_run_parses_to_the_same_world(tmp_path):
    failed = failed_episodes(_report("sr300", ("moved", "slip")), tmp_path / "eval.failures")
    assert [entry["seed"] for entry in failed] == [4, 6, 7]  # errors too, by seed; not the success
    for entry in failed:
        words = shlex.split(entry["replay"])
        assert words[0] == "fcbt"
        args = build_parser().parse_args(words[1:])
        assert (args.command, args.file, args.sim, args.seed) == ("run", "my tasks/grasp.yaml", True, entry["seed"])
        assert (args.variation, args.max_ticks, args.sensor, args.perturb) == ("wide", 40, "sr300", ("moved", "slip"))
        assert args.out == entry["out"] == str(tmp_path / "eval.failures" / f"seed-{entry['seed']}")
    table = "\n".join(failures_table(failed, "sr300"))
    assert "seed 7 failure: align: no consensus" in table and failed[2]["replay"] in table
    assert "can differ" in table  # a noisy sensor's replay is said not to be exact


def test_an_ideal_camera_replay_is_not_flagged_and_a_plain_one_names_no_sensor(tmp_path):
    failed = failed_episodes(_report(), tmp_path)
    assert "--sensor" not in failed[0]["replay"] and "--perturb" not in failed[0]["replay"]
    assert "can differ" not in "\n".join(failures_table(failed, "ideal"))


@pytest.mark.render
def test_save_failures_replays_a_failed_episode_with_its_video_and_the_same_outcome(tmp_path, capsys):
    out = tmp_path / "grasp-wide.json"
    code = main(
        ["eval", str(GRASP), "--episodes", "1", "--seed", "3", "--variation", "wide", "--max-ticks", "4"]
        + ["--quiet", "--out", str(out), "--save-failures"]
    )
    assert code == 0
    printed = capsys.readouterr().out
    report = json.loads(out.read_text())
    (episode,) = report["episodes"]
    (failed,) = report["failed"]
    assert not episode["success"] and failed["seed"] == 3 and failed["replay_exit_code"] == 1
    assert failed["replay"] in printed
    replay = Path(failed["out"])
    assert replay == tmp_path / "grasp-wide.failures" / "seed-3"
    assert (replay / "video.mp4").stat().st_size > 0 and (replay / "run.rrd").stat().st_size > 0
    summary = json.loads((replay / "report.json").read_text())["summary"]
    assert (summary["outcome"], summary["ticks"]) == (episode["outcome"], episode["ticks"])
    assert summary["leaf_ticks"] == episode["leaf_ticks"]


def _options(command: str) -> set[str]:
    parser = build_parser()
    subparsers = next(action for action in parser._actions if action.dest == "command")
    return {option for action in subparsers.choices[command]._actions for option in action.option_strings}


def test_fcbt_run_takes_every_world_option_fcbt_eval_takes():
    how_eval_runs = {"--episodes", "--min-success", "--out", "--quiet", "--save-failures", "--workers", "--ray"}
    how_eval_runs |= {"--timeout", "--retries", "--store", "--rerun"}
    world = _options("eval") - how_eval_runs - {"-h", "--help"}
    assert world == {"--seed", "--variation", "--max-ticks", "--sensor", "--perturb"}
    assert world <= _options("run")
