"""A tree file read as a YAML node graph within bounds, so that a hostile or mistaken file is refused with
a line and a reason instead of hanging, exhausting memory or ending in a traceback.

The bounds: the file's size, its encoding (UTF-8 text), its nesting depth, the size its aliases expand
to (an alias bomb is a few lines that expand to billions of values), aliases that contain themselves,
and its tags (tree files hold plain mappings, lists, strings, numbers, true/false and null).
"""

from __future__ import annotations

import codecs
from pathlib import Path

import yaml

MAX_BYTES = 1 << 20
MAX_DEPTH = 100
MAX_VALUES = 100_000

_CORE = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_CORE + name for name in ("str", "int", "float", "bool", "null")}
_COLLECTION_TAGS = {yaml.SequenceNode: _CORE + "seq", yaml.MappingNode: _CORE + "map"}
_OTHER_ENCODINGS = (
    (codecs.BOM_UTF32_LE, "UTF-32"),
    (codecs.BOM_UTF32_BE, "UTF-32"),
    (codecs.BOM_UTF16_LE, "UTF-16"),
    (codecs.BOM_UTF16_BE, "UTF-16"),
)
PLAIN_VALUES = "plain mappings, lists, strings, numbers, true/false and null"


class Line(int):
    """A 1-based line (0: the whole file) that also knows the 1-based column where what it locates begins
    (1: the line as a whole); it is the line wherever a number is wanted."""

    column: int

    def __new__(cls, line: int, column: int = 1) -> Line:
        located = super().__new__(cls, line)
        located.column = column
        return located


def mark_line(mark: yaml.Mark) -> Line:
    """The line and column of a position in YAML text (PyYAML counts both from 0)."""
    return Line(mark.line + 1, mark.column + 1)


def located_at(file: str, line: int) -> str:
    """``FILE:LINE:COL`` of a located problem (column 1 where only its line is known), ``FILE`` for one of the
    whole file (line 0): what every located fcbt error begins with."""
    return f"{file}:{line}:{getattr(line, 'column', 1)}" if line else file


class RefusedError(Exception):
    """A file that is not read: the 1-based line of the problem (0: the whole file) and what is wrong."""

    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.message = message


def read_text(path: Path) -> str:
    """The text of a tree file: a regular file of at most ``MAX_BYTES`` in UTF-8 (``OSError`` if unreadable)."""
    if path.exists() and not path.is_file():
        raise RefusedError(0, "not a regular file")
    with path.open("rb") as stream:
        data = stream.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise RefusedError(0, f"the file is larger than {MAX_BYTES >> 20} MiB (a tree file is a few kB of text)")
    return decode(data)


