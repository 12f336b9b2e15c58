"""Load and validate fcbt task trees from YAML, then build them as py_trees.

A tree file::

    fcbt_tree: 1                 # the schema version
    name: grasp                  # optional
    world: grasp                 # optional: the simulated world ``fcbt run --sim`` uses (fcbt record's tasks)
    demo: {dataset: ../datasets/grasp, episode: 0}   # path relative to this file
    defaults: {servo: {gain: 0.8}}                   # per leaf type, optional
    root:
      sequence:
        - focus: {object: cube_main}
        - servo: {frame: 0}

A file meant for ``include`` may declare ``params: {name: default}`` (null: required) and use
``${name}`` in its values; it uses the demo of the tree that includes it. Validation happens before
anything runs and reports every problem at once, each with file, line and node path.
"""

from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass, field
from pathlib import Path

import py_trees

from fcbt.behaviours import LEAVES, Demo, TaskContext
from fcbt.behaviours.decorators import TickTimeout
from fcbt.behaviours.servo import ServoParams
from fcbt.demos.dataset import DemoDatasetError, load_demo
from fcbt.demos.keyframes import keyframes, segments
from fcbt.hw.sim.catalogue import TASKS
from fcbt.tree.located import Located, TreeError, TreeValidationError, read_located
from fcbt.tree.spec import (
    COMPOSITES,
    DECORATORS,
    LEAF_PARAMS,
    NODE_TYPES,
    SCHEMA_VERSION,
    TrackParams,
    coerce,
    describe_type,
    fields_of,
    semantic_problems,
)

TOP_LEVEL_KEYS = ("fcbt_tree", "name", "description", "world", "demo", "params", "defaults", "root")
PLACEHOLDER = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")


@dataclass
class NodeSpec:
    """A validated node: its type, name, checked parameters, children, and where it was written."""

    kind: str
    name: str
    params: object
    children: list[NodeSpec] = field(default_factory=list)
    file: str = ""
    line: int = 0
    path: str = ""

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass
class TaskTree:
    """A validated tree file: its name, its demo (loaded) and the root node."""

    file: Path
    name: str
    description: str
    demo: Demo
    root: NodeSpec
    world: str | None = None


