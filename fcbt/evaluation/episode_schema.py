"""The schema of a stored evaluation episode: the file the episode store writes (format, key, fcbt version,
time, the episode record of ``fcbt.evaluation.episode``), each field's type, and bounds on its sizes, so that
a file read back is used only if it is one the store could have written."""

from __future__ import annotations

from dataclasses import dataclass

NUMBER = (int, float)
NONE = type(None)


@dataclass(frozen=True)
class StoreLimits:
    """The most a stored file holds: ``file_bytes`` in all, ``items`` in a list or mapping, ``text_chars``
    in a string, nested ``depth`` deep."""

    file_bytes: int = 64 * 1024 * 1024
    items: int = 1_000_000
    text_chars: int = 10_000
    depth: int = 6


# A field's kind: a tuple of types, ("list", item kind) or ("map", value kind) with string keys, or ANY_JSON
# (numbers, strings, booleans, null, and lists and mappings of them, within the limits).
ANY_JSON = ("json",)
TRACE_POINT = ("map", (int, float, str))
PERTURBATION_EVENT = ("map", ANY_JSON)
EPISODE_FIELDS: dict[str, object] = {
    "seed": (int,),
    "success": (bool,),
    "outcome": (str,),
    "task_success": (bool, NONE),
    "ticks": (int,),
    "seconds": NUMBER,
    "object_position_m": ("list", NUMBER),
    "object_yaw_deg": NUMBER,
    "final_alignment_mm": (*NUMBER, NONE),
    "final_alignment_deg": (*NUMBER, NONE),
    "true_error_mm": (*NUMBER, NONE),
    "true_error_deg": (*NUMBER, NONE),
    "failure": (str,),
    "leaf_ticks": ("map", (int,)),
    "leaf_names": ("map", (str,)),
    "alignment_trace": ("list", TRACE_POINT),
    "perturb": (str,),
    "perturbations": ("list", PERTURBATION_EVENT),
}
STORED_FIELDS: dict[str, object] = {
    "format": (int,),
    "key": ("map", (int, str)),
    "fcbt_version": (str,),
    "stored_at": (str,),
    "episode": EPISODE_FIELDS,
}


def _problem(value: object, kind: object, where: str, limits: StoreLimits, depth: int) -> str | None:
    if depth > limits.depth:
        return f"{where} is nested more than {limits.depth} deep"
    if isinstance(kind, dict):
        return _record_problem(value, kind, where, limits, depth)
    if kind == ANY_JSON:
        if isinstance(value, list):
            return _problem(value, ("list", ANY_JSON), where, limits, depth)
        if isinstance(value, dict):
            return _problem(value, ("map", ANY_JSON), where, limits, depth)
        return _problem(value, (*NUMBER, str, bool, NONE), where, limits, depth)
    if isinstance(kind, tuple) and kind and kind[0] in ("list", "map"):
        container = list if kind[0] == "list" else dict
        if not isinstance(value, container):
            return f"{where} must be a {'list' if container is list else 'mapping'}, got {type(value).__name__}"
        if len(value) > limits.items:
            return f"{where} holds {len(value)} items, at most {limits.items}"
        if container is dict:
            bad_key = next((k for k in value if not isinstance(k, str) or len(k) > limits.text_chars), None)
            if bad_key is not None:
                return f"{where} has a key that is not a short string"
        items = value.items() if container is dict else enumerate(value)
        for name, item in items:
            found = _problem(item, kind[1], f"{where}[{name!r}]", limits, depth + 1)
            if found:
                return found
        return None
    types = tuple(kind)
    if isinstance(value, bool) and bool not in types:
        return f"{where} must be {' or '.join(t.__name__ for t in types)}, got bool"
    if not isinstance(value, types):
        return f"{where} must be {' or '.join(t.__name__ for t in types)}, got {type(value).__name__}"
    if isinstance(value, str) and len(value) > limits.text_chars:
        return f"{where} is a string of {len(value)} characters, at most {limits.text_chars}"
    return None


def _record_problem(value: object, fields: dict, where: str, limits: StoreLimits, depth: int) -> str | None:
    if not isinstance(value, dict):
        return f"{where} must be a mapping, got {type(value).__name__}"
    missing = [name for name in fields if name not in value]
    unknown = [name for name in value if name not in fields]
    if missing or unknown:
        return (
            f"{where} lacks {missing[:3]}"
            if missing
            else f"{where} has unknown fields {[str(u)[:40] for u in unknown[:3]]}"
        )
    for name, kind in fields.items():
        found = _problem(value[name], kind, f"{where}.{name}", limits, depth + 1)
        if found:
            return found
    return None


def episode_problem(episode: object, limits: StoreLimits = StoreLimits()) -> str | None:
    """What makes ``episode`` not an episode record of the schema (None: it is one)."""
    return _problem(episode, EPISODE_FIELDS, "episode", limits, 1)


def stored_problem(stored: object, key: dict, format_: int, limits: StoreLimits = StoreLimits()) -> str | None:
    """What makes ``stored`` not the stored file of ``key`` in format ``format_`` (None: it is that)."""
    found = _problem(stored, STORED_FIELDS, "the file", limits, 0)
    if found:
        return found
    if stored["format"] != format_:
        return f"format {stored['format']}, this fcbt stores format {format_}"
    if stored["key"] != key:
        return "the file of another episode's key"
    if stored["episode"]["seed"] != key.get("seed"):
        return f"an episode of seed {stored['episode']['seed']}, its key's is {key.get('seed')}"
    return None
