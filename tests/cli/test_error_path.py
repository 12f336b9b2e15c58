"""The one error path of the fcbt command: every kind of error a command raises becomes one message on
stderr and its documented exit code, a traceback only with --debug; and bad command-line input."""

import argparse
import json
import signal
from pathlib import Path

import pytest

from fcbt.cli import main
from fcbt.cli.conventions import EXIT_ERROR, EXIT_FAILED, EXIT_INVALID, EXIT_USAGE
from fcbt.cli.dispatch import run_command
from fcbt.errors import FcbtError
from fcbt.interrupt import Interrupted
from fcbt.tree.located import TreeError, TreeValidationError

ROOT = Path(__file__).resolve().parents[2]


def fake_command(error: BaseException, bad_input: int = EXIT_USAGE, debug: bool = False, on_interrupt=None):
    """A parsed command line whose handler raises ``error``."""

    def handler(args):
        raise error

    return argparse.Namespace(
        handler=handler, prog="fcbt fake", bad_input=bad_input, debug=debug, on_interrupt=on_interrupt
    )


def decode_error() -> UnicodeDecodeError:
    try:
        b"\xff\xfe tree".decode("utf-8")
    except UnicodeDecodeError as error:
        return error
    raise AssertionError("decoded")


def json_error() -> json.JSONDecodeError:
    try:
        json.loads('{"K": [1, 2,\n ]}')
    except json.JSONDecodeError as error:
        return error
    raise AssertionError("parsed")


@pytest.mark.parametrize(
    ("error", "code", "says"),
    [
        (
            FcbtError("demo.yaml: frame 7 outside the demo"),
            EXIT_USAGE,
            "fcbt fake: demo.yaml: frame 7 outside the demo",
        ),
        (
            TreeValidationError([TreeError("t.yaml", 4, "root/servo", "bad frame")]),
            EXIT_INVALID,
            "t.yaml:4:1: root/servo",
        ),
        (FileNotFoundError(2, "No such file or directory", "in.json"), EXIT_USAGE, "in.json: No such file"),
        (IsADirectoryError(21, "Is a directory", "out"), EXIT_USAGE, "fcbt fake: out: Is a directory"),
        (decode_error(), EXIT_USAGE, "not UTF-8 text (byte 0"),
        (json_error(), EXIT_USAGE, "not valid JSON (line 2 column 2"),
    ],
    ids=["fcbt-error", "invalid-tree", "missing-file", "folder", "not-utf8", "bad-json"],
)
def test_bad_input_is_one_message_and_its_exit_code_without_a_traceback(error, code, says, capsys):
    assert run_command(fake_command(error)) == code
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and err.startswith("fcbt fake: ")


def test_a_tree_file_that_cannot_be_read_is_bad_input_not_an_invalid_tree(capsys):
    from fcbt.tree.located import UnreadableTreeFileError

    unreadable = UnreadableTreeFileError([TreeError("t.yaml", 0, "", "cannot read (No such file or directory)")])
    assert run_command(fake_command(unreadable)) == EXIT_USAGE
    assert "fcbt fake: t.yaml: cannot read (No such file or directory)" in capsys.readouterr().err


def test_a_bug_is_an_internal_error_that_says_how_to_see_its_traceback(capsys):
    assert run_command(fake_command(ZeroDivisionError("division by zero"))) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "internal error (ZeroDivisionError: division by zero)" in err and "fcbt --debug fake" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("error", [ZeroDivisionError("x"), FcbtError("bad.yaml: x"), Interrupted("SIGTERM")])
def test_debug_prints_the_traceback_and_keeps_the_exit_code(error, capsys):
    code = run_command(fake_command(error))
    capsys.readouterr()
    assert run_command(fake_command(error, debug=True)) == code
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and type(error).__name__ in err


def test_an_interruption_says_what_the_command_kept_and_exits_4(capsys):
    def kept(args, stop):
        return f"kept 2 episodes ({stop.signal_name})"

    assert run_command(fake_command(Interrupted("SIGTERM"), on_interrupt=kept)) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "fcbt fake: interrupted (SIGTERM); kept 2 episodes (SIGTERM)" in err and "Traceback" not in err
    assert run_command(fake_command(KeyboardInterrupt())) == EXIT_ERROR
    assert "fcbt fake: interrupted (Ctrl-C)" in capsys.readouterr().err


def test_a_failure_to_write_what_an_interrupted_command_keeps_is_said(capsys):
    def broken(args, stop):
        raise PermissionError(13, "Permission denied", "out/report.json")

    assert run_command(fake_command(Interrupted("SIGINT"), on_interrupt=broken)) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "interrupted (Ctrl-C); and could not write what it keeps: out/report.json: Permission denied" in err


def test_the_central_path_leaves_no_signal_handler_behind():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    main(["schema", "--out", "/nonexistent-folder/schema.json"])
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_a_binary_or_malformed_run_log_names_the_file_and_line(tmp_path, capsys):
    logs = {
        "binary.jsonl": (b"\x89PNG\r\n\x1a\n\x00\x00", "binary.jsonl: not a run log (not UTF-8 text"),
        "text.jsonl": (b'{"event": "start", "tree": "t", "name": "n", "demo": "d", "episode": 0}\nhello\n', ":2: "),
        "list.jsonl": (b"[1, 2]\n", "list.jsonl:1: not a run log line"),
        "end.jsonl": (b'{"event": "end", "summary": 3}\n', "end.jsonl:1: end line whose summary is not an object"),
        "tick.jsonl": (b'{"event": "tick", "tick": 1, "changes": [{"node": "x"}]}\n', "tick.jsonl:1: tick line"),
        "deep.jsonl": (b"[" * 100_000 + b"]" * 100_000 + b"\n", "deep.jsonl:1: not a run log line"),
    }
    for name, (data, says) in logs.items():
        (tmp_path / name).write_bytes(data)
        assert main(["log", str(tmp_path / name)]) == EXIT_USAGE, name
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, (name, err)
    assert main(["log", str(tmp_path)]) == EXIT_USAGE
    assert f"{tmp_path}: Is a directory" in capsys.readouterr().err


