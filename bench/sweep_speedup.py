"""How much faster a sweep runs on 2 workers than on 1, and what Ray costs per episode.

    python bench/sweep_speedup.py [--tree tasks/grasp.yaml] [--episodes 20] [--max-ticks 400]

Runs the same sweep (one tree, the default variation, the ideal sensor, seeds 0..N-1, no episode store) four
times: on the local pool with 1 worker, on a Ray cluster started for the run with 1 CPU, on one with 2 CPUs,
and on the local pool with 2 workers, and prints each run's wall time (from the command's start, and from
its pool's start, so without the cluster's start-up), the speed-ups of 2 workers over 1, Ray's overhead per
episode (Ray's time from its pool's start less the local pool's, over the episodes, 1 worker each), the load
average before and after, and whether every run gave the same episodes. Targets: speed-up >= 1.8 with 2
workers on a 2-core machine, Ray's overhead under 1 s an episode.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from fcbt.cli.conventions import quiet_robosuite
from fcbt.evaluation.schedule import PoolConfig
from fcbt.evaluation.sweep import SweepSpec, run_sweep

RUNS = (
    ("local pool, 1 worker", PoolConfig(workers=1)),
    ("Ray, 1 worker", PoolConfig(workers=1, ray="local")),
    ("Ray, 2 workers", PoolConfig(workers=2, ray="local")),
    ("local pool, 2 workers", PoolConfig(workers=2)),
)


def timed(spec: SweepSpec, pool: PoolConfig) -> tuple[float, float, dict]:
    """Wall seconds from the start and from the pool's start, and the report."""
    pool_started = []
    started = time.perf_counter()
    report = run_sweep(spec, pool, on_pool=lambda _: pool_started.append(time.perf_counter()))
    ended = time.perf_counter()
    return ended - started, ended - pool_started[0], report


def outcomes(report: dict) -> list[dict]:
    return [{k: v for k, v in e.items() if k != "seconds"} for e in report["episodes"]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tree", default="tasks/grasp.yaml")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--max-ticks", type=int, default=400)
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    quiet_robosuite()
    spec = SweepSpec((Path(args.tree),), seeds=tuple(range(args.episodes)), max_ticks=args.max_ticks)
    print(f"{args.tree}, {args.episodes} episodes of at most {args.max_ticks} ticks; {os.cpu_count()} CPUs")
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    walls, reports = {}, {}
    for name, pool in RUNS:
        total, after_start, report = timed(spec, pool)
        walls[name], reports[name] = (total, after_start), report
        mean = sum(e["seconds"] for e in report["episodes"]) / len(report["episodes"])
        print(
            f"{name:22s} {total:7.1f} s from the start, {after_start:7.1f} s from the pool's start; "
            f"episode run_in_sim mean {mean:.2f} s; errors {len(report['errors'])}"
        )
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    for kind in ("Ray", "local pool"):
        one, two = walls[f"{kind}, 1 worker"][1], walls[f"{kind}, 2 workers"][1]
        print(f"speed-up of 2 workers over 1, {kind}: {one / two:.2f}x (from the pool's start)")
    overhead = (walls["Ray, 1 worker"][1] - walls["local pool, 1 worker"][1]) / args.episodes
    print(f"Ray's overhead per episode (1 worker, from the pool's start, less the local pool's): {overhead:+.2f} s")
    first = outcomes(reports[RUNS[0][0]])
    same = all(outcomes(report) == first for report in reports.values())
    print(f"every run gave the same episodes: {same}")


if __name__ == "__main__":
    main()
