"""One evaluation episode: a tree in its world at one seed and variation, as the JSON-able record reports keep."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fcbt.hw.sensor.presets import SensorPreset


def run_episode(
    tree_path: str,
    variation: str,
    seed: int,
    max_ticks: int,
    sensor: str | SensorPreset = "ideal",
    perturb: tuple[str, ...] = (),
) -> dict:
    """One episode of a tree in its world, seen through the ``sensor`` preset (or its name), with the named
    perturbations (``fcbt.hw.sim.perturb``); a JSON-able record, with every change the perturbations made."""
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.run.observer import RunConfig
    from fcbt.run.sim import SimWorld, run_in_sim
    from fcbt.tree.loader import load_tree

    tree = load_tree(tree_path)
    world = SimWorld(tree.world, seed, variation, sensor, perturb=tuple(perturb))
    started = time.perf_counter()
    episode = run_in_sim(tree, world, RunConfig(max_ticks=max_ticks, live_view=False))
    summary, T_world_object = episode.summary, episode.T_world_object
    alignment = summary.last_alignment
    return {
        "seed": seed,
        "perturb": perturb_label(perturb),
        "success": bool(summary.succeeded and summary.task_success),
        "outcome": summary.outcome,
        "task_success": summary.task_success,
        "ticks": summary.ticks,
        "seconds": round(time.perf_counter() - started, 2),
        "object_position_m": np.round(T_world_object[:3, 3], 4).tolist(),
        "object_yaw_deg": round(float(np.rad2deg(np.arctan2(T_world_object[1, 0], T_world_object[0, 0]))), 2),
        "final_alignment_mm": alignment.get("translation_mm"),
        "final_alignment_deg": alignment.get("rotation_deg"),
        "true_error_mm": episode.true_error_mm,
        "true_error_deg": episode.true_error_deg,
        "failure": "" if summary.succeeded and summary.task_success else (summary.reason or "the world says not done"),
        "leaf_ticks": summary.leaf_ticks,
        "leaf_names": summary.leaf_names,
        "alignment_trace": summary.alignment_trace,
        "perturbations": episode.perturbations,
    }


def perturb_label(perturb: tuple[str, ...]) -> str:
    """The perturbations as reports name them: comma-separated, or "none"."""
    return ",".join(perturb) or "none"
