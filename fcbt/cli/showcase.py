"""The ``fcbt`` commands that run the showcase programs: align-demo."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from fcbt.cli.conventions import EXIT_FAILED, EXIT_OK, PIXELS_MAX, TICKS_MAX, add_command, seed, whole_number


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


def _add_demo_options(parser: argparse.ArgumentParser, out: str, textures: list[str]) -> None:
    parser.add_argument("--out", default=out, help="output folder")
    parser.add_argument("--seed", type=seed, default=0, help="the scene's randomisation seed")
    parser.add_argument("--width", type=whole_number(1, PIXELS_MAX), default=320, help="image width, pixels")
    parser.add_argument("--height", type=whole_number(1, PIXELS_MAX), default=240, help="image height, pixels")
    parser.add_argument("--texture", choices=textures, default=textures[0], help="the scene's texture")
    parser.add_argument("--max-steps", type=whole_number(1, TICKS_MAX), default=40, help="servo steps before giving up")


def add_showcase_commands(commands) -> None:
    """Add the showcase programs (align-demo) to the ``fcbt`` sub-command parser."""
    converged = {"ok": "the servo converged", "failed": "it did not converge"}
    demo = add_command(
        commands,
        "align-demo",
        "servo a camera onto a demo view of a textured MuJoCo scene with FrameAlign (video + report)",
        "Render a demo view and a displaced live view of a textured scene, then servo the live camera with "
        "FrameAlign until aligned.",
        **converged,
    )
    _add_demo_options(demo, "out/align-demo", ["rich", "weak", "plain"])
    demo.set_defaults(handler=_align_demo)
