"""A sweep's report: per cell (tree x variation x sensor x perturbations) the success rate with its confidence
interval and the episodes' medians and failure kinds, every episode, every error, and how the run went; as
JSON, a table (trees down, variation/sensor(/perturbations) across) and a plot (success rates with their
intervals, side by side).

Everything but the ``run`` section (where and how fast the episodes ran, which were retried) and the
episodes' ``seconds`` is the same for the same sweep wherever its episodes ran or came from.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from fcbt.evaluation.episode_store import EpisodeStore
from fcbt.evaluation.evaluate import error_entry, run_line, run_section, summarise, write_whole
from fcbt.evaluation.schedule import JobResult, PoolConfig


def sweep_report(spec, cells: list[tuple[object, list[JobResult]]], pool: PoolConfig, store, seconds: float) -> dict:
    """The report of a sweep ``spec`` whose cells ended with these results."""
    report_cells, episodes, errors, every = [], [], [], []
    for cell, results in cells:
        where = {"tree": cell.tree, "variation": cell.variation, "sensor": cell.sensor, "perturb": cell.perturb}
        finished = [result.episode for result in results if result.episode is not None]
        failed = [result for result in results if result.episode is None]
        report_cells.append({**asdict(cell), **summarise(finished, len(failed), spec.confidence)})
        episodes += [{**where, **episode} for episode in finished]
        errors += [{**where, **error_entry(result)} for result in failed]
        every += results
    return {
        "sweep": {
            "name": spec.name,
            "trees": list(spec.labels),
            "variations": list(spec.variations),
            "sensors": list(spec.sensors),
            "perturbations": list(spec.perturbations),
            "seeds": list(spec.seeds),
            "max_ticks": spec.max_ticks,
            "confidence": spec.confidence,
            "episodes": spec.episodes,
        },
        "cells": report_cells,
        "episodes": episodes,
        "errors": errors,
        "run": run_section(every, pool, store if isinstance(store, EpisodeStore) else None, seconds),
    }


def _rate(cell: dict) -> str:
    if not cell["episodes"]:
        text = "no episode"
    else:
        low, high = cell["success_interval"]
        rate = 100 * cell["success_rate"]
        text = f"{cell['successes']}/{cell['episodes']} {rate:3.0f}% [{100 * low:.0f}-{100 * high:.0f}]"
    return text + (f" +{cell['errors']} err" if cell["errors"] else "")


def _perturbations(sweep: dict) -> list[str]:
    """The sweep's perturbation sets (a report written before sweeps had them: none)."""
    return sweep.get("perturbations", ["none"])


def _cells(report: dict) -> dict[tuple[str, str, str, str], dict]:
    return {(c["tree"], c["variation"], c["sensor"], c.get("perturb", "none")): c for c in report["cells"]}


def _where(entry: dict) -> str:
    """A cell's variation/sensor, and its perturbations when it has any."""
    perturb = entry.get("perturb", "none")
    return f"{entry['variation']}/{entry['sensor']}" + ("" if perturb == "none" else f"/{perturb}")


def sweep_table(report: dict) -> str:
    """The success rates as text: a row per tree, a column per variation/sensor(/perturbations), then the
    run's line and every error."""
    sweep = report["sweep"]
    perturbations = _perturbations(sweep)
    columns = [
        {"variation": variation, "sensor": sensor, "perturb": perturb}
        for variation in sweep["variations"]
        for sensor in sweep["sensors"]
        for perturb in perturbations
    ]
    cells = _cells(report)
    header = ["tree", *(_where(column) for column in columns)]
    rows = [
        [tree, *(_rate(cells[(tree, column["variation"], column["sensor"], column["perturb"])]) for column in columns)]
        for tree in sweep["trees"]
    ]
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]
    seeds = sweep["seeds"]
    sets = "" if perturbations == ["none"] else f"{len(perturbations)} perturbation sets x "
    lines = [
        f"sweep {sweep['name']}: {len(sweep['trees'])} trees x {len(sweep['variations'])} variations x "
        f"{len(sweep['sensors'])} sensors x {sets}{len(seeds)} seeds ({seeds[0]}..{seeds[-1]}) = "
        f"{sweep['episodes']} episodes, at most {sweep['max_ticks']} ticks each; successes, rate "
        f"[{100 * sweep['confidence']:.0f} % Wilson interval]",
        *(
            "  ".join(value.ljust(width) for value, width in zip(row, widths, strict=True)).rstrip()
            for row in [header, *rows]
        ),
    ]
    lines += [f"ERROR {e['tree']} {_where(e)} seed {e['seed']}: {e['error']}" for e in report["errors"]]
    lines.append(run_line(report["run"]))
    return "\n".join(lines)


