"""Compare a tree run through the real drivers against the emulated cell with the same tree in ``fcbt run
--sim``, on the same seeds and sensor model: per seed whether each succeeded (the world's verdict), and the
totals; and how fast the emulated world ran against real time (it steps in real time, slower on a loaded
machine).

The emulated lab is ``labs/emulated.yaml`` with the tree's world, the seed and the sensor; the simulated run
is ``run_in_sim`` with the same world, seed and sensor. Run:
``MUJOCO_GL=egl python bench/lab_vs_sim.py tasks/grasp.yaml [--seeds 20] [--first 100] [--sensor sr300]
[--motion blocking] [--keep-failures DIR]``. With ``--keep-failures`` every run that fails leaves its run log
(``seed_N_sim.jsonl``, ``seed_N_emulated.jsonl``: every tick's leaves, alignments and motions) in DIR, and an
emulated one the arm driver's command log too (``seed_N_arm.jsonl``: every command, pose wait and fault).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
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
    parser.add_argument("--keep-failures", type=Path, help="a folder for the logs of the runs that fail")
    args = parser.parse_args()
    tree = load_tree(args.tree)
    base = load_lab(ROOT / "labs" / "emulated.yaml")
    kept = args.keep_failures
    if kept is not None:
        kept.mkdir(parents=True, exist_ok=True)
    totals = {"sim": 0, "emulated": 0}
    print(
        f"{args.tree}, sensor {args.sensor}, seeds {args.first}..{args.first + args.seeds - 1}, {args.motion} motions"
    )
    for seed in range(args.first, args.first + args.seeds):
        started = time.perf_counter()
        logs = {name: None if kept is None else kept / f"seed_{seed}_{name}.jsonl" for name in ("sim", "emulated")}
        config = RunConfig(live_view=False, log_path=logs["sim"])
        sim = run_in_sim(tree, SimWorld(tree.world, seed, sensor=args.sensor), config).summary
        config = RunConfig(live_view=False, log_path=logs["emulated"])
        emulate = dataclasses.replace(base.emulate, world=tree.world, seed=seed, sensor=args.sensor)
        lab = dataclasses.replace(base, emulate=emulate, arm=dataclasses.replace(base.arm, motion=args.motion))
        episode = run_on_lab(tree, lab, config)
        emulated = episode.summary
        results = {"sim": sim, "emulated": emulated}
        for name, summary in results.items():
            totals[name] += bool(summary.succeeded and summary.task_success)
            if logs[name] is not None and summary.succeeded and summary.task_success:
                logs[name].unlink(missing_ok=True)
        if kept is not None and not (emulated.succeeded and emulated.task_success):
            lines = "".join(json.dumps(entry) + "\n" for entry in episode.arm_log)
            (kept / f"seed_{seed}_arm.jsonl").write_text(lines)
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
