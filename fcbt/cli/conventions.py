"""What every ``fcbt`` command shares: exit codes, help that shows defaults, checked numbers, quiet robosuite
start-up."""

from __future__ import annotations

import argparse
import importlib
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

from fcbt.cli.catalogue import PERTURBATIONS, SENSORS

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INVALID, EXIT_ERROR = 0, 1, 2, 3, 4
SEED_MAX = 2**31 - 1  # a seed and the seeds after it (seed + episode) stay within numpy's 32 bits
EPISODES_MAX = 10_000  # episodes one eval or sweep cell runs (as many seeds as a sweep or spec file lists)
RECORD_EPISODES_MAX = 10_000  # demonstrations one recording holds
PIXELS_MAX = 4096  # an image's width or height
TICKS_MAX = 1_000_000  # ticks or servo steps of one run
FPS_MAX = 1000
WORKERS_MAX = 1024
RETRIES_MAX = 100
PORT_MAX = 65535
ROBOSUITE_LOGGER = "robosuite_logs"
STOPPED = "stopped by Ctrl-C or SIGTERM, or an internal error (a bug: --debug shows its traceback)"


class HelpFormatter(argparse.HelpFormatter):
    """Help with each option's default appended (``off`` for a switch) unless its help states one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "(default" in text or not action.option_strings or action.default is argparse.SUPPRESS:
            return text
        if action.nargs == 0:
            return f"{text} (default: {'on' if action.default else 'off'})"
        return f"{text} (default: %(default)s)"


def _whole_number(text: str, minimum: int, maximum: int | None = None) -> int:
    """The whole number an argument gives, within ``minimum..maximum``; ArgumentTypeError otherwise."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text[:40]!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise argparse.ArgumentTypeError(f"must be at most {maximum}, got {text[:40]}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1 (ticks, episodes, workers, pixels)."""
    return _whole_number(text, 1)


def non_negative_int(text: str) -> int:
    """An argparse type: a whole number of at least 0 (retries)."""
    return _whole_number(text, 0)


def whole_number(minimum: int, maximum: int) -> Callable[[str], int]:
    """An argparse type: a whole number within ``minimum..maximum``, both said when it is not."""

    def checked(text: str) -> int:
        return _whole_number(text, minimum, maximum)

    checked.__name__ = f"whole number within {minimum}..{maximum}"
    return checked


def seed(text: str) -> int:
    """An argparse type: a randomisation seed, 0..SEED_MAX."""
    return _whole_number(text, 0, SEED_MAX)


def port(text: str) -> int:
    """An argparse type: a TCP port, 0 (any free one) to 65535."""
    return _whole_number(text, 0, PORT_MAX)


def finite_number(text: str) -> float:
    """An argparse type: a finite number (not NaN, not infinite)."""
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text[:40]}")
    return value


def _number(text: str) -> float:
    """The number an argument gives; ArgumentTypeError if it is none (NaN passes: the caller's range refuses it)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def fraction(text: str) -> float:
    """An argparse type: a number within 0..1 (a success rate)."""
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be within 0..1, got {text}")
    return value


def seconds(text: str) -> float:
    """An argparse type: a duration in seconds, more than 0 and finite (a timeout)."""
    value = _number(text)
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number of seconds more than 0, got {text}")
    return value


def field_of_view_deg(text: str) -> float:
    """An argparse type: a camera's field of view, degrees, strictly between 0 and 180."""
    value = _number(text)
    if not 0.0 < value < 180.0:
        raise argparse.ArgumentTypeError(f"must be a number of degrees between 0 and 180, got {text}")
    return value


def exit_codes(**meanings: str) -> str:
    """The epilog listing a command's exit codes: ``exit_codes(ok="...", failed="...")``."""
    codes = {"ok": EXIT_OK, "failed": EXIT_FAILED, "usage": EXIT_USAGE, "invalid": EXIT_INVALID, "error": EXIT_ERROR}
    listed = sorted((codes[name], meaning) for name, meaning in meanings.items())
    return "exit codes: " + "; ".join(f"{code} {meaning}" for code, meaning in listed)


BAD_INPUT = "bad usage or bad input (a missing, unreadable or malformed file or dataset)"
BAD_TREE_INPUT = "bad usage or bad input (a missing or unreadable file, or another input than a tree file malformed)"


@dataclass(frozen=True)
class Later:
    """A command's function (its ``handler``, its ``on_interrupt``) named by module and name, and imported from
    there only when it is called, as the command runs: building the parser imports none of what the commands
    use."""

    module: str
    name: str

    def __call__(self, *args: object) -> object:
        return getattr(importlib.import_module(self.module), self.name)(*args)


def add_command(commands, name: str, help: str, description: str | None = None, **meanings: str):
    """A sub-command parser with fcbt's help conventions (defaults shown, exit codes in the epilog: every
    command exits 2 on bad usage and bad input, ``meanings["usage"]`` saying what that is where it is more
    than ``BAD_INPUT``)."""
    parser = commands.add_parser(
        name,
        help=help,
        description=description or help,
        epilog=exit_codes(**{"error": STOPPED, "usage": BAD_INPUT, **meanings}) if meanings else None,
        formatter_class=HelpFormatter,
    )
    parser.set_defaults(prog=parser.prog)  # the command's name in its errors
    return parser


class QuietRobosuite(logging.Filter):
    """Drops robosuite's records below ERROR (its start-up warnings about macros and optional robots)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.ERROR


def quiet_robosuite(quiet: bool = True) -> None:
    """Silence robosuite's start-up warnings (or, with ``quiet=False``, let them through again), before or
    after it is imported: a filter survives the handler and level robosuite sets on its logger."""
    logger = logging.getLogger(ROBOSUITE_LOGGER)
    for existing in [f for f in logger.filters if isinstance(f, QuietRobosuite)]:
        logger.removeFilter(existing)
    if quiet:
        logger.addFilter(QuietRobosuite())


def add_sensor_argument(
    parser: argparse.ArgumentParser,
    help: str = "the wrist camera's sensor model (docs/sensors.md); ideal: the renderer's perfect frames",
    default: str | None = "ideal",
) -> None:
    """``--sensor NAME``: the camera preset the wrist frames are seen through (run, eval, record), or checked
    against (validate); ``default`` None: the command tells a given sensor from none."""
    parser.add_argument("--sensor", default=default, choices=SENSORS, help=help)


def perturbation_list(text: str) -> tuple[str, ...]:
    """``--perturb``'s value: perturbation names, comma-separated ("none": none), each one known."""
    import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
    from fcbt.hw.sim.perturb.perturbation import UnknownPerturbationError, parse_perturbations

    try:
        return parse_perturbations(text)
    except UnknownPerturbationError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def add_perturb_argument(parser: argparse.ArgumentParser) -> None:
    """``--perturb NAME[,NAME...]``: the perturbations of the simulated world during a run (run, eval)."""
    parser.add_argument(
        "--perturb",
        type=perturbation_list,
        default=(),
        metavar="NAME[,NAME...]",
        help=f"change the world during the run, seeded by the episode's seed (docs/perturbations.md): "
        f"{', '.join(PERTURBATIONS)}, or none (default)",
    )
