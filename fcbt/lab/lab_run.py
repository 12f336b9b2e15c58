"""Run a task tree on the cell a lab file describes (real or emulated), with the outputs of a simulated run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fcbt.errors import FcbtError
from fcbt.lab.cell import connected
from fcbt.lab.lab_file import LabConfig
from fcbt.perception import se3
from fcbt.run.observer import RunConfig, RunSummary
from fcbt.run.runner import run_tree
from fcbt.tree.spec import TaskTree


@dataclass
class LabEpisode:
    """One run on a cell: the run's summary, the arm driver's command log (every command sent, every fault)
    and, in an emulated cell, the faults injected and the seconds from the first fault the driver logged
    to the emulated arm receiving ``forceStop`` (None when there was no fault or no stop), and how far the
    lab's ``T_tcp_cam`` is from the emulated camera's true mounting (mm, degrees)."""

    summary: RunSummary
    arm_log: list[dict] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)
    stop_after_fault_s: float | None = None
    calibration_error: tuple[float, float] | None = None


def _stop_after_fault_s(arm_log: list[dict], received: list[tuple[float, str]]) -> float | None:
    """Seconds from the driver's first fault to the first ``forceStop`` the emulated arm received after it."""
    fault_s = next((entry["t"] for entry in arm_log if entry["event"] == "fault"), None)
    if fault_s is None:
        return None
    stop_s = next((t for t, line in received if line == "forceStop" and t >= fault_s), None)
    return None if stop_s is None else stop_s - fault_s


def run_on_lab(tree: TaskTree, lab: LabConfig, config: RunConfig = RunConfig()) -> LabEpisode:
    """Connect the cell, run the tree on it, stop and close everything. In an emulated cell the emulated
    world's verdict is the summary's ``task_success``. A cell that cannot be connected ends the run as an
    error before its first tick (the summary says why)."""
    episode = None
    try:
        with connected(lab, tree.demo.info.camera) as (robot, emulators):
            task_success = emulators.world.task_success if emulators is not None else None
            summary = run_tree(tree, robot, config, task_success=task_success)
            episode = LabEpisode(summary, robot.log)
            if emulators is not None:
                episode.faults = lab.emulate.faults.active
                episode.stop_after_fault_s = _stop_after_fault_s(episode.arm_log, emulators.arm.received)
                rotation, translation = se3.relative_error(lab.T_tcp_cam, emulators.world.T_tcp_cam)
                episode.calibration_error = (translation * 1e3, float(np.rad2deg(rotation)))
    except (FcbtError, ConnectionError, OSError) as error:
        if episode is not None:  # the run ended; closing the cell failed after it
            episode.summary.reason += f"{'; ' if episode.summary.reason else ''}closing the cell: {error}"
            return episode
        reason = f"the cell could not be connected: {type(error).__name__}: {error}"
        return LabEpisode(RunSummary("error", 0, 0.0, reason=reason))
    return episode
