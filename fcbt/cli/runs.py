"""The ``fcbt`` commands that run task trees and look at runs: run, eval, test, log (which prints a run log back)
and view."""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from fcbt.cli.conventions import (
    EXIT_ERROR,
    EXIT_FAILED,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_USAGE,
)
from fcbt.cli.lab_options import SIM_WORLD_DEFAULTS, with_emulation_options
from fcbt.cli.pool_options import kept, pool_config
from fcbt.cli.trees import load, within_range
from fcbt.errors import UsageError
from fcbt.run.viewer import RRD_NAME

if TYPE_CHECKING:
    from fcbt.run.observer import RunConfig


def print_summary(summary) -> None:
    task = "" if summary.task_success is None else f", task {'done' if summary.task_success else 'NOT done'}"
    print(f"outcome: {summary.outcome}{task} after {summary.ticks} ticks, {summary.seconds:.1f} s")
    if summary.reason:
        print(f"reason: {summary.reason}")
    if summary.last_alignment:
        alignment = summary.last_alignment
        if "translation_mm" in alignment:
            print(
                f"last alignment: frame {alignment['frame']}, {alignment['translation_mm']:.2f} mm, "
                f"{alignment['rotation_deg']:.2f} deg"
            )
    for node_id, ticks in summary.leaf_ticks.items():
        print(f"  {ticks:4d} ticks  {summary.leaf_status.get(node_id, ''):8s} {summary.leaf_names[node_id]}")


def _write_report(
    out: Path, args: argparse.Namespace, world: str | None, summary, episode=None, robot=None, lab=None
) -> Path:
    """``out/report.json``: the tree, world, seed, variation, sensor, perturbations, summary, (sim) true error
    and what the perturbations changed, (on a lab's cell) the lab file, the faults injected and the arm
    driver's command log, written whole or not at all. On a lab's cell the world, seed, variation and sensor
    are those of its emulation (null on a real cell)."""
    from dataclasses import asdict

    if lab is None:
        seed, variation, sensor, perturb = args.seed, args.variation, args.sensor, ",".join(args.perturb) or "none"
    else:
        emulate = lab.emulate
        seed, variation, sensor = (
            (None, None, None) if emulate is None else (emulate.seed, emulate.variation, emulate.sensor)
        )
        perturb = None
    report = {
        "tree": str(args.file),
        "world": world,
        "seed": seed,
        "variation": variation,
        "sensor": sensor,
        "perturb": perturb,
        "summary": asdict(summary),
        "true_error_mm": episode.true_error_mm if episode else None,
        "true_error_deg": episode.true_error_deg if episode else None,
        "perturbations": episode.perturbations if episode else [],
    }
    if robot is not None:
        report.update(lab=str(args.robot), faults=robot.faults, arm_log=robot.arm_log)
        report.update(fault_detected_after_s=robot.fault_detected_after_s, stop_after_fault_s=robot.stop_after_fault_s)
    path = out / "report.json"
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(json.dumps(report, indent=1))
    partial.replace(path)
    return path


def _under_a_file(path: Path) -> Path | None:
    """The file that ``path`` would have to be written under (its nearest existing ancestor, when that is
    not a folder), or None."""
    for ancestor in path.absolute().parents:
        if ancestor.exists():
            return ancestor if not ancestor.is_dir() else None
    return None


def _output_paths(args: argparse.Namespace) -> tuple[Path | None, Path | None, Path | None, Path | None]:
    """The run's output folder, log, video and Rerun recording; UsageError, before anything runs, if one
    is a folder where a file is meant, the other way round, or under a file."""
    out = Path(args.out) if args.out else None
    log = Path(args.log) if args.log else (out / "run.jsonl" if out else None)
    video = Path(args.video) if args.video else (out / "video.mp4" if out else None)
    rrd = Path(args.rrd) if args.rrd else (out / RRD_NAME if out else None)
    if out is not None and out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    files = (("--log", log), ("--video", video), ("--rrd", rrd))
    for flag, path in files:
        if path is not None and path.is_dir():
            raise UsageError(f"{flag} {path} is a folder, not a file")
    for flag, path in (("--out", out), *files):
        blocking = _under_a_file(path) if path is not None else None
        if blocking is not None:
            raise UsageError(f"{flag} {path} cannot be written: {blocking} is a file, not a folder")
    return out, log, video, rrd


