"""The ``fcbt`` commands that read task trees without running them: validate, schema, render.

They read the demo with the torch-free parquet reader, so they start in about a second.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fcbt.cli.conventions import EXIT_INVALID, EXIT_OK, EXIT_USAGE


def load(path: str, fast: bool = False):
    """The validated tree, or None after printing its problems; ``fast``: read the demo without lerobot. A
    file that cannot be read is raised (``UnreadableTreeFileError``: bad input)."""
    from fcbt.tree.loader import load_tree
    from fcbt.tree.located import TreeValidationError, UnreadableTreeFileError

    try:
        if not fast:
            return load_tree(path)
        from fcbt.demos.dataset import demo_reader
        from fcbt.demos.parquet_reader import load_demo_parquet

        with demo_reader(load_demo_parquet):
            return load_tree(path)
    except UnreadableTreeFileError:
        raise
    except TreeValidationError as error:
        print(str(error), file=sys.stderr)
        count = len(error.errors)
        print(f"{path}: {count} error{'s' if count != 1 else ''}", file=sys.stderr)
        return None


def within_range(tree, sensor: str) -> bool:
    """Print every aligning view of the tree outside the camera's depth range (errors, then warnings, as
    validation errors are printed); False if one is an error."""
    from fcbt.behaviours.camera_range import range_findings
    from fcbt.hw.sensor.presets import preset

    findings = range_findings(tree, preset(sensor))
    for finding in sorted(findings, key=lambda finding: not finding.severe):
        print(str(finding), file=sys.stderr)
    errors = sum(finding.severe for finding in findings)
    if errors:
        views = f"{errors} view{'s' if errors != 1 else ''}"
        print(f"{tree.file}: {views} outside {sensor}'s depth range", file=sys.stderr)
    return not errors


def _validate(args: argparse.Namespace) -> int:
    """Every file checked, each problem said; the exit code of the first file that was not valid."""
    from fcbt.tree.located import UnreadableTreeFileError

    status = EXIT_OK
    for path in args.files:
        try:
            tree = load(path, fast=True)
        except UnreadableTreeFileError as error:
            print(f"{args.prog}: {error}", file=sys.stderr)
            status = status or EXIT_USAGE
            continue
        if tree is None or not within_range(tree, args.sensor):
            status = status or EXIT_INVALID
        else:
            leaves = sum(1 for node in tree.root.walk() if not node.children)
            others = f", and {len(tree.demos) - 1} more demos" if len(tree.demos) > 1 else ""
            print(
                f"{path}: ok ({leaves} leaves, demo {Path(tree.demo.path).name} with {len(tree.demo)} frames{others})"
            )
    return status


def _schema(args: argparse.Namespace) -> int:
    from fcbt.tree.schema import json_schema

    text = json.dumps(json_schema(), indent=2)
    if args.out:
        Path(args.out).write_text(text + "\n")
        print(f"wrote {args.out}")
    else:
        print(text)
    return EXIT_OK


def _render(args: argparse.Namespace) -> int:
    from fcbt.tree.render import ascii_tree, render

    if not args.ascii and not args.out:
        print("fcbt render: give -o FILE.svg|png and/or --ascii", file=sys.stderr)
        return EXIT_USAGE
    tree = load(args.file, fast=True)
    if tree is None:
        return EXIT_INVALID
    if args.ascii:
        print(ascii_tree(tree))
    if args.out:
        try:
            render(tree, Path(args.out))
        except ValueError as error:  # an extension render does not write (file errors take the central path)
            print(f"fcbt render: {error}", file=sys.stderr)
            return EXIT_USAGE
        print(f"wrote {args.out}")
    return EXIT_OK
