"""A regression spec file (``*.fcbt.yaml``) read and checked: YAML within the tree reader's bounds (size,
UTF-8 text, nesting, aliases, plain values only), every value of the type and range it must have, and
every problem of the file said at once, in one ``SpecError`` naming the file and each problem's line and column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fcbt.errors import FcbtError
from fcbt.hw.sim.worlds.world import variation_names
from fcbt.tree.bounded_yaml import located_at
from fcbt.tree.located import Located, TreeValidationError, read_located
from fcbt.tree.params import shown

SPEC_KEYS = ("fcbt_spec", "name", "tree", "world", "run_log", "expect", "max_ticks_per_episode")
EXPECT_KEYS = ("outcome", "success_rate", "max_ticks", "final_alignment_mm", "leaves_ran")
WORLD_KEYS = ("variation", "seeds", "sensor", "perturb")
OUTCOMES = ("success", "failure", "max_ticks", "interrupted", "error")
MAX_SEEDS = 10_000
MAX_SEED = 2**32 - 1


class SpecError(FcbtError, ValueError):
    """A spec file is malformed; the message names the file (and line) and the problem."""


@dataclass(frozen=True)
class Spec:
    """A parsed spec."""

    path: Path
    name: str
    tree: Path | None
    variation: str
    seeds: tuple[int, ...]
    run_log: Path | None
    expect: dict
    max_ticks_per_episode: int | None = None  # None: a run's, RunConfig.max_ticks
    sensor: str = "ideal"  # the camera preset the wrist frames are seen through
    perturb: tuple[str, ...] = ()  # the perturbations of every episode (fcbt.hw.sim.perturb), in registry order


class _Checks:
    """Checks of a spec's values, each failure a ``SpecError`` at the value's line; ``attempt`` keeps the
    failures of independent checks, and ``raise_problems`` raises them all in one error."""

    error_class: type[FcbtError] = SpecError

    def __init__(self, path: Path) -> None:
        self.path = path
        self.problems: list[str] = []

    def error(self, line: int, message: str) -> FcbtError:
        return self.error_class(f"{located_at(str(self.path), line)}: {message}")

    def problem(self, line: int, message: str) -> None:
        """Keep a problem to be said with the others."""
        self.problems.append(str(self.error(line, message)))

    def attempt(self, read, default=None):
        """What ``read()`` returns, or ``default`` after keeping the problem it raised."""
        try:
            return read()
        except self.error_class as error:
            self.problems.append(str(error))
            return default

    def raise_problems(self) -> None:
        """Raise every kept problem, in the order of their lines, as one error (nothing if there is none)."""
        if self.problems:
            raise self.error_class("\n".join(sorted(self.problems, key=_line_of_problem)))

    def mapping(self, loc: Located, what: str, keys: tuple[str, ...]) -> dict[str, Located]:
        """A mapping's known keys (each unknown one a problem kept)."""
        if not loc.is_mapping:
            raise self.error(loc.line, f"{what} must be a mapping of {', '.join(keys)}, got {shown(loc.plain())}")
        for key, item in loc.value.items():
            if key not in keys:
                self.problem(item.line, f"unknown key {key!r} in {what}; it has {', '.join(keys)}")
        return {key: item for key, item in loc.value.items() if key in keys}

    def string(self, loc: Located, what: str, choices: tuple[str, ...] = ()) -> str:
        """A non-empty string (one of ``choices`` if given)."""
        if not isinstance(loc.value, str) or not loc.value.strip():
            raise self.error(loc.line, f"{what} must be a non-empty string, got {shown(loc.plain())}")
        if choices and loc.value not in choices:
            raise self.error(loc.line, f"{what} must be one of {', '.join(choices)}, got {shown(loc.plain())}")
        return loc.value

    def whole(self, loc: Located, what: str, low: int, high: int | None = None) -> int:
        """A whole number in ``low..high`` (not a bool)."""
        value = loc.value
        if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
            bound = f"in {low}..{high}" if high is not None else f"of at least {low}"
            raise self.error(loc.line, f"{what} must be a whole number {bound}, got {shown(loc.plain())}")
        return value

    def number(self, loc: Located, what: str, low: float, high: float = math.inf) -> float:
        """A finite number in ``low..high`` (not a bool)."""
        value = loc.value
        real = isinstance(value, int | float) and not isinstance(value, bool)
        if not real or not math.isfinite(value) or not low <= value <= high:
            bound = f"in {low}..{high}" if math.isfinite(high) else f"of at least {low}"
            raise self.error(loc.line, f"{what} must be a finite number {bound}, got {shown(loc.plain())}")
        return float(value)

    def strings(self, loc: Located, what: str) -> list[str]:
        """A list of non-empty strings."""
        if not loc.is_sequence:
            raise self.error(loc.line, f"{what} must be a list of names, got {shown(loc.plain())}")
        return [self.string(item, f"each of {what}") for item in loc.value]


def _line_of_problem(problem: str) -> int:
    """The line a kept problem names (0 for one of the whole file), for saying them in order."""
    head = problem.split(": ", 1)[0].rsplit(":", 2)
    return int(head[1]) if len(head) == 3 and head[1].isdigit() else 0


