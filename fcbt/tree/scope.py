"""Where a node was written and what it is read with: the value types the loader passes down the tree."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from fcbt.tree.located import Located, TreeError

Defaults = Mapping[str, Mapping[str, Located]]


@dataclass(frozen=True)
class Where:
    """A place in a tree file: the file (as read and as messages show it), the line and the node path."""

    file: Path
    shown: str
    line: int
    path: str

    def at(self, line: int) -> Where:
        """The same node, another line."""
        return dataclasses.replace(self, line=line)

    def child(self, segment: str, line: int | None = None) -> Where:
        """The place of a node below this one (``segment`` appended to the path)."""
        return dataclasses.replace(self, path=f"{self.path}{segment}", line=self.line if line is None else line)

    def error(self, message: str, line: int | None = None) -> TreeError:
        """A problem at this place (or at another line of it)."""
        return TreeError(self.shown, self.line if line is None else line, self.path, message)


@dataclass(frozen=True)
class Scope:
    """What a subtree is read with: ``${name}`` values, per-leaf-type defaults and the chain of files
    being included (the outermost first)."""

    env: Mapping[str, object] = field(default_factory=dict)
    defaults: Defaults = field(default_factory=dict)
    stack: tuple[Path, ...] = ()

    def defaults_for(self, kind: str) -> Mapping[str, Located]:
        """The defaults declared for a node type (empty if none)."""
        return self.defaults.get(kind, {})
