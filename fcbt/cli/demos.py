"""The ``fcbt`` commands for demo data: record, convert (folder, robomimic, flowcontrol), demo info / show."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from fcbt.cli.conventions import EXIT_FAILED, EXIT_OK, EXIT_USAGE, add_command, add_sensor_argument


def _record(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from tqdm import tqdm

    from fcbt.demos.recorder import record_demo

    if args.episodes < 1:
        print(f"fcbt record: --episodes must be at least 1, got {args.episodes}", file=sys.stderr)
        return EXIT_USAGE
    with tqdm(total=args.episodes, desc=f"recording {args.task}", unit="episode") as bar:

        def saved(message: str) -> None:
            bar.set_postfix_str(message)
            bar.update(1)

        try:
            info = record_demo(
                args.task,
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
            )
        except FileExistsError as error:
            print(f"fcbt record: {error}", file=sys.stderr)
            return EXIT_USAGE
    print(f"wrote {args.out}: {info.n_episodes} episodes, {info.n_frames} frames, objects {list(info.object_names)}")
    return EXIT_OK


def _converted(name: str, out: str, convert: Callable[[], object], errors: tuple[type[Exception], ...] = ()) -> int:
    """Run one converter; print what it wrote, or its error (exit 1)."""
    from fcbt.errors import FcbtError

    try:
        info = convert()
    except (FcbtError, FileExistsError, *errors) as error:
        print(f"fcbt convert {name}: {error}", file=sys.stderr)
        return EXIT_FAILED
    parts = [f"{info.n_episodes} episodes", f"{info.n_frames} frames", f"{info.camera.width}x{info.camera.height}"]
    if info.object_names:
        parts.append(f"objects {list(info.object_names)}")
    if info.keyframes:
        parts.append(f"{len(info.keyframes)} keyframes")
    print(f"wrote {out}: {', '.join(parts)}")
    return EXIT_OK


def _convert_folder(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.folder import convert_frame_folder

    return _converted(
        "folder", args.out, lambda: convert_frame_folder(args.source, args.out, args.task, args.fps, args.overwrite)
    )


def _robomimic_source(args: argparse.Namespace):
    from fcbt.demos.convert.checks import read_camera_json
    from fcbt.demos.convert.robomimic import RobomimicSource

    camera, _ = read_camera_json(Path(args.camera))
    return RobomimicSource(
        camera, args.camera_name, args.depth_near, args.depth_far, args.depth_metric, not args.opencv_images
    )


def _convert_robomimic(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.robomimic import convert_robomimic

    def convert():
        return convert_robomimic(args.source, args.out, _robomimic_source(args), args.task, args.fps, args.overwrite)

    return _converted("robomimic", args.out, convert, (OSError, KeyError, ValueError))


def _convert_flowcontrol(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.flowcontrol import convert_flowcontrol

    return _converted(
        "flowcontrol", args.out, lambda: convert_flowcontrol(args.source, args.out, args.task, args.fps, args.overwrite)
    )


def _demo_info(args: argparse.Namespace) -> int:
    from fcbt.demos.dataset import DemoDatasetError
    from fcbt.demos.inspection import describe

    try:
        print(describe(Path(args.dataset), args.episode))
    except DemoDatasetError as error:
        print(f"fcbt demo info: {error}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _demo_show(args: argparse.Namespace) -> int:
    from fcbt.demos.dataset import DemoDatasetError
    from fcbt.demos.inspection import SheetOutputError, contact_sheet

    try:
        print(f"wrote {contact_sheet(Path(args.dataset), Path(args.out), args.episode)}")
    except DemoDatasetError as error:
        print(f"fcbt demo show: {error}", file=sys.stderr)
        return EXIT_FAILED
    except SheetOutputError as error:
        print(f"fcbt demo show: {error}", file=sys.stderr)
        return EXIT_USAGE
    return EXIT_OK


def _add_record(commands) -> None:
    from fcbt.hw.sim.catalogue import TASKS

    record = add_command(
        commands,
        "record",
        "record scripted-expert demonstrations of a task world as an fcbt LeRobot dataset",
        "Run a task world's scripted expert and write its demonstrations (RGB, exact depth, object masks, TCP "
        "state, actions, camera model) as a LeRobot v3.0 dataset, deterministically for a seed.",
        ok="the dataset was written",
    )
    record.add_argument("task", choices=sorted(TASKS), help="the task world")
    record.add_argument("--out", required=True, help="dataset folder to write, e.g. datasets/grasp")
    record.add_argument("--seed", type=int, default=0, help="the first episode's seed (episode i uses seed + i)")
    record.add_argument("--episodes", type=int, default=1, help="demonstrations to record")
    record.add_argument("--width", type=int, default=320, help="wrist image width, pixels")
    record.add_argument("--height", type=int, default=240, help="wrist image height, pixels")
    record.add_argument(
        "--fovy", type=float, help="the wrist camera's vertical field of view, degrees (default: robosuite's, 75)"
    )
    record.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")
    record.add_argument(
        "--nominal",
        action="store_true",
        help="objects at their nominal spots and yaws (the seed varies only the arm's start), so that the "
        "worlds' randomisation is the objects' displacement from the demo",
    )
    add_sensor_argument(record)
    record.set_defaults(handler=_record)


def _add_convert_options(parser: argparse.ArgumentParser, fps: int, fps_help: str = "the recording's frame rate"):
    parser.add_argument("source", help="what to convert")
    parser.add_argument("--out", required=True, help="dataset folder to write")
    parser.add_argument("--task", required=True, help="the task string stored with every frame")
    parser.add_argument("--fps", type=int, default=fps, help=fps_help)
    parser.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")


def _add_convert(commands) -> None:
    convert = add_command(commands, "convert", "convert recorded demonstrations into an fcbt demo dataset")
    formats = convert.add_subparsers(dest="format", metavar="FORMAT", required=True)
    converted = {"ok": "the dataset was written", "failed": "the source could not be converted"}
    folder = add_command(
        formats, "folder", "a folder of RGB / 16-bit depth / mask PNGs, poses and camera JSON", **converted
    )
    _add_convert_options(folder, 30)
    folder.set_defaults(handler=_convert_folder)
    robomimic = add_command(
        formats, "robomimic", "a robomimic / robosuite hdf5 file (each demo an episode)", **converted
    )
    _add_convert_options(robomimic, 20)
    robomimic.add_argument("--camera", required=True, help="camera JSON: K, width, height, T_tcp_cam (optional)")
    robomimic.add_argument("--camera-name", default="robot0_eye_in_hand", help="observation prefix of the camera")
    robomimic.add_argument("--depth-near", type=float, help="near plane (m) of the normalised depth (default: none)")
    robomimic.add_argument("--depth-far", type=float, help="far plane (m) of the normalised depth (default: none)")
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


def _add_demo(commands) -> None:
    demo = add_command(commands, "demo", "inspect a demo dataset (info, show)")
    demo_commands = demo.add_subparsers(dest="demo_command", metavar="DEMO_COMMAND", required=True)
    readable = {"ok": "done", "failed": "the dataset is missing or malformed"}
    info = add_command(demo_commands, "info", "episodes, frames, fps, features, camera, segments", **readable)
    info.add_argument("dataset", help="the dataset folder")
    info.add_argument("--episode", type=int, default=0, help="the episode whose segments to list")
    info.set_defaults(handler=_demo_info)
    show = add_command(
        demo_commands, "show", "a contact sheet of keyframes with masks and colourised depth", **readable
    )
    show.add_argument("dataset", help="the dataset folder")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--episode", type=int, default=0, help="the episode to show")
    show.set_defaults(handler=_demo_show)


def add_demo_commands(commands) -> None:
    """Add record, convert and demo to the ``fcbt`` sub-command parser."""
    _add_record(commands)
    _add_convert(commands)
    _add_demo(commands)