EMULATION_OPTIONS = ("world", "seed", "variation", "sensor")


def _with_sim_defaults(args: argparse.Namespace) -> argparse.Namespace:
    """The command line with the simulated world's settings that were not given at their defaults."""
    given = vars(args)
    return argparse.Namespace(**{**given, **{k: v for k, v in SIM_WORLD_DEFAULTS.items() if given.get(k) is None}})


def _with_emulation_options(lab, args: argparse.Namespace, tree_world: str | None):
    """The lab with its emulated world set by ``--world``, ``--seed``, ``--variation`` and ``--sensor`` where
    given (the world: else the tree's, where it names one); UsageError for any of them, or ``--perturb``, on
    a real cell."""
    given = {name: getattr(args, name) for name in EMULATION_OPTIONS if getattr(args, name) is not None}
    if args.perturb:
        raise UsageError(f"--perturb is for --sim; the cell of {args.robot} has no perturbations")
    if lab.emulate is not None and "world" not in given and tree_world is not None:
        given["world"] = tree_world
    return with_emulation_options(lab, args.robot, given)


def _run_interrupted(args: argparse.Namespace, stop: KeyboardInterrupt) -> str:
    """A run stopped before its first tick (while starting up): its report and log end line say so."""
    from fcbt import interrupt
    from fcbt.run.observer import RunSummary
    from fcbt.run.run_log import RunLog

    args = args if args.robot else _with_sim_defaults(args)
    out, log, _, _ = _output_paths(args)
    summary = RunSummary("interrupted", 0, 0.0, reason=f"{interrupt.reason(stop)} before the run started")
    written = []
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        written.append(str(_write_report(out, args, args.world, summary)))
    if log is not None:
        RunLog(log).on_end(summary)
        written.append(str(log))
    return f"wrote {' and '.join(written)}" if written else "nothing was written"


def _run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    out, log, video, rrd = _output_paths(args)
    if args.sim == bool(args.robot):
        print("fcbt run: say where to run: --sim (the tree's simulated world) or --robot LAB.yaml", file=sys.stderr)
        return EXIT_USAGE
    if args.dry_run and not args.robot:
        print("fcbt run: --dry-run goes with --robot (it checks a lab file and connects nothing)", file=sys.stderr)
        return EXIT_USAGE
    if args.robot:
        return _run_on_robot(args, out, log, video, rrd)
    args = _with_sim_defaults(args)
    from fcbt.run.sim import SimWorld, run_in_sim

    tree = load(args.file)
    if tree is None:
        return EXIT_INVALID
    if not within_range(tree, args.sensor):
        print(f"fcbt run: {args.file} cannot see what it aligns to through {args.sensor}; not run", file=sys.stderr)
        return EXIT_INVALID
    world = args.world or tree.world
    if world is None:
        print(f"fcbt run: {args.file} names no world; pass --world", file=sys.stderr)
        return EXIT_USAGE
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    config = _run_config(args, log, video, rrd)
    sim_world = SimWorld(world, args.seed, args.variation, args.sensor, perturb=args.perturb)
    episode = run_in_sim(tree, sim_world, config)
    summary = episode.summary
    print_summary(summary)
    for event in episode.perturbations:
        print(f"perturbation: {_event_line(event)}")
    if episode.true_error_mm is not None:
        print(f"true error from the reference view: {episode.true_error_mm:.2f} mm, {episode.true_error_deg:.2f} deg")
    if out is not None:
        print(f"wrote {_write_report(out, args, world, summary, episode)}")
    for label, path in (("log", log), ("video", video), ("recording", rrd)):
        if path:
            print(f"wrote {label} {path}")
    if summary.outcome in ("error", "interrupted"):
        return EXIT_ERROR
    return EXIT_OK if summary.succeeded and summary.task_success is not False else EXIT_FAILED


