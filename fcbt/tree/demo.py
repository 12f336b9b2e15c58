"""The demo a tree file names (``demo: {dataset: PATH, episode: N}``): checked, then loaded once per version."""

from __future__ import annotations

import functools
from pathlib import Path

from fcbt.behaviours.context import Demo
from fcbt.demos.dataset import DemoDatasetError, DemoReader, current_demo_reader
from fcbt.tree.checking import Problems
from fcbt.tree.located import Located
from fcbt.tree.params import shown
from fcbt.tree.scope import Where


def _episode(loc: Located, where: Where, problems: Problems) -> int | None:
    """The episode index the demo entry names (default 0), or None after reporting it."""
    episode_loc = loc.value.get("episode", Located(0, loc.line))
    episode = episode_loc.value
    if not isinstance(episode, int) or isinstance(episode, bool) or episode < 0:
        problems.add(
            where, f"episode must be a non-negative integer, got {shown(episode_loc.plain())}", episode_loc.line
        )
        return None
    return episode


def load_tree_demo(loc: Located | None, where: Where, problems: Problems) -> Demo | None:
    """The demo of the ``demo:`` entry of the file at ``where``, or None after reporting why not."""
    where = Where(where.file, where.shown, 1, "demo")
    if loc is None:
        problems.add(where, "missing 'demo: {dataset: PATH, episode: N}'")
        return None
    where = where.at(loc.line)
    named = loc.value.get("dataset", Located(None, 0)).value if loc.is_mapping else None
    if not isinstance(named, str) or not named:
        problems.add(where, "demo needs 'dataset' (a path relative to this file)")
        return None
    for key in loc.value:
        if key not in ("dataset", "episode"):
            problems.add(where, f"unknown demo key {key!r}", loc.value[key].line)
    episode = _episode(loc, where, problems)
    if episode is None:
        return None
    dataset_loc = loc.value["dataset"]
    dataset = where.file.parent / dataset_loc.value
    if not dataset.exists():
        problems.add(where, f"dataset {dataset_loc.value!r} not found", dataset_loc.line)
        return None
    try:
        info, frames = _load_demo_cached(str(dataset), episode, _modified(dataset), current_demo_reader())
    except DemoDatasetError as error:
        problems.add(where, str(error), dataset_loc.line)
        return None
    return Demo(info, frames, str(dataset.resolve()), episode)


def _modified(dataset: Path) -> float:
    info = dataset / "meta" / "info.json"
    return info.stat().st_mtime if info.is_file() else 0.0


@functools.lru_cache(maxsize=8)
def _load_demo_cached(dataset: str, episode: int, modified: float, reader: DemoReader) -> tuple:
    """``load_demo``'s reader, once per dataset version (validating many trees over one demo reads it once);
    keyed on the reader, so that a run reads with lerobot even after a fast validation in the same process."""
    return reader(dataset, episode)