def _suggest(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def default_name(kind: str, params: object) -> str:
    """A readable name for a node from its type and parameters."""
    if kind == "servo":
        return f"servo {params.frame}" + (f" {params.object}" if params.object else "")
    if kind == "measure":
        return f"measure {params.key} @{params.frame}"
    if kind == "replay":
        return f"replay {params.start}->{params.stop}"
    if kind == "gripper":
        return f"gripper {params.command}" + (f" @{params.frame}" if params.frame is not None else "")
    if kind == "focus":
        return f"focus {params.object}"
    if kind == "wait":
        return f"wait {params.ticks} ticks" if params.ticks is not None else f"wait {params.seconds} s"
    if kind == "retry":
        return f"retry x{params.attempts}"
    if kind == "repeat":
        return f"repeat x{params.times}"
    if kind == "timeout":
        return f"timeout {params.ticks} ticks" if params.ticks is not None else f"timeout {params.seconds} s"
    return kind


class _Loader:
    def __init__(self) -> None:
        self.errors: list[TreeError] = []
        self.demo: Demo | None = None

    def error(self, file: str, line: int, path: str, message: str) -> None:
        self.errors.append(TreeError(file, line, path, message))

    # -- values -------------------------------------------------------------------------------

    def substitute(self, loc: Located, env: dict, file: str, path: str) -> Located:
        """``loc`` with ``${name}`` placeholders replaced from ``env`` (an unknown name is an error)."""
        value = loc.value
        if isinstance(value, dict):
            return Located({k: self.substitute(v, env, file, path) for k, v in value.items()}, loc.line)
        if isinstance(value, list):
            return Located([self.substitute(v, env, file, path) for v in value], loc.line)
        if not isinstance(value, str) or "${" not in value:
            return loc
        names = PLACEHOLDER.findall(value)
        unknown = [n for n in names if n not in env]
        if unknown:
            declared = ", ".join(sorted(env)) or "none"
            self.error(file, loc.line, path, f"unknown placeholder ${{{unknown[0]}}} (declared params: {declared})")
            return loc
        whole = PLACEHOLDER.fullmatch(value)
        if whole:
            return Located(env[whole.group(1)], loc.line)
        return Located(PLACEHOLDER.sub(lambda m: str(env[m.group(1)]), value), loc.line)

    def check_params(
        self,
        kind: str,
        params_type: type,
        body: dict[str, Located],
        defaults: dict[str, Located],
        file: str,
        line: int,
        path: str,
        skip: tuple[str, ...] = (),
    ):
        """The parameter dataclass for ``body`` (with defaults filled in), or None after reporting errors."""
        fields = {k: v for k, v in fields_of(params_type).items() if k not in skip}
        values: dict[str, object] = {}
        ok = True
        merged = {**defaults, **body}
        for key, loc in merged.items():
            if key not in fields:
                self.error(file, loc.line, path, f"unknown parameter {key!r} for {kind}{_suggest(key, fields)}")
                ok = False
                continue
            hint = fields[key][0]
            good, converted = coerce(loc.plain(), hint)
            if not good:
                self.error(file, loc.line, path, f"{key} must be {describe_type(hint)}, got {loc.plain()!r}")
                ok = False
                continue
            values[key] = converted
        for key, (_, required) in fields.items():
            if required and key not in merged:
                self.error(file, line, path, f"missing parameter {key!r} for {kind}")
                ok = False
        if not ok:
            return None
        if skip:
            return values
        params = params_type(**values)
        if self.demo is not None:
            for name, message in semantic_problems(kind, params, self.demo):
                where = merged[name].line if name in merged else line
                self.error(file, where, path, message)
        return params

    # -- nodes --------------------------------------------------------------------------------

    def node(self, loc: Located, file: Path, shown: str, prefix: str, scope: dict) -> NodeSpec | None:
        if not loc.is_mapping or len(loc.value) != 1:
            got = f"keys {', '.join(loc.value)}" if loc.is_mapping else repr(loc.plain())
            self.error(shown, loc.line, prefix, f"a node is a one-key mapping {{type: parameters}}, got {got}")
            return None
        ((kind, body_loc),) = loc.value.items()
        path = f"{prefix}/{kind}"
        if kind not in NODE_TYPES:
            self.error(shown, body_loc.line, path, f"unknown node type {kind!r}{_suggest(kind, NODE_TYPES)}")
            return None
        body_loc = self.substitute(body_loc, scope["env"], shown, path)
        line = body_loc.line
        if kind in COMPOSITES and body_loc.is_sequence:
            body_loc = Located({"children": body_loc}, line)
        if body_loc.value is None:
            body_loc = Located({}, line)
        if not body_loc.is_mapping:
            self.error(shown, line, path, f"the body of {kind} must be a mapping, got {body_loc.plain()!r}")
            return None
        body = dict(body_loc.value)
        name_loc = body.pop("name", None)
        if name_loc is not None and not isinstance(name_loc.value, str):
            self.error(shown, name_loc.line, path, f"name must be a string, got {name_loc.value!r}")
            name_loc = None
        name = name_loc.value if name_loc is not None else None

        if kind in COMPOSITES:
            return self.composite(kind, body, file, shown, line, path, name, scope)
        if kind in DECORATORS:
            return self.decorator(kind, body, file, shown, line, path, name, scope)
        if kind == "include":
            return self.include(body, file, shown, line, path, name, scope)
        if kind == "track":
            return self.track(body, shown, line, path, name, scope)
        defaults = scope["defaults"].get(kind, {})
        params = self.check_params(kind, LEAF_PARAMS[kind], body, defaults, shown, line, path)
        if params is None:
            return None
        return NodeSpec(kind, name or default_name(kind, params), params, [], shown, line, path)

    def composite(self, kind, body, file, shown, line, path, name, scope) -> NodeSpec | None:
        children_loc = body.pop("children", None)
        params = self.check_params(kind, COMPOSITES[kind], body, {}, shown, line, path)
        if children_loc is None:
            self.error(shown, line, path, f"{kind} needs children")
            return None
        if not children_loc.is_sequence or not children_loc.value:
            self.error(shown, children_loc.line, path, f"children of {kind} must be a non-empty list")
            return None
        children = [
            self.node(child, file, shown, f"{path}[{index}]", scope) for index, child in enumerate(children_loc.value)
        ]
        if params is None or any(child is None for child in children):
            return None
        return NodeSpec(kind, name or kind, params, children, shown, line, path)

    def decorator(self, kind, body, file, shown, line, path, name, scope) -> NodeSpec | None:
        child_loc = body.pop("child", None)
        params = self.check_params(kind, DECORATORS[kind], body, {}, shown, line, path)
        if child_loc is None:
            self.error(shown, line, path, f"{kind} needs a child")
            return None
        child = self.node(child_loc, file, shown, path, scope)
        if params is None or child is None:
            return None
        return NodeSpec(kind, name or default_name(kind, params), params, [child], shown, line, path)

    def include(self, body, file: Path, shown, line, path, name, scope) -> NodeSpec | None:
        given_loc = body.pop("params", Located({}, line))
        params = self.check_params("include", NODE_TYPES["include"], body, {}, shown, line, path)
        if params is None:
            return None
        target = (file.parent / params.file).resolve()
        target_shown = str(Path(shown).parent / params.file)
        if target in scope["stack"]:
            chain = " -> ".join([*(p.name for p in scope["stack"]), target.name])
            self.error(shown, line, path, f"include cycle: {chain}")
            return None
        if not target.is_file():
            self.error(shown, body["file"].line, path, f"included file {params.file!r} not found")
            return None
        if not given_loc.is_mapping:
            self.error(shown, given_loc.line, path, "params of include must be a mapping")
            return None
        try:
            document = read_located(target, target_shown)
        except TreeValidationError as error:
            self.errors.extend(error.errors)
            return None
        top = self.top_level(document, target_shown, path)
        if top is None:
            return None
        declared = top.get("params", Located({}, 0))
        if not declared.is_mapping:
            self.error(target_shown, declared.line, path, "params must map names to defaults (null: required)")
            return None
        env = {}
        count = len(self.errors)
        for key, loc in given_loc.value.items():
            if key not in declared.value:
                known = ", ".join(declared.value) or "none"
                self.error(shown, loc.line, path, f"{params.file} has no param {key!r} (declared: {known})")
            else:
                env[key] = loc.plain()
        for key, loc in declared.value.items():
            if key not in env:
                if loc.value is None:
                    self.error(shown, line, path, f"{params.file} needs param {key!r}")
                else:
                    env[key] = loc.plain()
        if len(self.errors) > count:
            return None
        defaults = self.defaults(top.get("defaults"), target_shown, scope["defaults"])
        if "root" not in top:
            self.error(target_shown, document.line, path, "no root node")
            return None
        child_scope = {"env": env, "defaults": defaults, "stack": [*scope["stack"], target]}
        root = self.node(top["root"], target, target_shown, f"{path}({params.file})", child_scope)
        if root is not None and name:
            root.name = name
        return root

    def track(self, body, shown, line, path, name, scope) -> NodeSpec | None:
        servo_loc = body.pop("servo", Located({}, line))
        params = self.check_params("track", TrackParams, body, {}, shown, line, path)
        if not servo_loc.is_mapping:
            self.error(shown, servo_loc.line, path, "servo of track must be a mapping of servo parameters")
            return None
        servo_defaults = scope["defaults"].get("servo", {})
        servo_values = self.check_params(
            "track servo", ServoParams, servo_loc.value, servo_defaults, shown, servo_loc.line, path, skip=("frame",)
        )
        if params is None or servo_values is None or self.demo is None:
            return None
        probe = ServoParams(frame=params.start, **servo_values)
        for key, message in semantic_problems("servo", probe, self.demo):
            if key != "frame":
                self.error(shown, servo_loc.value.get(key, servo_loc).line, path, message)
        children = []
        for index, (kind, leaf_params) in enumerate(expand_track(self.demo, params, servo_values)):
            children.append(
                NodeSpec(kind, default_name(kind, leaf_params), leaf_params, [], shown, line, f"{path}[{index}]/{kind}")
            )
        stop = params.stop if params.stop is not None else len(self.demo) - 1
        return NodeSpec(
            "sequence", name or f"track {params.start}..{stop}", COMPOSITES["sequence"](), children, shown, line, path
        )

    # -- files --------------------------------------------------------------------------------

    def top_level(self, document: Located, shown: str, path: str) -> dict[str, Located] | None:
        if not document.is_mapping:
            self.error(shown, document.line, path, "a tree file is a mapping with fcbt_tree, demo and root")
            return None
        top = document.value
        for key, loc in top.items():
            if key not in TOP_LEVEL_KEYS:
                self.error(shown, loc.line, path, f"unknown top-level key {key!r}{_suggest(key, TOP_LEVEL_KEYS)}")
        version = top.get("fcbt_tree")
        if version is None:
            self.error(shown, document.line, path, f"missing 'fcbt_tree: {SCHEMA_VERSION}' (the schema version)")
        elif version.value != SCHEMA_VERSION:
            self.error(
                shown, version.line, path, f"fcbt_tree {version.value!r}: this fcbt reads version {SCHEMA_VERSION}"
            )
        return top

    def defaults(self, loc: Located | None, shown: str, inherited: dict) -> dict:
        merged = {kind: dict(values) for kind, values in inherited.items()}
        if loc is None:
            return merged
        if not loc.is_mapping:
            self.error(shown, loc.line, "defaults", "defaults must map leaf types to parameters")
            return merged
        for kind, values in loc.value.items():
            if kind not in LEAF_PARAMS:
                self.error(
                    shown,
                    values.line,
                    "defaults",
                    f"defaults for unknown leaf type {kind!r}{_suggest(kind, LEAF_PARAMS)}",
                )
            elif not values.is_mapping:
                self.error(shown, values.line, "defaults", f"defaults for {kind} must be a mapping")
            else:
                fields = fields_of(LEAF_PARAMS[kind])
                for key, value in values.value.items():
                    if key not in fields:
                        self.error(
                            shown,
                            value.line,
                            "defaults",
                            f"unknown parameter {key!r} for {kind}{_suggest(key, fields)}",
                        )
                    elif not coerce(value.plain(), fields[key][0])[0]:
                        self.error(
                            shown,
                            value.line,
                            "defaults",
                            f"{key} must be {describe_type(fields[key][0])}, got {value.plain()!r}",
                        )
                    else:
                        merged.setdefault(kind, {})[key] = value
        return merged

    def load_demo(self, loc: Located | None, file: Path, shown: str) -> None:
        if loc is None:
            self.error(shown, 1, "demo", "missing 'demo: {dataset: PATH, episode: N}'")
            return
        if not loc.is_mapping or not isinstance(loc.value.get("dataset", Located(None, 0)).value, str):
            self.error(shown, loc.line, "demo", "demo needs 'dataset' (a path relative to this file)")
            return
        unknown = [k for k in loc.value if k not in ("dataset", "episode")]
        for key in unknown:
            self.error(shown, loc.value[key].line, "demo", f"unknown demo key {key!r}")
        episode_loc = loc.value.get("episode", Located(0, loc.line))
        episode = episode_loc.value
        if not isinstance(episode, int) or isinstance(episode, bool) or episode < 0:
            self.error(shown, episode_loc.line, "demo", f"episode must be a non-negative integer, got {episode!r}")
            return
        dataset_loc = loc.value["dataset"]
        dataset = file.parent / dataset_loc.value
        if not dataset.exists():
            self.error(shown, dataset_loc.line, "demo", f"dataset {dataset_loc.value!r} not found")
            return
        try:
            info, frames = _load_demo_cached(str(dataset), episode, _modified(dataset))
        except DemoDatasetError as error:
            self.error(shown, dataset_loc.line, "demo", str(error))
            return
        self.demo = Demo(info, frames, str(dataset.resolve()), episode)


def _modified(dataset: Path) -> float:
    info = dataset / "meta" / "info.json"
    return info.stat().st_mtime if info.is_file() else 0.0


@functools.lru_cache(maxsize=8)
def _load_demo_cached(dataset: str, episode: int, modified: float):
    """``load_demo``, once per dataset version (validating many trees over one demo reads it once)."""
    return load_demo(dataset, episode)


def expand_track(demo: Demo, params: TrackParams, servo_values: dict) -> list[tuple[str, object]]:
    """The leaves of a ``track`` macro, as (type, parameters)."""
    from fcbt.behaviours.gripper import GripperParams, WaitForCloseParams
    from fcbt.behaviours.motion import ReplayParams

    stop = params.stop if params.stop is not None else len(demo) - 1
    frames = demo.frames
    slow = None if params.slow_mm is None else params.slow_mm * 1e-3
    chosen = {
        k for k in keyframes(frames, every_n=params.every, slow_speed_m_per_frame=slow) if params.start <= k <= stop
    }
    changes = {part.start for part in segments(frames)[1:] if params.start < part.start <= stop}
    points = sorted(chosen | changes | {params.start, stop})
    leaves: list[tuple[str, object]] = [("servo", ServoParams(frame=points[0], **servo_values))]
    for previous, current in zip(points[:-1], points[1:], strict=True):
        if params.between == "replay":
            leaves.append(("replay", ReplayParams(start=previous, stop=current)))
        else:
            leaves.append(("servo", ServoParams(frame=current, **servo_values)))
        if current in changes:
            leaves.append(("gripper", GripperParams(command="demo", frame=current)))
            leaves.append(("wait_for_close", WaitForCloseParams()))
    return leaves


def _unmeasured_placements(root: NodeSpec) -> list[TreeError]:
    """Replays ``relative_to`` a key that no ``measure`` leaf of the tree keeps a placement under."""
    keys = {node.params.key for node in root.walk() if node.kind == "measure"}
    return [
        TreeError(
            node.file,
            node.line,
            node.path,
            f"no measure leaf keeps a placement under {node.params.relative_to!r}"
            f" (measured: {', '.join(sorted(keys)) or 'none'})",
        )
        for node in root.walk()
        if node.kind == "replay" and node.params.relative_to and node.params.relative_to not in keys
    ]


def load_tree(path: str | Path) -> TaskTree:
    """Read and validate a tree file (and what it includes); ``TreeValidationError`` lists every problem."""
    path = Path(path)
    shown = str(path)
    loader = _Loader()
    document = read_located(path, shown)
    top = loader.top_level(document, shown, "")
    if top is None:
        raise TreeValidationError(loader.errors)
    loader.load_demo(top.get("demo"), path, shown)
    defaults = loader.defaults(top.get("defaults"), shown, {})
    if "world" in top and top["world"].value not in TASKS:
        world = top["world"]
        loader.error(shown, world.line, "world", f"unknown world {world.value!r}; worlds: {', '.join(TASKS)}")
    if "params" in top:
        loader.error(shown, top["params"].line, "", "params are for files that are included; this one has a demo")
    if "root" not in top:
        loader.error(shown, document.line, "", "no root node")
        raise TreeValidationError(loader.errors)
    scope = {"env": {}, "defaults": defaults, "stack": [path.resolve()]}
    root = loader.node(top["root"], path, shown, "root", scope)
    if root is not None:
        loader.errors.extend(_unmeasured_placements(root))
    if loader.errors or root is None:
        raise TreeValidationError(loader.errors or [TreeError(shown, 0, "root", "the tree did not validate")])
    name = top.get("name", Located(path.stem, 0)).value
    description = top.get("description", Located("", 0)).value
    world = top["world"].value if "world" in top else None
    return TaskTree(path, str(name), str(description), loader.demo, root, world)


def build(spec: NodeSpec, context: TaskContext) -> py_trees.behaviour.Behaviour:
    """The py_trees behaviour of a validated node (and its children)."""
    children = [build(child, context) for child in spec.children]
    kind, params = spec.kind, spec.params
    if kind in LEAVES:
        return LEAVES[kind][0](spec.name, context, params)
    if kind == "sequence":
        return py_trees.composites.Sequence(spec.name, memory=params.memory, children=children)
    if kind == "selector":
        return py_trees.composites.Selector(spec.name, memory=params.memory, children=children)
    if kind == "parallel":
        policy = (
            py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=params.synchronise)
            if params.policy == "all"
            else py_trees.common.ParallelPolicy.SuccessOnOne()
        )
        return py_trees.composites.Parallel(spec.name, policy=policy, children=children)
    (child,) = children
    if kind == "retry":
        return py_trees.decorators.Retry(spec.name, child, num_failures=params.attempts)
    if kind == "repeat":
        return py_trees.decorators.Repeat(spec.name, child, num_success=params.times)
    if kind == "timeout":
        if params.ticks is not None:
            return TickTimeout(spec.name, child, params.ticks)
        return py_trees.decorators.Timeout(spec.name, child, duration=params.seconds)
    decorator = {
        "inverter": py_trees.decorators.Inverter,
        "failure_is_success": py_trees.decorators.FailureIsSuccess,
        "success_is_failure": py_trees.decorators.SuccessIsFailure,
        "running_is_failure": py_trees.decorators.RunningIsFailure,
    }[kind]
    return decorator(name=spec.name, child=child)