def test_run_refuses_an_out_that_is_a_file_and_a_log_that_is_a_folder(tmp_path, capsys):
    tree = str(ROOT / "tasks" / "grasp.yaml")
    (tmp_path / "taken").write_text("keep me")
    assert main(["run", tree, "--sim", "--out", str(tmp_path / "taken")]) == EXIT_USAGE
    assert f"--out {tmp_path / 'taken'} is a file, not a folder" in capsys.readouterr().err
    assert (tmp_path / "taken").read_text() == "keep me"
    assert main(["run", tree, "--sim", "--log", str(tmp_path)]) == EXIT_USAGE
    assert "is a folder, not a file" in capsys.readouterr().err
    assert main(["run", tree, "--sim", "--out", str(tmp_path / "taken" / "sub")]) == EXIT_USAGE
    assert f"cannot be written: {tmp_path / 'taken'} is a file, not a folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    "command",
    [
        ["run", "tasks/grasp.yaml", "--sim", "--max-ticks", "0"],
        ["run", "tasks/grasp.yaml", "--sim", "--max-ticks", "-5"],
        ["eval", "tasks/grasp.yaml", "--episodes", "0"],
        ["eval", "tasks/grasp.yaml", "--workers", "-1"],
        ["eval", "tasks/grasp.yaml", "--min-success", "nan"],
        ["record", "grasp", "--episodes", "0"],
        ["record", "grasp", "--width", "0"],
        ["record", "grasp", "--spread", "--spread-yaw-deg", "200"],
        ["record", "grasp", "--spread", "--spread-mm", "-1"],
        ["convert", "folder", "src", "--task", "t", "--fps", "0"],
    ],
    ids=lambda command: "-".join(command[:1] + command[-2:]),
)
def test_numbers_out_of_range_are_usage_errors_and_nothing_is_written(command, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*command, "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "must be" in err and "Traceback" not in err
    assert not out.exists()


def test_a_stopped_record_says_which_episodes_it_kept(monkeypatch, tmp_path, capsys):
    import fcbt.demos.recorder as recorder

    def interrupted(*args, **kwargs):
        raise Interrupted("SIGTERM")

    monkeypatch.setattr(recorder, "record_demo", interrupted)
    assert main(["record", "grasp", "--out", str(tmp_path / "demo")]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "fcbt record: interrupted (SIGTERM); no episode was finished" in err and "Traceback" not in err

    def interrupted_in_the_third(*args, progress, **kwargs):
        progress("episode 1/3 saved")
        progress("episode 2/3 saved")
        raise Interrupted("SIGINT")

    monkeypatch.setattr(recorder, "record_demo", interrupted_in_the_third)
    assert main(["record", "grasp", "--out", str(tmp_path / "demo"), "--episodes", "3"]) == EXIT_ERROR
    assert "interrupted (Ctrl-C); " + f"{tmp_path / 'demo'} keeps the 2 episodes finished before the stop" in (
        capsys.readouterr().err
    )


def test_an_eval_stopped_part_way_says_no_report_was_written(monkeypatch, tmp_path, capsys):
    import fcbt.evaluation.evaluate as evaluate

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "evaluate", interrupted)
    out = tmp_path / "report.json"
    assert main(["eval", str(ROOT / "tasks" / "grasp.yaml"), "--quiet", "--out", str(out)]) == EXIT_ERROR
    assert (
        "fcbt eval: interrupted (Ctrl-C); its workers were stopped; no episode had finished; no report was written"
        in capsys.readouterr().err
    )
    assert not out.exists()


def test_a_run_stopped_while_starting_writes_an_interrupted_report_and_log(monkeypatch, tmp_path, capsys):
    import fcbt.cli.runs

    def interrupted(path):
        raise Interrupted("SIGTERM")

    monkeypatch.setattr(fcbt.cli.runs, "load", interrupted)
    out = tmp_path / "run"
    assert main(["run", str(ROOT / "tasks" / "grasp.yaml"), "--sim", "--out", str(out)]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "fcbt run: interrupted (SIGTERM); wrote" in err and "Traceback" not in err
    report = json.loads((out / "report.json").read_text())
    assert report["summary"]["outcome"] == "interrupted" and report["summary"]["ticks"] == 0
    assert "SIGTERM before the run started" in report["summary"]["reason"]
    monkeypatch.undo()
    assert main(["log", str(out / "run.jsonl")]) == EXIT_FAILED
    assert "outcome: interrupted after 0 ticks; SIGTERM before the run started" in capsys.readouterr().out


def test_a_signal_held_while_a_command_finishes_still_ends_it_with_exit_4(capsys):
    import os

    from fcbt import interrupt

    def finishing(args):
        interrupt.hold()  # as a run does once its robot is stopped
        os.kill(os.getpid(), signal.SIGTERM)
        return 0

    args = fake_command(RuntimeError("unused"))
    args.handler = finishing
    with interrupt.stop_on_signals():
        assert run_command(args) == EXIT_ERROR
    assert "fcbt fake: interrupted (SIGTERM) as it finished" in capsys.readouterr().err
