"""The ``fcbt`` command line: the top-level parser, its global options and the one list of its command groups."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from fcbt import __version__, interrupt
from fcbt.cli.conventions import EXIT_USAGE, HelpFormatter, exit_codes, quiet_robosuite
from fcbt.cli.demo_options import add_demo_commands
from fcbt.cli.run_options import add_run_commands
from fcbt.cli.showcase_options import add_showcase_commands
from fcbt.cli.sweep_options import add_sweep_command
from fcbt.cli.tree_options import add_tree_commands

COMMAND_GROUPS = (add_tree_commands, add_run_commands, add_sweep_command, add_demo_commands, add_showcase_commands)


def build_parser() -> argparse.ArgumentParser:
    """The ``fcbt`` parser with every sub-command, group by group in the order ``fcbt --help`` lists them; it
    imports no command's implementation (each is imported as it runs: ``conventions.Later``)."""
    parser = argparse.ArgumentParser(
        prog="fcbt",
        description="FlowControl behaviour trees: one-shot imitation by optical-flow visual servoing.",
        epilog=exit_codes(
            ok="success",
            failed="the command ran and failed (a tree failed, a task was not done, a check did not pass)",
            usage="bad usage or bad input (a file or dataset that is missing, unreadable or malformed, a tree file "
            "only missing or unreadable)",
            invalid="a tree did not validate (a tree file that is not valid YAML included)",
            error="a run ended by an error, an internal error (a bug: --debug shows its traceback), or "
            "interrupted by Ctrl-C or SIGTERM (the robot stopped, the log ended and the report written first)",
        )
        + "; each command's --help lists its own. A located error reads FILE:LINE:COL: message.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="show robosuite's start-up warnings")
    parser.add_argument("--debug", action="store_true", help="print the full traceback of an error")
    parser.set_defaults(prog=parser.prog, on_interrupt=None)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add_group in COMMAND_GROUPS:
        add_group(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fcbt`` console command; returns the exit code. SIGINT and SIGTERM stop it
    in order from here on (``fcbt.interrupt``): while the command line is read they wait, then stop
    the command before it starts."""
    from fcbt.cli.dispatch import run_command

    with interrupt.stop_on_signals():
        interrupt.hold()
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as done:  # --help, --version or bad usage: argparse has said why
            return done.code if isinstance(done.code, int) else EXIT_USAGE
        quiet_robosuite(not args.verbose)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        return run_command(args)
