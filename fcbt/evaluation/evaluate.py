"""Batch evaluation: run a task tree on N randomised worlds (in parallel processes) and report.

Episode i uses seed ``seed + i``; each runs in a fresh simulator, so the same seeds give the same
results. The JSON report holds every episode (seed, object pose, success, ticks, time, final
alignment error, failure reason) and a summary; a PNG (matplotlib) plots the outcomes and, per servo
leaf, the error curves.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import re
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fcbt.run import interrupt

if TYPE_CHECKING:
    from fcbt.hw.sensor.presets import SensorPreset

VARIATIONS = {
    "default": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0))},
    "wide": {"position_range_m": 0.08, "yaw_range_rad": float(np.deg2rad(45.0))},
    "lighting": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "light_range": 0.3},
    "colour": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "colour_range": 0.4},
    "size": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "size_range": 0.2},
}


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate: episodes, first seed, worker processes, the world's variation, tick limit per
    episode (None: a run's, ``RunConfig.max_ticks``), and the camera preset the wrist frames are seen
    through (``fcbt.hw.sensor``; ``ideal``: the renderer's perfect frames)."""

    episodes: int = 10
    seed: int = 0
    workers: int = 1
    variation: str = "default"
    max_ticks: int | None = None
    sensor: str = "ideal"

    def __post_init__(self) -> None:
        from fcbt.hw.sensor.presets import preset_names

        if self.sensor not in preset_names():
            raise ValueError(f"unknown sensor {self.sensor!r}; sensors: {', '.join(preset_names())}")
        if self.max_ticks is None:
            from fcbt.run.runner import RunConfig

            object.__setattr__(self, "max_ticks", RunConfig.max_ticks)
        if self.variation not in VARIATIONS:
            raise ValueError(f"unknown variation {self.variation!r}; variations: {', '.join(VARIATIONS)}")
        if self.episodes < 1 or self.workers < 1:
            raise ValueError("episodes and workers must be at least 1")


def run_episode(
    tree_path: str, variation: str, seed: int, max_ticks: int, sensor: str | SensorPreset = "ideal"
) -> dict:
    """One episode of a tree in its world, seen through the ``sensor`` preset (or its name); a JSON-able record."""
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.hw.sim.task_worlds import TableWorld
    from fcbt.run.runner import RunConfig
    from fcbt.run.sim import SimWorld, run_in_sim
    from fcbt.tree.loader import load_tree

    tree = load_tree(tree_path)
    world = SimWorld(tree.world, seed, (("world", TableWorld(**VARIATIONS[variation])),), sensor)
    started = time.perf_counter()
    episode = run_in_sim(tree, world, RunConfig(max_ticks=max_ticks, live_view=False))
    summary, T_world_object = episode.summary, episode.T_world_object
    alignment = summary.last_alignment
    return {
        "seed": seed,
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
    }


def _episode(arguments: tuple) -> dict:
    return run_episode(*arguments)


ROBOSUITE_LOGGER = "robosuite_logs"


def _filter_logs_like_the_parent(filters: tuple[logging.Filter, ...]) -> None:
    """In a worker: robosuite's log filters as in the process that started the evaluation."""
    for log_filter in filters:
        logging.getLogger(ROBOSUITE_LOGGER).addFilter(log_filter)


def evaluate(tree_path: str | Path, config: EvalConfig | None = None, progress: bool = True) -> dict:
    """Run the episodes (by default ``EvalConfig()``'s) and return the report (episodes sorted by seed, and a
    summary)."""
    from fcbt.tree.loader import load_tree

    config = config or EvalConfig()

    tree = load_tree(tree_path)
    if tree.world is None:
        raise ValueError(f"{tree_path}: the tree names no world to evaluate in")
    jobs = [
        (str(tree_path), config.variation, config.seed + i, config.max_ticks, config.sensor)
        for i in range(config.episodes)
    ]
    started = time.perf_counter()
    if config.workers == 1:
        iterator = map(_episode, jobs)
        episodes = list(_progress(iterator, len(jobs), progress))
    else:
        filters = tuple(logging.getLogger(ROBOSUITE_LOGGER).filters)
        context = multiprocessing.get_context("spawn")
        with interrupt.unseen_by_children():  # Ctrl-C stops this process, which stops the workers
            pool = context.Pool(config.workers, _filter_logs_like_the_parent, (filters,))
        with pool:
            episodes = list(_progress(pool.imap_unordered(_episode, jobs), len(jobs), progress))
    episodes.sort(key=lambda e: e["seed"])
    successes = sum(e["success"] for e in episodes)
    errors = [e["final_alignment_mm"] for e in episodes if e["final_alignment_mm"] is not None]
    summary = {
        "tree": str(tree_path),
        "world": tree.world,
        "variation": config.variation,
        "variation_settings": VARIATIONS[config.variation],
        "sensor": config.sensor,
        "seeds": [config.seed, config.seed + config.episodes - 1],
        "episodes": len(episodes),
        "successes": successes,
        "success_rate": successes / len(episodes),
        "median_ticks": float(np.median([e["ticks"] for e in episodes])),
        "median_final_alignment_mm": float(np.median(errors)) if errors else None,
        "max_final_alignment_mm": float(np.max(errors)) if errors else None,
        **_true_error_summary(episodes),
        "failures": dict(Counter(_reason_kind(e["failure"]) for e in episodes if not e["success"])),
        "wall_seconds": round(time.perf_counter() - started, 1),
    }
    return {"summary": summary, "config": asdict(config), "episodes": episodes}


