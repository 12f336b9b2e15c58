"""Load and validate fcbt task trees from YAML, then build them as py_trees.

A tree file::

    fcbt_tree: 1                 # the schema version
    name: grasp                  # optional
    world: grasp                 # optional: the simulated world ``fcbt run --sim`` uses (``fcbt.hw.sim.worlds``)
    demo: {dataset: ../datasets/grasp, episode: 0}   # path relative to this file (or episodes: [0, 1],
                                                     # or a list of such entries: see fcbt.tree.demo)
    defaults: {servo: {gain: 0.8}}                   # per leaf type, optional
    root:
      sequence:
        - focus: {object: cube_main}
        - servo: {frame: 0}

A file meant for ``include`` may declare ``params: {name: default}`` (null: required) and use
``${name}`` in its values; it uses the demo of the tree that includes it. Validation happens before
anything runs and reports every problem at once, each with file, line and node path. Node types are
looked up in the registry (``fcbt.tree.registry``); the loader knows them only by their category.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from fcbt.demos.demo import Demo
from fcbt.hw.sim.worlds.world import world_names
from fcbt.tree import registry
from fcbt.tree.build import build
from fcbt.tree.checking import Problems, check_params, check_values, report, substitute, suggest
from fcbt.tree.demo import load_tree_demos
from fcbt.tree.located import Located, TreeError, TreeValidationError, read_located
from fcbt.tree.params import shown
from fcbt.tree.provisions import unmet_requirements
from fcbt.tree.registry import NodeType
from fcbt.tree.scope import Defaults, Scope, Where
from fcbt.tree.spec import MAX_NODE_DEPTH, SCHEMA_VERSION, TOP_LEVEL_KEYS, TOP_LEVEL_STRINGS, NodeSpec, TaskTree

__all__ = ["Expansion", "NodeSpec", "TaskTree", "build", "load_tree"]


@dataclass(frozen=True)
class _Written:
    """A node as written, its type looked up: the body's parameters (``name`` taken out) and where it is."""

    node_type: NodeType
    body: dict[str, Located]
    name: str | None
    where: Where


def _take(body: Mapping[str, Located], key: str) -> tuple[Located | None, dict[str, Located]]:
    """One key's value of a body (None if not written) and the body without it."""
    return body.get(key), {k: v for k, v in body.items() if k != key}


@dataclass(frozen=True)
class TreeFile:
    """The top level of a tree file that was read: its keys and the line the document starts at."""

    top: dict[str, Located]
    line: int


