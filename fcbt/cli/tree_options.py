"""The options of the ``fcbt`` commands that read task trees without running them: validate, schema, render
(run by ``fcbt.cli.trees``)."""

from __future__ import annotations

from fcbt.cli.conventions import BAD_TREE_INPUT, Later, add_command, add_sensor_argument


def add_tree_commands(commands) -> None:
    """Add validate, schema and render to the ``fcbt`` sub-command parser."""
    validate = add_command(
        commands,
        "validate",
        "check task trees (YAML) without running them",
        "Check task trees and their demos; every problem is reported with file, line and node path. With "
        "--sensor, also the views the tree aligns to that lie outside that camera's depth range.",
        ok="every tree is valid",
        usage=BAD_TREE_INPUT,
        invalid="a tree did not validate (a tree file that is not valid YAML included)",
    )
    validate.add_argument("files", nargs="+", help="tree files")
    add_sensor_argument(
        validate,
        "also check every servo, measure, search and choose_demo view against this camera's depth range "
        "(docs/sensors.md); ideal (default): no range",
    )
    validate.set_defaults(handler=Later("fcbt.cli.trees", "_validate"))

    schema = add_command(commands, "schema", "print the JSON Schema of tree files (for editors)", ok="written")
    schema.add_argument("--out", help="write it to this file (default: print it)")
    schema.set_defaults(handler=Later("fcbt.cli.trees", "_schema"))

    render = add_command(
        commands,
        "render",
        "draw a task tree as SVG/PNG or text",
        ok="drawn",
        usage=BAD_TREE_INPUT,
        invalid="the tree did not validate (a tree file that is not valid YAML included)",
    )
    render.add_argument("file", help="the tree file")
    render.add_argument("-o", "--out", help="tree.svg or tree.png to write (default: none)")
    render.add_argument("--ascii", action="store_true", help="print the tree as text")
    render.set_defaults(handler=Later("fcbt.cli.trees", "_render"))
