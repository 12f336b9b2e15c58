"""The options of the ``fcbt`` commands that run the showcase programs: align-demo (run by ``fcbt.cli.showcase``)."""

from __future__ import annotations

import argparse

from fcbt.cli.conventions import PIXELS_MAX, TICKS_MAX, Later, add_command, seed, whole_number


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
    demo.set_defaults(handler=Later("fcbt.cli.showcase", "_align_demo"))
