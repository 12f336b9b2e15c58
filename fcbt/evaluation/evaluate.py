"""Batch evaluation: run a task tree on N randomised worlds (in parallel processes) and report.

Episode i uses seed ``seed + i``; each runs in a fresh simulator, so the same seeds give the same
results. The JSON report holds every episode (seed, object pose, success, ticks, time, final
alignment error, failure reason) and a summary; a PNG plots the outcomes and the servo error curves.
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


def plot_report(report: dict, path: Path) -> None:
    """Outcome per episode (a green or red cell per seed) and the servo error (mm, log scale) per servo
    tick of every episode, drawn with OpenCV."""
    import cv2

    episodes, s = report["episodes"], report["summary"]
    width, height, margin = 1100, 420, 50
    image = np.full((height, width, 3), 255, np.uint8)
    title = f"{Path(s['tree']).stem} ({s['variation']}): {s['successes']}/{s['episodes']} succeeded"
    cv2.putText(image, title, (margin, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    green, red, grey = (60, 160, 60), (50, 50, 210), (120, 120, 120)
    columns = 10
    cell = min(38, (width // 2 - 2 * margin) // columns)
    for index, episode in enumerate(episodes):
        x, y = margin + (index % columns) * cell, 60 + (index // columns) * cell
        cv2.rectangle(image, (x, y), (x + cell - 3, y + cell - 3), green if episode["success"] else red, -1)
        cv2.putText(
            image,
            str(episode["seed"]),
            (x + 3, y + cell // 2 + 4),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.35,
            (255, 255, 255),
            1,
            cv2.LINE_AA,
        )
    left, right, top, bottom = width // 2 + margin, width - 20, 60, height - margin
    cv2.rectangle(image, (left, top), (right, bottom), grey, 1)
    traces = [[p["translation_mm"] for p in e["alignment_trace"]] for e in episodes]
    longest = max((len(t) for t in traces), default=1)
    low, high = -1.0, 2.0  # log10 mm: 0.1 mm .. 100 mm
    for exponent in range(int(low), int(high) + 1):
        y = int(bottom - (exponent - low) / (high - low) * (bottom - top))
        cv2.line(image, (left, y), (right, y), (225, 225, 225), 1)
        cv2.putText(image, f"{10.0**exponent:g} mm", (left - 48, y + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.35, grey, 1)
    for episode, trace in zip(episodes, traces, strict=True):
        if len(trace) < 2:
            continue
        xs = left + np.arange(len(trace)) / max(longest - 1, 1) * (right - left)
        logs = np.clip(np.log10(np.maximum(trace, 1e-3)), low, high)
        ys = bottom - (logs - low) / (high - low) * (bottom - top)
        points = np.column_stack([xs, ys]).round().astype(np.int32)
        cv2.polylines(image, [points], False, green if episode["success"] else red, 1, cv2.LINE_AA)
    cv2.putText(image, "servo error per servo tick", (left, top - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
    cv2.imwrite(str(path), image)
