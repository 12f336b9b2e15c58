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
)
from fcbt.cli.demo_options import EDITOR_PORT
from fcbt.cli.lab_options import SIM_WORLD_DEFAULTS, with_emulation_options
from fcbt.errors import UsageError


def _record_on_robot(args: argparse.Namespace) -> int:
    """``fcbt record --robot LAB.yaml``: demonstrations on the lab's cell, driven by the teleoperator."""
    from contextlib import ExitStack

    from fcbt.hw.teleop import KeyboardTeleop
    from fcbt.lab.lab_file import load_lab
    from fcbt.lab.lab_record import record_on_lab

    if args.world is not None or not args.task:
        raise UsageError("with --robot, name no world and give --task (the task string of every frame)")
    given = {name: getattr(args, name) for name in ("seed", "sensor") if getattr(args, name) is not None}
    lab = with_emulation_options(load_lab(args.robot), args.robot, given)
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
            teleop = keyboard
            if args.teleop == "spacemouse":
                from fcbt.hw.spacemouse import SpaceMouseTeleop

                teleop = stack.enter_context(SpaceMouseTeleop(keyboard))

            def teleop_for(emulators):
                print("demonstrate, then press Enter to end the episode")
                return teleop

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
            _given(args.seed, SIM_WORLD_DEFAULTS["seed"]),
            args.episodes,
            args.width,
            args.height,
            args.overwrite,
            progress=saved,
            fovy_deg=args.fovy,
            nominal=args.nominal,
            sensor=_given(args.sensor, SIM_WORLD_DEFAULTS["sensor"]),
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
