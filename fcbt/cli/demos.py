"""The ``fcbt`` commands for demo data: record, convert (folder, robomimic, flowcontrol, lerobot), demo info / show /
mask / upgrade."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path

from fcbt.cli.conventions import (
    EXIT_OK,
    EXIT_USAGE,
    FPS_MAX,
    PIXELS_MAX,
    RECORD_EPISODES_MAX,
    add_command,
    add_sensor_argument,
    field_of_view_deg,
    finite_number,
    non_negative_int,
    port,
    seed,
    whole_number,
)
from fcbt.errors import UsageError

EDITOR_PORT = 8765


def _record_on_robot(args: argparse.Namespace) -> int:
    """``fcbt record --robot LAB.yaml``: demonstrations on the lab's cell, driven by the teleoperator."""
    from contextlib import ExitStack

    from fcbt.hw.teleop import KeyboardTeleop
    from fcbt.lab.lab_file import load_lab
    from fcbt.lab.lab_record import record_on_lab

    if args.world is not None or not args.task:
        raise UsageError("with --robot, name no world and give --task (the task string of every frame)")
    lab = load_lab(args.robot)
    if args.teleop == "scripted-hand" and lab.emulate is None:
        raise UsageError(f"--teleop scripted-hand needs an emulated cell; {args.robot} has no emulate section")
    args.episodes_saved = 0

    def saved(message: str) -> None:
        args.episodes_saved += 1  # what an interruption keeps (_record_interrupted)
        print(message)

    with ExitStack() as stack:
        if args.teleop == "scripted-hand":
            from fcbt.hw.emulated.hand import ScriptedHand

            def teleop_for(emulators):
                return ScriptedHand(emulators.world)

        else:
            keyboard = stack.enter_context(KeyboardTeleop(moves=args.teleop == "keyboard"))

            def teleop_for(emulators):
                print("demonstrate, then press Enter to end the episode")
                return keyboard

        info = record_on_lab(
            lab, args.out, teleop_for, args.task, args.episodes, overwrite=args.overwrite, progress=saved
        )
    print(f"wrote {args.out}: {info.n_episodes} episodes, {info.n_frames} frames")
    return EXIT_OK


