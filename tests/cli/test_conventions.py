"""The command-line conventions: help and defaults on every option, exit codes in --help, one tick limit,
eval's --min-success, the run-log printer's name, fast metadata commands and quiet robosuite start-up."""

import argparse
import json
import logging
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from fcbt.cli import main
from fcbt.cli.conventions import EXIT_FAILED, HelpFormatter, QuietRobosuite
from fcbt.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[2]


def parsers(parser: argparse.ArgumentParser, name: str = "fcbt"):
    """Every parser and sub-parser, with its command line."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command, child in action.choices.items():
                yield from parsers(child, f"{name} {command}")


def test_every_argument_has_help_and_every_option_shows_its_default():
    formatter = HelpFormatter("fcbt")
    for name, parser in parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._VersionAction | argparse._SubParsersAction):
                continue
            assert action.help, f"{name} {action.dest} has no help"
            if action.option_strings and not action.required:
                assert "(default" in formatter._get_help_string(action), f"{name} {action.option_strings[0]}"


def test_exit_codes_are_listed_in_help():
    listed = {name for name, parser in parsers(build_parser()) if "exit codes:" in parser.format_help()}
    for name in ("fcbt", "fcbt validate", "fcbt render", "fcbt run", "fcbt eval", "fcbt test", "fcbt log"):
        assert name in listed
    assert "3 a tree did not validate" in build_parser().format_help()


def test_one_tick_limit_default_for_run_eval_and_their_configs():
    from fcbt.evaluation.evaluate import EvalConfig
    from fcbt.run.observer import RunConfig

    parser = build_parser()
    run, evaluation = parser.parse_args(["run", "t.yaml"]), parser.parse_args(["eval", "t.yaml"])
    assert run.max_ticks == evaluation.max_ticks == EvalConfig().max_ticks == RunConfig.max_ticks


@pytest.fixture
def fake_evaluation(monkeypatch):
    import fcbt.cli.runs
    import fcbt.evaluation.evaluate as evaluate

    report = {"summary": {"success_rate": 0.5}, "episodes": [], "errors": []}
    monkeypatch.setattr(fcbt.cli.runs, "load", lambda path, fast=False: SimpleNamespace(world="grasp"))
    monkeypatch.setattr(evaluate, "evaluate", lambda path, config, progress, pool, store, rerun: report)
    monkeypatch.setattr(evaluate, "write_report", lambda report, out: (out, out.with_suffix(".png")))
    monkeypatch.setattr(evaluate, "summary_table", lambda report: "table")


def test_eval_exits_failed_below_min_success(fake_evaluation, tmp_path, capsys):
    out = ["--out", str(tmp_path / "report.json"), "--quiet"]
    assert main(["eval", "tasks/grasp.yaml", *out]) == 0
    assert main(["eval", "tasks/grasp.yaml", *out, "--min-success", "0.5"]) == 0
    capsys.readouterr()
    assert main(["eval", "tasks/grasp.yaml", *out, "--min-success", "0.8"]) == EXIT_FAILED
    assert "success rate 0.50 is below --min-success 0.80" in capsys.readouterr().err
    assert main(["eval", "tasks/grasp.yaml", *out, "--min-success", "1.5"]) == 2


def test_log_prints_a_run_log_and_replay_is_a_deprecated_alias(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    entries = [
        {"event": "start", "tree": "t.yaml", "name": "t", "demo": "grasp", "episode": 0},
        {"event": "tick", "tick": 3, "changes": [{"node": "focus", "from": "RUNNING", "to": "SUCCESS"}]},
        {"event": "end", "summary": {"outcome": "success", "ticks": 3, "reason": ""}},
    ]
    log.write_text("\n".join(json.dumps(entry) for entry in entries))
    assert main(["log", str(log)]) == 0
    captured = capsys.readouterr()
    assert "tick    3  focus: RUNNING -> SUCCESS" in captured.out and "outcome: success" in captured.out
    assert captured.err == ""
    assert main(["replay", str(log)]) == 0
    captured = capsys.readouterr()
    assert "outcome: success" in captured.out and "deprecated" in captured.err and "fcbt log" in captured.err
    assert main(["log", str(tmp_path / "missing.jsonl")]) == 2


def test_metadata_commands_import_neither_torch_nor_robosuite():
    script = (
        "import sys\n"
        "from fcbt.cli import main\n"
        "assert main(['validate', 'tasks/grasp.yaml']) == 0\n"
        "assert main(['render', 'tasks/grasp.yaml', '--ascii']) == 0\n"
        "assert main(['demo', 'info', 'datasets/grasp']) == 0\n"
        "assert main(['schema']) == 0\n"
        "print('heavy:', sorted(m for m in ('torch', 'robosuite', 'lerobot') if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "heavy: []" in done.stdout


def test_robosuite_is_quiet_unless_verbose(capsys):
    logger = logging.getLogger("robosuite_logs")
    main(["--verbose"])
    assert not any(isinstance(f, QuietRobosuite) for f in logger.filters)
    main([])
    assert any(isinstance(f, QuietRobosuite) for f in logger.filters)
    capsys.readouterr()


def test_quiet_robosuite_silences_its_start_up_warnings():
    script = "from fcbt.cli.conventions import quiet_robosuite\nquiet_robosuite()\nimport robosuite\n"
    quiet = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, check=True)
    loud = subprocess.run([sys.executable, "-c", "import robosuite"], cwd=ROOT, capture_output=True, text=True)
    assert "[robosuite WARNING]" in loud.stdout + loud.stderr
    assert "robosuite" not in quiet.stdout + quiet.stderr


def test_a_tree_loaded_after_a_fast_validation_reads_its_demo_with_its_own_reader():
    from fcbt.demos.dataset import demo_reader, load_demo_lerobot
    from fcbt.tree.loader import load_tree

    assert main(["validate", str(ROOT / "tasks" / "grasp.yaml")]) == 0
    read = []

    def lerobot(root, episode):
        read.append(root)
        return load_demo_lerobot(root, episode)

    with demo_reader(lerobot):
        tree = load_tree(ROOT / "tasks" / "grasp.yaml")
    assert read and len(tree.demo) == 31
