"""The options of the ``fcbt`` commands for demo data: record, convert (folder, robomimic, flowcontrol, lerobot),
demo info / show / mask / upgrade (run by ``fcbt.cli.demos``)."""

from __future__ import annotations

import argparse

from fcbt.cli.catalogue import WORLDS
from fcbt.cli.conventions import (
    FPS_MAX,
    PIXELS_MAX,
    RECORD_EPISODES_MAX,
    Later,
    add_command,
    add_sensor_argument,
    field_of_view_deg,
    finite_number,
    non_negative_int,
    port,
    seed,
    whole_number,
)

EDITOR_PORT = 8765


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
    record.add_argument("world", nargs="?", choices=sorted(WORLDS), help="the world to record in (not with --robot)")
    record.add_argument(
        "--robot", metavar="LAB", help="record on the cell a lab file describes (real or emulated), driven by --teleop"
    )
    record.add_argument(
        "--teleop",
        choices=("keyboard", "spacemouse", "hand", "scripted-hand"),
        default="keyboard",
        help="with --robot: keyboard (w/s a/d r/f q/e step the TCP), spacemouse (a 3Dconnexion SpaceMouse through "
        "spacenavd steps x, y, z and yaw; its left button closes the gripper, the right opens it), hand "
        "(hand-guided; the keyboard only works the gripper: c close, o open; Enter ends each demo, with every "
        "teleoperator), scripted-hand (the emulated cell's scripted demonstrator)",
    )
    record.add_argument("--task", help="with --robot: the task string of every frame (required there)")
    record.add_argument("--out", required=True, help="dataset folder to write, e.g. datasets/grasp")
    record.add_argument(
        "--seed",
        type=seed,
        help="the first episode's seed (episode i uses seed + i; default 0); with --robot on an emulated cell, the "
        "emulated world's (a real cell takes neither --seed nor --sensor)",
    )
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
    add_sensor_argument(
        record,
        "the wrist camera's sensor model (docs/sensors.md; default ideal: the renderer's perfect frames); with --robot "
        "on an emulated cell, the emulated camera's",
        default=None,
    )
    record.set_defaults(
        handler=Later("fcbt.cli.demos", "_record"), on_interrupt=Later("fcbt.cli.demos", "_record_interrupted")
    )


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
    folder.set_defaults(handler=Later("fcbt.cli.demos", "_convert_folder"))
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
    robomimic.set_defaults(handler=Later("fcbt.cli.demos", "_convert_robomimic"))
    flowcontrol = add_command(
        formats,
        "flowcontrol",
        "a recording of the authors' FlowControl code (frame_*.npz, camera_info.npz, ...)",
        **converted,
    )
    _add_convert_options(flowcontrol, 20, "the recording's control rate")
    flowcontrol.set_defaults(handler=Later("fcbt.cli.demos", "_convert_flowcontrol"))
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
    lerobot.set_defaults(handler=Later("fcbt.cli.demos", "_convert_lerobot"))


def _add_demo(commands) -> None:
    demo = add_command(commands, "demo", "inspect a demo dataset (info, show) or upgrade its layout")
    demo_commands = demo.add_subparsers(dest="demo_command", metavar="DEMO_COMMAND", required=True)
    readable = {"ok": "done"}
    info = add_command(demo_commands, "info", "episodes, frames, fps, features, camera, segments", **readable)
    info.add_argument("dataset", help="the dataset folder")
    info.add_argument("--episode", type=non_negative_int, default=0, help="the episode whose segments to list")
    info.set_defaults(handler=Later("fcbt.cli.demos", "_demo_info"))
    show = add_command(
        demo_commands,
        "show",
        "a contact sheet of keyframes: RGB with outlined masks, depth with a colour bar",
        **readable,
    )
    show.add_argument("dataset", help="the dataset folder")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--episode", type=non_negative_int, default=0, help="the episode to show")
    show.set_defaults(handler=Later("fcbt.cli.demos", "_demo_show"))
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
    mask.set_defaults(handler=Later("fcbt.cli.demos", "_demo_mask"))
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
    upgrade.set_defaults(handler=Later("fcbt.cli.demos", "_demo_upgrade"))


def add_demo_commands(commands) -> None:
    """Add record, convert and demo to the ``fcbt`` sub-command parser."""
    _add_record(commands)
    _add_convert(commands)
    _add_demo(commands)
