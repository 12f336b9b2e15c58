"""How much of a small commanded TCP step the simulated iiwa carries out, with its tracking as configured,
without the tracking's integral term, and as it tracked before it had one.

A servo near its goal sends sub-millimetre steps; an arm that stops short of them leaves the servo hovering
above its thresholds. Each step is sent with ``RobosuiteIIWA.move_tcp`` in the localisation world's scene
(the arm at rest between steps); the executed share is the TCP's motion along the commanded one over the
commanded length (1: carried out, 0: not moved). Prints the mean and the smallest share per step size, and
the simulated seconds a step took. Run: `python bench/arm_tracking.py [--steps 8]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA  # noqa: E402
from fcbt.hw.sim.worlds.table_world import TableWorld  # noqa: E402
from fcbt.hw.sim.worlds.world import world_named  # noqa: E402
from fcbt.perception import se3  # noqa: E402

TRANSLATIONS_MM = (0.2, 0.3, 0.5, 1.0, 3.0, 10.0)
ROTATIONS_DEG = (0.1, 0.2, 0.5, 2.0)


def executed_shares(config: RobosuiteConfig, steps: int, seed: int) -> list[tuple[str, float, float, float]]:
    """(step, mean share, smallest share, simulated seconds per step) for every step size."""
    rows = []
    rng = np.random.default_rng(seed)
    with RobosuiteIIWA(config) as robot:
        robot.reset(seed=seed)
        robot.hold(30)
        for size_mm in TRANSLATIONS_MM:
            shares, start_s = [], robot.env.sim.data.time
            for _ in range(steps):
                direction = rng.normal(size=3)
                direction[2] = 0.0
                commanded = direction * size_mm * 1e-3 / np.linalg.norm(direction)
                T_base_before = robot.T_base_tcp()
                robot.move_tcp(se3.make_transform(translation=commanded))
                moved = (se3.invert(T_base_before) @ robot.T_base_tcp())[:3, 3]
                shares.append(float(moved @ commanded / (commanded @ commanded)))
                robot.hold(2)
            seconds = (robot.env.sim.data.time - start_s) / steps
            rows.append((f"{size_mm} mm", float(np.mean(shares)), float(np.min(shares)), seconds))
        for size_deg in ROTATIONS_DEG:
            shares, start_s = [], robot.env.sim.data.time
            for index in range(steps):
                angle = np.deg2rad(size_deg) * (1 if index % 2 else -1)
                T_base_before = robot.T_base_tcp()
                robot.move_tcp(se3.from_rotvec([0.0, 0.0, angle], [0.0, 0.0, 0.0]))
                turned = se3.rotvec_of(se3.invert(T_base_before) @ robot.T_base_tcp())
                shares.append(float(turned[2] / angle))
                robot.hold(2)
            seconds = (robot.env.sim.data.time - start_s) / steps
            rows.append((f"{size_deg} deg yaw", float(np.mean(shares)), float(np.min(shares)), seconds))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=8, help="steps per size")
    parser.add_argument("--seed", type=int, default=5001)
    args = parser.parse_args()
    declared = world_named("localise")
    base = RobosuiteConfig(
        env_name=declared.env_name,
        width=64,
        height=48,
        segmentation=False,
        env_options=(("world", TableWorld(**declared.variation("default"))),),
    )
    variants = {
        "as configured": base,
        "without the integral term": dataclasses.replace(base, tracking_integral_gain=0.0),
        "without it, to 0.2 mm / 0.2 deg (the earlier tracking)": dataclasses.replace(
            base, tracking_integral_gain=0.0, position_tolerance_m=0.0002, rotation_tolerance_rad=np.deg2rad(0.2)
        ),
    }
    print(
        f"tolerance {base.position_tolerance_m * 1e3:.2f} mm / {np.rad2deg(base.rotation_tolerance_rad):.2f} deg, "
        f"integral gain {base.tracking_integral_gain}, at most {base.max_control_steps} control steps a motion"
    )
    for name, config in variants.items():
        print(f"\n{name}: step, executed share (mean, smallest), simulated s per step")
        for step, mean, smallest, seconds in executed_shares(config, args.steps, args.seed):
            print(f"  {step:14s} {mean:5.2f} {smallest:5.2f} {seconds:5.2f}")


if __name__ == "__main__":
    main()
