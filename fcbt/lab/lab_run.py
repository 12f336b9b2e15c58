"""Run a task tree on the cell a lab file describes (real or emulated), with the outputs of a simulated run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fcbt.errors import FcbtError
from fcbt.lab.cell import Emulators, connected
from fcbt.lab.lab_file import LabConfig
from fcbt.perception import se3
from fcbt.run.observer import RunConfig, RunSummary
from fcbt.run.runner import run_tree
from fcbt.tree.spec import TaskTree


@dataclass
class LabEpisode:
    """One run on a cell: the run's summary, the arm driver's command log (every command sent, every fault)
    and, in an emulated cell, the faults injected; for the first that struck, the seconds from it to the
    driver logging it (``fault_detected_after_s``) and to the emulated arm being stopped
    (``stop_after_fault_s``; None when no fault struck or the arm was never stopped); and how far the
    lab's ``T_tcp_cam`` is from the emulated camera's true mounting (mm, degrees); and how fast the emulated
    world ran against real time (``EmulatedWorld.real_time_factor``) and the most one control step of it
    was late (s)."""

    summary: RunSummary
    arm_log: list[dict] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    fault_detected_after_s: float | None = None
    stop_after_fault_s: float | None = None
    calibration_error: tuple[float, float] | None = None
    world_real_time_factor: float | None = None
    world_lag_s: float | None = None


def _fault_timing(episode: LabEpisode, emulators: Emulators) -> None:
    """When the first injected fault struck, was logged by the driver, and the arm stood still after it."""
    struck = [t for t in (emulators.arm.fault_s, emulators.camera.fault_s) if t is not None]
    if not struck:
        return
    struck_s = min(struck)
    detected_s = next((entry["t"] for entry in episode.arm_log if entry["event"] == "fault"), None)
    if detected_s is not None:
        episode.fault_detected_after_s = detected_s - struck_s
    first_stop_s = min((t for t in emulators.world.stop_times if t >= struck_s), default=None)
    if first_stop_s is not None:
        episode.stop_after_fault_s = first_stop_s - struck_s


def run_on_lab(tree: TaskTree, lab: LabConfig, config: RunConfig = RunConfig()) -> LabEpisode:
    """Connect the cell, run the tree on it, stop and close everything. In an emulated cell the emulated
    world's verdict is the summary's ``task_success``. A cell that cannot be connected ends the run as an
    error before its first tick (the summary says why)."""
    episode, emulated = None, None
    try:
        with connected(lab, tree.demo.info.camera) as (robot, emulators):
            emulated = emulators
            task_success = emulators.world.task_success if emulators is not None else None
            summary = run_tree(tree, robot, config, task_success=task_success)
            episode = LabEpisode(summary, robot.log)
    except (FcbtError, ConnectionError, OSError) as error:
        if episode is None:
            reason = f"the cell could not be connected: {type(error).__name__}: {error}"
            return LabEpisode(RunSummary("error", 0, 0.0, reason=reason))
        episode.summary.reason += f"{'; ' if episode.summary.reason else ''}closing the cell: {error}"
    if emulated is not None:  # measured once the cell is closed and the emulators have seen everything
        episode.faults = lab.emulate.faults.active
        _fault_timing(episode, emulated)
        rotation, translation = se3.relative_error(lab.T_tcp_cam, emulated.world.T_tcp_cam)
        episode.calibration_error = (translation * 1e3, float(np.rad2deg(rotation)))
        episode.world_real_time_factor = emulated.world.real_time_factor
        episode.world_lag_s = emulated.world.lag_s
    return episode
