"""The options of the ``fcbt`` commands that run task trees and look at runs: run, eval, test, log and view (run
by ``fcbt.cli.runs``)."""

from __future__ import annotations

from fcbt.cli.catalogue import MAX_TICKS, VARIATIONS
from fcbt.cli.conventions import (
    BAD_TREE_INPUT,
    EPISODES_MAX,
    TICKS_MAX,
    Later,
    add_command,
    add_perturb_argument,
    add_sensor_argument,
    fraction,
    seed,
    whole_number,
)
from fcbt.cli.pool_options import EPISODE_ERRORS, add_pool_arguments


def _add_run(commands, max_ticks: int) -> None:
    run = add_command(
        commands,
        "run",
        "run a task tree (in the robosuite sim with --sim, on a real or emulated cell with --robot LAB.yaml)",
        ok="the tree succeeded (and the world says the task was done)",
        failed="the tree failed, ran out of ticks, or the world says the task was not done",
        usage=BAD_TREE_INPUT,
        invalid="the tree did not validate (a tree file that is not valid YAML included)",
        error="the run ended by an error, Ctrl-C or SIGTERM (robot stopped, log and report written), or an "
        "internal error",
    )
    run.add_argument("file", help="the tree file")
    run.add_argument("--sim", action="store_true", help="run in the tree's robosuite world")
    run.add_argument("--robot", metavar="LAB", help="run on the cell a lab file describes (real or emulated)")
    run.add_argument(
        "--dry-run", action="store_true", help="with --robot: check the tree and the lab file, connect nothing"
    )
    run.add_argument(
        "--world", help="the world to run in (default: the tree's 'world'; with --robot: an emulated lab's, see below)"
    )
    run.add_argument("--seed", type=seed, help="the world's randomisation seed (default 0)")
    run.add_argument("--variation", choices=sorted(VARIATIONS), help="the world's variation (default: default)")
    run.add_argument(
        "--max-ticks", type=whole_number(1, TICKS_MAX), default=max_ticks, help="stop after this many ticks"
    )
    add_sensor_argument(
        run,
        "the wrist camera's sensor model (docs/sensors.md; default ideal: the renderer's perfect frames). With "
        "--robot, --world, --seed, --variation and --sensor set an emulated lab's world in place of its "
        "emulate section's (the world: the tree's where the tree names one); a real cell takes none of them",
        default=None,
    )
    add_perturb_argument(run)
    run.add_argument("--out", help="folder for video.mp4, run.rrd, run.jsonl and report.json (default: none)")
    run.add_argument(
        "--video",
        help="H.264 MP4 of demo | live | blend | flow | third person | status per tick (default: OUT/video.mp4 "
        "or none)",
    )
    run.add_argument("--rrd", help="Rerun recording of the run, for 'fcbt view' (default: OUT/run.rrd or none)")
    run.add_argument("--log", help="JSON-lines run log (default: OUT/run.jsonl or none)")
    run.add_argument("--no-live", action="store_true", help="no live tree view even on a terminal")
    run.set_defaults(handler=Later("fcbt.cli.runs", "_run"), on_interrupt=Later("fcbt.cli.runs", "_run_interrupted"))


def _add_eval(commands, max_ticks: int) -> None:
    evaluation = add_command(
        commands,
        "eval",
        "run a tree on N randomised worlds (local processes or Ray); JSON report, table and plot",
        ok="evaluated, and the success rate reached --min-success",
        failed="the success rate is below --min-success",
        usage=BAD_TREE_INPUT,
        invalid="the tree did not validate (a tree file that is not valid YAML included)",
        error=EPISODE_ERRORS,
    )
    evaluation.add_argument("file", help="the tree file")
    evaluation.add_argument("--episodes", type=whole_number(1, EPISODES_MAX), default=10, help="episodes to run")
    evaluation.add_argument("--seed", type=seed, default=0, help="first seed (episode i uses seed + i)")
    evaluation.add_argument("--variation", default="default", choices=sorted(VARIATIONS), help="the worlds' variation")
    evaluation.add_argument(
        "--max-ticks", type=whole_number(1, TICKS_MAX), default=max_ticks, help="tick limit per episode"
    )
    add_sensor_argument(evaluation)
    add_perturb_argument(evaluation)
    evaluation.add_argument(
        "--min-success",
        type=fraction,
        default=0.0,
        metavar="RATE",
        help="exit 1 if the success rate (0..1) is below it",
    )
    evaluation.add_argument("--out", help="report JSON (default: out/eval/<tree>-<variation>.json; plot beside it)")
    add_pool_arguments(evaluation, "the report's path with .episodes for .json")
    evaluation.add_argument(
        "--save-failures",
        action="store_true",
        help="replay every failed episode with its video, recording, log and report into "
        "<report>.failures/seed-N/ (the command the report gives for it)",
    )
    evaluation.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluation.set_defaults(
        handler=Later("fcbt.cli.runs", "_eval"), on_interrupt=Later("fcbt.cli.runs", "_eval_interrupted")
    )


def _add_log(commands) -> None:
    logged = {"ok": "the run succeeded", "failed": "the run failed or the log has no end"}
    for name, summary, handler in (
        ("log", "print the status history of a run log", Later("fcbt.cli.runs", "_log")),
        ("replay", "deprecated name of 'fcbt log'", Later("fcbt.cli.runs", "_replay_alias")),
    ):
        log = add_command(commands, name, summary, **logged)
        log.add_argument("log", help="the run log (run.jsonl)")
        log.add_argument("--all", action="store_true", help="every status change, not only successes and failures")
        log.set_defaults(handler=handler)


def _add_view(commands) -> None:
    view = add_command(
        commands,
        "view",
        "open a run's Rerun recording (run.rrd) in the Rerun viewer",
        ok="the viewer opened (and was closed), or --dry-run printed its command",
        failed="the viewer ended with an error",
    )
    view.add_argument("run", help="the run's --out folder, or an .rrd file")
    view.add_argument("--dry-run", action="store_true", help="print the viewer command instead of running it")
    view.set_defaults(handler=Later("fcbt.cli.runs", "_view"))


def add_run_commands(commands) -> None:
    """Add run, eval, test, log and view to the ``fcbt`` sub-command parser."""
    _add_run(commands, MAX_TICKS)
    _add_eval(commands, MAX_TICKS)
    test = add_command(
        commands,
        "test",
        "check tree-level regression specs (*.fcbt.yaml) without pytest",
        ok="every spec passed",
        failed="a spec did not pass",
    )
    test.add_argument("specs", nargs="+", help="spec files")
    test.set_defaults(handler=Later("fcbt.cli.runs", "_test"))
    _add_log(commands)
    _add_view(commands)
