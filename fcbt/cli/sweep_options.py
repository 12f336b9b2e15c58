"""The options of ``fcbt sweep`` (run by ``fcbt.cli.sweeps``)."""

from __future__ import annotations

from fcbt.cli.catalogue import MAX_TICKS, PERTURBATIONS, SENSORS, VARIATIONS
from fcbt.cli.conventions import (
    BAD_TREE_INPUT,
    EPISODES_MAX,
    TICKS_MAX,
    Later,
    add_command,
    fraction,
    perturbation_list,
    seed,
    whole_number,
)
from fcbt.cli.pool_options import EPISODE_ERRORS, add_pool_arguments


def add_sweep_command(commands) -> None:
    """Add ``sweep`` to the ``fcbt`` sub-command parser."""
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
        "--variations", nargs="+", choices=sorted(VARIATIONS), help="the worlds' variations (default: default)"
    )
    sweep.add_argument("--sensors", nargs="+", choices=SENSORS, help="sensor models (default: ideal)")
    sweep.add_argument(
        "--perturbations",
        nargs="+",
        type=perturbation_list,
        metavar="SET",
        help=f"sets of perturbations, each none or NAME[,NAME...] of {', '.join(PERTURBATIONS)} "
        "(default: none; docs/perturbations.md)",
    )
    sweep.add_argument(
        "--episodes",
        type=whole_number(1, EPISODES_MAX),
        help="seeds per cell: seed, seed + 1, ... (default: the file's seeds, or 10)",
    )
    sweep.add_argument("--seed", type=seed, help="the first seed; episode i uses seed + i (default: 0)")
    sweep.add_argument(
        "--max-ticks", type=whole_number(1, TICKS_MAX), help=f"tick limit per episode (default: {MAX_TICKS})"
    )
    sweep.add_argument("--confidence", type=fraction, help="of the success rates' intervals (default: 0.95)")
    sweep.add_argument("--name", help="the sweep's name (default: the file's name, or sweep)")
    sweep.add_argument("--out", help="report folder (default: out/sweep/<name>)")
    add_pool_arguments(sweep, "OUT/episodes")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(
        handler=Later("fcbt.cli.sweeps", "_sweep"), on_interrupt=Later("fcbt.cli.sweeps", "_sweep_interrupted")
    )
