"""Run the scripted experts on many seeds of their task worlds and print how often they succeed.

`python bench/experts.py [--seeds 20]` (the README's environment).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import fcbt.hw.task_worlds  # noqa: E402,F401  (registers the worlds with robosuite)
from fcbt.hw.experts import grasp_expert  # noqa: E402
from fcbt.hw.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA  # noqa: E402
from fcbt.hw.task_worlds import GraspWorld  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print(f"{'world':28s} {'successes':>10s} {'s per episode':>14s}")
    for label, world in (("grasp (textured)", GraspWorld()), ("grasp (plain)", GraspWorld(texture="plain"))):
        config = RobosuiteConfig(env_name="FcbtGrasp", segmentation=False, env_options=(("world", world),))
        with RobosuiteIIWA(config) as robot:
            successes, started = 0, time.perf_counter()
            failed = []
            for seed in range(args.seeds):
                robot.reset(seed=seed)
                if grasp_expert(robot):
                    successes += 1
                else:
                    failed.append(seed)
            per_episode = (time.perf_counter() - started) / args.seeds
        note = f"  failed seeds: {failed}" if failed else ""
        print(f"{label:28s} {successes:>4d}/{args.seeds:<5d} {per_episode:14.1f}{note}")


if __name__ == "__main__":
    main()