def _true_error_summary(episodes: list[dict]) -> dict:
    """Median and max true error (localisation world only)."""
    errors = [e["true_error_mm"] for e in episodes if e["true_error_mm"] is not None]
    if not errors:
        return {}
    return {"median_true_error_mm": float(np.median(errors)), "max_true_error_mm": float(np.max(errors))}


def _reason_kind(reason: str) -> str:
    """A failure reason without its numbers, so that alike failures count together."""
    leaf, _, what = reason.partition(": ")
    what = re.sub(r"\d+(\.\d+)?", "#", what.split(" (")[0])
    return f"{leaf}: {what}" if what else reason


def _progress(iterator, total: int, enabled: bool):
    if not enabled:
        return iterator
    from tqdm import tqdm

    return tqdm(iterator, total=total, desc="episodes", unit="ep")


def summary_table(report: dict) -> str:
    """The report's summary as text."""
    s = report["summary"]
    lines = [
        f"{s['tree']} in {s['world']} ({s['variation']}, sensor {s.get('sensor', 'ideal')}), "
        f"seeds {s['seeds'][0]}..{s['seeds'][1]}:",
        f"  success {s['successes']}/{s['episodes']} ({100 * s['success_rate']:.0f} %), median {s['median_ticks']:.0f} "
        f"ticks, final alignment median {_mm(s['median_final_alignment_mm'])} max {_mm(s['max_final_alignment_mm'])}",
    ]
    if "median_true_error_mm" in s:
        lines.append(
            f"  true error from the reference view: median {s['median_true_error_mm']:.2f} mm, "
            f"max {s['max_true_error_mm']:.2f} mm"
        )
    for reason, count in sorted(s["failures"].items(), key=lambda item: -item[1]):
        lines.append(f"  {count:3d} x {reason}")
    return "\n".join(lines)


def _mm(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} mm"


def write_report(report: dict, out: Path) -> tuple[Path, Path]:
    """``out`` (JSON) and the plot beside it (same name, .png)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    plot = out.with_suffix(".png")
    plot_report(report, plot)
    return out, plot


def _servo_traces(episodes: list[dict]) -> dict[str, list[tuple[bool, list[dict]]]]:
    """Per servo leaf (in the order first seen), each episode's alignments by that leaf, with its success."""
    traces: dict[str, list[tuple[bool, list[dict]]]] = {}
    for episode in episodes:
        by_leaf: dict[str, list[dict]] = {}
        for point in episode["alignment_trace"]:
            by_leaf.setdefault(point["leaf"], []).append(point)
        for leaf, points in by_leaf.items():
            traces.setdefault(leaf, []).append((episode["success"], points))
    return traces


def _median_curve(runs: list[list[float]]) -> np.ndarray:
    """The median over the runs at every step that at least one run reached."""
    longest = max(len(run) for run in runs)
    return np.array([np.median([run[i] for run in runs if len(run) > i]) for i in range(longest)])


def plot_report(report: dict, path: Path) -> None:
    """Ticks per episode (green: success, red: failure) and, per servo leaf, the remaining translation
    (mm) and rotation (deg) at every alignment step, on log scales: each episode thin, the median over
    the episodes thick, one colour per leaf."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    episodes, s = report["episodes"], report["summary"]
    figure = Figure(figsize=(15, 4.8), layout="constrained")
    outcome, translation, rotation = figure.subplots(1, 3, width_ratios=[1.1, 1, 1])
    figure.suptitle(
        f"{Path(s['tree']).stem} in {s['world']} ({s['variation']}, sensor {s.get('sensor', 'ideal')}): "
        f"{s['successes']}/{s['episodes']} succeeded"
    )
    seeds = [e["seed"] for e in episodes]
    colours = ["tab:green" if e["success"] else "tab:red" for e in episodes]
    outcome.bar([str(seed) for seed in seeds], [e["ticks"] for e in episodes], color=colours)
    outcome.set(title="outcome per episode (green: success, red: failure)", xlabel="seed", ylabel="ticks")
    outcome.tick_params(axis="x", labelrotation=90 if len(seeds) > 20 else 0, labelsize=7 if len(seeds) > 20 else 9)
    palette = [f"C{i}" for i in range(10)]
    for index, (leaf, runs) in enumerate(_servo_traces(episodes).items()):
        colour = palette[index % len(palette)]
        for axes, key in ((translation, "translation_mm"), (rotation, "rotation_deg")):
            values = [[max(p[key], 1e-4) for p in points] for _, points in runs]
            for (success, _), run in zip(runs, values, strict=True):
                axes.plot(range(1, len(run) + 1), run, color=colour, alpha=0.25, lw=0.8, ls="-" if success else ":")
            median = _median_curve(values)
            axes.plot(range(1, len(median) + 1), median, color=colour, lw=2.2, label=f"{leaf} (median)")
    for axes, title, unit in ((translation, "translation", "mm"), (rotation, "rotation", "deg")):
        axes.set_yscale("log")
        axes.set(title=f"remaining {title} per servo step", xlabel="alignment step of the leaf", ylabel=unit)
        axes.grid(True, which="both", alpha=0.3)
        axes.xaxis.set_major_locator(MaxNLocator(integer=True))
        if axes.lines:
            axes.legend(fontsize=8, title="servo leaf (thin: episodes, dotted: failed)", title_fontsize=8)
    figure.savefig(path, dpi=100)
