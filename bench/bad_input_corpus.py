"""The bad-input corpus, end to end: malformed trees, datasets and recordings, bad arguments and run logs,
signals, unsafe motion commands and misbehaving drivers, attacks on the mask editor's server, bad files in
the episode store, hostile paths in printed commands and options out of range or without the option they
need, each through the real ``fcbt`` command line (a child process with a timeout and the network blocked;
the editor's attacks sent to it over sockets) or, for safety and drivers, the real classes in this process.
Prints one table per class and every case that was not handled cleanly.

    PYTHONPATH=$PWD python bench/bad_input_corpus.py [--only CLASS ...] [--jobs N] [--json FILE]

A case is clean when it ends without a traceback (or internal error), a failure names the file or option at
fault, bad input is refused (not exit 0), a failed command leaves its folder exactly as it was (nothing
partial written, no source or existing dataset destroyed), it ends within its timeout, no pickled call runs
(the marker file it would create stays absent), no network access is attempted, and no command moves the
TCP by more than one clipped step.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.corpus.runner import PROBLEMS, Outcome, run_case  # noqa: E402

NON_FINITE = re.compile(r"(?<![a-z])(nan|inf|infinite|infinity)(?![a-z])", re.IGNORECASE)
CLASSES = (
    "trees",
    "datasets",
    "converters",
    "cli",
    "signals",
    "safety",
    "drivers",
    "editor",
    "store",
    "printed",
    "options",
)


def subprocess_cases(cls: str) -> list:
    from bench.corpus import cli_and_signals, converters, stores_and_options, trees_and_datasets

    return {
        "trees": trees_and_datasets.tree_cases,
        "datasets": trees_and_datasets.dataset_cases,
        "converters": converters.converter_cases,
        "cli": cli_and_signals.cli_cases,
        "signals": cli_and_signals.signal_cases,
        "store": stores_and_options.store_cases,
        "printed": stores_and_options.printed_cases,
        "options": stores_and_options.option_cases,
    }[cls]()


def run_class(cls: str, jobs: int, keep: bool) -> list[Outcome]:
    """Every case of one class, in order."""
    if cls in ("safety", "drivers"):
        from bench.corpus import motion

        cases = motion.safety_cases() if cls == "safety" else motion.driver_cases()
        return [motion.run_in_process(*case) for case in cases]
    if cls == "editor":
        from bench.corpus.editor_attacks import editor_outcomes

        return editor_outcomes(keep)
    cases = subprocess_cases(cls)
    if cls == "signals":
        jobs = 1  # timing-sensitive, and each starts the simulator
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return list(pool.map(lambda case: run_case(case, keep), cases))


def table(cls: str, outcomes: list[Outcome], seconds: float) -> str:
    """One class's counts: cases, clean, and each kind of problem."""
    counts = [sum(problem in o.problems for o in outcomes) for problem in PROBLEMS]
    clean = sum(not o.problems for o in outcomes)
    header = f"{'class':<11}{'cases':>6}{'clean':>6}" + "".join(f"{p:>11}" for p in PROBLEMS) + f"{'seconds':>9}"
    row = f"{cls:<11}{len(outcomes):>6}{clean:>6}" + "".join(f"{c:>11}" for c in counts) + f"{seconds:>9.0f}"
    return header + "\n" + row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", choices=CLASSES, help="run only this class (repeatable)")
    parser.add_argument("--jobs", type=int, default=1, help="child processes at a time (default: 1)")
    parser.add_argument("--json", type=Path, help="write every case's outcome to this JSON file")
    parser.add_argument("--keep", action="store_true", help="keep each case's folder (for looking into one)")
    args = parser.parse_args(argv)
    outcomes: list[Outcome] = []
    start = time.monotonic()
    for cls in args.only or CLASSES:
        begin = time.monotonic()
        found = run_class(cls, args.jobs, args.keep)
        print(table(cls, found, time.monotonic() - begin), flush=True)
        outcomes += found
    unclean = [o for o in outcomes if o.problems]
    print(
        f"\n{len(outcomes)} cases, {len(outcomes) - len(unclean)} clean, {len(unclean)} not, "
        f"{time.monotonic() - start:.0f} s"
    )
    non_finite = [o for o in outcomes if NON_FINITE.search(o.name)]
    print(
        f"NaN or infinity: {len(non_finite)} cases, {sum('accepted' in o.problems for o in non_finite)} accepted; "
        f"motions over a step limit: {sum('over_step' in o.problems for o in outcomes)}"
    )
    for o in unclean:
        print(f"\n[{o.cls}] {o.name}\n  {o.command}")
        for note in o.notes:
            print(f"  - {note}")
    if args.json:
        args.json.write_text(json.dumps([vars(o) for o in outcomes], indent=1))
    return 1 if unclean else 0


if __name__ == "__main__":
    sys.exit(main())
