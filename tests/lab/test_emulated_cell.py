"""The shipped grasp tree through the real drivers (Sunrise iiwa, WSG-50, RealSense through LeRobot) against
the emulated devices of a simulated world: it grasps and lifts the block, and no motion the emulated arm
received was over a step limit; and every fault the emulators inject ends the run as an error that says
what happened, with the arm stopped within one state period (100 ms) and the log and report kept."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from fcbt.hw.real.kuka_sunrise import tcp_pose_from_xyzabc
from fcbt.lab.lab_file import load_lab
from fcbt.lab.lab_run import run_on_lab
from fcbt.perception import se3
from fcbt.run.observer import RunConfig
from fcbt.tree.loader import load_tree
from tests.lab.emulated_lab import ROOT, emulated_lab

pytestmark = pytest.mark.render
STATE_PERIOD_S = 0.1


@pytest.fixture(scope="module")
def grasp_tree():
    return load_tree(ROOT / "tasks" / "grasp.yaml")


def motions_within_limits(episode, lab) -> None:
    """Every motion the driver sent keeps to the lab's step limits."""
    limits = lab.limits
    for entry in episode.arm_log:
        if entry["event"] == "send" and entry["command"].startswith("MoveXYZABC"):
            step = tcp_pose_from_xyzabc([float(v) for v in entry["command"].split()[1:]])
            assert se3.translation_norm(step) <= limits.max_step_translation_m + 1e-6
            assert se3.rotation_angle(step) <= limits.max_step_rotation_rad + 1e-6


def test_the_grasp_tree_grasps_and_lifts_through_the_real_drivers(grasp_tree, tmp_path):
    lab = load_lab(ROOT / "labs" / "emulated.yaml")
    episode = run_on_lab(grasp_tree, lab, RunConfig(max_ticks=120, live_view=False, log_path=tmp_path / "run.jsonl"))
    summary = episode.summary
    assert summary.outcome == "success" and summary.task_success, summary.reason
    sent = [entry["command"].split()[0] for entry in episode.arm_log if entry["event"] == "send"]
    assert sent[:2] == ["setCartVelocity", "setCartImpCtrl"] and sent.count("MoveXYZABC") >= 10  # in impedance
    motions_within_limits(episode, lab)
    millimetres, degrees = episode.calibration_error
    assert millimetres < 0.1 and degrees < 0.01  # the shipped lab file has the emulated camera's mounting


ARM_FAULTS = [
    ({"disconnect_at_motion": 2}, "IiwaConnectionError: the Sunrise application closed the connection"),
    ({"error_at_motion": 2}, "IiwaMotionError: the iiwa reported an error"),
    ({"malformed_at_motion": 2}, "IiwaProtocolError: malformed Tool_Pos record"),
]
CAMERA_FAULTS = [
    ({"stale_after_frames": 50}, "WristCameraError: .*stale frame, taken"),
    ({"camera_stops_after_frames": 50}, r"WristCameraError: .*no frame within \d+ ms"),
]


@pytest.mark.parametrize(
    "faults, says", ARM_FAULTS + CAMERA_FAULTS, ids=lambda v: next(iter(v)) if isinstance(v, dict) else ""
)
def test_a_fault_stops_the_arm_within_one_state_period_and_the_run_says_what_happened(
    grasp_tree, tmp_path, faults, says
):
    lab = load_lab(emulated_lab(tmp_path, faults))
    log = tmp_path / "run.jsonl"
    episode = run_on_lab(grasp_tree, lab, RunConfig(max_ticks=60, live_view=False, log_path=log))
    summary = episode.summary
    assert summary.outcome == "error"
    assert re.match(says, summary.reason), summary.reason
    assert "(tick " in summary.reason  # where in the run it struck
    assert episode.faults == list(faults)
    assert episode.stop_after_fault_s is not None and episode.fault_detected_after_s is not None
    if (faults, says) in ARM_FAULTS:  # the arm is stopped within one state period of the fault
        assert episode.stop_after_fault_s < STATE_PERIOD_S
    else:  # a camera's fault shows at the next read, once a frame is late or old: the arm is stopped then
        assert episode.stop_after_fault_s - episode.fault_detected_after_s < STATE_PERIOD_S
    ended = json.loads(log.read_text().splitlines()[-1])
    assert ended["event"] == "end" and ended["summary"]["outcome"] == "error"
    motions_within_limits(episode, lab)


def test_latency_jitter_and_dropped_records_and_frames_slow_the_run_without_ending_it(grasp_tree, tmp_path):
    faults = {"latency_s": 0.03, "jitter_s": 0.03, "drop_records": 0.2, "drop_frames": 0.2}
    lab = load_lab(emulated_lab(tmp_path, faults))
    episode = run_on_lab(grasp_tree, lab, RunConfig(max_ticks=8, live_view=False))
    assert episode.summary.outcome == "max_ticks", episode.summary.reason
    assert not [entry for entry in episode.arm_log if entry["event"] == "fault"]


def test_the_command_exits_4_with_the_report_and_log_kept_after_a_fault(tmp_path):
    lab = emulated_lab(tmp_path, {"disconnect_at_motion": 1})
    out = tmp_path / "out"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "fcbt.cli",
            "run",
            "tasks/grasp.yaml",
            "--robot",
            str(lab),
            "--out",
            str(out),
            "--no-live",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 4, done.stderr
    assert "reason: IiwaConnectionError" in done.stdout and "arm stopped" in done.stdout
    report = json.loads((out / "report.json").read_text())
    assert report["summary"]["outcome"] == "error" and report["faults"] == ["disconnect_at_motion"]
    emulate = yaml.safe_load(lab.read_text())["emulate"]
    assert (report["world"], report["seed"], report["sensor"]) == (emulate["world"], emulate["seed"], emulate["sensor"])
    assert any(entry["event"] == "fault" for entry in report["arm_log"])
    assert json.loads((out / "run.jsonl").read_text().splitlines()[-1])["event"] == "end"
    assert np.isfinite(report["stop_after_fault_s"]) and report["stop_after_fault_s"] < STATE_PERIOD_S
    assert report["fault_detected_after_s"] < STATE_PERIOD_S


def test_streaming_motions_are_absolute_goals_not_waited_for(grasp_tree, tmp_path):
    lab = load_lab(emulated_lab(tmp_path, motion="streaming"))
    episode = run_on_lab(grasp_tree, lab, RunConfig(max_ticks=12, live_view=False))
    assert episode.summary.outcome == "max_ticks", episode.summary.reason
    sent = [entry["command"] for entry in episode.arm_log if entry["event"] == "send"]
    goals = [command for command in sent if command.startswith("setPositionXYZABC")]
    assert len(goals) >= 5 and all(command.endswith(" lin") for command in goals)
    assert not any(command.startswith("MoveXYZABC") for command in sent)
    positions = np.array([[float(v) for v in command.split()[1:4]] for command in goals]) / 1e3
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    # each goal is at most one step from the pose it was sent from; consecutive goals stay within two steps
    assert np.all(steps <= 2 * lab.limits.max_step_translation_m + 1e-6)
