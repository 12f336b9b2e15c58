"""``fcbt sweep``: trees x variations x sensor models x seeds, from the command line or a sweep file, on the
local pool or Ray; one report comparing them (JSON, table, plot), the episodes kept in a store."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from fcbt.cli.conventions import (
    BAD_TREE_INPUT,
    EPISODES_MAX,
    EXIT_ERROR,
    EXIT_OK,
    TICKS_MAX,
    add_command,
    fraction,
    seed,
    whole_number,
)
from fcbt.cli.pool_options import EPISODE_ERRORS, add_pool_arguments, kept, pool_config
from fcbt.errors import UsageError


def _spec(args: argparse.Namespace):
    """The sweep the file and the options describe (the options replace what the file says)."""
    from fcbt.evaluation.sweep import SweepSpec
    from fcbt.evaluation.sweep_file import load_sweep

    if args.file is None and not args.trees:
        raise UsageError("give a sweep file or --trees")
    base = load_sweep(args.file) if args.file else None
    if args.seed is not None and args.episodes is None:
        args.episodes = len(base.seeds) if base is not None else 10
    options = {}
    if args.trees:
        options |= {"trees": tuple(Path(tree) for tree in args.trees), "labels": tuple(args.trees)}
    elif base is not None:
        options |= {"trees": base.trees, "labels": base.labels}
    for name in ("variations", "sensors", "max_ticks", "name", "confidence"):
        given = getattr(args, name)
        if given is not None:
            options[name] = tuple(given) if isinstance(given, list) else given
        elif base is not None:
            options[name] = getattr(base, name)
    if args.episodes is not None:
        start = 0 if args.seed is None else args.seed
        options["seeds"] = tuple(range(start, start + args.episodes))
    elif base is not None:
        options["seeds"] = base.seeds
    return SweepSpec(**options)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", name).strip("-") or "sweep"


def _paths(args: argparse.Namespace, name: str) -> tuple[Path, Path]:
    """The report folder and the episode store."""
    out = Path(args.out) if args.out else Path("out") / "sweep" / _slug(name)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    return out, Path(args.store) if args.store else out / "episodes"


def _sweep(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.evaluation.episode_store import EpisodeStore
    from fcbt.evaluation.sweep import run_sweep
    from fcbt.evaluation.sweep_report import sweep_table, write_sweep_report

    spec = _spec(args)
    out, store = _paths(args, spec.name)
    args.store_path = store  # for the interruption's message
    bar = None

    def started(pool) -> None:
        nonlocal bar
        if not args.quiet:
            from tqdm import tqdm

            print(f"sweep {spec.name}: {spec.episodes} episodes on {pool.describe()}; episodes kept in {store}")
            bar = tqdm(total=spec.episodes, initial=done[0], desc="episodes", unit="ep")

    done = [0]

    def finished(result) -> None:
        done[0] += 1
        if bar is not None:
            bar.update()

    try:
        report = run_sweep(spec, pool_config(args), EpisodeStore(store), args.rerun, finished, started)
    finally:
        if bar is not None:
            bar.close()
    paths = write_sweep_report(report, out)
    print(sweep_table(report))
    print(f"wrote {', '.join(str(path) for path in paths)}")
    if report["errors"]:
        print(f"fcbt sweep: {len(report['errors'])} episodes ended in an error (listed above)", file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK


def _sweep_interrupted(args: argparse.Namespace, stop: KeyboardInterrupt) -> str:
    store = getattr(args, "store_path", None)
    return "no episode had started" if store is None else kept(store) + "; no report was written"


def add_sweep_command(commands) -> None:
    """Add ``sweep`` to the ``fcbt`` sub-command parser."""
    from fcbt.hw.sensor.presets import preset_names
    from fcbt.hw.sim.worlds.world import variation_names
    from fcbt.run.observer import RunConfig

    sweep = add_command(
        commands,
        "sweep",
        "run trees x variations x sensors x seeds (local processes or Ray); one report comparing them",
        "Run every tree in every variation through every sensor model at every seed, on local worker processes "
        "or as Ray tasks (--ray); each finished episode is stored as it finishes, so that running the same "
        "sweep again computes only what is missing. Writes OUT/report.json, report.txt (the table) and "
        "report.png (success rates with their confidence intervals). Options replace what the sweep file says.",
        ok="every episode finished (whatever its outcome)",
        usage=BAD_TREE_INPUT,
        invalid="a tree did not validate (a tree file that is not valid YAML included)",
        error=EPISODE_ERRORS,
    )
    sweep.add_argument("file", nargs="?", help="a sweep file (YAML: fcbt_sweep: 1, trees, seeds, ...; docs/sweeps.md)")
    sweep.add_argument("--trees", nargs="+", metavar="TREE", help="tree files (default: the sweep file's)")
    sweep.add_argument(
        "--variations", nargs="+", choices=sorted(variation_names()), help="the worlds' variations (default: default)"
    )
    sweep.add_argument("--sensors", nargs="+", choices=preset_names(), help="sensor models (default: ideal)")
    sweep.add_argument(
        "--episodes",
        type=whole_number(1, EPISODES_MAX),
        help="seeds per cell: seed, seed + 1, ... (default: the file's seeds, or 10)",
    )
    sweep.add_argument("--seed", type=seed, help="the first seed; episode i uses seed + i (default: 0)")
    sweep.add_argument(
        "--max-ticks", type=whole_number(1, TICKS_MAX), help=f"tick limit per episode (default: {RunConfig.max_ticks})"
    )
    sweep.add_argument("--confidence", type=fraction, help="of the success rates' intervals (default: 0.95)")
    sweep.add_argument("--name", help="the sweep's name (default: the file's name, or sweep)")
    sweep.add_argument("--out", help="report folder (default: out/sweep/<name>)")
    add_pool_arguments(sweep, "OUT/episodes")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(handler=_sweep, on_interrupt=_sweep_interrupted)
