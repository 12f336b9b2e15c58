"""A sweep: every tree x variation x sensor model x perturbation set x seed, one episode each, run on a pool
(local worker processes or Ray tasks, ``fcbt.evaluation.schedule``) with an episode store, so that a sweep
that was stopped or lost workers is finished by running it again. ``fcbt.evaluation.sweep_report`` reports it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fcbt.errors import FcbtError
from fcbt.evaluation.binomial import CONFIDENCE
from fcbt.evaluation.episode_store import EpisodeStore
from fcbt.evaluation.evaluate import plan_jobs
from fcbt.evaluation.schedule import JobResult, PoolConfig, run_jobs
from fcbt.hw.sim.worlds.world import variation_names

MAX_EPISODES = 1_000_000


class SweepError(FcbtError, ValueError):
    """A sweep that cannot run (an unknown variation or sensor, a tree without a world, nothing to run)."""


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: each tree (a file; ``labels``: how the report names them, default the paths as
    given) in each variation, through each sensor preset, with each set of perturbations (``perturbations``:
    each "none" or comma-separated names, as ``fcbt eval --perturb`` takes them), at each seed, at most
    ``max_ticks`` ticks an episode (None: a run's, ``RunConfig.max_ticks``); success rates with
    ``confidence`` intervals."""

    trees: tuple[Path, ...]
    variations: tuple[str, ...] = ("default",)
    sensors: tuple[str, ...] = ("ideal",)
    perturbations: tuple[str, ...] = ("none",)
    seeds: tuple[int, ...] = tuple(range(10))
    max_ticks: int | None = None
    name: str = "sweep"
    confidence: float = CONFIDENCE
    labels: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        from fcbt.hw.sensor.presets import preset_names
        from fcbt.run.observer import RunConfig

        object.__setattr__(self, "trees", tuple(Path(tree) for tree in self.trees))
        if self.max_ticks is None:
            object.__setattr__(self, "max_ticks", RunConfig.max_ticks)
        if not self.labels:
            object.__setattr__(self, "labels", tuple(str(tree) for tree in self.trees))
        object.__setattr__(self, "perturbations", tuple(perturbation_set(text) for text in self.perturbations))
        for what, values, known in (
            ("variation", self.variations, tuple(variation_names())),
            ("sensor", self.sensors, preset_names()),
        ):
            unknown = [value for value in values if value not in known]
            if unknown:
                raise SweepError(f"unknown {what} {unknown[0]!r}; {what}s: {', '.join(known)}")
        for what, values in (
            ("trees", self.labels),
            ("variations", self.variations),
            ("sensors", self.sensors),
            ("perturbations", self.perturbations),
            ("seeds", self.seeds),
        ):
            if not values:
                raise SweepError(f"a sweep needs at least one of its {what}")
            if len(set(values)) != len(values):
                raise SweepError(f"the sweep's {what} list {_repeated(values)!r} twice")
        if len(self.labels) != len(self.trees):
            raise SweepError("a sweep needs one label per tree")
        if self.max_ticks < 1:
            raise SweepError(f"max_ticks must be at least 1, got {self.max_ticks}")
        if not 0.0 < self.confidence < 1.0:
            raise SweepError(f"confidence must be between 0 and 1, got {self.confidence}")
        if self.episodes > MAX_EPISODES:
            raise SweepError(f"the sweep has {self.episodes} episodes, at most {MAX_EPISODES}")

    @property
    def episodes(self) -> int:
        return len(self.trees) * len(self.variations) * len(self.sensors) * len(self.perturbations) * len(self.seeds)


def perturbation_set(text: str) -> str:
    """One set of perturbations as reports name it ("none" or its names in the registry's order); a
    ``SweepError`` naming the known ones for an unknown name."""
    import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
    from fcbt.evaluation.episode import perturb_label
    from fcbt.hw.sim.perturb.perturbation import UnknownPerturbationError, parse_perturbations

    try:
        return perturb_label(parse_perturbations(text))
    except UnknownPerturbationError as error:
        raise SweepError(str(error)) from None


def _repeated(values: tuple) -> object:
    seen = set()
    for value in values:
        if value in seen:
            return value
        seen.add(value)
    return None


@dataclass(frozen=True)
class Cell:
    """One tree in one variation through one sensor with one set of perturbations: its label, world and
    content hashes."""

    tree: str
    world: str
    variation: str
    sensor: str
    tree_hash: str
    demo_hash: str
    perturb: str = "none"


def plan_sweep(spec: SweepSpec) -> list[tuple[Cell, list]]:
    """Every cell of the sweep with its jobs (each tree loaded and validated once, here)."""
    from fcbt.evaluation.episode_job import load_keyed_tree
    from fcbt.hw.sim.perturb.perturbation import parse_perturbations

    planned = []
    for path, label in zip(spec.trees, spec.labels, strict=True):
        tree = load_keyed_tree(path)
        if tree.world is None:
            raise SweepError(f"{path}: the tree names no world to evaluate in")
        for variation in spec.variations:
            for sensor in spec.sensors:
                for perturb in spec.perturbations:
                    names = parse_perturbations(perturb)
                    jobs = plan_jobs(path, tree, variation, sensor, spec.seeds, spec.max_ticks, names)
                    key = jobs[0].key
                    cell = Cell(label, tree.world, variation, sensor, key.tree_hash, key.demo_hash, perturb)
                    planned.append((cell, jobs))
    return planned


def run_sweep(
    spec: SweepSpec,
    pool: PoolConfig = PoolConfig(),
    store: EpisodeStore | None = None,
    rerun: bool = False,
    on_result: Callable[[JobResult], None] | None = None,
    on_pool: Callable[[object], None] | None = None,
) -> dict:
    """Run the sweep (stored episodes taken from ``store``, new ones stored as they finish) and return its
    report (``fcbt.evaluation.sweep_report.sweep_report``)."""
    from fcbt.evaluation.sweep_report import sweep_report

    started = time.perf_counter()
    planned = plan_sweep(spec)
    jobs = [job for _, cell_jobs in planned for job in cell_jobs]
    results = run_jobs(jobs, pool, store, rerun, on_result, on_pool)
    by_job = dict(zip(jobs, results, strict=True))
    cells = [(cell, [by_job[job] for job in cell_jobs]) for cell, cell_jobs in planned]
    return sweep_report(spec, cells, pool, store, time.perf_counter() - started)
