"""The node types of fcbt's YAML trees, their parameters, how parameters are checked, and the JSON Schema.

Every node is a one-key mapping ``{type: body}``. Leaves and decorators take a mapping of parameters
(decorators also ``child``), composites a mapping with ``children`` (or just the list of children).
Any node may carry ``name``.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass
from typing import Literal

from fcbt.behaviours import LEAVES
from fcbt.behaviours.context import Demo
from fcbt.behaviours.servo import AXES

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class SequenceParams:
    """``sequence``: tick children in order; FAILURE at the first failure, SUCCESS when all succeed.
    memory: true (default) resumes at the running child; false re-ticks from the first child every tick."""

    memory: bool = True


@dataclass(frozen=True)
class SelectorParams:
    """``selector``: the first child that does not fail decides (a fallback).
    memory: true (default) resumes at the running child; false re-checks higher-priority children every tick."""

    memory: bool = True


@dataclass(frozen=True)
class ParallelParams:
    """``parallel``: tick all children every tick. policy: ``all`` succeeds when all succeed, ``one``
    when one does. synchronise: a child that succeeded is not ticked again."""

    policy: Literal["all", "one"] = "all"
    synchronise: bool = True


@dataclass(frozen=True)
class RetryParams:
    """``retry``: run the child again after a failure, up to ``attempts`` runs in all."""

    attempts: int


@dataclass(frozen=True)
class RepeatParams:
    """``repeat``: run the child until it has succeeded ``times`` times (FAILURE on a failure)."""

    times: int


@dataclass(frozen=True)
class TimeoutParams:
    """``timeout``: FAILURE if the child is still running after ``ticks`` ticks (or ``seconds`` of wall time)."""

    ticks: int | None = None
    seconds: float | None = None


@dataclass(frozen=True)
class NoParams:
    """A decorator without parameters."""


@dataclass(frozen=True)
class TrackParams:
    """``track`` (macro): servo along the demo from ``start`` to ``stop`` (default: the last frame) over
    keyframes (every ``every`` frames, the frames at gripper changes and where the demonstrator moved
    less than ``slow_mm`` per frame; null: none), with a gripper copy and a wait at every gripper change.
    between: ``replay`` (default) servos to the first keyframe and replays the demo's motion between the
    others; ``servo`` servos to every keyframe. servo: parameters for the servo leaves (not ``frame``)."""

    start: int = 0
    stop: int | None = None
    every: int = 10
    slow_mm: float | None = 0.5
    between: Literal["replay", "servo"] = "replay"
    servo: dict | None = None


@dataclass(frozen=True)
class IncludeParams:
    """``include``: the tree of another file (``file``, relative to this one), with ``params`` for the
    ``${name}`` placeholders that file declares."""

    file: str
    params: dict | None = None


COMPOSITES = {"sequence": SequenceParams, "selector": SelectorParams, "parallel": ParallelParams}
DECORATORS = {
    "retry": RetryParams,
    "repeat": RepeatParams,
    "timeout": TimeoutParams,
    "inverter": NoParams,
    "failure_is_success": NoParams,
    "success_is_failure": NoParams,
    "running_is_failure": NoParams,
}
MACROS = {"track": TrackParams, "include": IncludeParams}
LEAF_PARAMS = {kind: params for kind, (_, params) in LEAVES.items()}
NODE_TYPES = {**LEAF_PARAMS, **COMPOSITES, **DECORATORS, **MACROS}


def _type_name(hint) -> str:
    origin = typing.get_origin(hint)
    if origin is Literal:
        return " or ".join(repr(v) for v in typing.get_args(hint))
    if origin in (types.UnionType, typing.Union):
        return " or ".join(_type_name(a) for a in typing.get_args(hint) if a is not type(None)) + " or null"
    if origin is tuple:
        element = typing.get_args(hint)[0]
        return "a list of " + {str: "strings", float: "numbers", int: "integers"}.get(element, _type_name(element))
    return {int: "an integer", float: "a number", bool: "true or false", str: "a string", dict: "a mapping"}.get(
        hint, str(hint)
    )


def coerce(value: object, hint) -> tuple[bool, object]:
    """``(True, value)`` converted to the hinted type (int -> float, list -> tuple), or ``(False, None)``."""
    origin = typing.get_origin(hint)
    if origin is Literal:
        return (value in typing.get_args(hint), value)
    if origin in (types.UnionType, typing.Union):
        if value is None:
            return (type(None) in typing.get_args(hint), None)
        for option in typing.get_args(hint):
            if option is not type(None):
                ok, converted = coerce(value, option)
                if ok:
                    return True, converted
        return False, None
    if origin is tuple:
        if not isinstance(value, list):
            return False, None
        element = typing.get_args(hint)[0]
        converted = [coerce(item, element) for item in value]
        return (all(ok for ok, _ in converted), tuple(item for _, item in converted))
    if hint is bool:
        return isinstance(value, bool), value
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool), value
    if hint is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return ok, float(value) if ok else None
    if hint is str:
        return isinstance(value, str), value
    if hint is dict:
        return isinstance(value, dict), value
    return False, None


def fields_of(params_type: type) -> dict[str, tuple[object, bool]]:
    """Field name -> (type hint, required) of a parameter dataclass."""
    hints = typing.get_type_hints(params_type)
    return {
        f.name: (hints[f.name], f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
        for f in dataclasses.fields(params_type)
    }


def describe_type(hint) -> str:
    return _type_name(hint)


def frame_problem(frame: int | None, demo: Demo, what: str = "frame") -> str | None:
    """The message for a frame index outside the demo, or None."""
    if frame is not None and not 0 <= frame < len(demo):
        return f"{what} {frame} outside demo (0..{len(demo) - 1})"
    return None


def object_problem(name: str, demo: Demo) -> str | None:
    if name and name not in demo.info.object_names:
        return f"object {name!r} is not in the demo's masks (objects: {', '.join(demo.info.object_names) or 'none'})"
    return None


def axes_problem(axes: tuple[str, ...]) -> str | None:
    if not axes or any(axis not in AXES for axis in axes):
        return f"axes must be a non-empty list of {', '.join(AXES)}; got {list(axes)}"
    return None


def min_ncc_problem(min_ncc: float | None) -> str | None:
    if min_ncc is not None and not -1.0 <= min_ncc <= 1.0:
        return f"min_ncc must be in [-1, 1] or null, got {min_ncc}"
    return None


def semantic_problems(kind: str, params: object, demo: Demo) -> list[tuple[str, str]]:
    """(parameter, message) for values of the right type that are still wrong for this node and demo."""
    p = params
    problems: list[tuple[str, str | None]] = []

    def positive(*names: str) -> None:
        for name in names:
            value = getattr(p, name)
            if value is not None and value <= 0:
                problems.append((name, f"{name} must be positive, got {value}"))

    if kind == "servo":
        problems.append(("frame", frame_problem(p.frame, demo)))
        problems.append(("object", object_problem(p.object, demo)))
        if not 0 < p.gain <= 1:
            problems.append(("gain", f"gain must be in (0, 1], got {p.gain}"))
        positive("threshold_mm", "threshold_deg", "max_step_mm", "max_step_deg", "max_steps", "lost_ticks")
        problems.append(("axes", axes_problem(p.axes)))
        problems.append(("min_ncc", min_ncc_problem(p.min_ncc)))
        positive("max_chroma_shift")
        if (
            p.object
            and frame_problem(p.frame, demo) is None
            and object_problem(p.object, demo) is None
            and not (demo.frames[p.frame].mask == demo.object_id(p.object)).any()
        ):
            problems.append(("object", f"object {p.object!r} is not visible in demo frame {p.frame}"))
    elif kind == "measure":
        problems.append(("frame", frame_problem(p.frame, demo)))
        problems.append(("object", object_problem(p.object, demo)))
        problems.append(("min_ncc", min_ncc_problem(p.min_ncc)))
        positive("attempts", "max_chroma_shift")
        if not p.key:
            problems.append(("key", "measure needs a key to keep the placement under"))
    elif kind == "gripper":
        if p.command in ("demo", "demo_width") and p.frame is None:
            problems.append(("frame", f"command {p.command!r} needs the frame whose gripper state is copied"))
        problems.append(("frame", frame_problem(p.frame, demo)))
    elif kind == "wait_for_close":
        problems.append(("frame", frame_problem(p.frame, demo)))
        positive("tolerance_mm", "settle_ticks", "settle_mm", "timeout_ticks")
    elif kind == "wait":
        if (p.ticks is None) == (p.seconds is None):
            problems.append(("ticks", "wait needs exactly one of ticks and seconds"))
        positive("ticks", "seconds")
    elif kind == "focus":
        problems.append(("object", object_problem(p.object, demo)))
    elif kind == "replay":
        if p.relative_to and p.reference != "base":
            problems.append(("relative_to", "relative_to needs reference: base"))
        problems.append(("axes", axes_problem(p.axes)))
        problems.append(("start", frame_problem(p.start, demo, "start frame")))
        problems.append(("stop", frame_problem(p.stop, demo, "stop frame")))
        positive("max_step_mm", "max_step_deg", "tolerance_mm", "tolerance_deg", "max_steps")
    elif kind == "move":
        problems.append(("axes", axes_problem(p.axes)))
        for name in ("translation_mm", "rotation_deg"):
            if len(getattr(p, name)) != 3:
                problems.append((name, f"{name} needs 3 values, got {len(getattr(p, name))}"))
        positive("max_step_mm", "max_step_deg", "tolerance_mm", "tolerance_deg", "max_steps")
    elif kind in ("retry",):
        positive("attempts")
    elif kind == "repeat":
        positive("times")
    elif kind == "timeout":
        if (p.ticks is None) == (p.seconds is None):
            problems.append(("ticks", "timeout needs exactly one of ticks and seconds"))
        positive("ticks", "seconds")
    elif kind == "track":
        problems.append(("start", frame_problem(p.start, demo, "start frame")))
        problems.append(("stop", frame_problem(p.stop, demo, "stop frame")))
        if p.stop is not None and p.stop <= p.start:
            problems.append(("stop", f"stop frame {p.stop} is not after start frame {p.start}"))
        positive("every", "slow_mm")
    return [(name, message) for name, message in problems if message]


def _json_type(hint) -> dict:
    origin = typing.get_origin(hint)
    if origin is Literal:
        return {"enum": list(typing.get_args(hint))}
    if origin in (types.UnionType, typing.Union):
        return {"anyOf": [_json_type(a) if a is not type(None) else {"type": "null"} for a in typing.get_args(hint)]}
    if origin is tuple:
        return {"type": "array", "items": _json_type(typing.get_args(hint)[0])}
    return {"type": {int: "integer", float: "number", bool: "boolean", str: "string", dict: "object"}[hint]}


def json_schema() -> dict:
    """The JSON Schema of fcbt tree files, for editors."""
    node_ref = {"$ref": "#/$defs/node"}
    definitions: dict[str, dict] = {}
    for kind, params_type in NODE_TYPES.items():
        properties = {"name": {"type": "string"}}
        required = []
        for name, (hint, is_required) in fields_of(params_type).items():
            properties[name] = _json_type(hint)
            if is_required:
                required.append(name)
        if kind in COMPOSITES:
            properties["children"] = {"type": "array", "items": node_ref}
            required.append("children")
        elif kind in DECORATORS:
            properties["child"] = node_ref
            required.append("child")
        body_object = {
            "type": "object",
            "description": (params_type.__doc__ or "").strip(),
            "properties": properties,
            "required": required,
            "additionalProperties": False,
        }
        body = {"anyOf": [{"type": "array", "items": node_ref}, body_object]} if kind in COMPOSITES else body_object
        definitions[kind] = {
            "type": "object",
            "properties": {kind: body},
            "required": [kind],
            "additionalProperties": False,
        }
    definitions["node"] = {"oneOf": [{"$ref": f"#/$defs/{kind}"} for kind in NODE_TYPES]}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "fcbt task tree",
        "type": "object",
        "properties": {
            "fcbt_tree": {"const": SCHEMA_VERSION},
            "name": {"type": "string"},
            "description": {"type": "string"},
            "demo": {
                "type": "object",
                "properties": {"dataset": {"type": "string"}, "episode": {"type": "integer", "minimum": 0}},
                "required": ["dataset"],
                "additionalProperties": False,
            },
            "params": {"type": "object"},
            "defaults": {"type": "object", "properties": {k: {"type": "object"} for k in LEAF_PARAMS}},
            "root": node_ref,
        },
        "required": ["fcbt_tree", "root"],
        "additionalProperties": False,
        "$defs": definitions,
    }
