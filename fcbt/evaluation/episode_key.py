"""What identifies an evaluation episode: the tree's, the demo's and fcbt's code's content hashes, the
world, the variation, the sensor, the seed, the tick limit and the perturbations. Two episodes with the
same key give the same result, so a finished one is never computed again (``fcbt.evaluation.episode_store``).

The tree's hash covers what the validated tree does: its name, world and every node (type, display name,
checked parameters, node id, children, included files expanded), not its comments, layout or description,
nor the file and line each node was written at. The demo's hash covers the episode's metadata and frames
(images, depth, masks, poses, actions), not where the dataset lies. The code's hash covers fcbt's own
source files and the versions of the packages that simulate, render and align, so that a change to fcbt
or to the locked environment computes its episodes anew instead of serving ones from before it.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import importlib.metadata
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fcbt.demos.demo import Demo
    from fcbt.tree.spec import TaskTree

NODE_LOCATION_FIELDS = ("file", "line")
EPISODE_PACKAGES = ("mujoco", "robosuite", "numpy", "scipy", "opencv-python-headless", "py-trees", "lerobot", "torch")


def _feed(hasher: hashlib._Hash, value: object, skip: tuple[str, ...] = ()) -> None:
    """Feed a canonical encoding of ``value`` (dataclasses, arrays, mappings, sequences, plain values)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        hasher.update(f"<{type(value).__name__}".encode())
        for item in dataclasses.fields(value):
            if item.name not in skip:
                hasher.update(f"|{item.name}=".encode())
                _feed(hasher, getattr(value, item.name), skip)
        hasher.update(b">")
    elif isinstance(value, np.ndarray):
        contiguous = np.ascontiguousarray(value)
        hasher.update(f"<array {contiguous.dtype.str} {contiguous.shape}>".encode())
        hasher.update(contiguous.tobytes())
    elif isinstance(value, dict):
        hasher.update(b"{")
        for key in sorted(value, key=repr):
            _feed(hasher, key, skip)
            hasher.update(b":")
            _feed(hasher, value[key], skip)
        hasher.update(b"}")
    elif isinstance(value, list | tuple):
        hasher.update(b"[")
        for item in value:
            _feed(hasher, item, skip)
            hasher.update(b",")
        hasher.update(b"]")
    elif isinstance(value, enum.Enum):
        hasher.update(f"<{type(value).__name__}.{value.name}>".encode())
    elif value is None or isinstance(value, bool | int | float | str | np.generic | PurePath):
        hasher.update(f"{type(value).__name__}:{value!r}".encode())
    else:
        raise TypeError(f"cannot hash a {type(value).__name__} of a tree or demo")


def tree_hash(tree: TaskTree) -> str:
    """The hex SHA-256 of what the validated tree does (see the module)."""
    hasher = hashlib.sha256(b"fcbt tree 1\n")
    _feed(hasher, (tree.name, tree.world))
    _feed(hasher, tree.root, NODE_LOCATION_FIELDS)
    return hasher.hexdigest()


def demo_hash(demo: Demo) -> str:
    """The hex SHA-256 of the demo episode's metadata and frames (see the module)."""
    hasher = hashlib.sha256(b"fcbt demo 1\n")
    _feed(hasher, (demo.info, demo.frames))
    return hasher.hexdigest()


def demos_hash(demos: Sequence[Demo]) -> str:
    """The hex SHA-256 of a tree's demos: the one demo's ``demo_hash``, or one over each demo's, in order."""
    if len(demos) == 1:
        return demo_hash(demos[0])
    return hashlib.sha256("\n".join(demo_hash(demo) for demo in demos).encode()).hexdigest()


@functools.cache
def code_hash() -> str:
    """The hex SHA-256 of fcbt's source files and of the versions of ``EPISODE_PACKAGES`` (see the module)."""
    import fcbt

    return source_hash(Path(fcbt.__file__).parent)


def source_hash(root: Path) -> str:
    """The hex SHA-256 of the Python files under ``root`` (names and contents) and of the versions of
    ``EPISODE_PACKAGES``."""
    hasher = hashlib.sha256(b"fcbt code 1\n")
    for path in sorted(root.rglob("*.py")):
        hasher.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    for name in EPISODE_PACKAGES:
        try:
            version = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            version = "absent"
        hasher.update(f"{name}=={version}\n".encode())
    return hasher.hexdigest()


@dataclass(frozen=True)
class EpisodeKey:
    """Everything an episode's result depends on (see the module)."""

    tree_hash: str
    demo_hash: str
    code_hash: str
    world: str
    variation: str
    sensor: str
    seed: int
    max_ticks: int
    perturb: str = ""  # the perturbations' names, comma-separated in the registry's order ("": none)

    @property
    def digest(self) -> str:
        """A short, stable name for the key (the stored episode's file name)."""
        text = json.dumps(dataclasses.asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)
