"""The ``fcbt`` commands that run the showcase programs: align-demo."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from fcbt.cli.conventions import EXIT_FAILED, EXIT_OK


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
