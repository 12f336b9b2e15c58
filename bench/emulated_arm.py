"""How the emulated iiwa carries out relative motions: for each step, the seconds until it reports the motion
finished, how far its TCP is from the goal then, and the most it strays from the goal over the next 1.5 s.

The emulated world (the grasp world, stepped in real time on its thread) is driven through its own interface,
as the emulated Sunrise application drives it: ``move_relative`` at 100 mm/s, the goal the previous goal times
the step. Run: ``MUJOCO_GL=egl python bench/emulated_arm.py [--seed 101] [--steps 12]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fcbt.hw.emulated.world import EmulatedWorld, EmulatedWorldConfig
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

SIZES_M = (0.02, 0.02, 0.005, 0.001, 0.0005, 0.03)
WATCH_S = 1.5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=101)
    parser.add_argument("--steps", type=int, default=12)
    args = parser.parse_args()
    camera = CameraModel.from_fov(np.deg2rad(42.0), 320, 240)
    world = EmulatedWorld(EmulatedWorldConfig("grasp", camera, seed=args.seed))
    world.start()
    world.cartesian_velocity_m_s = 0.1
    rng = np.random.default_rng(0)
    T_base_goal = world.arm_state().T_base_tcp
    print("step: finished after | off the goal then | most off in the next 1.5 s")
    try:
        for index in range(args.steps):
            size = SIZES_M[index % len(SIZES_M)]
            direction = rng.normal(size=3)
            T_tcp_step = se3.from_rotvec(
                rng.normal(size=3) * 0.02 + [0.0, 0.0, rng.uniform(-0.1, 0.1)],
                direction / np.linalg.norm(direction) * size,
            )
            T_base_goal = T_base_goal @ T_tcp_step
            started = time.time()
            world.move_relative(T_tcp_step)
            while world.motion_progress() is not None or not world.arm_state().is_finished:
                time.sleep(0.005)
            finished = time.time()
            rotation, translation = se3.relative_error(world.arm_state().T_base_tcp, T_base_goal)
            time.sleep(WATCH_S)
            after = np.array([se3.relative_error(T, T_base_goal) for t, T in list(world.true_poses) if t >= finished])
            turn_deg = np.rad2deg(se3.rotation_angle(T_tcp_step))
            print(
                f"{size * 1e3:4.1f} mm, {turn_deg:4.1f} deg: {finished - started:.2f} s"
                f" | {translation * 1e3:.2f} mm {np.rad2deg(rotation):.2f} deg"
                f" | {after[:, 1].max() * 1e3:.2f} mm {np.rad2deg(after[:, 0].max()):.2f} deg",
                flush=True,
            )
        print(f"world at {world.real_time_factor:.2f} x real time, a control step up to {world.lag_s:.2f} s late")
    finally:
        world.close()


if __name__ == "__main__":
    main()
