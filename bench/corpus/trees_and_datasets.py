"""Corpus cases of the trees and datasets classes: every file of tests/tree/bad_trees and a few tree files
that are not files, through ``fcbt validate``; malformed copies of datasets/grasp through ``fcbt demo info``,
``fcbt demo show`` and ``fcbt validate`` of a tree pointing at them."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

from bench.corpus.runner import ROOT, Case
from tests.tree.corpus import BAD, expectations

GRASP = ROOT / "datasets" / "grasp"
TREE = "fcbt_tree: 1\ndemo: {dataset: demo, episode: 0}\nroot:\n  wait: {ticks: 1}\n"


def copy_bad_trees(work: Path, marker: Path) -> None:
    shutil.copytree(BAD, work / "bad_trees")


def tree_cases() -> list[Case]:
    """Each corpus file, validated in a copy of bad_trees (those without expectations are included parts:
    they need only be handled cleanly); a failure must name the file or one its expectations name."""
    cases = []
    for path in sorted(BAD.glob("*.yaml")):
        expected = expectations(path)
        named = {word.split(":")[0] for line in expected for word in line.split() if ".yaml" in word}
        cases.append(
            Case(
                "trees",
                path.stem,
                ["validate", "{w}/bad_trees/" + path.name],
                copy_bad_trees,
                "error" if expected else "any",
                locate=(path.name, *sorted(named)),
                timeout_s=60,
            )
        )
    return cases + not_files()


def _fifo(work: Path, marker: Path) -> None:
    os.mkfifo(work / "tree.yaml")


def _folder(work: Path, marker: Path) -> None:
    (work / "tree.yaml").mkdir()


def _huge(work: Path, marker: Path) -> None:
    (work / "tree.yaml").write_text("fcbt_tree: 1\n" + "# padding\n" * 200_000 + "root: {wait: {ticks: 1}}\n")


def _self_link(work: Path, marker: Path) -> None:
    (work / "tree.yaml").symlink_to(work / "tree.yaml")


def not_files() -> list[Case]:
    """Tree paths that are no regular text file: a FIFO (a read would block), a folder, a huge file, a link loop."""
    argv = ["validate", "{w}/tree.yaml"]
    return [
        Case("trees", "path_fifo", argv, _fifo, locate=("tree.yaml",), timeout_s=30),
        Case("trees", "path_folder", argv, _folder, locate=("tree.yaml",)),
        Case("trees", "path_missing", argv, None, locate=("tree.yaml",)),
        Case("trees", "file_2mib", argv, _huge, locate=("tree.yaml",)),
        Case("trees", "link_loop", argv, _self_link, locate=("tree.yaml",)),
    ]


def malformations() -> dict[str, tuple[Callable[[Path], None], str]]:
    """What breaks a copy of the dataset, and which commands must fail for it: "all" or "show" (a frame's data,
    which only the contact sheet reads; info and validate read the metadata)."""
    from tests.demos import test_malformed_datasets as m

    broken: dict[str, tuple[Callable[[Path], None], str]] = {}
    for name, (change, _) in m.MALFORMED_FIELDS.items():
        broken[f"info {name}"] = (lambda root, change=change: m.edit_info(root, change), "all")
    for name, (content, _) in m.MALFORMED_FILES.items():
        broken[f"info file {name}"] = (lambda root, c=content: (root / "meta" / "info.json").write_bytes(c), "all")
    for name, relative in m.MISSING.items():
        needed = "show" if name == "data" else "all"
        broken[f"missing {name}"] = (lambda root, r=relative: (root / r).unlink(), needed)
    for name in ("tasks", "episodes", "data"):
        needed = "show" if name == "data" else "all"
        broken[f"truncated {name}"] = (lambda root, r=m.MISSING[name]: _truncate(root / r), needed)
    for name, (column, value, _) in m.BAD_FRAMES.items():
        broken[f"frame {name}"] = (lambda root, c=column, v=value: m.replace_cell(root, c, 0, v), "show")
    for name, image in {
        "null image": None,
        "no bytes": {"bytes": None, "path": None},
        "not png": {"bytes": b"not a png", "path": None},
    }.items():
        broken[f"frame {name}"] = (lambda root, v=image: m.replace_cell(root, m.RGB, 1, v), "show")
    return broken


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _broken_copy(breaker: Callable[[Path], None]) -> Callable[[Path, Path], None]:
    def setup(work: Path, marker: Path) -> None:
        shutil.copytree(GRASP, work / "demo")
        breaker(work / "demo")
        (work / "tree.yaml").write_text(TREE)

    return setup


def dataset_cases() -> list[Case]:
    """Every malformation through the three commands that read a dataset."""
    commands = {
        "info": ["demo", "info", "{w}/demo"],
        "show": ["demo", "show", "{w}/demo", "--out", "{w}/sheet.png"],
        "validate": ["validate", "{w}/tree.yaml"],
    }
    cases = []
    for name, (breaker, needed) in malformations().items():
        for command, argv in commands.items():
            expect = "error" if needed == "all" or command == "show" else "any"
            locate = ("{w}/tree.yaml", "{w}/demo") if command == "validate" else ("{w}/demo",)
            cases.append(
                Case(
                    "datasets",
                    f"{name} / {command}",
                    argv,
                    _broken_copy(breaker),
                    expect,
                    locate=locate,
                    outputs=("sheet.png",),
                )
            )
    return cases
