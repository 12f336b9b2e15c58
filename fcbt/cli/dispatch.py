"""Running a parsed ``fcbt`` command: every error it raises becomes one message on stderr and a documented
exit code (the traceback only with ``--debug``), and Ctrl-C or SIGTERM an orderly stop (exit 4).

Bad input (any ``FcbtError``, a file that cannot be read, text that is not UTF-8, malformed JSON) exits
with 2, as bad usage does; a tree that did not validate with 3; anything else is a bug in fcbt: an
"internal error" (exit 4) that says how to get its traceback. A command may set
``on_interrupt(args, stop) -> str``: what it keeps or writes when stopped before it finished (``fcbt run``:
the report and the log's end line), said after "interrupted".
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback

from fcbt import interrupt
from fcbt.cli.conventions import EXIT_ERROR, EXIT_INVALID, EXIT_OK, EXIT_USAGE
from fcbt.errors import FcbtError

BAD_INPUT = (FcbtError, OSError, UnicodeDecodeError, json.JSONDecodeError)


def message(error: BaseException) -> str:
    """What is wrong, as the error says it: an OSError as ``FILE: reason``, the others as their text."""
    if isinstance(error, OSError) and error.filename is not None and error.strerror:
        files = f"{error.filename} -> {error.filename2}" if error.filename2 is not None else error.filename
        return f"{files}: {error.strerror}"
    if isinstance(error, UnicodeDecodeError):
        return f"not UTF-8 text (byte {error.start}: {error.reason})"
    if isinstance(error, json.JSONDecodeError):
        return f"not valid JSON (line {error.lineno} column {error.colno}: {error.msg})"
    return str(error) or type(error).__name__


def _exit_code(args: argparse.Namespace, error: BaseException) -> int:
    from fcbt.tree.located import TreeValidationError, UnreadableTreeFileError

    invalid = isinstance(error, TreeValidationError) and not isinstance(error, UnreadableTreeFileError)
    return EXIT_INVALID if invalid else EXIT_USAGE


def _interrupted(args: argparse.Namespace, stop: KeyboardInterrupt) -> int:
    """Say that the command was stopped and what it kept (its ``on_interrupt``); exit 4."""
    note = ""
    hook = getattr(args, "on_interrupt", None)
    if hook is not None:
        try:
            note = hook(args, stop)
        except Exception as error:  # noqa: BLE001  (a failure to write what it keeps is said, not raised)
            note = f"and could not write what it keeps: {message(error)}"
    print(f"{args.prog}: interrupted ({interrupt.reason(stop)})" + (f"; {note}" if note else ""), file=sys.stderr)
    return EXIT_ERROR


def _internal_error(args: argparse.Namespace, error: Exception) -> int:
    command = args.prog.removeprefix("fcbt ")
    print(
        f"{args.prog}: internal error ({type(error).__name__}: {error}); this is a bug in fcbt: "
        f"`fcbt --debug {command} ...` prints its traceback",
        file=sys.stderr,
    )
    return EXIT_ERROR


def run_command(args: argparse.Namespace) -> int:
    """Run ``args.handler(args)`` and return its exit code, or the code of what it raised (see the module)."""
    debug = getattr(args, "debug", False)
    try:
        interrupt.proceed()  # a signal that came while the command line was read stops it here
        code = args.handler(args)
    except BrokenPipeError:  # the reader went away (e.g. `fcbt schema | head`): nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return EXIT_OK
    except KeyboardInterrupt as stop:
        if debug:
            traceback.print_exc()
        return _interrupted(args, stop)
    except BAD_INPUT as error:
        if debug:
            traceback.print_exc()
        print(f"{args.prog}: {message(error)}", file=sys.stderr)
        return _exit_code(args, error)
    except Exception as error:  # noqa: BLE001  (a bug: said in one line, its traceback with --debug)
        if debug:
            traceback.print_exc()
        stop = interrupt.interruption_in(error)
        return _internal_error(args, error) if stop is None else _interrupted(args, stop)
    waiting = interrupt.waiting()
    if waiting is not None:
        print(f"{args.prog}: interrupted ({interrupt.describe(waiting)}) as it finished", file=sys.stderr)
        return EXIT_ERROR
    return code
