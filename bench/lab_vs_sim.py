"""Compare a tree run through the real drivers against the emulated cell with the same tree in ``fcbt run
--sim``, on the same seeds and sensor model: per seed whether each succeeded (the world's verdict), and the
totals; and how fast the emulated world ran against real time (it steps in real time, slower on a loaded
machine).

The emulated lab is ``labs/emulated.yaml`` with the tree's world, the seed and the sensor; the simulated run
is ``run_in_sim`` with the same world, seed and sensor. Run:
``MUJOCO_GL=egl python bench/lab_vs_sim.py tasks/grasp.yaml [--seeds 20] [--first 100] [--sensor sr300]
[--motion blocking]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from fcbt.lab.lab_file import load_lab
from fcbt.lab.lab_run import run_on_lab
from fcbt.run.observer import RunConfig
from fcbt.run.sim import SimWorld, run_in_sim
from fcbt.tree.loader import load_tree

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first", type=int, default=100, help="the first seed (fresh seeds: not the demo's)")
    parser.add_argument("--sensor", default="sr300")
    parser.add_argument("--motion", default="blocking", choices=("blocking", "streaming"))
    args = parser.parse_args()
    tree = load_tree(args.tree)
    base = load_lab(ROOT / "labs" / "emulated.yaml")
    config = RunConfig(live_view=False)
    totals = {"sim": 0, "emulated": 0}
    print(
        f"{args.tree}, sensor {args.sensor}, seeds {args.first}..{args.first + args.seeds - 1}, {args.motion} motions"
    )
    for seed in range(args.first, args.first + args.seeds):
        started = time.perf_counter()
        sim = run_in_sim(tree, SimWorld(tree.world, seed, sensor=args.sensor), config).summary
        emulate = dataclasses.replace(base.emulate, world=tree.world, seed=seed, sensor=args.sensor)
        lab = dataclasses.replace(base, emulate=emulate, arm=dataclasses.replace(base.arm, motion=args.motion))
        episode = run_on_lab(tree, lab, config)
        emulated = episode.summary
        results = {"sim": sim, "emulated": emulated}
        for name, summary in results.items():
            totals[name] += bool(summary.succeeded and summary.task_success)
        line = "  ".join(
            f"{name} {'ok' if s.succeeded and s.task_success else s.outcome} ({s.ticks} ticks)"
            for name, s in results.items()
        )
        pace, late_s = episode.world_real_time_factor, episode.world_lag_s
        pace_text = "" if pace is None else f", world at {pace:.2f} x real time, a step up to {late_s:.2f} s late"
        print(f"seed {seed}: {line}  [{time.perf_counter() - started:.0f} s{pace_text}]", flush=True)
        for name, summary in results.items():
            if summary.outcome != "success" or not summary.task_success:
                verdict = "" if summary.task_success is None else f", the world says done: {summary.task_success}"
                print(f"  {name} {summary.outcome}: {summary.reason or 'no reason given'}{verdict}", flush=True)
    print(f"successes: sim {totals['sim']}/{args.seeds}, emulated {totals['emulated']}/{args.seeds}")


if __name__ == "__main__":
    main()
