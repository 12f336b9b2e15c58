"""``fcbt sweep``: trees x variations x sensor models x seeds, from the command line or a sweep file, on the
local pool or Ray; one report comparing them (JSON, table, plot), the episodes kept in a store."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from fcbt.cli.conventions import (
    EXIT_ERROR,
    EXIT_OK,
)
from fcbt.cli.pool_options import kept, pool_config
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
    if args.perturbations is not None:
        args.perturbations = [",".join(names) or "none" for names in args.perturbations]
    for name in ("variations", "sensors", "perturbations", "max_ticks", "name", "confidence"):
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