def _expect(checks: _Checks, loc: Located | None) -> dict:
    """The expectations, each of its type and range."""
    if loc is None or (loc.is_mapping and not loc.value):
        line = 0 if loc is None else loc.line
        raise checks.error(line, f"needs 'expect' with at least one of {', '.join(EXPECT_KEYS)}")
    given = checks.mapping(loc, "expect", EXPECT_KEYS)
    read = {
        "outcome": lambda item: checks.string(item, "expect.outcome", OUTCOMES),
        "success_rate": lambda item: checks.number(item, "expect.success_rate", 0.0, 1.0),
        "max_ticks": lambda item: checks.whole(item, "expect.max_ticks", 1),
        "final_alignment_mm": lambda item: checks.number(item, "expect.final_alignment_mm", 0.0),
        "leaves_ran": lambda item: checks.strings(item, "expect.leaves_ran"),
    }
    missing = object()
    checked = {key: checks.attempt(lambda key=key, item=item: read[key](item), missing) for key, item in given.items()}
    return {key: value for key, value in checked.items() if value is not missing}


def _seeds(checks: _Checks, loc: Located) -> tuple[int, ...]:
    """A list of seeds, or ``{start: N, count: M}``."""
    what = "world.seeds"
    if loc.is_sequence and loc.value:
        if len(loc.value) > MAX_SEEDS:
            raise checks.error(loc.line, f"{what} lists {len(loc.value)} seeds, at most {MAX_SEEDS}")
        return tuple(checks.whole(item, f"each of {what}", 0, MAX_SEED) for item in loc.value)
    if loc.is_mapping and set(loc.value) == {"start", "count"}:
        start = checks.whole(loc.value["start"], f"{what}.start", 0, MAX_SEED)
        count = checks.whole(loc.value["count"], f"{what}.count", 1, min(MAX_SEEDS, MAX_SEED - start + 1))
        return tuple(range(start, start + count))
    raise checks.error(loc.line, f"{what} must be a list of seeds or {{start: N, count: M}}, got {shown(loc.plain())}")


def _world(checks: _Checks, loc: Located | None) -> tuple[str, tuple[int, ...], str, tuple[str, ...]]:
    """The variation, the seeds, the camera sensor preset and the perturbations."""
    if loc is None or not loc.is_mapping or "seeds" not in loc.value:
        line = 0 if loc is None else loc.line
        raise checks.error(line, "needs 'world: {variation: NAME, seeds: [...]}' (or run_log)")
    world = checks.mapping(loc, "world", WORLD_KEYS)
    variation = world.get("variation")
    name = "default" if variation is None else checks.string(variation, "world.variation", tuple(variation_names()))
    from fcbt.hw.sensor.presets import preset_names

    sensor = world.get("sensor")
    sensor_name = "ideal" if sensor is None else checks.string(sensor, "world.sensor", preset_names())
    perturb = () if "perturb" not in world else _perturbations(checks, world["perturb"])
    return name, _seeds(checks, world["seeds"]), sensor_name, perturb


def _perturbations(checks: _Checks, loc: Located) -> tuple[str, ...]:
    """A list of perturbation names, each a known one, in the registry's order."""
    import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
    from fcbt.hw.sim.perturb.perturbation import parse_perturbations, perturbation_names

    if not loc.is_sequence:
        raise checks.error(loc.line, f"world.perturb must be a list of perturbation names, got {shown(loc.plain())}")
    known = tuple(perturbation_names())
    return parse_perturbations(",".join(checks.string(item, "each of world.perturb", known) for item in loc.value))


def _document(checks: _Checks) -> dict[str, Located]:
    """The spec file's top-level mapping, read within the bounds."""
    try:
        document = read_located(checks.path, str(checks.path))
    except TreeValidationError as error:
        raise SpecError(str(error)) from None
    if not document.is_mapping:
        raise checks.error(document.line, "a spec is a mapping with fcbt_spec, tree, world and expect")
    return checks.mapping(document, "a spec", SPEC_KEYS)


def load_spec(path: str | Path) -> Spec:
    """Parse and check a spec file (not the tree it names: running it validates that); a ``SpecError`` says
    every problem found."""
    path = Path(path)
    checks = _Checks(path)
    top = _document(checks)
    version = top.get("fcbt_spec", Located(None, 0))
    if isinstance(version.value, bool) or version.value != 1:
        checks.problem(version.line, f"needs 'fcbt_spec: 1' (got {shown(version.value)})")
    default_name = path.name.removesuffix(".fcbt.yaml").removesuffix(".yaml")
    name = checks.attempt(lambda: checks.string(top["name"], "name"), default_name) if "name" in top else default_name
    expect = checks.attempt(lambda: _expect(checks, top.get("expect")), {})
    if "run_log" in top:
        if "world" in top:
            checks.problem(
                top["world"].line, "give either world (to run) or run_log (to check a recorded run), not both"
            )
        run_log = checks.attempt(lambda: path.parent / checks.string(top["run_log"], "run_log"))
        checks.raise_problems()
        return Spec(path, name, None, "", (), run_log, expect)
    if "tree" not in top:
        checks.problem(0, "needs 'tree' (a tree file, relative to the spec)")
    tree = checks.attempt(lambda: path.parent / checks.string(top["tree"], "tree")) if "tree" in top else None
    variation, seeds, sensor, perturb = checks.attempt(
        lambda: _world(checks, top.get("world")), ("default", (), "ideal", ())
    )
    ticks = top.get("max_ticks_per_episode", Located(None, 0))
    max_ticks = None if ticks.value is None else checks.attempt(lambda: checks.whole(ticks, "max_ticks_per_episode", 1))
    checks.raise_problems()
    return Spec(path, name, tree, variation, seeds, None, expect, max_ticks, sensor, perturb)
