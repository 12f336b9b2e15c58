"""Measure the servo loop on the emulated cell: alignments a second, latency from frame to command, and how
well each frame is paired with the arm's pose, in the blocking and the streaming motion modes.

Runs the shipped grasp tree once per mode through the real drivers against the emulated iiwa, WSG-50 and
RealSense (``labs/emulated.yaml``, its camera at ``--fps``), and prints per mode:

- ticks, seconds, alignments (ticks that sent a motion), and alignments a second: from the first to the
  last, and while aligning (the gaps between motions with a gripper command in them, whose wait for the
  fingers is not the servo loop's, left out);
- latency: from a frame's timestamp to the motion computed from it being commanded (median, 90th
  percentile);
- pose-record stamping: how late the driver stamps each ``Tool_Pos`` record after the emulated arm read
  that pose (median, 95th percentile, maximum, the share under 2 ms; the record's own timing error, which
  the pairing inherits), and the part of it after the emulated application handed the record to its
  socket (the driver's share: the rest is the application's, which shares the interpreter with the
  simulated world);
- pairing error: the pose the driver paired with each frame against the emulated arm's true pose at the
  frame's timestamp (median, 95th percentile, maximum, mm and degrees), and the same for the newest pose
  record at that moment (what a driver without pairing would use).

Run: ``MUJOCO_GL=egl python bench/lab_servo_loop.py [--fps 30] [--seed 0] [--modes blocking,streaming]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from fcbt.hw.emulated.faults import FaultConfig
from fcbt.lab.cell import connected
from fcbt.lab.lab_file import load_lab
from fcbt.perception import se3
from fcbt.run.observer import RunConfig
from fcbt.run.runner import run_tree
from fcbt.tree.loader import load_tree

ROOT = Path(__file__).resolve().parents[1]


class RecordingRobot:
    """The driver, with the timestamp and paired pose of every observation and the time of every motion."""

    def __init__(self, robot) -> None:
        self._robot = robot
        self.observations: list[tuple[float, np.ndarray]] = []
        self.motions: list[tuple[float, float]] = []  # (sent at, timestamp of the frame observed before)
        self.gripper_commands: list[float] = []  # when each was sent

    def observe(self):
        observation = self._robot.observe()
        self.observations.append((observation.timestamp_s, observation.T_base_tcp))
        return observation

    def move_tcp(self, motion):
        if self.observations:
            self.motions.append((time.time(), self.observations[-1][0]))
        return self._robot.move_tcp(motion)

    def set_gripper(self, width_m: float) -> None:
        self.gripper_commands.append(time.time())
        self._robot.set_gripper(width_m)

    def open_gripper(self) -> None:
        self.gripper_commands.append(time.time())
        self._robot.open_gripper()

    def close_gripper(self) -> None:
        self.gripper_commands.append(time.time())
        self._robot.close_gripper()

    def __getattr__(self, name: str):
        return getattr(self._robot, name)


def _stamped_records(robot) -> list[tuple[float, np.ndarray]]:
    """Every pose record the driver stamps, kept (its pose stream keeps only the last seconds)."""
    kept: list[tuple[float, np.ndarray]] = []
    add = robot.poses.add

    def keep(time_s: float, T_base_tcp: np.ndarray) -> None:
        kept.append((time_s, T_base_tcp))
        add(time_s, T_base_tcp)

    robot.poses.add = keep
    return kept


def _errors(pairs: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    errors = np.array([se3.relative_error(a, b) for a, b in pairs])
    return errors[:, 1] * 1e3, np.rad2deg(errors[:, 0])


def _describe(values: np.ndarray, unit: str) -> str:
    return (
        f"median {np.median(values):.2f} {unit}, p95 {np.percentile(values, 95):.2f} {unit}, "
        f"max {np.max(values):.2f} {unit}"
    )


def measure(mode: str, fps: float, seed: int) -> None:
    lab = load_lab(ROOT / "labs" / "emulated.yaml")
    emulate = dataclasses.replace(lab.emulate, seed=seed, camera_fps=fps, faults=FaultConfig())
    lab = dataclasses.replace(lab, arm=dataclasses.replace(lab.arm, motion=mode), emulate=emulate)
    tree = load_tree(ROOT / "tasks" / "grasp.yaml")
    with connected(lab, tree.demo.info.camera) as (robot, emulators):
        records = _stamped_records(robot)
        recording = RecordingRobot(robot)
        summary = run_tree(
            tree, recording, RunConfig(max_ticks=1000, live_view=False), task_success=emulators.world.task_success
        )
        sent = list(emulators.arm.sent_records)
        world = emulators.world
        true_at = {time_s: T for time_s, T in world.true_poses}
        lag_s = world.lag_s
    print(
        f"{mode}: {summary.outcome}, task {'done' if summary.task_success else 'NOT done'}, {summary.ticks} ticks, "
        f"{summary.seconds:.1f} s; the world fell behind real time by at most {lag_s * 1e3:.0f} ms"
    )
    if summary.reason:
        print(f"  reason: {summary.reason}")
    ticks = ", ".join(f"{summary.leaf_names[node]} {count}" for node, count in summary.leaf_ticks.items())
    print(f"  ticks per leaf: {ticks}")
    motions = np.array(recording.motions)
    sent_s = motions[:, 0]
    span_s = sent_s[-1] - sent_s[0] if len(motions) > 1 else float("nan")
    gaps_s = np.diff(sent_s)
    gripper_s = np.array(recording.gripper_commands)
    with_gripper = np.searchsorted(gripper_s, sent_s[1:]) > np.searchsorted(gripper_s, sent_s[:-1], side="right")
    aligning = gaps_s[~with_gripper]
    print(
        f"  alignments (ticks that sent a motion): {len(motions)}, {len(motions) / span_s:.1f} a second from the "
        f"first to the last, {len(aligning) / aligning.sum():.1f} a second while aligning (the "
        f"{int(with_gripper.sum())} gaps with a gripper command in them left out)"
    )
    latency_ms = (motions[:, 0] - motions[:, 1]) * 1e3
    print(
        f"  latency frame -> command: median {np.median(latency_ms):.0f} ms, p90 {np.percentile(latency_ms, 90):.0f} ms"
    )
    stamped, handed = [], []
    for stamp_s, T in records:
        read = [r for r in sent if r.read_s <= stamp_s and np.allclose(r.T_base_tcp[:3, 3], T[:3, 3], atol=2e-6)]
        if read:
            stamped.append((stamp_s - read[-1].read_s) * 1e3)
            handed.append((stamp_s - read[-1].sent_s) * 1e3)
    stamped, handed = np.array(stamped), np.array(handed)
    print(
        f"  pose records stamped after the arm read them: median {np.median(stamped):.2f} ms, "
        f"p95 {np.percentile(stamped, 95):.2f} ms, max {np.max(stamped):.2f} ms, {np.mean(stamped < 2.0):.1%} "
        f"under 2 ms ({len(stamped)} of {len(records)} records matched)"
    )
    print(
        f"    of which after the application sent them: median {np.median(handed):.2f} ms, "
        f"p95 {np.percentile(handed, 95):.2f} ms, max {np.max(handed):.2f} ms"
    )
    paired, newest = [], []
    record_times = np.array([t for t, _ in records])
    for frame_s, T_paired in recording.observations:
        T_true = true_at.get(frame_s)
        if T_true is None:
            continue
        paired.append((T_paired, T_true))
        before = np.searchsorted(record_times, frame_s) - 1
        if before >= 0:
            newest.append((records[before][1], T_true))
    for label, pairs in (("paired at the frame's timestamp", paired), ("newest record instead", newest)):
        millimetres, degrees = _errors(pairs)
        print(f"  {label} ({len(pairs)} frames): {_describe(millimetres, 'mm')}; {_describe(degrees, 'deg')}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--modes", default="blocking,streaming")
    args = parser.parse_args()
    for mode in args.modes.split(","):
        measure(mode, args.fps, args.seed)


if __name__ == "__main__":
    main()
