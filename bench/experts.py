"""Run the scripted experts on many seeds of their task worlds and print how often they succeed.

`python bench/experts.py [--seeds 20]` (the README's environment).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

import fcbt.hw.sim.task_worlds  # noqa: E402,F401  (registers the worlds with robosuite)
from fcbt.hw.sim.experts import (  # noqa: E402
    displace_camera,
    grasp_expert,
    localise_expert,
    pick_and_stow_expert,
    shape_sorter_expert,
    wheel_insertion_expert,
)
from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA  # noqa: E402
from fcbt.hw.sim.task_worlds import TableWorld  # noqa: E402


def run_world(label: str, env_name: str, world: TableWorld, expert, seeds: int) -> None:
    config = RobosuiteConfig(env_name=env_name, segmentation=False, env_options=(("world", world),))
    with RobosuiteIIWA(config) as robot:
        failed, started = [], time.perf_counter()
        for seed in range(seeds):
            robot.reset(seed=seed)
            if env_name == "FcbtLocalise":
                displace_camera(robot, np.random.default_rng(seed))
            if not expert(robot):
                failed.append(seed)
        per_episode = (time.perf_counter() - started) / seeds
    note = f"  failed seeds: {failed}" if failed else ""
    print(f"{label:34s} {seeds - len(failed):>4d}/{seeds:<5d} {per_episode:14.1f}{note}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    print(f"{'world':34s} {'successes':>10s} {'s per episode':>14s}")
    for texture in ("textured", "plain"):
        world = TableWorld(texture=texture)
        run_world(f"grasp ({texture})", "FcbtGrasp", world, grasp_expert, args.seeds)
        run_world(f"pick-and-stow ({texture})", "FcbtPickAndStow", world, pick_and_stow_expert, args.seeds)
    varied = TableWorld(light_range=0.3, colour_range=0.3)
    run_world("grasp (lighting + colour)", "FcbtGrasp", varied, grasp_expert, args.seeds)
    default = TableWorld()
    run_world("shape-sorter (textured)", "FcbtShapeSorter", default, shape_sorter_expert, args.seeds)
    run_world("wheel insertion (textured)", "FcbtWheelInsertion", default, wheel_insertion_expert, args.seeds)
    lit = TableWorld(light_range=0.3)
    run_world("localise (8 cm starts, lighting)", "FcbtLocalise", lit, localise_expert, args.seeds)


if __name__ == "__main__":
    main()
