"""The failed episodes of an evaluation, each with the ``fcbt run`` command that replays it with a video, a
Rerun recording, a run log and a report (the same tree, world, seed, variation, sensor, perturbations and
tick limit), into a folder of its own beside the evaluation's report."""

from __future__ import annotations

import shlex
from pathlib import Path


def replay_arguments(summary: dict, config: dict, seed: int, out: Path) -> list[str]:
    """The arguments of ``fcbt run`` (after ``fcbt``) that replay the evaluation episode at ``seed`` into
    ``out``; ``summary`` and ``config`` are the evaluation report's."""
    arguments = ["run", summary["tree"], "--sim", "--seed", str(seed), "--variation", config["variation"]]
    arguments += ["--max-ticks", str(config["max_ticks"])]
    if config["sensor"] != "ideal":
        arguments += ["--sensor", config["sensor"]]
    if config["perturb"]:
        arguments += ["--perturb", ",".join(config["perturb"])]
    return [*arguments, "--no-live", "--out", str(out)]


def failed_episodes(report: dict, failures_dir: Path) -> list[dict]:
    """Every episode of ``report`` that did not succeed or ended in an error, by seed: its outcome, why, the
    folder its replay writes to (``failures_dir/seed-N``) and the replay command, quoted for a POSIX shell."""
    failed = [
        {"seed": e["seed"], "outcome": e["outcome"], "why": e["failure"]}
        for e in report["episodes"]
        if not e["success"]
    ]
    failed += [{"seed": e["seed"], "outcome": "error", "why": e["error"]} for e in report["errors"]]
    failed.sort(key=lambda entry: entry["seed"])
    for entry in failed:
        out = failures_dir / f"seed-{entry['seed']}"
        arguments = replay_arguments(report["summary"], report["config"], entry["seed"], out)
        entry["out"] = str(out)
        entry["replay"] = shlex.join(["fcbt", *arguments])
    return failed


def save_failures(failed: list[dict], workers: int = 1) -> list[int]:
    """Run each failed episode's replay command (``workers`` at a time, each in a process of its own, as the
    command would run from a shell here); their exit codes, in order."""
    import subprocess
    import sys
    from concurrent.futures import ThreadPoolExecutor

    def replay(entry: dict) -> int:
        arguments = shlex.split(entry["replay"])[1:]  # the very command the report gives, after "fcbt"
        done = subprocess.run([sys.executable, "-m", "fcbt.cli", *arguments], capture_output=True, text=True)
        return done.returncode

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        return list(pool.map(replay, failed))


def failures_table(failed: list[dict], sensor: str) -> list[str]:
    """The failed episodes as lines of the evaluation's table: seed, outcome and why, then the replay command."""
    if not failed:
        return []
    lines = [f"  failed episodes ({len(failed)}), each with the command that replays it with a video:"]
    for entry in failed:
        lines.append(f"    seed {entry['seed']} {entry['outcome']}: {entry['why']}")
        lines.append(f"      {entry['replay']}")
    if sensor != "ideal":
        lines.append(
            f"    ({sensor} draws fresh noise per observation and a run with a video observes more often, so a "
            "replay's noise, and possibly its outcome, can differ)"
        )
    return lines
