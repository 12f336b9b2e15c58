"""One evaluation episode to run, as a worker (a local process or a Ray task) receives it, and what one
attempt at it came to. ``run_job`` is the one function both pools run: it checks that the worker sees the
tree and demo that were planned, then runs ``fcbt.evaluation.episode.run_episode``."""

from __future__ import annotations

import logging
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from fcbt.errors import FcbtError
from fcbt.evaluation.episode_key import EpisodeKey, code_hash, demos_hash, tree_hash

if TYPE_CHECKING:
    from fcbt.tree.spec import TaskTree

ROBOSUITE_LOGGER = "robosuite_logs"


class WorkerMismatchError(FcbtError):
    """A worker sees another tree or demo at the planned path than the process that planned the sweep."""


@dataclass(frozen=True)
class EpisodeJob:
    """An episode to run: the tree file (absolute, as every worker must see it) and the episode's key."""

    tree_path: str
    key: EpisodeKey

    def describe(self) -> str:
        key = self.key
        perturb = f" perturb {key.perturb}" if key.perturb else ""
        return f"{Path(self.tree_path).name} {key.variation}/{key.sensor}{perturb} seed {key.seed}"


@dataclass(frozen=True)
class Attempt:
    """What one attempt at a job came to: the episode record, or a fault (``died``: the worker process
    ended; ``timeout``: it ran past the timeout and was stopped; ``raised``: the episode raised) and what
    happened, in words. Died and timed-out attempts are worth retrying; a raised one is not (it would
    raise again)."""

    job: EpisodeJob
    episode: dict | None = None
    fault: str = ""
    detail: str = ""

    @property
    def retryable(self) -> bool:
        return self.fault in ("died", "timeout")


def filter_logs(filters: tuple[logging.Filter, ...]) -> None:
    """In a worker: robosuite's log filters as in the process that planned the sweep (once each)."""
    logger = logging.getLogger(ROBOSUITE_LOGGER)
    present = {type(existing) for existing in logger.filters}
    for log_filter in filters:
        if type(log_filter) not in present:
            logger.addFilter(log_filter)


def load_keyed_tree(path: str | Path) -> TaskTree:
    """The validated tree whose content an episode's key hashes, its demo read without lerobot (fast, and
    the frames lerobot reads)."""
    from fcbt.demos.dataset import demo_reader
    from fcbt.demos.parquet_reader import load_demo_parquet
    from fcbt.tree.loader import load_tree

    with demo_reader(load_demo_parquet):
        return load_tree(path)


def run_job(job: EpisodeJob, log_filters: tuple[logging.Filter, ...] = ()) -> dict:
    """Run the job's episode and return its record; ``WorkerMismatchError`` if the tree or demo found at the
    job's path here is not the planned one (a node of a cluster with another checkout)."""
    from fcbt.evaluation.episode import run_episode

    filter_logs(log_filters)
    key = job.key
    tree = load_keyed_tree(job.tree_path)
    seen = {"tree": tree_hash(tree), "demo": demos_hash(tree.demos), "fcbt code": code_hash()}
    planned = {"tree": key.tree_hash, "demo": key.demo_hash, "fcbt code": key.code_hash}
    for what in seen:
        if seen[what] != planned[what]:
            raise WorkerMismatchError(
                f"on {socket.gethostname()} the {what} of {job.tree_path} has content hash {seen[what][:12]}, "
                f"not the planned {planned[what][:12]}: every node needs the same fcbt, trees and datasets "
                "at the same paths"
            )
    perturb = tuple(name for name in key.perturb.split(",") if name)
    return run_episode(job.tree_path, key.variation, key.seed, key.max_ticks, key.sensor, perturb)
