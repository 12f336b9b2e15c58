"""Batch evaluation: run a task tree on N randomised worlds (in local worker processes or as Ray tasks,
``fcbt.evaluation.schedule``) and report.

Episode i uses seed ``seed + i``; each runs in a fresh simulator, so the same seeds give the same
results wherever they run. The JSON report holds every episode (seed, object pose, success, ticks, time,
final alignment error, failure reason), the episodes that ended in an error instead (a worker that died or
hung, every retry used), a summary with the success rate's confidence interval, how the run went and,
once ``fcbt.evaluation.failures`` has listed them, the failed episodes with their replay commands; a
PNG (matplotlib) plots the outcomes and, per servo leaf, the error curves. ``fcbt.evaluation.sweep`` runs
many such evaluations.
"""

from __future__ import annotations

import json
import re
import time
from collections import Counter
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fcbt.evaluation.binomial import CONFIDENCE, wilson_interval
from fcbt.evaluation.episode import perturb_label
from fcbt.evaluation.failures import failures_table
from fcbt.hw.sim.worlds.world import variation_names, world_named

if TYPE_CHECKING:
    from fcbt.evaluation.episode_job import EpisodeJob
    from fcbt.evaluation.episode_store import EpisodeStore
    from fcbt.evaluation.schedule import JobResult, PoolConfig
    from fcbt.tree.spec import TaskTree


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate: episodes, first seed, the world's variation, tick limit per episode (None: a run's,
    ``RunConfig.max_ticks``), the camera preset the wrist frames are seen through (``fcbt.hw.sensor``;
    ``ideal``: the renderer's perfect frames), and the perturbations of every episode (``fcbt.hw.sim.perturb``,
    by name; kept in the registry's order). Where the episodes run is a ``PoolConfig``'s."""

    episodes: int = 10
    seed: int = 0
    variation: str = "default"
    max_ticks: int | None = None
    sensor: str = "ideal"
    perturb: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
        from fcbt.hw.sensor.presets import preset_names
        from fcbt.hw.sim.perturb.perturbation import parse_perturbations

        object.__setattr__(self, "perturb", parse_perturbations(",".join(self.perturb)))

        if self.sensor not in preset_names():
            raise ValueError(f"unknown sensor {self.sensor!r}; sensors: {', '.join(preset_names())}")
        if self.max_ticks is None:
            from fcbt.run.observer import RunConfig

            object.__setattr__(self, "max_ticks", RunConfig.max_ticks)
        if self.variation not in variation_names():
            raise ValueError(f"unknown variation {self.variation!r}; variations: {', '.join(variation_names())}")
        if self.episodes < 1:
            raise ValueError("episodes must be at least 1")


def evaluate(
    tree_path: str | Path,
    config: EvalConfig | None = None,
    progress: bool = True,
    pool: PoolConfig | None = None,
    store: EpisodeStore | None = None,
    rerun: bool = False,
) -> dict:
    """Run the episodes (by default ``EvalConfig()``'s) on the pool (by default one local worker process) and
    return the report: episodes sorted by seed, the episodes that ended in an error instead, a summary, and
    how the run went. Episodes in ``store`` are taken from it (unless ``rerun``), the others stored as they
    finish."""
    from fcbt.evaluation.episode_job import load_keyed_tree
    from fcbt.evaluation.schedule import PoolConfig, run_jobs

    config = config or EvalConfig()
    tree = load_keyed_tree(tree_path)
    if tree.world is None:
        raise ValueError(f"{tree_path}: the tree names no world to evaluate in")
    variation_settings = world_named(tree.world).variation(config.variation)
    seeds = range(config.seed, config.seed + config.episodes)
    jobs = plan_jobs(tree_path, tree, config.variation, config.sensor, seeds, config.max_ticks, config.perturb)
    started = time.perf_counter()
    with _progress(len(jobs), progress) as bar:
        results = run_jobs(jobs, pool or PoolConfig(), store, rerun, on_result=lambda _: bar.update())
    episodes = [result.episode for result in results if result.episode is not None]
    errors = [error_entry(result) for result in results if result.episode is None]
    summary = {
        "tree": str(tree_path),
        "world": tree.world,
        "variation": config.variation,
        "variation_settings": variation_settings,
        "sensor": config.sensor,
        "perturb": perturb_label(config.perturb),
        "seeds": [config.seed, config.seed + config.episodes - 1],
        **summarise(episodes, len(errors)),
    }
    return {
        "summary": summary,
        "config": asdict(config),
        "episodes": episodes,
        "errors": errors,
        "run": run_section(results, pool or PoolConfig(), store, time.perf_counter() - started),
    }


def plan_jobs(
    tree_path: str | Path,
    tree: TaskTree,
    variation: str,
    sensor: str,
    seeds,
    max_ticks: int,
    perturb: tuple[str, ...] = (),
) -> list[EpisodeJob]:
    """The jobs of a tree's episodes at these seeds (keyed by the loaded tree's, demo's and fcbt's code's
    content, and by the perturbations)."""
    from fcbt.evaluation.episode_job import EpisodeJob
    from fcbt.evaluation.episode_key import EpisodeKey, code_hash, demos_hash, tree_hash

    hashes = (tree_hash(tree), demos_hash(tree.demos), code_hash())
    absolute = str(Path(tree_path).absolute())
    keyed = ",".join(perturb)
    return [
        EpisodeJob(absolute, EpisodeKey(*hashes, tree.world, variation, sensor, seed, max_ticks, keyed))
        for seed in seeds
    ]


def error_entry(result: JobResult) -> dict:
    """A job that ended in an error instead of an episode, for a report."""
    return {"seed": result.job.key.seed, "error": result.error, "attempts": result.attempts}


def run_section(results: list[JobResult], pool: PoolConfig, store: EpisodeStore | None, seconds: float) -> dict:
    """How the episodes were had: where they ran, how many came from the store, which were retried and why."""
    return {
        "pool": "local" if pool.ray is None else f"ray ({pool.ray})",
        "workers": pool.workers,
        "timeout_s": pool.timeout_s,
        "retries": pool.retries,
        "store": None if store is None else str(store.root),
        "from_store": sum(result.from_store for result in results),
        "computed": sum(result.episode is not None and not result.from_store for result in results),
        "errors": sum(result.episode is None for result in results),
        "retried": [
            {**result.job.key.as_dict(), "attempts": result.attempts, "faults": result.faults}
            for result in results
            if result.attempts > 1
        ],
        "wall_seconds": round(seconds, 1),
    }


def summarise(episodes: list[dict], errors: int = 0, confidence: float = CONFIDENCE) -> dict:
    """Counts, the success rate with its Wilson interval, medians and failure kinds of finished episodes
    (``errors``: how many ended in an error instead; they count in no rate)."""
    successes = sum(e["success"] for e in episodes)
    interval = wilson_interval(successes, len(episodes), confidence)
    alignment = [e["final_alignment_mm"] for e in episodes if e["final_alignment_mm"] is not None]
    return {
        "episodes": len(episodes),
        "errors": errors,
        "successes": successes,
        "success_rate": interval.rate,
        "success_interval": [round(interval.low, 4), round(interval.high, 4)],
        "confidence": confidence,
        "median_ticks": float(np.median([e["ticks"] for e in episodes])) if episodes else None,
        "median_final_alignment_mm": float(np.median(alignment)) if alignment else None,
        "max_final_alignment_mm": float(np.max(alignment)) if alignment else None,
        **_true_error_summary(episodes),
        "failures": dict(Counter(_reason_kind(e["failure"]) for e in episodes if not e["success"])),
    }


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


class _NoProgress:
    def update(self, count: int = 1) -> None:
        pass


@contextmanager
def _progress(total: int, enabled: bool):
    """A progress bar of episodes (or a stand-in that shows nothing)."""
    if not enabled:
        yield _NoProgress()
        return
    from tqdm import tqdm

    with tqdm(total=total, desc="episodes", unit="ep") as bar:
        yield bar


def summary_table(report: dict) -> str:
    """The report's summary as text."""
    s = report["summary"]
    lines = [
        f"{s['tree']} in {s['world']} ({s['variation']}, sensor {s.get('sensor', 'ideal')}"
        f"{_perturbed(s)}), seeds {s['seeds'][0]}..{s['seeds'][1]}:"
    ]
    if s["episodes"]:
        low, high = s["success_interval"]
        lines.append(
            f"  success {s['successes']}/{s['episodes']} ({100 * s['success_rate']:.0f} %, "
            f"{100 * s['confidence']:.0f} % interval {100 * low:.0f}-{100 * high:.0f} %), median "
            f"{s['median_ticks']:.0f} ticks, final alignment median {_mm(s['median_final_alignment_mm'])} "
            f"max {_mm(s['max_final_alignment_mm'])}"
        )
    else:
        lines.append("  no episode finished")
    if "median_true_error_mm" in s:
        lines.append(
            f"  true error from the reference view: median {s['median_true_error_mm']:.2f} mm, "
            f"max {s['max_true_error_mm']:.2f} mm"
        )
    for reason, count in sorted(s["failures"].items(), key=lambda item: -item[1]):
        lines.append(f"  {count:3d} x {reason}")
    for error in report.get("errors", []):
        lines.append(f"  ERROR seed {error['seed']}: {error['error']}")
    lines += failures_table(report.get("failed", []), s.get("sensor", "ideal"))
    if "run" in report:
        lines.append("  " + run_line(report["run"]))
    return "\n".join(lines)


def _perturbed(summary: dict) -> str:
    """``, perturb NAMES`` for a perturbed evaluation's summary, else nothing."""
    perturb = summary.get("perturb", "none")
    return "" if perturb == "none" else f", perturb {perturb}"


def run_line(run: dict) -> str:
    """How the episodes were had, in one line."""
    retried = f", {len(run['retried'])} retried" if run["retried"] else ""
    errors = f", {run['errors']} ERROR{'S' if run['errors'] != 1 else ''}" if run["errors"] else ""
    return (
        f"{run['computed']} episodes computed on {run['pool']}, {run['from_store']} from the store{retried}{errors}, "
        f"{run['wall_seconds']:.0f} s"
    )


def _mm(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} mm"


def write_report(report: dict, out: Path) -> tuple[Path, Path]:
    """``out`` (JSON) and the plot beside it (same name, .png)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    write_whole(out, json.dumps(report, indent=1))
    plot = out.with_suffix(".png")
    plot_report(report, plot)
    return out, plot


def write_whole(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all (a sibling renamed into place)."""
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(text)
    partial.replace(path)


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
        f"{Path(s['tree']).stem} in {s['world']} ({s['variation']}, sensor {s.get('sensor', 'ideal')}"
        f"{_perturbed(s)}): "
        f"{s['successes']}/{s['episodes']} succeeded"
        + (f", {len(report['errors'])} ended in an error (not plotted)" if report.get("errors") else "")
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
