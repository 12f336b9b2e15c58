"""Every command driven with a missing input, a malformed one and bad usage: each exits with the one code its
own ``--help`` gives that class, and says what is wrong naming the file."""

import re
from pathlib import Path

import pytest

from fcbt.cli import main
from fcbt.cli.main import build_parser

MALFORMED_TREE = "fcbt_tree: 1\nname: broken\nroot: {sequence: [\n"
MALFORMED_YAML = "fcbt_spec: [1, 2\n"
CAMERA = '{"K": [[100, 0, 1], [0, 100, 1], [0, 0, 1]], "width": 2, "height": 2}'
CONVERTED = ["--out", "{tmp}/out", "--task", "t"]

# command words, then arguments after the input (None: the command takes no input of that kind)
COMMANDS = {
    "validate": (["validate"], []),
    "render": (["render"], ["--ascii"]),
    "run": (["run"], ["--sim"]),
    "eval": (["eval"], ["--quiet"]),
    "sweep": (["sweep"], []),
    "test": (["test"], []),
    "log": (["log"], []),
    "replay": (["replay"], []),
    "view": (["view"], ["--dry-run"]),
    "convert folder": (["convert", "folder"], CONVERTED),
    "convert robomimic": (["convert", "robomimic"], [*CONVERTED, "--camera", "{tmp}/c.json", "--depth-metric"]),
    "convert flowcontrol": (["convert", "flowcontrol"], CONVERTED),
    "demo info": (["demo", "info"], []),
    "demo show": (["demo", "show"], ["--out", "{tmp}/sheet.png"]),
    "demo mask": (["demo", "mask"], []),
    "demo upgrade": (["demo", "upgrade"], []),
}
NO_INPUT = {"schema": ["schema"], "record": ["record", "grasp", "--out", "{tmp}/rec"], "align-demo": ["align-demo"]}
TREE_INPUTS = {"validate", "render", "run", "eval"}


def _codes(words: list[str]) -> dict[int, str]:
    """The exit codes a command's --help lists, with what each means."""
    parser = build_parser()
    for word in words:
        parser = next(action for action in parser._actions if action.dest in ("command", "demo_command", "format"))
        parser = parser.choices[word]
    epilog = " ".join(parser.epilog.split())
    listed = re.findall(r"(\d) (.*?)(?=; \d |$)", epilog.removeprefix("exit codes: "))
    return {int(code): meaning for code, meaning in listed}


def _malformed(tmp: Path, name: str) -> Path:
    """An input of the kind the command reads, present but malformed."""
    if name in TREE_INPUTS:
        (tmp / "broken.yaml").write_text(MALFORMED_TREE)
        return tmp / "broken.yaml"
    if name in ("sweep", "test"):
        (tmp / "broken.yaml").write_text(MALFORMED_YAML)
        return tmp / "broken.yaml"
    if name in ("log", "replay"):
        (tmp / "run.jsonl").write_text("this is not a run log\n")
        return tmp / "run.jsonl"
    if name == "convert robomimic":
        (tmp / "demo.hdf5").write_bytes(b"not an hdf5 file")
        return tmp / "demo.hdf5"
    folder = tmp / "dataset"
    (folder / "meta").mkdir(parents=True)
    (folder / "meta" / "info.json").write_text("{not json")
    (folder / "meta" / "camera_info.npz").write_bytes(b"not npz")
    return folder


def _argv(name: str, source: Path, tmp: Path) -> list[str]:
    (tmp / "c.json").write_text(CAMERA)
    words, after = COMMANDS[name]
    return [*words, str(source), *(word.format(tmp=tmp) for word in after)]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_missing_input_exits_2_as_its_help_says_naming_the_file(name, tmp_path, capsys):
    missing = tmp_path / "missing.yaml"
    code = main(_argv(name, missing, tmp_path))
    error = capsys.readouterr().err
    assert code == 2, error
    assert "missing" in _codes(COMMANDS[name][0])[2]
    assert str(missing) in error and len(error.strip().splitlines()) <= 2, error


@pytest.mark.parametrize("name", sorted(set(COMMANDS) - {"view"}))  # view opens any file it is given
def test_a_malformed_input_exits_as_its_help_says_naming_the_file(name, tmp_path, capsys):
    source = _malformed(tmp_path, name)
    code = main(_argv(name, source, tmp_path))
    error = capsys.readouterr().err
    expected = 3 if name in TREE_INPUTS else 2
    assert code == expected, error
    meaning = _codes(COMMANDS[name][0])[expected]
    assert ("not valid YAML" if name in TREE_INPUTS else "malformed") in meaning
    assert str(source) in error or source.name in error, error


@pytest.mark.parametrize("name", sorted(COMMANDS) + sorted(NO_INPUT))
def test_bad_usage_exits_2_as_its_help_says(name, tmp_path, capsys):
    if name in COMMANDS:
        words, argv = COMMANDS[name][0], _argv(name, tmp_path / "input", tmp_path)
    else:
        words, argv = NO_INPUT[name][:1], [word.format(tmp=tmp_path) for word in NO_INPUT[name]]
    assert main([*argv, "--no-such-option"]) == 2
    assert "--no-such-option" in capsys.readouterr().err
    assert "bad usage" in _codes(words)[2]


def test_a_located_error_reads_file_line_column_message(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text(MALFORMED_TREE)
    assert main(["validate", str(broken)]) == 3
    first = capsys.readouterr().err.splitlines()[0]
    assert re.fullmatch(rf"{re.escape(str(broken))}:\d+:\d+: \S.*", first), first
