"""YAML read with the line of every value, so that tree errors can point at the line that caused them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from fcbt.errors import FcbtError
from fcbt.tree.bounded_yaml import RefusedError, compose, line_of, located_at, read_text, scalar
from fcbt.tree.params import shown


@dataclass(frozen=True)
class TreeError:
    """One problem in a tree file: where it is (a ``bounded_yaml.Line`` knows its column too) and what is
    wrong; said as ``FILE:LINE:COL: PATH: message``."""

    file: str
    line: int
    path: str
    message: str

    def __str__(self) -> str:
        located = located_at(self.file, self.line)
        return f"{located}: {self.path}: {self.message}" if self.path else f"{located}: {self.message}"


class TreeValidationError(FcbtError, ValueError):
    """A tree did not validate; ``errors`` lists every problem found."""

    def __init__(self, errors: list[TreeError]) -> None:
        self.errors = errors
        super().__init__("\n".join(str(error) for error in errors))


class UnreadableTreeFileError(TreeValidationError):
    """A tree file that cannot be read at all (missing, a folder, no permission): bad input rather than an
    invalid tree, unless another tree includes it."""


@dataclass(frozen=True)
class Located:
    """A YAML value and its 1-based line. Mappings hold ``dict[str, Located]``, sequences
    ``list[Located]``, scalars their Python value."""

    value: object
    line: int

    @property
    def is_mapping(self) -> bool:
        return isinstance(self.value, dict)

    @property
    def is_sequence(self) -> bool:
        return isinstance(self.value, list)

    def plain(self) -> object:
        """The value without line information."""
        if isinstance(self.value, dict):
            return {key: item.plain() for key, item in self.value.items()}
        if isinstance(self.value, list):
            return [item.plain() for item in self.value]
        return self.value


def _locate(node: yaml.Node, constructor: yaml.constructor.SafeConstructor) -> Located:
    line = line_of(node)
    if isinstance(node, yaml.MappingNode):
        mapping: dict[str, Located] = {}
        for key_node, value_node in node.value:
            key = _key(key_node, constructor)
            if key in mapping:
                raise RefusedError(line_of(key_node), f"duplicate key {shown(key)}")
            mapping[key] = Located(_locate(value_node, constructor).value, line_of(key_node))
        return Located(mapping, line)
    if isinstance(node, yaml.SequenceNode):
        return Located([_locate(item, constructor) for item in node.value], line)
    return Located(scalar(node, constructor), line)


def _key(node: yaml.Node, constructor: yaml.constructor.SafeConstructor) -> str:
    """A mapping key, which must be a string."""
    if not isinstance(node, yaml.ScalarNode):
        kind = "a mapping" if isinstance(node, yaml.MappingNode) else "a list"
        raise RefusedError(line_of(node), f"a key must be a string, got {kind}")
    key = scalar(node, constructor)
    if not isinstance(key, str):
        raise RefusedError(line_of(node), f"key {shown(key)} is not a string")
    return key


def read_located(path: Path, shown_as: str) -> Located:
    """A YAML file as ``Located`` values; a file that cannot be read, is not YAML text, or goes beyond
    the bounds of ``fcbt.tree.bounded_yaml`` is a ``TreeValidationError`` naming the line."""
    try:
        node = compose(read_text(path))
        if node is None:
            raise RefusedError(1, "the file is empty")
        return _locate(node, yaml.constructor.SafeConstructor())
    except OSError as error:
        raise UnreadableTreeFileError(
            [TreeError(shown_as, 0, "", f"cannot read ({error.strerror or error})")]
        ) from None
    except RefusedError as refused:
        raise TreeValidationError([TreeError(shown_as, refused.line, "", refused.message)]) from None
