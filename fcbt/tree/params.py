"""Node parameters: declared once on a frozen dataclass, read from YAML, checked, and described as JSON Schema.

A parameter is a dataclass field made with ``param``: its type hint, its default, its doc and its
range live there and nowhere else. From those the loader coerces YAML values (int -> float,
list -> tuple), checks ranges, and reports with the same messages that the JSON Schema and the leaf
reference are generated from. Every number must be finite (NaN and infinity are refused for every
number parameter, in lists too) and no number is true or false. Checks that need the demo or several
parameters at once are a method ``problems(self, demo) -> Iterable[(parameter, message or None)]`` on
the dataclass; a shared parameter group (a base dataclass) checks its own fields in its ``problems``,
and a subclass adds its own with ``yield from super().problems(demo)``. Checks between parameters
that need no demo are declared as ``RULES`` on the dataclass (``ExactlyOne``, ``Implies``), so that
the JSON Schema says them too.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

MISSING = dataclasses.MISSING


@dataclass(frozen=True)
class Range:
    """A numeric range for a parameter (bounds None: open-ended); ``positive`` is ``Range(0, open low)``."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return not (self.high is not None and (value >= self.high if self.high_open else value > self.high))

    def message(self, name: str, value: object, nullable: bool) -> str:
        if self == POSITIVE:
            return f"{name} must be positive, got {value}"
        low = "(" if self.low_open else "["
        high = ")" if self.high_open else "]"
        text = f"{low}{_number(self.low, '-inf')}, {_number(self.high, 'inf')}{high}"
        return f"{name} must be in {text}{' or null' if nullable else ''}, got {value}"

    def schema(self) -> dict:
        bounds: dict[str, float] = {}
        if self.low is not None:
            bounds["exclusiveMinimum" if self.low_open else "minimum"] = self.low
        if self.high is not None:
            bounds["exclusiveMaximum" if self.high_open else "maximum"] = self.high
        return bounds


def _number(value: float | None, unbounded: str) -> str:
    if value is None:
        return unbounded
    return f"{value:g}" if isinstance(value, float) else str(value)


POSITIVE = Range(low=0, low_open=True)


@dataclass(frozen=True)
class Items:
    """Constraints on a list parameter: each item one of ``choices`` (if given), a fixed ``length`` or a minimum."""

    choices: tuple[str, ...] = ()
    length: int | None = None
    min_length: int = 0

    def problem(self, name: str, value: tuple) -> str | None:
        if self.choices and (len(value) < max(self.min_length, 1) or any(v not in self.choices for v in value)):
            return f"{name} must be a non-empty list of {', '.join(self.choices)}; got {list(value)}"
        if self.length is not None and len(value) != self.length:
            return f"{name} needs {self.length} values, got {len(value)}"
        return None

    def schema(self) -> dict:
        schema: dict[str, Any] = {}
        if self.choices:
            schema["items"] = {"enum": list(self.choices)}
            schema["minItems"] = max(self.min_length, 1)
        if self.length is not None:
            schema["minItems"] = schema["maxItems"] = self.length
        return schema


@dataclass(frozen=True)
class ParamsOf:
    """A mapping parameter that holds parameters of another node type (less ``leave_out``)."""

    node_type: str
    leave_out: tuple[str, ...] = ()


def param(
    default: Any = MISSING,
    *,
    doc: str,
    range: Range | None = None,  # noqa: A002  (the word users read in the reference)
    items: Items | None = None,
    non_empty: bool = False,
    params_of: ParamsOf | None = None,
) -> Any:
    """A parameter field: its default (none: required), its doc, a numeric ``range``, list ``items``
    constraints, ``non_empty`` for a string that must be given (a required string is never empty), or
    ``params_of`` for a mapping of another node type's parameters."""
    metadata = {"doc": doc, "range": range, "items": items, "non_empty": non_empty, "params_of": params_of}
    if isinstance(default, (list, dict)):
        raise TypeError("a parameter default must be immutable (use a tuple)")
    return dataclasses.field(default=default, metadata=metadata)


@dataclass(frozen=True)
class Field:
    """One parameter as the loader, schema and reference see it."""

    name: str
    hint: Any
    required: bool
    default: Any
    doc: str
    range: Range | None
    items: Items | None
    non_empty: bool
    params_of: ParamsOf | None = None

    @property
    def nullable(self) -> bool:
        return typing.get_origin(self.hint) in (types.UnionType, typing.Union) and type(None) in typing.get_args(
            self.hint
        )