def _record(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.robot:
        return _record_on_robot(args)
    if args.world is None:
        raise UsageError("name the world to record in, or --robot LAB.yaml")
    from tqdm import tqdm

    from fcbt.demos.recorder import record_demo
    from fcbt.demos.spread import Spread

    needs(args, "--spread", args.spread, spread_yaw_deg="--spread-yaw-deg", spread_mm="--spread-mm")
    spread = Spread(_given(args.spread_yaw_deg, 60.0), _given(args.spread_mm, 0.0)) if args.spread else None
    args.episodes_saved = 0
    with tqdm(total=args.episodes, desc=f"recording {args.world}", unit="episode") as bar:

        def saved(message: str) -> None:
            args.episodes_saved += 1  # what an interruption keeps (_record_interrupted)
            bar.set_postfix_str(message)
            bar.update(1)

        info = record_demo(
            args.world,
            Path(args.out),
            args.seed,
            args.episodes,
            args.width,
            args.height,
            args.overwrite,
            progress=saved,
            fovy_deg=args.fovy,
            nominal=args.nominal,
            sensor=args.sensor,
            rgb_video=args.video,
            spread=spread,
        )
    print(f"wrote {args.out}: {info.n_episodes} episodes, {info.n_frames} frames, objects {list(info.object_names)}")
    return EXIT_OK


def needs(args: argparse.Namespace, option: str, given: bool, **dependent: str) -> None:
    """UsageError naming the first of the ``dependent`` options (attribute: option) given without ``option``."""
    if given:
        return
    for attribute, name in dependent.items():
        if getattr(args, attribute) is not None:
            raise UsageError(f"{name} is used only with {option}, which is not given")


def _given(value, default):
    return default if value is None else value


def _record_interrupted(args: argparse.Namespace, stop: KeyboardInterrupt) -> str:
    """What a stopped recording kept: the episodes saved before the stop."""
    kept = getattr(args, "episodes_saved", 0)
    if not kept:
        return "no episode was finished"
    return f"{args.out} keeps the {kept} episode{'s' if kept != 1 else ''} finished before the stop"


def _converted(out: str, info) -> int:
    """Say what a converter wrote (its errors are bad input: exit 1)."""
    parts = [f"{info.n_episodes} episodes", f"{info.n_frames} frames", f"{info.camera.width}x{info.camera.height}"]
    if info.object_names:
        parts.append(f"objects {list(info.object_names)}")
    if info.keyframes:
        parts.append(f"{len(info.keyframes)} keyframes")
    print(f"wrote {out}: {', '.join(parts)}")
    if not info.object_names:
        command = f"fcbt demo mask {shlex.quote(str(out))}"
        print(f"it has no object masks, which every servo leaf needs: `{command}` proposes them")
    return EXIT_OK


def _convert_folder(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.folder import convert_frame_folder

    return _converted(args.out, convert_frame_folder(args.source, args.out, args.task, args.fps, args.overwrite))


def _robomimic_source(args: argparse.Namespace):
    from fcbt.demos.convert.checks import ConversionError, read_camera_json
    from fcbt.demos.convert.robomimic import RobomimicSource

    camera, _ = read_camera_json(Path(args.camera))
    try:
        return RobomimicSource(
            camera, args.camera_name, args.depth_near, args.depth_far, args.depth_metric, not args.opencv_images
        )
    except ValueError as error:  # the depth options do not fit together
        raise ConversionError(str(error)) from None


def _convert_robomimic(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.robomimic import convert_robomimic

    source = _robomimic_source(args)
    return _converted(args.out, convert_robomimic(args.source, args.out, source, args.task, args.fps, args.overwrite))


def _convert_lerobot(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.lerobot_dataset import convert_lerobot

    info = convert_lerobot(args.source, args.out, args.camera, args.camera_name, args.task, args.overwrite)
    return _converted(args.out, info)


def _convert_flowcontrol(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.flowcontrol import convert_flowcontrol

    return _converted(args.out, convert_flowcontrol(args.source, args.out, args.task, args.fps, args.overwrite))


def _demo_info(args: argparse.Namespace) -> int:
    from fcbt.demos.inspection import describe

    print(describe(Path(args.dataset), args.episode))
    return EXIT_OK


def _demo_show(args: argparse.Namespace) -> int:
    from fcbt.demos.inspection import SheetOutputError
    from fcbt.figures.demo_sheet import demo_sheet

    try:
        print(f"wrote {demo_sheet(Path(args.dataset), Path(args.out), args.episode)}")
    except SheetOutputError as error:
        print(f"fcbt demo show: {error}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


def _demo_mask(args: argparse.Namespace) -> int:
    needs(args, "--edit", args.edit, episode="--episode", port="--port")
    if args.edit:
        return _edit_masks(args)
    import numpy as np

    from fcbt.demos.masking.store import REPORT_FILE, mask_demo

    names = tuple(name.strip() for name in args.names.split(",")) if args.names else ()
    for masked in mask_demo(args.dataset, names, args.replace):
        proposal = masked.proposal
        print(
            f"episode {masked.episode}: {len(masked.object_names)} objects in {len(proposal.masks)} frames "
            f"({proposal.seconds:.1f} s)"
        )
        for number, name in enumerate(masked.object_names):
            seen = proposal.confidence[:, number]
            present = seen[~np.isnan(seen)]
            lowest = f", lowest {present.min():.2f} (frame {int(np.nanargmin(seen))})" if len(present) else ""
            median = np.median(present) if len(present) else 0.0
            print(f"  {name}: in {len(present)} frames, median confidence {median:.2f}{lowest}")
    print(f"wrote the masks into {args.dataset}; confidence per object and frame: {Path(args.dataset) / REPORT_FILE}")
    print(f"check them: fcbt demo show {shlex.quote(args.dataset)} --out masks.png")
    print(f"correct them in a browser: fcbt demo mask {shlex.quote(args.dataset)} --edit")
    return EXIT_OK


def _edit_masks(args: argparse.Namespace) -> int:
    import numpy as np

    from fcbt.demos.dataset import load_demo
    from fcbt.demos.masking.editor import MaskEditor
    from fcbt.demos.masking.editor_server import EditorSession, dataset_saver, editor_url, start_editor
    from fcbt.demos.masking.store import proposed, read_report

    episode, port_number = _given(args.episode, 0), _given(args.port, EDITOR_PORT)
    info, frames = load_demo(args.dataset, episode)
    masks = np.stack([frame.mask for frame in frames])
    names = list(info.object_names)
    confidence = next(
        (e["objects"] for e in read_report(args.dataset).get("episodes", []) if e["episode"] == episode), {}
    )
    if not masks.any() or args.replace:
        proposal = proposed(args.dataset, episode, info, frames)
        masks, names = proposal.masks, list(proposal.object_names)
        confidence = {name: proposal.confidence[:, i].tolist() for i, name in enumerate(names)}
        print(f"proposed {len(names)} objects in {proposal.seconds:.1f} s (not saved until you save them)")
    title = f"{Path(args.dataset).name}, episode {episode}"
    save = dataset_saver(Path(args.dataset), episode, confidence)
    session = EditorSession(MaskEditor(info, frames, masks, names), save, title, confidence=confidence)
    try:
        server = start_editor(session, port_number)
    except OSError as error:
        raise UsageError(
            f"--port {port_number}: cannot serve on 127.0.0.1:{port_number} ({error.strerror or error}); "
            "give another port, or 0 for any free one"
        ) from None
    print(f"mask editor at {editor_url(server)} (this machine only); Ctrl-C or 'done' on the page stops it")
    try:
        session.finished.wait()
    finally:
        server.shutdown()
        if session.unsaved:
            print(f"{session.unsaved} changes (edits, undos, redos) were not saved")
        if session.refused:
            print(f"refused {session.refused} requests that were not from the editor's page or were malformed")
    return EXIT_OK


def _demo_upgrade(args: argparse.Namespace) -> int:
    from fcbt.cli.dispatch import BAD_INPUT, message
    from fcbt.demos.upgrade import upgrade_demo

    failed = []
    for dataset in args.datasets:
        try:
            upgraded = upgrade_demo(Path(dataset))
        except BAD_INPUT as error:  # said, and the others are still upgraded
            print(f"fcbt demo upgrade: {message(error)}", file=sys.stderr)
            failed.append(dataset)
            continue
        print(f"{dataset}: {'upgraded to' if upgraded else 'already in'} the current layout")
    if failed:
        print(
            f"fcbt demo upgrade: {len(failed)} of {len(args.datasets)} datasets not upgraded (left as they were): "
            + ", ".join(failed),
            file=sys.stderr,
        )
        return EXIT_USAGE
    return EXIT_OK


def _spread_yaw(text: str) -> float:
    return _bounded(text, 0.0, 180.0, "degrees")


def _spread_mm(text: str) -> float:
    return _bounded(text, 0.0, 200.0, "mm")


def _bounded(text: str, low: float, high: float, unit: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"must be within {low:g}..{high:g} {unit}, got {text}")
    return value


def _add_record(commands) -> None:
    from fcbt.hw.sim.worlds.world import world_names

    record = add_command(
        commands,
        "record",
        "record demonstrations as an fcbt LeRobot dataset: a scripted expert in a simulated world, or a person "
        "on the cell of a lab file (--robot)",
        "Run a world's scripted expert and write its demonstrations (RGB, exact depth, object masks, TCP "
        "state, actions, camera model) as a LeRobot v3.0 dataset, deterministically for a seed.",
        ok="the dataset was written",
        error="stopped by Ctrl-C or SIGTERM (the finished episodes are kept), or an internal error",
    )
    record.add_argument(
        "world", nargs="?", choices=sorted(world_names()), help="the world to record in (not with --robot)"
    )
    record.add_argument(
        "--robot", metavar="LAB", help="record on the cell a lab file describes (real or emulated), driven by --teleop"
    )
    record.add_argument(
        "--teleop",
        choices=("keyboard", "hand", "scripted-hand"),
        default="keyboard",
        help="with --robot: keyboard (w/s a/d r/f q/e step the TCP), hand (hand-guided; the keyboard only works "
        "the gripper: c close, o open; Enter ends each demo), scripted-hand (the emulated cell's scripted "
        "demonstrator)",
    )
    record.add_argument("--task", help="with --robot: the task string of every frame (required there)")
    record.add_argument("--out", required=True, help="dataset folder to write, e.g. datasets/grasp")
    record.add_argument("--seed", type=seed, default=0, help="the first episode's seed (episode i uses seed + i)")
    record.add_argument(
        "--episodes", type=whole_number(1, RECORD_EPISODES_MAX), default=1, help="demonstrations to record"
    )
    record.add_argument("--width", type=whole_number(1, PIXELS_MAX), default=320, help="wrist image width, pixels")
    record.add_argument("--height", type=whole_number(1, PIXELS_MAX), default=240, help="wrist image height, pixels")
    record.add_argument(
        "--fovy",
        type=field_of_view_deg,
        help="the wrist camera's vertical field of view, degrees (default: robosuite's, 75)",
    )
    record.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")
    record.add_argument(
        "--nominal",
        action="store_true",
        help="objects at their nominal spots and yaws (the seed varies only the arm's start), so that the "
        "worlds' randomisation is the objects' displacement from the demo",
    )
    record.add_argument(
        "--spread",
        action="store_true",
        help="record the episodes at spread placements for a tree's choose_demo node: episode 0 nominal, the "
        "others with the object the first view is on turned (and moved) from it, all with episode 0's frames at "
        "the same indices (implies --nominal)",
    )
    record.add_argument(
        "--spread-yaw-deg",
        type=_spread_yaw,
        help="with --spread: the largest turn from the nominal yaw, degrees (default 60)",
    )
    record.add_argument(
        "--spread-mm",
        type=_spread_mm,
        help="with --spread: how far the object is also moved from its nominal spot, mm (default 0)",
    )
    record.add_argument(
        "--video",
        action="store_true",
        help="store RGB as LeRobot's (lossy) video instead of PNG frames; depth and masks stay lossless",
    )
    add_sensor_argument(record)
    record.set_defaults(handler=_record, on_interrupt=_record_interrupted)


def _add_convert_options(parser: argparse.ArgumentParser, fps: int, fps_help: str = "the recording's frame rate"):
    parser.add_argument("source", help="what to convert")
    parser.add_argument("--out", required=True, help="dataset folder to write")
    parser.add_argument("--task", required=True, help="the task string stored with every frame")
    parser.add_argument("--fps", type=whole_number(1, FPS_MAX), default=fps, help=fps_help)
    parser.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")


def _add_convert(commands) -> None:
    convert = add_command(commands, "convert", "convert recorded demonstrations into an fcbt demo dataset")
    formats = convert.add_subparsers(dest="format", metavar="FORMAT", required=True)
    converted = {"ok": "the dataset was written"}
    folder = add_command(
        formats,
        "folder",
        "a folder of RGB / 16-bit depth / mask PNGs, poses and camera JSON",
        **converted,
    )
    _add_convert_options(folder, 30)
    folder.set_defaults(handler=_convert_folder)
    robomimic = add_command(
        formats,
        "robomimic",
        "a robomimic / robosuite hdf5 file (each demo an episode)",
        **converted,
    )
    _add_convert_options(robomimic, 20)
    robomimic.add_argument("--camera", required=True, help="camera JSON: K, width, height, T_tcp_cam (optional)")
    robomimic.add_argument("--camera-name", default="robot0_eye_in_hand", help="observation prefix of the camera")
    robomimic.add_argument(
        "--depth-near", type=finite_number, help="near plane (m) of the normalised depth (default: none)"
    )
    robomimic.add_argument(
        "--depth-far", type=finite_number, help="far plane (m) of the normalised depth (default: none)"
    )
    robomimic.add_argument("--depth-metric", action="store_true", help="depth is already in metres")
    robomimic.add_argument("--opencv-images", action="store_true", help="images are already top row first")
    robomimic.set_defaults(handler=_convert_robomimic)
    flowcontrol = add_command(
        formats,
        "flowcontrol",
        "a recording of the authors' FlowControl code (frame_*.npz, camera_info.npz, ...)",
        **converted,
    )
    _add_convert_options(flowcontrol, 20, "the recording's control rate")
    flowcontrol.set_defaults(handler=_convert_flowcontrol)
    lerobot = add_command(
        formats,
        "lerobot",
        "a dataset recorded with LeRobot's own recorder (colour and depth of a RealSense, TCP pose in the state)",
        **converted,
    )
    lerobot.add_argument("source", help="the LeRobot dataset folder")
    lerobot.add_argument("--out", required=True, help="dataset folder to write")
    lerobot.add_argument("--camera", required=True, help="camera JSON: K, width, height, T_tcp_cam (optional)")
    lerobot.add_argument("--camera-name", default="wrist", help="the camera: observation.images.NAME (and NAME_depth)")
    lerobot.add_argument("--task", help="the task string of every frame (default: the dataset's own)")
    lerobot.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")
    lerobot.set_defaults(handler=_convert_lerobot)


def _add_demo(commands) -> None:
    demo = add_command(commands, "demo", "inspect a demo dataset (info, show) or upgrade its layout")
    demo_commands = demo.add_subparsers(dest="demo_command", metavar="DEMO_COMMAND", required=True)
    readable = {"ok": "done"}
    info = add_command(demo_commands, "info", "episodes, frames, fps, features, camera, segments", **readable)
    info.add_argument("dataset", help="the dataset folder")
    info.add_argument("--episode", type=non_negative_int, default=0, help="the episode whose segments to list")
    info.set_defaults(handler=_demo_info)
    show = add_command(
        demo_commands,
        "show",
        "a contact sheet of keyframes: RGB with outlined masks, depth with a colour bar",
        **readable,
    )
    show.add_argument("dataset", help="the dataset folder")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--episode", type=non_negative_int, default=0, help="the episode to show")
    show.set_defaults(handler=_demo_show)
    mask = add_command(
        demo_commands,
        "mask",
        "propose object masks for a demo recorded without them, and write them in",
        "From the demo's own depth (what stands above the table), gripper (what moves with the TCP once the "
        "fingers close is the object they closed on), optical flow (into pixels without depth) and colour (the "
        "boundaries). Objects are named object_1, object_2, ... in the order they are found, unless --names "
        "says otherwise. The dataset is rewritten in place and only when complete.",
        ok="the masks are written",
        usage="bad usage or bad input (a dataset that is missing, unreadable or malformed, has masks already "
        "without --replace, or where no table was found; it is left as it was)",
    )
    mask.add_argument("dataset", help="the dataset folder")
    mask.add_argument("--names", default="", help="comma-separated object names, in the order proposed")
    mask.add_argument("--replace", action="store_true", help="replace the masks the dataset has")
    mask.add_argument(
        "--edit", action="store_true", help="correct the masks in a browser (proposed first if there are none)"
    )
    mask.add_argument("--episode", type=non_negative_int, help="with --edit: the episode to edit (default 0)")
    mask.add_argument(
        "--port", type=port, help=f"with --edit: the local port to serve on, 0: any free one (default {EDITOR_PORT})"
    )
    mask.set_defaults(handler=_demo_mask)
    upgrade = add_command(
        demo_commands,
        "upgrade",
        "rewrite demo datasets of an older fcbt layout in the current one, in place and losslessly",
        "Each dataset is rebuilt next to itself and renamed into place only when complete, so a failure leaves "
        "it as it was; a dataset already in the current layout is left untouched.",
        ok="every dataset is in the current layout",
        usage="bad usage or bad input (a dataset that is missing, unreadable, malformed or could not be upgraded; "
        "it is left as it was, and the others are still upgraded)",
    )
    upgrade.add_argument("datasets", nargs="+", help="the dataset folders")
    upgrade.set_defaults(handler=_demo_upgrade)


def add_demo_commands(commands) -> None:
    """Add record, convert and demo to the ``fcbt`` sub-command parser."""
    _add_record(commands)
    _add_convert(commands)
    _add_demo(commands)