def _run_config(args: argparse.Namespace, log: Path | None, video: Path | None, rrd: Path | None) -> RunConfig:
    """The run's settings from the command line: tick limit, live view and the outputs to write."""
    from fcbt.run.observer import RunConfig

    live_view = None if not args.no_live else False
    return RunConfig(max_ticks=args.max_ticks, live_view=live_view, log_path=log, video_path=video, rrd_path=rrd)


def _run_on_robot(
    args: argparse.Namespace, out: Path | None, log: Path | None, video: Path | None, rrd: Path | None
) -> int:
    """``fcbt run TREE --robot LAB.yaml``: the tree on the lab's cell (real or emulated); ``--dry-run``
    validates both files and says what it would connect, connecting nothing."""
    from fcbt.lab.cell import plan
    from fcbt.lab.lab_file import load_lab

    lab = load_lab(args.robot)  # a LabFileError lists every problem (exit 3)
    tree = load(args.file)
    if tree is None:
        return EXIT_INVALID
    lab = _with_emulation_options(lab, args, tree.world)
    if lab.emulate is not None and not within_range(tree, lab.emulate.sensor):
        print(
            f"fcbt run: {args.file} cannot see what it aligns to through {lab.emulate.sensor}; not run", file=sys.stderr
        )
        return EXIT_INVALID
    demo_camera = tree.demo.info.camera
    if (lab.camera.width, lab.camera.height) != (demo_camera.width, demo_camera.height):
        print(
            f"fcbt run: {args.robot}: camera is {lab.camera.width}x{lab.camera.height}, the demo of {args.file} "
            f"was recorded at {demo_camera.width}x{demo_camera.height}; not run",
            file=sys.stderr,
        )
        return EXIT_INVALID
    for line in plan(lab):
        print(line)
    if args.dry_run:
        print(f"dry run: {args.file} and {args.robot} are valid; nothing was connected")
        return EXIT_OK
    from fcbt.lab.lab_run import run_on_lab

    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    config = _run_config(args, log, video, rrd)
    episode = run_on_lab(tree, lab, config)
    summary = episode.summary
    print_summary(summary)
    if episode.calibration_error is not None:
        millimetres, degrees = episode.calibration_error
        print(f"T_tcp_cam is {millimetres:.1f} mm, {degrees:.2f} deg from the emulated camera's true mounting")
    if episode.stop_after_fault_s is not None:
        print(f"arm stopped {episode.stop_after_fault_s * 1e3:.0f} ms after the fault struck")
    world = lab.emulate.world if lab.emulate is not None else None
    if out is not None:
        print(f"wrote {_write_report(out, args, world, summary, robot=episode, lab=lab)}")
    for label, path in (("log", log), ("video", video), ("recording", rrd)):
        if path and path.exists():
            print(f"wrote {label} {path}")
    if summary.outcome in ("error", "interrupted"):
        return EXIT_ERROR
    return EXIT_OK if summary.succeeded and summary.task_success is not False else EXIT_FAILED


def _event_line(event: dict) -> str:
    """One perturbation event in words: tick, kind, object and what it did."""
    details = ", ".join(f"{key} {value}" for key, value in event.items() if key not in ("tick", "kind", "object"))
    return f"tick {event['tick']} {event['kind']} {event['object']}" + (f": {details}" if details else "")


def _eval_out(args: argparse.Namespace) -> tuple[Path, Path]:
    """The report's path and the episode store's (beside it unless --store)."""
    suffix = "" if args.sensor == "ideal" else f"-{args.sensor}"
    suffix += "".join(f"-{name}" for name in args.perturb)
    out = Path(args.out) if args.out else Path("out") / "eval" / f"{Path(args.file).stem}-{args.variation}{suffix}.json"
    return out, Path(args.store) if args.store else out.with_suffix(".episodes")