def fields_of(params_type: type) -> dict[str, Field]:
    """The parameters of a parameters dataclass, by name, in declaration order."""
    hints = typing.get_type_hints(params_type)
    result = {}
    for f in dataclasses.fields(params_type):
        required = f.default is MISSING and f.default_factory is MISSING
        default = None if required else (f.default if f.default is not MISSING else f.default_factory())
        meta = f.metadata
        result[f.name] = Field(
            f.name,
            hints[f.name],
            required,
            default,
            meta.get("doc", ""),
            meta.get("range"),
            meta.get("items"),
            meta.get("non_empty", False) or (required and hints[f.name] is str),
            meta.get("params_of"),
        )
    return result


def describe_type(hint: Any) -> str:
    """A type hint in words, as error messages say it."""
    origin = typing.get_origin(hint)
    if origin is Literal:
        return " or ".join(repr(v) for v in typing.get_args(hint))
    if origin in (types.UnionType, typing.Union):
        return " or ".join(describe_type(a) for a in typing.get_args(hint) if a is not type(None)) + " or null"
    if origin is tuple:
        element = typing.get_args(hint)[0]
        return "a list of " + {str: "strings", float: "numbers", int: "integers"}.get(element, describe_type(element))
    return {int: "an integer", float: "a number", bool: "true or false", str: "a string", dict: "a mapping"}.get(
        hint, str(hint)
    )


def coerce(value: object, hint: Any) -> tuple[bool, object]:
    """``(True, value)`` converted to the hinted type (int -> float, list -> tuple), or ``(False, None)``."""
    origin = typing.get_origin(hint)
    if origin is Literal:
        return (any(type(value) is type(v) and value == v for v in typing.get_args(hint)), value)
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
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return False, None
        try:
            return True, float(value)
        except OverflowError:
            return True, math.inf if value > 0 else -math.inf
    if hint is str:
        return isinstance(value, str), value
    if hint is dict:
        return isinstance(value, dict), value
    return False, None


def shown(value: object, limit: int = 80) -> str:
    """A YAML value as messages show it: strings quoted, true, false and null as YAML writes them,
    anything longer than ``limit`` characters cut short."""
    text = _shown(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _shown(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key!r}: {_shown(item)}" for key, item in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_shown(item) for item in value) + "]"
    if isinstance(value, int) and value.bit_length() > 256:
        if value.bit_length() > 10_000:  # Python refuses to write such an integer out
            return "an integer of over 3000 digits"
        return f"{str(value)[:20]}... ({len(str(value))} digits)"
    return repr(value)


def _finite(value: object) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    return not isinstance(value, tuple) or all(_finite(item) for item in value)


def read_value(name: str, hint: Any, value: object) -> tuple[bool, object, str]:
    """``(True, converted, "")`` for a YAML value of the hinted type (see ``coerce``) whose numbers are
    finite, else ``(False, None, message)``."""
    ok, converted = coerce(value, hint)
    if not ok:
        return False, None, f"{name} must be {describe_type(hint)}, got {shown(value)}"
    if not _finite(converted):
        return False, None, f"{name} must be {_finite_kind(converted)}, got {shown(value)}"
    return True, converted, ""


def _finite_kind(value: object) -> str:
    return "a list of finite numbers" if isinstance(value, tuple) else "a finite number"


def value_problem(field: Field, value: object) -> str | None:
    """The message for a converted value outside what its field declares (finite, range, items, not
    empty), or None."""
    if value is None:
        return None
    if not _finite(value):
        return f"{field.name} must be {_finite_kind(value)}, got {shown(value)}"
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if field.range is not None and numeric and not field.range.contains(value):
        return field.range.message(field.name, value, field.nullable)
    if field.items is not None and isinstance(value, tuple):
        return field.items.problem(field.name, value)
    if field.non_empty and value == "":
        return f"{field.name} must not be empty"
    return None


def given_problems(params_type: type, values: Mapping[str, object]) -> list[tuple[str, str]]:
    """(parameter, message) for the converted ``values`` (some of ``params_type``'s parameters) outside
    what their fields declare."""
    fields = fields_of(params_type)
    found = ((name, value_problem(fields[name], value)) for name, value in values.items())
    return [(name, message) for name, message in found if message]


def declared_problems(params: object) -> list[tuple[str, str]]:
    """(parameter, message) for values outside the ranges and constraints their fields declare."""
    return given_problems(type(params), {name: getattr(params, name) for name in fields_of(type(params))})


def _given(value: object) -> bool:
    return value is not None and value != ""


