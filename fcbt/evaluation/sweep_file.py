"""A sweep file (YAML, read within the tree reader's bounds) as a ``SweepSpec``; each problem a
``SweepFileError`` naming the file and the line::

    fcbt_sweep: 1
    name: grasp robustness                      # optional; default the file's name
    trees: [../tasks/grasp.yaml, ../tasks/grasp_any_colour.yaml]   # relative to this file
    variations: [default, wide]                 # optional; default [default]
    sensors: [ideal, sr300]                     # optional; default [ideal]
    perturbations: [none, moved, "moved,slip"]  # optional; default [none]; each a set, as eval --perturb
    seeds: {start: 0, count: 50}                # or a list: [0, 1, 2]
    max_ticks: 400                              # optional; default a run's tick limit
    confidence: 0.95                            # optional; of the success rates' intervals
"""

from __future__ import annotations

from pathlib import Path

from fcbt.errors import FcbtError
from fcbt.evaluation.spec_file import MAX_SEED, MAX_SEEDS
from fcbt.evaluation.spec_file import _Checks as SpecChecks
from fcbt.evaluation.sweep import SweepError, SweepSpec, perturbation_set
from fcbt.hw.sim.worlds.world import variation_names
from fcbt.tree.located import Located, TreeValidationError, read_located
from fcbt.tree.params import shown

SWEEP_KEYS = (
    "fcbt_sweep",
    "name",
    "trees",
    "variations",
    "sensors",
    "perturbations",
    "seeds",
    "max_ticks",
    "confidence",
)


class SweepFileError(FcbtError, ValueError):
    """A sweep file is malformed; the message names the file (and line) and the problem."""


class _Checks(SpecChecks):
    error_class = SweepFileError


def _seeds(checks: _Checks, loc: Located) -> tuple[int, ...]:
    if loc.is_sequence and loc.value:
        if len(loc.value) > MAX_SEEDS:
            raise checks.error(loc.line, f"seeds lists {len(loc.value)} seeds, at most {MAX_SEEDS}")
        return tuple(checks.whole(item, "each of seeds", 0, MAX_SEED) for item in loc.value)
    if loc.is_mapping and set(loc.value) == {"start", "count"}:
        start = checks.whole(loc.value["start"], "seeds.start", 0, MAX_SEED)
        count = checks.whole(loc.value["count"], "seeds.count", 1, min(MAX_SEEDS, MAX_SEED - start + 1))
        return tuple(range(start, start + count))
    raise checks.error(loc.line, f"seeds must be a list of seeds or {{start: N, count: M}}, got {shown(loc.plain())}")


def _names(checks: _Checks, loc: Located, what: str, choices: tuple[str, ...]) -> tuple[str, ...]:
    if not loc.is_sequence or not loc.value:
        raise checks.error(loc.line, f"{what} must be a non-empty list, got {shown(loc.plain())}")
    return tuple(checks.string(item, f"each of {what}", choices) for item in loc.value)


def _perturbation_sets(checks: _Checks, loc: Located) -> tuple[str, ...]:
    if not loc.is_sequence or not loc.value:
        raise checks.error(loc.line, f"perturbations must be a non-empty list, got {shown(loc.plain())}")
    sets = []
    for item in loc.value:
        text = checks.string(item, "each of perturbations")
        try:
            sets.append(perturbation_set(text))
        except SweepError as error:
            raise checks.error(item.line, str(error)) from None
    return tuple(sets)


def load_sweep(path: str | Path) -> SweepSpec:
    """Parse and check a sweep file (not its trees: planning the sweep validates them)."""
    from fcbt.hw.sensor.presets import preset_names

    path = Path(path)
    checks = _Checks(path)
    try:
        document = read_located(path, str(path))
    except TreeValidationError as error:
        raise SweepFileError(str(error)) from None
    if not document.is_mapping:
        raise checks.error(document.line, "a sweep file is a mapping with fcbt_sweep, trees and seeds")
    top = checks.mapping(document, "a sweep file", SWEEP_KEYS)
    version = top.get("fcbt_sweep", Located(None, 0))
    if isinstance(version.value, bool) or version.value != 1:
        checks.problem(version.line, f"needs 'fcbt_sweep: 1' (got {shown(version.value)})")
    for required in ("trees", "seeds"):
        if required not in top:
            checks.problem(0, f"needs '{required}'")
    written = checks.attempt(lambda: _names(checks, top["trees"], "trees", ()), ()) if "trees" in top else ()
    options: dict = {
        "trees": tuple(path.parent / tree for tree in written),
        "labels": written,
        "seeds": checks.attempt(lambda: _seeds(checks, top["seeds"]), ()) if "seeds" in top else (),
        "name": checks.attempt(lambda: checks.string(top["name"], "name"), "")
        if "name" in top
        else path.name.removesuffix(".yaml"),
    }
    readers = {
        "variations": lambda item: _names(checks, item, "variations", tuple(variation_names())),
        "sensors": lambda item: _names(checks, item, "sensors", preset_names()),
        "perturbations": lambda item: _perturbation_sets(checks, item),
        "max_ticks": lambda item: checks.whole(item, "max_ticks", 1),
        "confidence": lambda item: checks.number(item, "confidence", 0.5, 0.999),
    }
    for key, read in readers.items():
        if key in top:
            options[key] = checks.attempt(lambda read=read, key=key: read(top[key]))
    checks.raise_problems()
    try:
        return SweepSpec(**options)
    except SweepError as error:
        raise checks.error(0, str(error)) from None
