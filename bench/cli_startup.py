"""Benchmark the wall time of fcbt's metadata commands, each run as a fresh process.

Runs ``fcbt validate``, ``render --ascii``, ``schema``, ``demo info`` and ``--help`` N times each through
``python -m fcbt.cli`` and prints the median and the fastest wall seconds per command, and the median CPU
seconds (user + system: less affected by other load on the machine). ``--root`` points
at another checkout (e.g. a baseline) to time its code on its own files:
``python bench/cli_startup.py [--repeat 5] [--root ../fcbt-baseline]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = (
    ("validate", ["validate", "tasks/grasp.yaml"]),
    ("render --ascii", ["render", "tasks/grasp.yaml", "--ascii"]),
    ("schema", ["schema"]),
    ("demo info", ["demo", "info", "datasets/grasp"]),
    ("--help", ["--help"]),
)


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def time_command(root: Path, arguments: list[str], repeat: int) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds of ``repeat`` runs of ``python -m fcbt.cli ARGUMENTS`` in ``root`` (empty if one
    failed)."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    seconds, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), _cpu_seconds()
        done = subprocess.run(
            [sys.executable, "-m", "fcbt.cli", *arguments], cwd=root, env=env, capture_output=True, check=False
        )
        seconds.append(time.perf_counter() - start)
        cpu.append(_cpu_seconds() - start_cpu)
        if done.returncode != 0:
            print(f"fcbt {' '.join(arguments)} exited {done.returncode}: {done.stderr.decode().strip()[-300:]}")
            return [], []
    return seconds, cpu


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("--repeat", type=int, default=5, help="runs per command")
    parser.add_argument("--root", default=str(Path(__file__).resolve().parents[1]), help="the checkout to time")
    args = parser.parse_args()
    root = Path(args.root).resolve()
    print(f"{root}, {args.repeat} runs each (wall seconds)")
    print(f"{'command':16s} {'median':>8s} {'fastest':>8s} {'cpu':>8s}")
    for name, arguments in COMMANDS:
        seconds, cpu = time_command(root, arguments, args.repeat)
        if seconds:
            print(f"{name:16s} {statistics.median(seconds):8.2f} {min(seconds):8.2f} {statistics.median(cpu):8.2f}")


if __name__ == "__main__":
    main()
