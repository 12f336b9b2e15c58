"""Building the parser imports none of the commands' libraries: ``fcbt --help``, every command's
``--help`` and ``--version`` run without cv2, numpy, scipy, py_trees, torch, robosuite, mujoco, lerobot or
rerun; the commands' functions, imported only as they run, exist where the parser names them."""

import argparse
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from fcbt.cli.conventions import Later
from fcbt.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("cv2", "numpy", "scipy", "py_trees", "torch", "robosuite", "mujoco", "lerobot", "rerun")


def _command_words(parser: argparse.ArgumentParser, words: tuple[str, ...] = ()):
    """The words of every command and sub-command (``()``: fcbt itself), with its parser."""
    yield words, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for word, child in action.choices.items():
                yield from _command_words(child, (*words, word))


COMMANDS = [words for words, _ in _command_words(build_parser())]


def imported_by(arguments: list[str]) -> tuple[int, set[str]]:
    """The exit code of ``python -m fcbt.cli ARGUMENTS`` and the top-level packages it imported (``-X importtime``)."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "fcbt.cli", *arguments], cwd=ROOT, capture_output=True, text=True
    )
    names = {
        line.rsplit("|", 1)[1].strip().split(".")[0]
        for line in done.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    }
    return done.returncode, names


def test_importtime_shows_a_heavy_import_where_there_is_one():
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import numpy"], cwd=ROOT, capture_output=True, text=True
    )
    assert any(line.rstrip().endswith("| numpy") for line in done.stderr.splitlines())


@pytest.mark.parametrize("words", COMMANDS, ids=lambda words: " ".join(("fcbt", *words)))
def test_help_imports_no_heavy_library(words):
    code, names = imported_by([*words, "--help"])
    assert code == 0
    assert "fcbt" in names and sorted(names & set(HEAVY)) == []


@pytest.mark.parametrize("arguments", [["--version"], []], ids=["--version", "no command"])
def test_version_and_the_bare_command_import_no_heavy_library(arguments):
    code, names = imported_by(arguments)
    assert code == (0 if arguments else 2)
    assert "fcbt" in names and sorted(names & set(HEAVY)) == []


def test_every_command_names_functions_that_exist():
    named = 0
    for words, parser in _command_words(build_parser()):
        for key in ("handler", "on_interrupt"):
            later = parser.get_default(key)
            if isinstance(later, Later):
                assert callable(getattr(importlib.import_module(later.module), later.name)), (words, later)
                named += 1
    assert named >= 20
