import json
import socket
import sys
import threading
import time

import numpy as np
import pytest

from fcbt.hw.real.kuka_sunrise import (
    IiwaConnectionError,
    IiwaMotionError,
    IiwaProtocolError,
    IiwaTimeoutError,
    KukaSunriseIIWA,
    SunriseConfig,
    tcp_pose_from_xyzabc,
    xyzabc_from_motion,
)
from fcbt.hw.robot import Robot
from fcbt.hw.safety import SafetyLimits
from fcbt.perception import se3
from tests.hw.real.fake_sunrise import FakeFrameSource, FakeSunriseApp


def eventually(condition, timeout_s: float = 2.0) -> bool:
    """Whether ``condition()`` becomes true within the timeout (the fake app reads on its own thread)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.01)
    return condition()


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


LIMITS = SafetyLimits(max_step_translation_m=0.02, workspace_min_base_m=(0, -1, 0), workspace_max_base_m=(1, 1, 1))


def config_on(port: int, **changes) -> SunriseConfig:
    settings = {"connect_timeout_s": 5.0, "state_timeout_s": 0.5, "motion_timeout_s": 0.5, "limits": LIMITS}
    return SunriseConfig(listen_host="127.0.0.1", port=port, **{**settings, **changes})


def connect(fault=None, tmp_path=None, port=None, **changes):
    """The driver listening on a (free) loopback port, and the fake Sunrise app connected to it."""
    port = free_port() if port is None else port
    apps = []
    threading.Thread(target=lambda: apps.append(FakeSunriseApp(port, fault)), daemon=True).start()
    config = config_on(port, log_path=None if tmp_path is None else tmp_path / "iiwa.jsonl", **changes)
    robot = KukaSunriseIIWA(config, FakeFrameSource())
    assert eventually(lambda: bool(apps))
    return robot, apps[0]


def test_kuka_abc_convention_round_trips():
    T = se3.from_rotvec([0.1, -0.2, 0.3], [0.01, 0.02, 0.03])
    np.testing.assert_allclose(tcp_pose_from_xyzabc(xyzabc_from_motion(T)), T, atol=1e-9)
    flipped = tcp_pose_from_xyzabc([0, 0, 0, 0, 0, 180])
    np.testing.assert_allclose(flipped[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-12)


def test_normal_operation_moves_in_the_tcp_frame_and_logs(tmp_path):
    robot, app = connect(tmp_path=tmp_path)
    assert isinstance(robot, Robot)
    with robot:
        start = robot.observe().T_base_tcp
        report = robot.move_tcp([0.01, 0.0, 0.0, np.deg2rad(5)])
        assert not report.clipped
        moved = se3.invert(start) @ robot.T_base_tcp()
        np.testing.assert_allclose(moved[:3, 3], [0.01, 0, 0], atol=1e-6)
        assert robot.move_tcp([0.1, 0, 0, 0]).clipped
        assert robot.move_tcp([np.nan, 0, 0, 0]).rejected
    assert eventually(lambda: app.commands[-1:] == ["forceStop"])
    assert app.commands[0].startswith("setCartVelocity")
    assert sum(c.startswith("MoveXYZABC") for c in app.commands) == 2
    lines = [json.loads(line) for line in (tmp_path / "iiwa.jsonl").read_text().splitlines()]
    assert lines == robot.log and lines[-1]["event"] == "close"
    assert lines[0]["event"] == "connect" and lines[0]["kernel_stamps"] == sys.platform.startswith("linux")
    app.close()


@pytest.mark.parametrize(
    "fault, error, message",
    [
        ("disconnect", (IiwaConnectionError, IiwaTimeoutError), "connection|no iiwa state"),
        ("silent", IiwaTimeoutError, "no iiwa state"),
        ("never_finish", IiwaTimeoutError, "did not finish"),
        ("malformed", IiwaProtocolError, "Tool_Pos"),
        ("error", IiwaMotionError, "hasError"),
    ],
)
def test_faults_stop_the_arm_raise_clearly_and_keep_the_log(tmp_path, fault, error, message):
    robot, app = connect(fault, tmp_path=tmp_path)
    with pytest.raises(error, match=message):
        robot.move_tcp([0.01, 0, 0, 0])
    events = [entry["event"] for entry in robot.log]
    assert "fault" in events
    if fault != "disconnect":
        assert eventually(lambda: "forceStop" in app.commands)

    def logged() -> list[dict]:
        return [json.loads(line) for line in (tmp_path / "iiwa.jsonl").read_text().splitlines()]

    # the reader thread may still record the lost connection; the file must hold what the memory holds
    assert eventually(lambda: logged() == robot.log)
    # the fault stopped the arm and closed the driver: stopping again (as a run does at its end) is only logged
    robot.stop()
    assert robot.log[-1]["event"] == "stop" and "after a fault" in robot.log[-1]["note"]
    robot.close()
    app.close()


@pytest.mark.parametrize("fault", ["held_short", "held_short_unseen"])
def test_a_motion_finished_held_short_ends_there_and_reports_its_shortfall(tmp_path, fault):
    robot, app = connect(fault, tmp_path=tmp_path, motion_timeout_s=2.0)
    with robot:
        start = robot.observe().T_base_tcp
        report = robot.move_tcp([0.01, 0.0, 0.0, 0.0])
        assert not report.rejected
        assert report.reasons == ("MoveXYZABC held 2.0 mm, 0.00 deg short of its goal",)
        np.testing.assert_allclose((se3.invert(start) @ robot.T_base_tcp())[:3, 3], [0.008, 0, 0], atol=1e-6)
        # the arm's goal becomes where it stands, so that it stops pressing on what holds it
        assert eventually(lambda: any(c.startswith("setPositionXYZABC") for c in app.commands))
        hold = next(c for c in app.commands if c.startswith("setPositionXYZABC")).split()
        assert hold[-1] == "lin"
        np.testing.assert_allclose(tcp_pose_from_xyzabc([float(v) for v in hold[1:7]]), robot.T_base_tcp(), atol=1e-5)
    held = [entry for entry in robot.log if entry["event"] == "held_short"]
    assert len(held) == 1 and held[0]["short_mm"] == pytest.approx(2.0, abs=1e-3)
    assert "fault" not in [entry["event"] for entry in robot.log]
    app.close()


def test_an_arm_that_takes_a_motion_up_late_is_not_taken_for_one_held_short(tmp_path):
    # still and finished for 10 records after the command (0.2 s), shorter than the 10 mm path at 50 mm/s may take
    robot, app = connect("late_start", tmp_path=tmp_path, motion_timeout_s=2.0)
    with robot:
        start = robot.observe().T_base_tcp
        report = robot.move_tcp([0.01, 0.0, 0.0, 0.0])
        assert report.reasons == ()
        np.testing.assert_allclose((se3.invert(start) @ robot.T_base_tcp())[:3, 3], [0.01, 0, 0], atol=1e-6)
    assert "held_short" not in [entry["event"] for entry in robot.log]
    app.close()


def test_a_motion_held_further_short_than_allowed_is_a_fault_that_stops_the_arm(tmp_path):
    robot, app = connect("held_far_short", tmp_path=tmp_path, motion_timeout_s=2.0, held_short_max_m=0.005)
    with pytest.raises(IiwaMotionError, match="held 10.0 mm, 0.00 deg short of its goal, beyond the 5.0 mm"):
        robot.move_tcp([0.01, 0.0, 0.0, 0.0])
    assert eventually(lambda: "forceStop" in app.commands)
    assert "fault" in [entry["event"] for entry in robot.log]
    robot.close()
    app.close()


def tilt_deg(T_base_tcp: np.ndarray) -> float:
    """How far the TCP z axis is from pointing straight down."""
    return float(np.rad2deg(np.arccos(np.clip(-T_base_tcp[2, 2], -1.0, 1.0))))


@pytest.mark.parametrize("mode", ["4dof", "6dof"])
def test_the_top_down_mode_drops_roll_and_pitch_and_turns_a_tilted_tool_back_down(mode):
    robot, app = connect(mode=mode)
    with robot:
        with app._lock:
            app.T_base_tcp = app.T_base_tcp @ se3.from_rotvec([np.deg2rad(3.0), 0.0, 0.0])
        assert eventually(lambda: tilt_deg(robot.T_base_tcp()) > 2.9)
        start = robot.T_base_tcp()
        robot.move_tcp([0.01, 0.0, 0.0, np.deg2rad(2.0), 0.0, np.deg2rad(1.0)])
        moved = se3.invert(start) @ robot.T_base_tcp()
        np.testing.assert_allclose(moved[:3, 3], [0.01, 0.0, 0.0], atol=1e-6)
        if mode == "4dof":
            assert tilt_deg(robot.T_base_tcp()) < 1e-4
            yaw = np.arctan2(moved[1, 0] - moved[0, 1], moved[0, 0] + moved[1, 1])
            assert np.rad2deg(yaw) == pytest.approx(1.0, abs=0.05)
        else:
            np.testing.assert_allclose(
                moved[:3, :3], se3.from_rotvec([np.deg2rad(2.0), 0.0, np.deg2rad(1.0)])[:3, :3], atol=1e-6
            )
    app.close()


def test_no_connection_is_a_clear_error():
    config = SunriseConfig(listen_host="127.0.0.1", port=free_port(), connect_timeout_s=0.2)
    with pytest.raises(IiwaConnectionError, match="did not connect"):
        KukaSunriseIIWA(config, FakeFrameSource())


def test_a_port_in_use_is_a_clear_error():
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
        with pytest.raises(IiwaConnectionError, match=f"cannot listen on 127.0.0.1:{port}"):
            KukaSunriseIIWA(config_on(port), FakeFrameSource())


def test_dry_run_logs_commands_and_integrates_the_pose():
    with KukaSunriseIIWA(SunriseConfig(dry_run=True), FakeFrameSource()) as robot:
        start = robot.T_base_tcp()
        robot.move_tcp([0.01, 0, 0, 0])
        np.testing.assert_allclose((se3.invert(start) @ robot.T_base_tcp())[:3, 3], [0.01, 0, 0], atol=1e-12)
    assert [entry["command"].split()[0] for entry in robot.log if entry["event"] == "send"] == [
        "MoveXYZABC",
        "forceStop",
    ]


def fake_app_that(behaviour: str, port: int) -> threading.Thread:
    """A fake Sunrise application that connects and then misbehaves before its first pose."""

    def run() -> None:
        with FakeSunriseApp._connect(port) as connection:
            if behaviour == "malformed":
                connection.sendall(b">Tool_Pos nan, nan>")
            if behaviour == "endless_record":
                connection.sendall(b">Tool_Pos " + b"1" * 100_000)
            if behaviour != "closes":
                time.sleep(1.5)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize(
    "behaviour, error",
    [
        ("closes", IiwaConnectionError),
        ("malformed", IiwaProtocolError),
        ("endless_record", IiwaProtocolError),
        ("silent", IiwaTimeoutError),
    ],
)
def test_fake_app_failing_before_its_first_pose_frees_the_port(behaviour, error):
    port = free_port()
    app = fake_app_that(behaviour, port)
    start = time.monotonic()
    with pytest.raises(error):
        KukaSunriseIIWA(config_on(port), FakeFrameSource())
    assert time.monotonic() - start < 5.0  # connect 5 s, first pose 0.5 s: bounded, not hanging
    app.join(timeout=5)
    with socket.create_server(("127.0.0.1", port)):  # nothing holds the port any more
        pass
    robot, healthy = connect(port=port)  # and the next driver listens there and works
    with robot:
        assert not robot.move_tcp([0.01, 0, 0, 0]).rejected
    healthy.close()


def test_fake_app_streamed_far_below_the_workspace_moves_one_step_per_command():
    """The fake app streams the TCP at z = 0.3 m, 0.5 m below a box starting at 0.8 m."""
    box = SafetyLimits(max_step_translation_m=0.02, workspace_min_base_m=(0, -1, 0.8), workspace_max_base_m=(1, 1, 1.5))
    robot, app = connect(limits=box)
    with robot:
        start = robot.T_base_tcp()
        for command in ([0.01, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0.01, 0]):
            before = robot.T_base_tcp()
            report = robot.move_tcp(command)
            assert report.clipped and "outside the workspace" in report.reasons[-1]
            moved = se3.translation_norm(se3.invert(before) @ robot.T_base_tcp())
            assert moved <= box.max_step_translation_m + 1e-6
        assert robot.T_base_tcp()[2, 3] - start[2, 3] <= 3 * box.max_step_translation_m + 1e-6
    moves = [command for command in app.commands if command.startswith("MoveXYZABC")]
    assert len(moves) == 3
    for move in moves:
        dx, dy, dz = (float(v) for v in move.split()[1:4])
        assert np.linalg.norm([dx, dy, dz]) <= 20.0 + 1e-3  # mm, one step
    app.close()


@pytest.mark.parametrize(
    "command",
    [np.diag([1.0, 1.0, -1.0, 1.0]), 2 * np.eye(4), np.array([0.01, 0, 0, 0], dtype=complex), np.zeros((3, 3))],
    ids=["reflection", "scale", "complex", "shape"],
)
def test_fake_app_receives_no_motion_for_a_bad_command(command):
    robot, app = connect()
    with robot:
        report = robot.move_tcp(command)
        assert report.rejected and report.reasons
        assert robot.log[-1]["event"] == "rejected"
    assert not any(c.startswith("MoveXYZABC") for c in app.commands)
    app.close()


@pytest.mark.parametrize(
    "changes",
    [{"state_timeout_s": 0.0}, {"motion_timeout_s": float("inf")}, {"held_short_max_m": -0.001}],
)
def test_timeouts_must_be_positive_and_finite(changes):
    with pytest.raises(ValueError, match="positive finite"):
        SunriseConfig(**changes)


def test_an_unknown_motion_mode_is_a_clear_error():
    with pytest.raises(ValueError, match="mode must be '4dof' or '6dof', got '5dof'"):
        SunriseConfig(mode="5dof")


def test_on_connecting_the_driver_sets_position_control_or_the_configured_impedance():
    robot, app = connect()
    with robot:
        assert eventually(lambda: len(app.commands) >= 2)
        assert app.commands[:2] == ["setCartVelocity 50.0", "resetCartImpCtrl"]
    app.close()
    robot, app = connect(impedance_n_m=(1500, 1500, 4000), impedance_nm_rad=(150, 160, 170), impedance_damping=0.8)
    with robot:
        assert eventually(lambda: len(app.commands) >= 2)
        assert app.commands[1] == "setCartImpCtrl 1500 1500 4000 170 160 150 0.8"  # A, B, C: about z, y, x
    app.close()


def test_an_impedance_outside_kukas_ranges_is_a_clear_error():
    with pytest.raises(ValueError, match="translational stiffness must be 3 numbers from 0 to 5000"):
        SunriseConfig(impedance_n_m=(1500, 1500, 8000))
    with pytest.raises(ValueError, match="damping must be from 0.1 to 1"):
        SunriseConfig(impedance_n_m=(1500, 1500, 4000), impedance_damping=2.0)
