"""The ``fcbt`` command line."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from fcbt import __version__

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


def _demo_config(config_type, args: argparse.Namespace):
    return config_type(
        width=args.width, height=args.height, texture=args.texture, seed=args.seed, max_steps=args.max_steps
    )


def _report_demo(name: str, report: dict, out: str) -> int:
    """Print a servo demo's outcome and files; exit 0 when it converged."""
    verdict = "converged" if report["converged"] else "did NOT converge"
    print(
        f"{name} {verdict} in {report['steps']} steps from {report['start_translation_mm']:.1f} mm / "
        f"{report['start_rotation_deg']:.1f} deg: true residual {report['final_true_translation_mm']:.2f} mm, "
        f"{report['final_true_rotation_deg']:.2f} deg; median FrameAlign {report['median_align_ms']:.1f} ms"
    )
    print(f"wrote {out}/video.mp4, {out}/contact_sheet.png, {out}/report.json")
    return EXIT_OK if report["converged"] else EXIT_FAILED


def _align_demo(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.showcase.align_demo import AlignDemoConfig, run_align_demo

    return _report_demo("align-demo", run_align_demo(Path(args.out), _demo_config(AlignDemoConfig, args)), args.out)


def _localise_demo(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from fcbt.showcase.localise_demo import LocaliseDemoConfig, run_localise_demo

    report = run_localise_demo(Path(args.out), _demo_config(LocaliseDemoConfig, args))
    return _report_demo("localise-demo", report, args.out)


def _record(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    from tqdm import tqdm

    from fcbt.demos.recorder import record_demo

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
            )
        except FileExistsError as error:
            print(f"fcbt record: {error}", file=sys.stderr)
            return EXIT_USAGE
    print(f"wrote {args.out}: {info.n_episodes} episodes, {info.n_frames} frames, objects {list(info.object_names)}")
    return EXIT_OK


def _convert_folder(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.folder import ConversionError, convert_frame_folder

    try:
        info = convert_frame_folder(args.source, args.out, args.task, args.fps, args.overwrite)
    except (ConversionError, FileExistsError) as error:
        print(f"fcbt convert folder: {error}", file=sys.stderr)
        return EXIT_FAILED
    print(f"wrote {args.out}: {info.n_frames} frames, {info.camera.width}x{info.camera.height}")
    return EXIT_OK


def _convert_robomimic(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from fcbt.demos.convert.folder import ConversionError
    from fcbt.demos.convert.robomimic import RobomimicSource, convert_robomimic
    from fcbt.perception.camera import CameraModel

    try:
        spec = json.loads(Path(args.camera).read_text())
        camera = CameraModel(
            K=np.array(spec["K"]),
            width=int(spec["width"]),
            height=int(spec["height"]),
            T_tcp_cam=np.array(spec.get("T_tcp_cam", np.eye(4))),
        )
        source = RobomimicSource(
            camera, args.camera_name, args.depth_near, args.depth_far, args.depth_metric, not args.opencv_images
        )
        info = convert_robomimic(args.source, args.out, source, args.task, args.fps, args.overwrite)
    except (ConversionError, FileExistsError, OSError, KeyError, ValueError) as error:
        print(f"fcbt convert robomimic: {error}", file=sys.stderr)
        return EXIT_FAILED
    print(f"wrote {args.out}: {info.n_episodes} episodes, {info.n_frames} frames")
    return EXIT_OK


def _convert_flowcontrol(args: argparse.Namespace) -> int:
    from fcbt.demos.convert.flowcontrol import convert_flowcontrol
    from fcbt.demos.convert.folder import ConversionError

    try:
        info = convert_flowcontrol(args.source, args.out, args.task, args.fps, args.overwrite)
    except (ConversionError, FileExistsError) as error:
        print(f"fcbt convert flowcontrol: {error}", file=sys.stderr)
        return EXIT_FAILED
    print(
        f"wrote {args.out}: {info.n_frames} frames, {info.camera.width}x{info.camera.height}, "
        f"objects {list(info.object_names)}, {len(info.keyframes)} keyframes"
    )
    return EXIT_OK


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
    from fcbt.demos.inspection import contact_sheet

    try:
        print(f"wrote {contact_sheet(Path(args.dataset), Path(args.out), args.episode)}")
    except DemoDatasetError as error:
        print(f"fcbt demo show: {error}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _add_demo_options(parser: argparse.ArgumentParser, out: str, textures: list[str]) -> None:
    parser.add_argument("--out", default=out, help=f"output folder (default {out})")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--texture", choices=textures, default=textures[0])
    parser.add_argument("--max-steps", type=int, default=40)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fcbt",
        description="FlowControl behaviour trees: one-shot imitation by optical-flow visual servoing.",
    )
    parser.add_argument("--version", action="version", version=__version__)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    demo = commands.add_parser(
        "align-demo",
        help="servo a camera onto a demo view of a textured MuJoCo scene with FrameAlign (video + report)",
        description="Render a demo view and a displaced live view of a textured scene, then servo the live "
        "camera with FrameAlign until aligned. Exit 0 when it converged, 1 when not.",
    )
    _add_demo_options(demo, "out/align-demo", ["rich", "weak", "plain"])
    demo.set_defaults(handler=_align_demo)

    localise = commands.add_parser(
        "localise-demo",
        help="the paper's localisation experiment in robosuite: FrameAlign servos the iiwa back to a demo view",
        description="Record a demonstration view of a textured plate with the scripted expert, change the "
        "lighting, displace the wrist camera up to 8 cm, and servo the robosuite iiwa back with FrameAlign. "
        "Exit 0 when it converged, 1 when not.",
    )
    _add_demo_options(localise, "out/localise-demo", ["textured", "plain"])
    localise.set_defaults(handler=_localise_demo)

    from fcbt.hw.sim.catalogue import TASKS

    record = commands.add_parser(
        "record",
        help="record scripted-expert demonstrations of a task world as an fcbt LeRobot dataset",
        description="Run a task world's scripted expert and write its demonstrations (RGB, exact depth, object "
        "masks, TCP state, actions, camera model) as a LeRobot v3.0 dataset, deterministically for a seed.",
    )
    record.add_argument("task", choices=sorted(TASKS))
    record.add_argument("--out", required=True, help="dataset folder, e.g. datasets/grasp")
    record.add_argument("--seed", type=int, default=0)
    record.add_argument("--episodes", type=int, default=1)
    record.add_argument("--width", type=int, default=320)
    record.add_argument("--height", type=int, default=240)
    record.add_argument("--fovy", type=float, help="the wrist camera's vertical field of view, degrees (default 75)")
    record.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder")
    record.add_argument(
        "--nominal",
        action="store_true",
        help="objects at their nominal spots and yaws (the seed varies only the arm's start), so that the "
        "worlds' randomisation is the objects' displacement from the demo",
    )
    record.set_defaults(handler=_record)

    convert = commands.add_parser("convert", help="convert recorded demonstrations into an fcbt demo dataset")
    formats = convert.add_subparsers(dest="format", metavar="FORMAT", required=True)
    folder = formats.add_parser("folder", help="a folder of RGB / 16-bit depth / mask PNGs, poses and camera JSON")
    folder.add_argument("source")
    folder.add_argument("--out", required=True, help="dataset folder to write")
    folder.add_argument("--task", required=True, help="the task string stored with every frame")
    folder.add_argument("--fps", type=int, default=30)
    folder.add_argument("--overwrite", action="store_true")
    folder.set_defaults(handler=_convert_folder)
    robomimic = formats.add_parser("robomimic", help="a robomimic / robosuite hdf5 file (each demo an episode)")
    robomimic.add_argument("source")
    robomimic.add_argument("--out", required=True, help="dataset folder to write")
    robomimic.add_argument("--task", required=True)
    robomimic.add_argument("--camera", required=True, help="camera JSON: K, width, height, T_tcp_cam (optional)")
    robomimic.add_argument("--camera-name", default="robot0_eye_in_hand", help="observation prefix of the camera")
    robomimic.add_argument("--depth-near", type=float, help="near plane (m) of the normalised depth")
    robomimic.add_argument("--depth-far", type=float, help="far plane (m) of the normalised depth")
    robomimic.add_argument("--depth-metric", action="store_true", help="depth is already in metres")
    robomimic.add_argument("--opencv-images", action="store_true", help="images are already top row first")
    robomimic.add_argument("--fps", type=int, default=20)
    robomimic.add_argument("--overwrite", action="store_true")
    robomimic.set_defaults(handler=_convert_robomimic)
    flowcontrol = formats.add_parser(
        "flowcontrol", help="a recording of the authors' FlowControl code (frame_*.npz, camera_info.npz, ...)"
    )
    flowcontrol.add_argument("source")
    flowcontrol.add_argument("--out", required=True, help="dataset folder to write")
    flowcontrol.add_argument("--task", required=True)
    flowcontrol.add_argument("--fps", type=int, default=20, help="the recording's control rate")
    flowcontrol.add_argument("--overwrite", action="store_true")
    flowcontrol.set_defaults(handler=_convert_flowcontrol)

    demo_parser = commands.add_parser("demo", help="inspect a demo dataset (info, show)")
    demo_commands = demo_parser.add_subparsers(dest="demo_command", metavar="DEMO_COMMAND", required=True)
    info = demo_commands.add_parser("info", help="episodes, frames, fps, features, camera, segments")
    info.add_argument("dataset")
    info.add_argument("--episode", type=int, default=0)
    info.set_defaults(handler=_demo_info)
    show = demo_commands.add_parser("show", help="a contact sheet of keyframes with masks and colourised depth")
    show.add_argument("dataset")
    show.add_argument("--out", required=True, help="PNG to write")
    show.add_argument("--episode", type=int, default=0)
    show.set_defaults(handler=_demo_show)

    from fcbt.cli.trees import add_tree_commands

    add_tree_commands(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fcbt`` console command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    return args.handler(args)