def _eval(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.evaluation.episode_store import EpisodeStore
    from fcbt.evaluation.evaluate import EvalConfig, evaluate, summary_table, write_report
    from fcbt.evaluation.failures import failed_episodes, save_failures

    tree = load(args.file, fast=True)
    if tree is None:
        return EXIT_INVALID
    if tree.world is None:
        print(f"fcbt eval: {args.file} names no world to evaluate in", file=sys.stderr)
        return EXIT_USAGE
    config = EvalConfig(args.episodes, args.seed, args.variation, args.max_ticks, args.sensor, args.perturb)
    out, store = _eval_out(args)
    report = evaluate(args.file, config, not args.quiet, pool_config(args), EpisodeStore(store), args.rerun)
    report["failed"] = failed_episodes(report, out.with_suffix(".failures"))
    if args.save_failures and report["failed"]:
        for entry, code in zip(report["failed"], save_failures(report["failed"], args.workers or 1), strict=True):
            entry["replay_exit_code"] = code
    json_path, plot_path = write_report(report, out)
    print(summary_table(report))
    print(f"wrote {json_path} and {plot_path}")
    if args.save_failures and report["failed"]:
        print(f"wrote the replays of {len(report['failed'])} failed episodes under {out.with_suffix('.failures')}")
    if report["errors"]:
        print(f"fcbt eval: {len(report['errors'])} episodes ended in an error (listed in the report)", file=sys.stderr)
        return EXIT_ERROR
    rate = report["summary"]["success_rate"]
    if rate < args.min_success:
        print(f"fcbt eval: success rate {rate:.2f} is below --min-success {args.min_success:.2f}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _eval_interrupted(args: argparse.Namespace, stop: KeyboardInterrupt) -> str:
    """An evaluation stopped part-way: its workers are gone; the store keeps what finished, no report."""
    return kept(_eval_out(args)[1]) + "; no report was written"


def _test(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.evaluation.regression import SpecError, check_spec, load_spec

    status = EXIT_OK
    for path in args.specs:
        try:
            result = check_spec(load_spec(path))
        except SpecError as error:
            print(f"fcbt test: {error}", file=sys.stderr)  # the error names the file
            status = EXIT_USAGE
            continue
        print(result.report())
        if not result.passed and status == EXIT_OK:
            status = EXIT_FAILED
    return status


def _print_change(entry: dict, every: bool) -> None:
    for change in entry["changes"]:
        if every or change["to"] in ("SUCCESS", "FAILURE"):
            print(f"tick {entry['tick']:4d}  {change['node']}: {change['from']} -> {change['to']}")


def _log(args: argparse.Namespace) -> int:
    from fcbt.run.run_log import read_run_log

    path = Path(args.log)
    entries = read_run_log(path)
    end = None
    for entry in entries:
        if entry.get("event") == "start":
            print(f"run of {entry['tree']} ({entry['name']}), demo {entry['demo']} episode {entry['episode']}")
        elif entry.get("event") == "tick":
            _print_change(entry, args.all)
        elif entry.get("event") == "end":
            end = entry["summary"]
    if end is None:
        print(f"{path}: the run log has no end (the run was cut off)")
        return EXIT_FAILED
    print(f"outcome: {end['outcome']} after {end['ticks']} ticks" + (f"; {end['reason']}" if end["reason"] else ""))
    return EXIT_OK if end["outcome"] == "success" else EXIT_FAILED


def _view(args: argparse.Namespace) -> int:
    from fcbt.run import viewer

    command = viewer.viewer_command(Path(args.run))
    if args.dry_run:
        print(shlex.join(command))  # pasted into a shell, it runs this command and no other
        return EXIT_OK
    return EXIT_OK if viewer.open_viewer(command) == 0 else EXIT_FAILED


def _replay_alias(args: argparse.Namespace) -> int:
    print("fcbt replay is deprecated and will be removed: use fcbt log", file=sys.stderr)
    return _log(args)
