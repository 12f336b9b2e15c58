"""Checking a node's parameters against its node type's declaration, and filling in ``${name}`` placeholders.

Every problem is collected (with file, line and node path), so that validation reports all of them at once.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping
from typing import Any

from fcbt.tree.located import Located, TreeError
from fcbt.tree.params import fields_of, given_problems, problems_of, read_value, shown
from fcbt.tree.scope import Where

PLACEHOLDER = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")


class Problems:
    """The problems found so far."""

    def __init__(self) -> None:
        self.errors: list[TreeError] = []

    def add(self, where: Where, message: str, line: int | None = None) -> None:
        self.errors.append(where.error(message, line))

    def extend(self, errors: Iterable[TreeError]) -> None:
        self.errors.extend(errors)

    def __len__(self) -> int:
        return len(self.errors)


def suggest(word: str, options: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest option, or nothing."""
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def substitute(loc: Located, env: Mapping[str, object], where: Where, problems: Problems) -> Located:
    """``loc`` with ``${name}`` placeholders replaced from ``env`` (an unknown name is a problem)."""
    value = loc.value
    if isinstance(value, dict):
        return Located({k: substitute(v, env, where, problems) for k, v in value.items()}, loc.line)
    if isinstance(value, list):
        return Located([substitute(v, env, where, problems) for v in value], loc.line)
    if not isinstance(value, str) or "${" not in value:
        return loc
    unknown = [name for name in PLACEHOLDER.findall(value) if name not in env]
    if unknown:
        declared = ", ".join(sorted(env)) or "none"
        problems.add(where, f"unknown placeholder ${{{unknown[0]}}} (declared params: {declared})", loc.line)
        return loc
    whole = PLACEHOLDER.fullmatch(value)
    if whole:
        return _located(env[whole.group(1)], loc.line)
    return Located(PLACEHOLDER.sub(lambda m: str(env[m.group(1)]), value), loc.line)


def _located(value: object, line: int) -> Located:
    """A plain value (a placeholder's) as ``Located`` values, all at ``line``."""
    if isinstance(value, dict):
        return Located({key: _located(item, line) for key, item in value.items()}, line)
    if isinstance(value, list):
        return Located([_located(item, line) for item in value], line)
    return Located(value, line)


def check_values(
    what: str,
    params_type: type,
    body: Mapping[str, Located],
    where: Where,
    problems: Problems,
    skip: tuple[str, ...] = (),
    partial: bool = False,
) -> dict[str, Any] | None:
    """The values of ``body`` converted to the declared types (parameters in ``skip`` left out), or None
    after reporting unknown, mistyped or non-finite, or (unless ``partial``) missing parameters; with
    ``partial`` (defaults, checked on their own) also values outside their declared ranges and
    constraints. ``what`` names the node in messages."""
    fields = {name: f for name, f in fields_of(params_type).items() if name not in skip}
    values: dict[str, Any] = {}
    count = len(problems)
    for key, loc in body.items():
        if key not in fields:
            problems.add(where, f"unknown parameter {shown(key)} for {what}{suggest(key, fields)}", loc.line)
            continue
        good, converted, message = read_value(key, fields[key].hint, loc.plain())
        if not good:
            problems.add(where, message, loc.line)
            continue
        values[key] = converted
    for key, f in fields.items():
        if f.required and key not in body and not partial:
            problems.add(where, f"missing parameter {key!r} for {what}")
    if partial:
        for key, message in given_problems(params_type, values):
            problems.add(where, message, body[key].line)
    return values if len(problems) == count else None


def check_params(
    what: str,
    params_type: type,
    body: Mapping[str, Located],
    where: Where,
    problems: Problems,
    demo: object | None,
) -> object | None:
    """The parameters of ``body`` (a ``params_type``), or None after reporting problems; the declared
    ranges and the type's own checks (those that read the demo only with a demo) are reported at the
    line of the parameter concerned."""
    values = check_values(what, params_type, body, where, problems)
    if values is None:
        return None
    params = params_type(**values)
    report(params, body, where, problems, demo)
    return params


def report(
    params: object,
    body: Mapping[str, Located],
    where: Where,
    problems: Problems,
    demo: object | None,
    ignore: tuple[str, ...] = (),
) -> None:
    """Report the problems of checked parameters (except those of the parameters in ``ignore``)."""
    for name, message in problems_of(params, demo):
        if name not in ignore:
            problems.add(where, message, body[name].line if name in body else None)
