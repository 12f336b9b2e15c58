"""YAML read with the line of every value, so that tree errors can point at the line that caused them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from fcbt.errors import FcbtError


@dataclass(frozen=True)
class TreeError:
    """One problem in a tree file: where it is and what is wrong."""

    file: str
    line: int
    path: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line else self.file
        return f"{where} {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class TreeValidationError(FcbtError, ValueError):
    """A tree did not validate; ``errors`` lists every problem found."""

    def __init__(self, errors: list[TreeError]) -> None:
        self.errors = errors
        super().__init__("\n".join(str(error) for error in errors))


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


def _locate(node: yaml.Node, constructor: yaml.constructor.SafeConstructor, file: str) -> Located:
    line = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        mapping: dict[str, Located] = {}
        for key_node, value_node in node.value:
            key = constructor.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                raise TreeValidationError(
                    [TreeError(file, key_node.start_mark.line + 1, "", f"key {key!r} is not a string")]
                )
            if key in mapping:
                raise TreeValidationError([TreeError(file, key_node.start_mark.line + 1, "", f"duplicate key {key!r}")])
            mapping[key] = _locate(value_node, constructor, file)
            mapping[key] = Located(mapping[key].value, key_node.start_mark.line + 1)
        return Located(mapping, line)
    if isinstance(node, yaml.SequenceNode):
        return Located([_locate(item, constructor, file) for item in node.value], line)
    return Located(constructor.construct_object(node, deep=True), line)


def read_located(path: Path, shown_as: str) -> Located:
    """A YAML file as ``Located`` values; invalid YAML is a ``TreeValidationError`` naming the line."""
    try:
        text = path.read_text()
    except OSError as error:
        raise TreeValidationError([TreeError(shown_as, 0, "", f"cannot read ({error.strerror or error})")]) from error
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        problem = getattr(error, "problem", None) or str(error)
        context, context_mark = getattr(error, "context", None), getattr(error, "context_mark", None)
        if context and context_mark is not None and mark is not None and context_mark.line != mark.line:
            problem += f" ({context} from line {context_mark.line + 1})"
        line = mark.line + 1 if mark is not None else 0
        raise TreeValidationError([TreeError(shown_as, line, "", f"invalid YAML: {problem}")]) from error
    if node is None:
        raise TreeValidationError([TreeError(shown_as, 1, "", "the file is empty")])
    try:
        return _locate(node, yaml.constructor.SafeConstructor(), shown_as)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = mark.line + 1 if mark is not None else 0
        raise TreeValidationError([TreeError(shown_as, line, "", f"invalid YAML: {error}")]) from error