def plot_sweep(report: dict, path: Path) -> None:
    """Bars of success rate per tree, grouped by variation (and perturbations), one panel per sensor, each with
    its interval and its successes/episodes; drawn with matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = report["sweep"]
    trees, sensors = sweep["trees"], sweep["sensors"]
    perturbations = _perturbations(sweep)
    groups = [(variation, perturb) for variation in sweep["variations"] for perturb in perturbations]
    cells = _cells(report)
    width = 0.8 / len(trees)
    figure, axes = plt.subplots(
        1,
        len(sensors),
        figsize=(2.0 + len(sensors) * max(3.5, 0.6 * len(groups) * len(trees)), 5.0),
        sharey=True,
        squeeze=False,
    )
    colours = plt.get_cmap("tab10")
    stems = [Path(tree).stem for tree in trees]
    names = stems if len(set(stems)) == len(stems) else trees
    for axis, sensor in zip(axes[0], sensors, strict=True):
        for index, tree in enumerate(trees):
            xs, rates, below, above, notes, tops = [], [], [], [], [], []
            for position, (variation, perturb) in enumerate(groups):
                cell = cells[(tree, variation, sensor, perturb)]
                rate = 100 * (cell["success_rate"] or 0.0)
                low, high = (100 * bound for bound in cell["success_interval"])
                xs.append(position - 0.4 + width * (index + 0.5))
                rates.append(rate)
                below.append(rate - low)
                above.append(high - rate)
                tops.append(high)
                errors = f"\n+{cell['errors']} err" if cell["errors"] else ""
                notes.append(f"{cell['successes']}/{cell['episodes']}{errors}")
            axis.bar(xs, rates, width * 0.92, color=colours(index % 10), label=names[index])
            axis.errorbar(xs, rates, yerr=[below, above], fmt="none", ecolor="black", capsize=3, linewidth=1)
            axis.scatter(xs, rates, marker="_", s=300, linewidths=3, color=colours(index % 10), zorder=3)  # 0 % too
            for x, top, note in zip(xs, tops, notes, strict=True):
                axis.text(x, top + 1.5, note, ha="center", va="bottom", fontsize=7)
        labels = [variation if perturb == "none" else f"{variation}\n{perturb}" for variation, perturb in groups]
        axis.set_xticks(range(len(groups)), labels)
        axis.set_title(f"sensor {sensor}")
        axis.set_ylim(0, 122)
        axis.set_yticks(range(0, 101, 20))
        axis.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel(f"success rate, % ({100 * sweep['confidence']:.0f} % Wilson interval)")
    axes[0][-1].legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncols=min(len(trees), 4), fontsize=8)
    seeds = sweep["seeds"]
    figure.suptitle(
        f"{sweep['name']}: {len(seeds)} seeds ({seeds[0]}..{seeds[-1]}) per bar, at most {sweep['max_ticks']} ticks"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_sweep_report(report: dict, out: Path) -> tuple[Path, Path, Path]:
    """``out/report.json``, ``out/report.txt`` (the table) and ``out/report.png`` (the plot), each whole."""
    out.mkdir(parents=True, exist_ok=True)
    json_path, table_path, plot_path = out / "report.json", out / "report.txt", out / "report.png"
    write_whole(json_path, json.dumps(report, indent=1))
    write_whole(table_path, sweep_table(report) + "\n")
    partial = plot_path.with_name(f".{plot_path.stem}.partial.png")
    plot_sweep(report, partial)
    partial.replace(plot_path)
    return json_path, table_path, plot_path