class _Loader:
    """Reads nodes and files into ``NodeSpec``s, collecting every problem on the way."""

    def __init__(self) -> None:
        self.problems = Problems()
        self.demos: list[Demo] = []
        self._depth = 0

    @property
    def demo(self) -> Demo | None:
        """The tree's own demo, the first it names (None if none loaded)."""
        return self.demos[0] if self.demos else None

    # -- nodes --------------------------------------------------------------------------------

    def node(self, loc: Located, where: Where, scope: Scope) -> NodeSpec | None:
        """The node written at ``loc`` (below ``where``), or None after reporting its problems (nodes
        nested deeper than ``MAX_NODE_DEPTH``, included files counted, are one)."""
        if self._depth >= MAX_NODE_DEPTH:
            self.problems.add(where, f"nodes nested deeper than {MAX_NODE_DEPTH} levels (included files too)", loc.line)
            return None
        self._depth += 1
        try:
            return self._node(loc, where, scope)
        finally:
            self._depth -= 1

    def _node(self, loc: Located, where: Where, scope: Scope) -> NodeSpec | None:
        written = self._written(loc, where, scope)
        if written is None:
            return None
        category = written.node_type.category
        if category == "composite":
            return self._composite(written, scope)
        if category == "decorator":
            return self._decorator(written, scope)
        if category == "macro":
            return self._macro(written, scope)
        return self._leaf(written, scope)

    def _written(self, loc: Located, where: Where, scope: Scope) -> _Written | None:
        if not loc.is_mapping or len(loc.value) != 1:
            got = f"keys {', '.join(loc.value)}" if loc.is_mapping else shown(loc.plain())
            self.problems.add(where, f"a node is a one-key mapping {{type: parameters}}, got {got}", loc.line)
            return None
        ((kind, body_loc),) = loc.value.items()
        where = where.child(f"/{kind}", body_loc.line)
        node_type = registry.get(kind)
        if node_type is None:
            self.problems.add(where, f"unknown node type {shown(kind)}{suggest(kind, registry.names())}")
            return None
        body_loc = substitute(body_loc, scope.env, where, self.problems)
        if node_type.category == "composite" and body_loc.is_sequence:
            body_loc = Located({"children": body_loc}, body_loc.line)
        if body_loc.value is None:
            body_loc = Located({}, body_loc.line)
        if not body_loc.is_mapping:
            self.problems.add(where, f"the body of {kind} must be a mapping, got {shown(body_loc.plain())}")
            return None
        body = dict(body_loc.value)
        name_loc = body.pop("name", None)
        if name_loc is not None and not isinstance(name_loc.value, str):
            self.problems.add(where, f"name must be a string, got {shown(name_loc.plain())}", name_loc.line)
            name_loc = None
        return _Written(node_type, body, None if name_loc is None else name_loc.value, where)

    def params(self, node_type: NodeType, body: Mapping[str, Located], where: Where, scope: Scope) -> object | None:
        """The checked parameters of a node of ``node_type`` (the scope's defaults for it filled in)."""
        merged = {**scope.defaults_for(node_type.name), **body}
        return check_params(node_type.name, node_type.params, merged, where, self.problems, self.demo)

    def _spec(self, written: _Written, params: object, children: list[NodeSpec]) -> NodeSpec:
        where = written.where
        name = written.name or written.node_type.display_name(params)
        spec = NodeSpec(written.node_type.name, name, params, children, where.shown, where.line, where.path)
        if self.demos:
            self.problems.extend(written.node_type.demo_problems(spec, self.demos))
        return spec

    def _leaf(self, written: _Written, scope: Scope) -> NodeSpec | None:
        params = self.params(written.node_type, written.body, written.where, scope)
        return None if params is None else self._spec(written, params, [])

    def _composite(self, written: _Written, scope: Scope) -> NodeSpec | None:
        kind, where = written.node_type.name, written.where
        children_loc, body = _take(written.body, "children")
        params = self.params(written.node_type, body, where, scope)
        if children_loc is None:
            self.problems.add(where, f"{kind} needs children")
            return None
        if not children_loc.is_sequence or not children_loc.value:
            self.problems.add(where, f"children of {kind} must be a non-empty list", children_loc.line)
            return None
        children = [self.node(child, where.child(f"[{i}]"), scope) for i, child in enumerate(children_loc.value)]
        if params is None or any(child is None for child in children):
            return None
        return self._spec(written, params, children)

    def _decorator(self, written: _Written, scope: Scope) -> NodeSpec | None:
        child_loc, body = _take(written.body, "child")
        params = self.params(written.node_type, body, written.where, scope)
        if child_loc is None:
            self.problems.add(written.where, f"{written.node_type.name} needs a child")
            return None
        child = self.node(child_loc, written.where, scope)
        if params is None or child is None:
            return None
        return self._spec(written, params, [child])

    def _macro(self, written: _Written, scope: Scope) -> NodeSpec | None:
        params = self.params(written.node_type, written.body, written.where, scope)
        if params is None:
            return None
        return written.node_type.expand(params, Expansion(self, written.where, scope, written.body, written.name))

    # -- files --------------------------------------------------------------------------------

    def tree_file(self, document: Located, where: Where) -> TreeFile | None:
        """The top level of a tree file, its keys and version checked (problems reported at ``where``)."""
        if not document.is_mapping:
            self.problems.add(where, "a tree file is a mapping with fcbt_tree, demo and root", document.line)
            return None
        top = document.value
        for key, loc in top.items():
            if key not in TOP_LEVEL_KEYS:
                self.problems.add(where, f"unknown top-level key {shown(key)}{suggest(key, TOP_LEVEL_KEYS)}", loc.line)
            elif key in TOP_LEVEL_STRINGS and not isinstance(loc.value, str):
                self.problems.add(where, f"{key} must be a string, got {shown(loc.plain())}", loc.line)
        version = top.get("fcbt_tree")
        if version is None:
            self.problems.add(where, f"missing 'fcbt_tree: {SCHEMA_VERSION}' (the schema version)", document.line)
        elif type(version.value) is not int or version.value != SCHEMA_VERSION:
            message = f"fcbt_tree {shown(version.plain())}: this fcbt reads version {SCHEMA_VERSION}"
            self.problems.add(where, message, version.line)
        return TreeFile(top, document.line)

    def defaults(self, loc: Located | None, shown: str, inherited: Defaults) -> Defaults:
        """``inherited`` with the ``defaults:`` of a file over it (each checked against its leaf type)."""
        merged = {kind: dict(values) for kind, values in inherited.items()}
        if loc is None:
            return merged
        where = Where(Path(shown), shown, loc.line, "defaults")
        if not loc.is_mapping:
            self.problems.add(where, "defaults must map leaf types to parameters")
            return merged
        leaves = registry.names("leaf")
        for kind, values in loc.value.items():
            if kind not in leaves:
                self.problems.add(where, f"defaults for unknown leaf type {kind!r}{suggest(kind, leaves)}", values.line)
            elif not values.is_mapping:
                self.problems.add(where, f"defaults for {kind} must be a mapping", values.line)
            elif self._default_values(kind, values, where) is not None:
                merged.setdefault(kind, {}).update(values.value)
        return merged

    def _default_values(self, kind: str, values: Located, where: Where) -> dict | None:
        """The checked values of one leaf type's defaults (none is required), or None."""
        return check_values(kind, registry.get(kind).params, values.value, where, self.problems, partial=True)


