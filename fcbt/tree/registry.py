"""The node-type registry: everything the tree language knows about a node type, declared in one place.

A node type (leaf, composite, decorator or macro) is one ``NodeType`` registered with ``register``:
its YAML name, its parameters dataclass (types, defaults, per-field docs and ranges: see
``fcbt.tree.params``), its builder, its display label and colour, what it provides to other nodes and
requires from them, and the blackboard keys it reads and writes. The loader, the schema, the renderer,
the leaf reference and the runner look node types up here; none of them knows a node type by name.

Each node type registers itself where it is declared: importing ``fcbt.tree`` registers the tree
language's own (composites, decorators, ``include``), importing ``fcbt.behaviours`` the leaves and ``track``.
Node types from other packages register through the entry-point group ``fcbt.nodes``: each entry point
names a module (or a callable) whose import (or call) registers its node types. fcbt names its own leaves
there too (``leaves = "fcbt.behaviours"`` in pyproject.toml), so the first lookup loads them as it loads any
plugin: ``load_tree`` alone knows every built-in node type, and the tree language imports no leaf.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Literal

from fcbt.errors import FcbtError

Category = Literal["leaf", "composite", "decorator", "macro"]
CATEGORIES: tuple[Category, ...] = ("leaf", "composite", "decorator", "macro")
ENTRY_POINT_GROUP = "fcbt.nodes"


class RegistryError(FcbtError):
    """A node type could not be registered (a duplicate name, a bad declaration) or a plugin did not load."""


@dataclass(frozen=True)
class Provision:
    """Something a node offers to the rest of its tree, e.g. ``Provision("placement", "box")``."""

    resource: str
    key: str


@dataclass(frozen=True)
class Requirement:
    """Something a node needs another node of its tree to provide. ``message`` is the validation error when
    none does; it may use ``{key}`` and ``{known}`` (the keys of that resource the tree does provide)."""

    resource: str
    key: str
    message: str

    def problem(self, known: Iterable[str]) -> str:
        return self.message.format(key=self.key, known=", ".join(sorted(known)) or "none")


def _nothing(params: Any) -> tuple:
    return ()


def _no_problems(node: Any, demos: Sequence[Any]) -> tuple:
    return ()


@dataclass(frozen=True)
class NodeType:
    """One node type of the tree language.

    name: the YAML key. category: leaf, composite (takes ``children``), decorator (takes ``child``) or
    macro (expands into other nodes while loading). params: a frozen dataclass, the only place of the
    node's parameter types, defaults and docs. build: ``(name, params, children, context) -> behaviour``
    (None for macros). expand: for macros, ``(params, expansion) -> NodeSpec | None``, with the loader's
    expansion context (``fcbt.tree.loader.Expansion``). label: the default display name from the
    parameters. colour and shape: the node's fill and Graphviz shape in drawings. symbol: a short glyph
    for composites in outlines. detail: the text drawings add after the node's name (its key
    parameters). provides / requires: what the
    node offers to and needs from the rest of the tree (checked generically by the loader). reads /
    writes: the blackboard keys the node's behaviour reads and writes. demo_problems: ``(node, demos) ->
    TreeErrors``, the problems of a node that was read (its subtree too) with the tree's demos, the first of
    which it was read against (e.g. a ``choose_demo`` checks its subtree against every other demo).
    """

    name: str
    category: Category
    params: type
    build: Callable[..., Any] | None = None
    expand: Callable[..., Any] | None = None
    label: Callable[[Any], str] | None = None
    colour: str = "#ffffff"
    shape: str = "box"
    symbol: str = ""
    detail: Callable[[Any], str] | None = None
    provides: Callable[[Any], Iterable[Provision]] = _nothing
    requires: Callable[[Any], Iterable[Requirement]] = _nothing
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    demo_problems: Callable[[Any, Sequence[Any]], Iterable[Any]] = _no_problems

    def __post_init__(self) -> None:
        if self.category not in CATEGORIES:
            raise RegistryError(f"node type {self.name!r}: category must be one of {', '.join(CATEGORIES)}")
        if not self.name.isidentifier():
            raise RegistryError(f"node type name {self.name!r} is not an identifier")
        if (self.category == "macro") != (self.expand is not None) or (self.category == "macro") == (
            self.build is not None
        ):
            raise RegistryError(f"node type {self.name!r}: a macro has expand and no build, any other type build")

    @property
    def summary(self) -> str:
        """The first paragraph of the parameters' docstring."""
        return " ".join((self.params.__doc__ or "").strip().split("\n\n")[0].split())

    def display_name(self, params: Any) -> str:
        """The name a node of this type gets when the tree gives it none."""
        return self.label(params) if self.label is not None else self.name


_TYPES: dict[str, NodeType] = {}
_loaded = False
_loading = threading.RLock()  # another thread waits until the plugins are loaded; this one may look them up


def register(node_type: NodeType) -> NodeType:
    """Add a node type; a second type of the same name is an error (plugins cannot shadow built-ins)."""
    existing = _TYPES.get(node_type.name)
    if existing is not None and existing != node_type:
        raise RegistryError(f"node type {node_type.name!r} is registered twice")
    _TYPES[node_type.name] = node_type
    return node_type


def _load() -> None:
    """Register the node types of installed plugins (once, whichever thread asks first)."""
    global _loaded
    with _loading:
        if _loaded:
            return
        _loaded = True
        for entry_point in entry_points(group=ENTRY_POINT_GROUP):
            try:
                loaded = entry_point.load()
            except Exception as error:  # noqa: BLE001  (a broken plugin is reported with its name)
                raise RegistryError(
                    f"fcbt plugin {entry_point.name!r} ({entry_point.value}) did not load: {error}"
                ) from error
            if callable(loaded):
                loaded()


def get(name: str) -> NodeType | None:
    """The node type called ``name``, or None."""
    _load()
    return _TYPES.get(name)


def node_types(category: Category | None = None) -> Iterator[NodeType]:
    """Every registered node type (of one category), in registration order."""
    _load()
    return (t for t in list(_TYPES.values()) if category is None or t.category == category)


def names(category: Category | None = None) -> list[str]:
    """The names of the registered node types (of one category)."""
    return [t.name for t in node_types(category)]