@dataclass(frozen=True)
class When:
    """A condition on one parameter: its value is one of ``values``, or (no values) it is given (not null
    or empty)."""

    name: str
    values: tuple = ()

    def holds(self, params: object) -> bool:
        value = getattr(params, self.name)
        return value in self.values if self.values else _given(value)

    def describe(self) -> str:
        if not self.values:
            return f"``{self.name}`` is given"
        return f"``{self.name}`` is {' or '.join(str(v) for v in self.values)}"

    def schema(self, params_type: type) -> dict:
        """The JSON Schema of a body for which the condition holds (the parameter's default counts)."""
        value = {"enum": list(self.values)} if self.values else {"not": {"enum": [None, ""]}}
        schema: dict[str, Any] = {"properties": {self.name: value}}
        field = fields_of(params_type)[self.name]
        default_holds = not field.required and (field.default in self.values if self.values else _given(field.default))
        if not default_holds:
            schema["required"] = [self.name]
        return schema


@dataclass(frozen=True)
class ExactlyOne:
    """Exactly one of two alternative parameters is given (not null); ``message`` is the problem otherwise."""

    first: str
    second: str
    message: str

    def problem(self, params: object) -> tuple[str, str] | None:
        if _given(getattr(params, self.first)) == _given(getattr(params, self.second)):
            return self.first, self.message
        return None

    def describe(self) -> str:
        return f"exactly one of ``{self.first}`` and ``{self.second}`` is given"

    def schema(self, params_type: type) -> dict:
        return {"oneOf": [When(self.first).schema(params_type), When(self.second).schema(params_type)]}


@dataclass(frozen=True)
class Implies:
    """When ``condition`` holds, ``then`` must; otherwise ``message`` (formatted with the parameters'
    values) is the problem of parameter ``at``."""

    condition: When
    then: When
    at: str
    message: str

    def problem(self, params: object) -> tuple[str, str] | None:
        if self.condition.holds(params) and not self.then.holds(params):
            values = {name: getattr(params, name) for name in fields_of(type(params))}
            return self.at, self.message.format(**values)
        return None

    def describe(self) -> str:
        return f"when {self.condition.describe()}, {self.then.describe()}"

    def schema(self, params_type: type) -> dict:
        return {"if": self.condition.schema(params_type), "then": self.then.schema(params_type)}


def rules_of(params_type: type) -> tuple[ExactlyOne | Implies, ...]:
    """The checks between parameters a parameters dataclass declares (its ``RULES``)."""
    return tuple(getattr(params_type, "RULES", ()))


def problems_of(params: object, demo: object | None) -> list[tuple[str, str]]:
    """Every problem of a parameters object: its declared constraints and rules, then its own
    ``problems(demo)`` (only with a demo: those checks read it) for the parameters whose declared
    constraints hold (one message for a value outside them)."""
    found = declared_problems(params)
    outside = {name for name, _ in found}
    found.extend(problem for rule in rules_of(type(params)) if (problem := rule.problem(params)) is not None)
    check = getattr(params, "problems", None)
    if check is not None and demo is not None:
        found.extend((name, message) for name, message in check(demo) if message and name not in outside)
    return found


def json_type(hint: Any) -> dict:
    """The JSON Schema of a type hint."""
    origin = typing.get_origin(hint)
    if origin is Literal:
        return {"enum": list(typing.get_args(hint))}
    if origin in (types.UnionType, typing.Union):
        return {"anyOf": [json_type(a) if a is not type(None) else {"type": "null"} for a in typing.get_args(hint)]}
    if origin is tuple:
        return {"type": "array", "items": json_type(typing.get_args(hint)[0])}
    return {"type": {int: "integer", float: "number", bool: "boolean", str: "string", dict: "object"}[hint]}


def field_schema(field: Field) -> dict:
    """The JSON Schema of one parameter: its type with its range, constraints, default and doc."""
    schema = json_type(field.hint)
    constraints: dict[str, Any] = {}
    if field.range is not None:
        constraints.update(field.range.schema())
    if field.items is not None:
        constraints.update(field.items.schema())
    if field.non_empty:
        constraints["minLength"] = 1
    if constraints:
        if "anyOf" in schema:
            schema = {
                "anyOf": [
                    {**option, **constraints} if option != {"type": "null"} else option for option in schema["anyOf"]
                ]
            }
        elif "items" in constraints and "items" in schema:
            schema = {**schema, **constraints}
        else:
            schema.update(constraints)
    if not field.required:
        schema["default"] = list(field.default) if isinstance(field.default, tuple) else field.default
    if field.doc:
        schema["description"] = field.doc
    return schema


def check_frame(frame: int | None, demo: Any, what: str = "frame") -> str | None:
    """The message for a frame index outside the demo, or None."""
    if frame is not None and not 0 <= frame < len(demo):
        return f"{what} {frame} outside demo (0..{len(demo) - 1})"
    return None


def check_object(name: str, demo: Any) -> str | None:
    """The message for an object name the demo's masks do not have, or None."""
    if name and name not in demo.info.object_names:
        return f"object {name!r} is not in the demo's masks (objects: {', '.join(demo.info.object_names) or 'none'})"
    return None
