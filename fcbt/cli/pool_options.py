"""The options that say where ``fcbt eval`` and ``fcbt sweep`` run their episodes and keep them: the local
pool or Ray, the timeout and retries of an attempt, the episode store."""

from __future__ import annotations

import argparse
from pathlib import Path

from fcbt.cli.catalogue import EPISODE_RETRIES, EPISODE_TIMEOUT_S
from fcbt.cli.conventions import RETRIES_MAX, WORKERS_MAX, seconds, whole_number

EPISODE_ERRORS = (
    "an episode ended in an error after every retry (its worker died or it ran past --timeout; the report lists "
    "it), the command was stopped by Ctrl-C or SIGTERM (the finished episodes are kept in the store), or an "
    "internal error"
)


def add_pool_arguments(parser: argparse.ArgumentParser, store_default: str) -> None:
    """--workers, --ray, --timeout, --retries, --store, --rerun."""
    parser.add_argument(
        "--workers",
        type=whole_number(1, WORKERS_MAX),
        help="episodes at once: local worker processes (default 1); with --ray the CPUs of a cluster started for "
        "the run (default all of this machine's) or the tasks at once on a running cluster (default its CPUs)",
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run the episodes as Ray tasks: without ADDRESS on a Ray cluster started on this machine for the run, "
        "with one on the running cluster there (auto: the one started here with `ray start`; HOST:PORT; "
        "ray://HOST:10001); give it after the file or as --ray=ADDRESS (default: the local pool)",
    )
    parser.add_argument(
        "--timeout", type=seconds, default=EPISODE_TIMEOUT_S, metavar="S", help="stop an episode running longer"
    )
    parser.add_argument(
        "--retries",
        type=whole_number(0, RETRIES_MAX),
        default=EPISODE_RETRIES,
        help="attempts after the first for an episode whose worker died or that ran past --timeout",
    )
    parser.add_argument(
        "--store", metavar="DIR", help=f"folder of finished episodes, reused by a re-run (default: {store_default})"
    )
    parser.add_argument("--rerun", action="store_true", help="compute every episode again, replacing the stored ones")


def pool_config(args: argparse.Namespace):
    """The ``PoolConfig`` of the parsed options."""
    from fcbt.evaluation.schedule import PoolConfig

    return PoolConfig(workers=args.workers, ray=args.ray, timeout_s=args.timeout, retries=args.retries)


def kept(store: Path) -> str:
    """What an interrupted eval or sweep kept, for its message."""
    from fcbt.evaluation.episode_store import EpisodeStore

    count = len(EpisodeStore(store)) if store.is_dir() else 0
    if not count:
        return "its workers were stopped; no episode had finished"
    return (
        f"its workers were stopped; {store} keeps the {count} episode{'s' if count != 1 else ''} finished so far, "
        "and the same command computes only the rest"
    )
