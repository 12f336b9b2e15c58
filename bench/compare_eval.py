"""Compare two ``fcbt eval`` reports episode by episode: did a change keep every outcome, tick and alignment?

    python bench/compare_eval.py BEFORE.json AFTER.json [BEFORE2.json AFTER2.json ...]

For each pair it prints the success counts, how many episodes are identical (success, outcome, ticks, final
alignment, true error, failure reason, ticks per leaf display name, the alignment trace) and, for every other
episode, which of those differ. Reports from before leaves were keyed by node id (``leaf_names`` absent) compare
by display name. Exit code 0 when every episode is identical, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

COMPARED = ("success", "outcome", "ticks", "final_alignment_mm", "final_alignment_deg", "true_error_mm", "failure")


def ticks_by_name(episode: dict) -> dict[str, int]:
    """Ticks per leaf display name (leaves with the same name added up, as older reports did)."""
    names = episode.get("leaf_names", {})
    totals: dict[str, int] = {}
    for key, ticks in episode.get("leaf_ticks", {}).items():
        name = names.get(key, key)
        totals[name] = totals.get(name, 0) + ticks
    return totals


def differences(before: dict, after: dict) -> list[str]:
    """The compared fields in which two episodes of the same seed differ."""
    changed = [key for key in COMPARED if before.get(key) != after.get(key)]
    if ticks_by_name(before) != ticks_by_name(after):
        changed.append("leaf_ticks")
    if before.get("alignment_trace") != after.get("alignment_trace"):
        changed.append("alignment_trace")
    return changed


def compare(before_path: Path, after_path: Path) -> bool:
    """Print the comparison of two reports; True when every episode is identical."""
    before, after = (json.loads(path.read_text()) for path in (before_path, after_path))
    episodes_after = {episode["seed"]: episode for episode in after["episodes"]}
    changed = {}
    for episode in before["episodes"]:
        other = episodes_after.get(episode["seed"])
        changed[episode["seed"]] = ["missing"] if other is None else differences(episode, other)
    identical = sum(not fields for fields in changed.values())
    print(
        f"{before_path.name} -> {after_path.name}: successes {before['summary']['successes']} -> "
        f"{after['summary']['successes']}, {identical}/{len(changed)} episodes identical"
    )
    for seed, fields in changed.items():
        if fields:
            print(f"  seed {seed}: {', '.join(fields)} differ")
    return identical == len(changed)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("reports", nargs="+", type=Path, help="pairs of reports: BEFORE AFTER [BEFORE AFTER ...]")
    args = parser.parse_args()
    if len(args.reports) % 2:
        parser.error("give reports in pairs: BEFORE AFTER")
    pairs = zip(args.reports[::2], args.reports[1::2], strict=True)
    results = [compare(before, after) for before, after in pairs]
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
