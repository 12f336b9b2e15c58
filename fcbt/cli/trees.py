"""The ``fcbt`` commands for task trees: validate, schema, render, run, replay.

Exit codes: 0 success, 1 the tree ran and failed (or the world says the task was not done), 2 bad
usage, 3 the tree did not validate, 4 the run ended by an error or Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INVALID, EXIT_ERROR = 0, 1, 2, 3, 4


def _load(path: str):
    from fcbt.tree.loader import load_tree
    from fcbt.tree.located import TreeValidationError

    try:
        return load_tree(path)
    except TreeValidationError as error:
        print(str(error), file=sys.stderr)
        count = len(error.errors)
        print(f"{path}: {count} error{'s' if count != 1 else ''}", file=sys.stderr)
        return None


def _validate(args: argparse.Namespace) -> int:
    status = EXIT_OK
    for path in args.files:
        tree = _load(path)
        if tree is None:
            status = EXIT_INVALID
        else:
            leaves = sum(1 for node in tree.root.walk() if not node.children)
            print(f"{path}: ok ({leaves} leaves, demo {Path(tree.demo.path).name} with {len(tree.demo)} frames)")
    return status


def _schema(args: argparse.Namespace) -> int:
    from fcbt.tree.spec import json_schema

    text = json.dumps(json_schema(), indent=2)
    if args.out:
        Path(args.out).write_text(text + "\n")
        print(f"wrote {args.out}")
    else:
        print(text)
    return EXIT_OK


def _render(args: argparse.Namespace) -> int:
    from fcbt.tree.render import ascii_tree, render

    tree = _load(args.file)
    if tree is None:
        return EXIT_INVALID
    if args.ascii:
        print(ascii_tree(tree))
    if args.out:
        try:
            render(tree, Path(args.out))
        except (ValueError, OSError, FileNotFoundError) as error:
            print(f"fcbt render: {error}", file=sys.stderr)
            return EXIT_USAGE
        print(f"wrote {args.out}")
    if not args.ascii and not args.out:
        print("fcbt render: give -o FILE.svg|png and/or --ascii", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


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
    for name, ticks in summary.leaf_ticks.items():
        print(f"  {ticks:4d} ticks  {summary.leaf_status.get(name, ''):8s} {name}")


def _run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from dataclasses import asdict

    from fcbt.run.runner import RunConfig
    from fcbt.run.sim import SimWorld, run_in_sim

    tree = _load(args.file)
    if tree is None:
        return EXIT_INVALID
    if not args.sim:
        print(
            "fcbt run: only --sim is available here (real robots: build a Robot and call fcbt.run.runner.run_tree)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    world = args.world or tree.world
    if world is None:
        print(f"fcbt run: {args.file} names no world; pass --world", file=sys.stderr)
        return EXIT_USAGE
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    log = Path(args.log) if args.log else (out / "run.jsonl" if out else None)
    video = Path(args.video) if args.video else (out / "video.mp4" if out else None)
    config = RunConfig(
        max_ticks=args.max_ticks, live_view=None if not args.no_live else False, log_path=log, video_path=video
    )
    episode = run_in_sim(tree, SimWorld(world, args.seed), config)
    summary = episode.summary
    print_summary(summary)
    if episode.true_error_mm is not None:
        print(f"true error from the reference view: {episode.true_error_mm:.2f} mm, {episode.true_error_deg:.2f} deg")
    if out is not None:
        report = {
            "tree": str(args.file),
            "world": world,
            "seed": args.seed,
            "summary": asdict(summary),
            "true_error_mm": episode.true_error_mm,
            "true_error_deg": episode.true_error_deg,
        }
        (out / "report.json").write_text(json.dumps(report, indent=1))
        print(f"wrote {out / 'report.json'}")
    for label, path in (("log", log), ("video", video)):
        if path:
            print(f"wrote {label} {path}")
    if summary.outcome in ("error", "interrupted"):
        return EXIT_ERROR
    return EXIT_OK if summary.succeeded and summary.task_success is not False else EXIT_FAILED


def _eval(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.evaluation.evaluate import EvalConfig, evaluate, summary_table, write_report

    if _load(args.file) is None:
        return EXIT_INVALID
    try:
        config = EvalConfig(args.episodes, args.seed, args.workers, args.variation, args.max_ticks)
        report = evaluate(args.file, config, progress=not args.quiet)
    except ValueError as error:
        print(f"fcbt eval: {error}", file=sys.stderr)
        return EXIT_USAGE
    out = Path(args.out) if args.out else Path("out") / "eval" / f"{Path(args.file).stem}-{args.variation}.json"
    json_path, plot_path = write_report(report, out)
    print(summary_table(report))
    print(f"wrote {json_path} and {plot_path}")
    return EXIT_OK


def _test(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.evaluation.regression import SpecError, check_spec, load_spec

    status = EXIT_OK
    for path in args.specs:
        try:
            result = check_spec(load_spec(path))
        except SpecError as error:
            print(f"{path}: {error}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        print(result.report())
        if not result.passed and status == EXIT_OK:
            status = EXIT_FAILED
    return status


def _replay(args: argparse.Namespace) -> int:
    path = Path(args.log)
    try:
        entries = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except (OSError, json.JSONDecodeError) as error:
        print(f"fcbt replay: {path}: {error}", file=sys.stderr)
        return EXIT_USAGE
    end = None
    for entry in entries:
        if entry.get("event") == "start":
            print(f"run of {entry['tree']} ({entry['name']}), demo {entry['demo']} episode {entry['episode']}")
        elif entry.get("event") == "tick":
            for change in entry["changes"]:
                if args.all or change["to"] in ("SUCCESS", "FAILURE"):
                    print(f"tick {entry['tick']:4d}  {change['node']}: {change['from']} -> {change['to']}")
        elif entry.get("event") == "end":
            end = entry["summary"]
    if end is None:
        print(f"{path}: the run log has no end (the run was cut off)")
        return EXIT_FAILED
    print(f"outcome: {end['outcome']} after {end['ticks']} ticks" + (f"; {end['reason']}" if end["reason"] else ""))
    return EXIT_OK if end["outcome"] == "success" else EXIT_FAILED


def add_tree_commands(commands) -> None:
    """Add validate, schema, render, run and replay to the ``fcbt`` sub-command parser."""
    validate = commands.add_parser("validate", help="check task trees (YAML) without running them; exit 3 if invalid")
    validate.add_argument("files", nargs="+")
    validate.set_defaults(handler=_validate)

    schema = commands.add_parser("schema", help="print the JSON Schema of tree files (for editors)")
    schema.add_argument("--out", help="write it to a file")
    schema.set_defaults(handler=_schema)

    render = commands.add_parser("render", help="draw a task tree as SVG/PNG or text")
    render.add_argument("file")
    render.add_argument("-o", "--out", help="tree.svg or tree.png")
    render.add_argument("--ascii", action="store_true", help="print the tree as text")
    render.set_defaults(handler=_render)

    run = commands.add_parser("run", help="run a task tree (in the robosuite sim with --sim)")
    run.add_argument("file")
    run.add_argument("--sim", action="store_true", help="run in the tree's robosuite world")
    run.add_argument("--world", help="the world (default: the tree's 'world')")
    run.add_argument("--seed", type=int, default=0, help="the world's randomisation seed")
    run.add_argument("--max-ticks", type=int, default=1500)
    run.add_argument("--out", help="folder for video.mp4, run.jsonl and report.json")
    run.add_argument("--video", help="MP4 of demo | live | blend | flow per tick")
    run.add_argument("--log", help="JSON-lines run log")
    run.add_argument("--no-live", action="store_true", help="no live tree view even on a terminal")
    run.set_defaults(handler=_run)

    from fcbt.evaluation.evaluate import VARIATIONS

    evaluation = commands.add_parser("eval", help="run a tree on N randomised worlds; JSON report, table and plot")
    evaluation.add_argument("file")
    evaluation.add_argument("--episodes", type=int, default=10)
    evaluation.add_argument("--seed", type=int, default=0, help="first seed (episode i uses seed + i)")
    evaluation.add_argument("--workers", type=int, default=1, help="parallel processes")
    evaluation.add_argument("--variation", default="default", choices=sorted(VARIATIONS))
    evaluation.add_argument("--max-ticks", type=int, default=400)
    evaluation.add_argument("--out", help="report JSON (default out/eval/<tree>-<variation>.json; plot beside it)")
    evaluation.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluation.set_defaults(handler=_eval)

    test = commands.add_parser("test", help="check tree-level regression specs (*.fcbt.yaml) without pytest")
    test.add_argument("specs", nargs="+")
    test.set_defaults(handler=_test)

    replay = commands.add_parser("replay", help="print the status history of a run log")
    replay.add_argument("log")
    replay.add_argument("--all", action="store_true", help="every status change, not only successes and failures")
    replay.set_defaults(handler=_replay)
