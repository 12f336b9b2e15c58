"""The mask editor's requests as data: a POST body read as one JSON object of known, typed and range-checked
fields, or refused with the HTTP status and a message that names the field at fault."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from http import HTTPStatus

from fcbt.errors import FcbtError


class RequestError(FcbtError):
    """A request the editor refuses: its HTTP ``status`` (a 4xx) and a message saying what is wrong."""

    def __init__(self, status: HTTPStatus, message: str) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class EditLimits:
    """What one request may ask: a body of at most ``body_bytes`` nested at most ``depth`` deep, a stroke of
    at most ``stroke_points`` points, a brush radius within ``radius_px``, a name of at most ``name_chars``."""

    body_bytes: int = 256 * 1024
    depth: int = 8
    stroke_points: int = 2000
    radius_px: tuple[float, float] = (0.5, 64.0)
    name_chars: int = 64


# Each edit's fields (besides "edit") and their kinds: "int" a whole number, "name" a string, "points" a stroke.
EDIT_FIELDS: dict[str, dict[str, str]] = {
    "keep": {"frame": "int", "x": "int", "y": "int"},
    "drop": {"frame": "int", "x": "int", "y": "int"},
    "merge": {"frame": "int", "x": "int", "y": "int", "into": "int"},
    "rename": {"object": "int", "name": "name"},
    "add": {"name": "name"},
    "paint": {"frame": "int", "points": "points", "radius": "number", "object": "int"},
    "undo": {},
    "redo": {},
}
OPTIONAL = {("add", "name"), ("paint", "radius")}
WHOLE_NUMBER_LIMIT = 1 << 31  # far beyond any frame, pixel or object id; the editor checks the real range


def _refuse(message: str) -> RequestError:
    return RequestError(HTTPStatus.BAD_REQUEST, message)


def _no_constant(name: str) -> float:
    raise _refuse(f"the body holds {name}, which is not a JSON number")


def _depth(value: object, limit: int, level: int = 1) -> None:
    if level > limit:
        raise _refuse(f"the body is nested more than {limit} deep")
    children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    for child in children:
        if isinstance(child, dict | list):
            _depth(child, limit, level + 1)


def read_body(body: bytes, limits: EditLimits = EditLimits()) -> dict:
    """The body as a JSON object (an empty body: an empty object); RequestError if it is too large, not UTF-8,
    not JSON, nested too deep or not an object."""
    if len(body) > limits.body_bytes:
        raise RequestError(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"the body is over {limits.body_bytes} bytes")
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as error:
        raise _refuse(f"the body is not UTF-8 (byte {error.start})") from None
    if not text.strip():
        return {}
    try:
        value = json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise _refuse(f"the body is nested more than {limits.depth} deep") from None
    except json.JSONDecodeError as error:
        raise _refuse(f"the body is not JSON ({error.msg} at line {error.lineno} column {error.colno})") from None
    except ValueError as error:  # a number of too many digits
        raise _refuse(f"the body holds a number fcbt does not read ({error})") from None
    _depth(value, limits.depth)
    if not isinstance(value, dict):
        raise _refuse(f"the body is a JSON {type(value).__name__}, not an object")
    return value


def _whole(field: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _refuse(f"{field} must be a whole number, got {json.dumps(value)[:40]}")
    if not -WHOLE_NUMBER_LIMIT < value < WHOLE_NUMBER_LIMIT:
        raise _refuse(f"{field} is out of range, got {str(value)[:40]}")
    return value


def _number(field: str, value: object, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _refuse(f"{field} must be a finite number, got {json.dumps(value)[:40]}")
    if not low <= value <= high:
        raise _refuse(f"{field} must be within {low:g}..{high:g}, got {value:g}")
    return float(value)


def _name(field: str, value: object, limits: EditLimits) -> str:
    if not isinstance(value, str):
        raise _refuse(f"{field} must be a string, got {json.dumps(value)[:40]}")
    if len(value) > limits.name_chars:
        raise _refuse(f"{field} is longer than {limits.name_chars} characters ({len(value)})")
    return value


def _points(field: str, value: object, limits: EditLimits) -> list[tuple[float, float]]:
    if not isinstance(value, list) or not value:
        raise _refuse(f"{field} must be a non-empty list of [x, y] pairs")
    if len(value) > limits.stroke_points:
        raise _refuse(f"{field} holds {len(value)} points, at most {limits.stroke_points} in one stroke")
    points = []
    for index, point in enumerate(value):
        if not isinstance(point, list) or len(point) != 2:
            raise _refuse(f"{field}[{index}] must be an [x, y] pair")
        x, y = (_number(f"{field}[{index}]", v, -WHOLE_NUMBER_LIMIT, WHOLE_NUMBER_LIMIT) for v in point)
        points.append((x, y))
    return points


def edit_request(request: dict, limits: EditLimits = EditLimits()) -> tuple[str, dict]:
    """The edit a request asks for and its checked fields (whole numbers, a bounded name, a bounded stroke
    and radius); RequestError naming the field for an unknown edit, a missing, unknown or ill-typed field."""
    kind = request.get("edit")
    if not isinstance(kind, str) or kind not in EDIT_FIELDS:
        raise _refuse(f"edit must be one of {', '.join(EDIT_FIELDS)}, got {json.dumps(kind)[:40]}")
    fields = EDIT_FIELDS[kind]
    unknown = sorted(set(request) - set(fields) - {"edit"})
    if unknown:
        raise _refuse(f"a {kind} edit has no field {unknown[0][:40]!r} (its fields: {', '.join(fields)})")
    checked: dict = {}
    for field, what in fields.items():
        if field not in request:
            if (kind, field) in OPTIONAL:
                continue
            raise _refuse(f"a {kind} edit needs {field}")
        value = request[field]
        if what == "int":
            checked[field] = _whole(field, value)
        elif what == "number":
            checked[field] = _number(field, value, *limits.radius_px)
        elif what == "name":
            checked[field] = _name(field, value, limits)
        else:
            checked[field] = _points(field, value, limits)
    return kind, checked