class Expansion:
    """What a macro's ``expand`` works with: where the macro was written, its body as written (with
    lines), the name it was given, the scope, the demo, and the loader's ways to report problems and
    to read nodes and files."""

    def __init__(
        self, loader: _Loader, where: Where, scope: Scope, body: Mapping[str, Located], name: str | None
    ) -> None:
        self._loader = loader
        self.where = where
        self.scope = scope
        self.body = body
        self.name = name

    @property
    def demo(self) -> Demo | None:
        """The tree's demo (None if it did not load)."""
        return self._loader.demo

    @property
    def problem_count(self) -> int:
        """How many problems were reported so far."""
        return len(self._loader.problems)

    def error(self, message: str, where: Where | None = None, line: int | None = None) -> None:
        """Report a problem at the macro (or at ``where``), at its line (or ``line``)."""
        self._loader.problems.add(where or self.where, message, line)

    def extend(self, errors: list[TreeError]) -> None:
        """Report problems found elsewhere (e.g. in reading another file)."""
        self._loader.problems.extend(errors)

    def line(self, key: str) -> int:
        """The line of one of the body's keys (the macro's line if it is not written)."""
        return self.body[key].line if key in self.body else self.where.line

    def values(
        self, kind: str, what: str, body: Mapping[str, Located], where: Where, skip: tuple[str, ...]
    ) -> dict | None:
        """The values of a body of ``kind`` parameters (with the scope's defaults; ``skip`` left out)."""
        merged = {**self.scope.defaults_for(kind), **body}
        return check_values(what, registry.get(kind).params, merged, where, self._loader.problems, skip)

    def report(self, params: object, body: Mapping[str, Located], where: Where, ignore: tuple[str, ...]) -> None:
        """Report the problems of parameters checked with ``values`` (but those of ``ignore``)."""
        report(params, body, where, self._loader.problems, self.demo, ignore)

    def leaf(self, kind: str, params: object, segment: str) -> NodeSpec:
        """A node of ``kind`` below the macro, named by its type's label."""
        where = self.where.child(segment)
        name = registry.get(kind).display_name(params)
        return NodeSpec(kind, name, params, [], where.shown, where.line, where.path)

    def composite(self, kind: str, name: str, children: list[NodeSpec]) -> NodeSpec:
        """A node of ``kind`` with its default parameters in the macro's place."""
        params = registry.get(kind).params()
        return NodeSpec(kind, name, params, children, self.where.shown, self.where.line, self.where.path)

    def node(self, loc: Located, where: Where, scope: Scope) -> NodeSpec | None:
        """Read a node written at ``loc`` below ``where`` in ``scope``."""
        return self._loader.node(loc, where, scope)

    def tree_file(self, document: Located, where: Where) -> TreeFile | None:
        """The top level of another tree file (see ``_Loader.tree_file``)."""
        return self._loader.tree_file(document, where)

    def defaults(self, loc: Located | None, shown: str) -> Defaults:
        """The scope's defaults with those of another file over them."""
        return self._loader.defaults(loc, shown, self.scope.defaults)


def _check_world_and_params(top: Mapping[str, Located], where: Where, problems: Problems) -> None:
    if "world" in top and isinstance(top["world"].value, str) and top["world"].value not in world_names():
        world = top["world"]
        message = f"unknown world {world.value!r}; worlds: {', '.join(world_names())}"
        problems.add(Where(where.file, where.shown, world.line, "world"), message)
    if "params" in top:
        problems.add(where, "params are for files that are included; this one has a demo", top["params"].line)


def load_tree(path: str | Path) -> TaskTree:
    """Read and validate a tree file (and what it includes); ``TreeValidationError`` lists every problem (an
    ``UnreadableTreeFileError`` where the file itself cannot be read)."""
    path = Path(path)
    shown = str(path)
    loader = _Loader()
    where = Where(path, shown, 0, "")
    document = read_located(path, shown)
    tree_file = loader.tree_file(document, where)
    if tree_file is None:
        raise TreeValidationError(loader.problems.errors)
    top = tree_file.top
    loader.demos = load_tree_demos(top.get("demo"), where, loader.problems)
    defaults = loader.defaults(top.get("defaults"), shown, {})
    _check_world_and_params(top, where, loader.problems)
    if "root" not in top:
        loader.problems.add(where, "no root node", document.line)
        raise TreeValidationError(loader.problems.errors)
    root = loader.node(top["root"], Where(path, shown, 0, "root"), Scope({}, defaults, (path.resolve(),)))
    if root is not None:
        loader.problems.extend(unmet_requirements(root))
    if loader.problems.errors or root is None:
        raise TreeValidationError(loader.problems.errors or [TreeError(shown, 0, "root", "the tree did not validate")])
    name = top.get("name", Located(path.stem, 0)).value
    description = top.get("description", Located("", 0)).value
    world = top["world"].value if "world" in top else None
    return TaskTree(path, str(name), str(description), loader.demo, root, world, tuple(loader.demos))