def decode(data: bytes) -> str:
    """The text of UTF-8 bytes (a leading byte-order mark dropped), refused if it is not YAML text."""
    for mark, encoding in _OTHER_ENCODINGS:
        if data.startswith(mark):
            raise RefusedError(1, f"the file is {encoding} text; tree files are UTF-8 (save it as UTF-8)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = Line(data.count(b"\n", 0, error.start) + 1, error.start - data.rfind(b"\n", 0, error.start))
        message = f"not UTF-8 text: byte 0x{data[error.start]:02x} (a binary file, or text in another encoding)"
        raise RefusedError(line, message) from None
    bad = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if bad is not None:
        line = Line(text.count("\n", 0, bad.start()) + 1, bad.start() - text.rfind("\n", 0, bad.start()))
        raise RefusedError(line, f"character U+{ord(bad.group()):04X} is not allowed in YAML text (a binary file?)")
    return text


class _DepthBoundedLoader(yaml.SafeLoader):
    """The safe loader, refusing nesting deeper than ``MAX_DEPTH`` while it composes (before recursing)."""

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise RefusedError(mark_line(self.peek_event().start_mark), f"nesting deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def compose(text: str) -> yaml.Node | None:
    """The node graph of a single YAML document (None if there is none), checked with ``check_graph``."""
    loader = _DepthBoundedLoader(text)
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as error:
        raise RefusedError(*_syntax_problem(error)) from None
    finally:
        loader.dispose()
    if node is not None:
        check_graph(node)
    return node


def _syntax_problem(error: yaml.YAMLError) -> tuple[Line, str]:
    """The line and message of a YAML syntax error (with where the construct it broke began)."""
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None) or str(error)
    context, context_mark = getattr(error, "context", None), getattr(error, "context_mark", None)
    if context and context_mark is not None and mark is not None and context_mark.line != mark.line:
        problem += f" ({context} from line {context_mark.line + 1})"
    return (mark_line(mark) if mark is not None else Line(0)), f"invalid YAML: {problem}"


def line_of(node: yaml.Node) -> Line:
    """A node's 1-based line and column."""
    return mark_line(node.start_mark)


def check_graph(root: yaml.Node) -> None:
    """Refuse a node graph whose aliases make a value contain itself, nest deeper than ``MAX_DEPTH``
    or expand to more than ``MAX_VALUES`` values, or that has a tag other than the plain ones; each
    node shared through aliases is measured once."""
    _measure(root, 1, {}, set())


def _measure(node: yaml.Node, depth: int, measured: dict[int, tuple[int, int]], open_: set[int]) -> tuple[int, int]:
    """The values and the height of ``node`` with its aliases expanded, refused beyond the bounds."""
    if id(node) in open_:
        raise RefusedError(line_of(node), "recursive alias: the value anchored here contains itself")
    if id(node) not in measured:
        if depth > MAX_DEPTH:
            raise RefusedError(line_of(node), f"nesting deeper than {MAX_DEPTH} levels (with aliases expanded)")
        check_tag(node)
        open_.add(id(node))
        children = [_measure(child, depth + 1, measured, open_) for child in _children(node)]
        open_.discard(id(node))
        values = 1 + sum(count for count, _ in children)
        if values > MAX_VALUES:
            message = f"this value holds more than {MAX_VALUES} values (each alias counted as the value it names)"
            raise RefusedError(line_of(node), message)
        measured[id(node)] = (values, 1 + max((height for _, height in children), default=0))
    values, height = measured[id(node)]
    if depth + height - 1 > MAX_DEPTH:
        raise RefusedError(line_of(node), f"nesting deeper than {MAX_DEPTH} levels (with aliases expanded)")
    return values, height


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def check_tag(node: yaml.Node) -> None:
    """Refuse a node whose tag (written or implied) is not one of the plain values'."""
    expected = _COLLECTION_TAGS.get(type(node))
    if node.tag == expected or (expected is None and node.tag in _SCALAR_TAGS):
        return
    if isinstance(node, yaml.ScalarNode) and node.tag == _CORE + "timestamp":
        raise RefusedError(line_of(node), f"{node.value} reads as a date; quote it to make it a string")
    if isinstance(node, yaml.ScalarNode) and node.tag == _CORE + "merge":
        message = "merge keys (<<) are not supported; defaults: gives leaf types shared parameters"
        raise RefusedError(line_of(node), message)
    tag = node.tag.replace(_CORE, "!!", 1) if node.tag.startswith(_CORE) else node.tag
    raise RefusedError(line_of(node), f"YAML tag {tag} is not supported: a tree file holds {PLAIN_VALUES}")


def scalar(node: yaml.ScalarNode, constructor: yaml.constructor.SafeConstructor) -> object:
    """The value of a plain scalar node (refused if it cannot be read, e.g. an integer of 5000 digits)."""
    try:
        return constructor.construct_object(node)
    except ValueError:
        message = f"the number {node.value[:20]}... has {len(node.value)} digits, too many to read"
        raise RefusedError(line_of(node), message) from None
    except yaml.YAMLError as error:
        raise RefusedError(line_of(node), f"cannot read {node.value[:40]!r}: {error}") from None
