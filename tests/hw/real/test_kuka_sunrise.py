import json
import socket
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


def connect(fault=None, tmp_path=None, **changes):
    """The driver listening on a free loopback port, and the fake Sunrise app connected to it."""
    port = free_port()
    apps = []
    threading.Thread(target=lambda: apps.append(FakeSunriseApp(port, fault)), daemon=True).start()
    config = SunriseConfig(
        listen_host="127.0.0.1",
        port=port,
        connect_timeout_s=5.0,
        state_timeout_s=0.5,
        motion_timeout_s=0.5,
        limits=SafetyLimits(
            max_step_translation_m=0.02, workspace_min_base_m=(0, -1, 0), workspace_max_base_m=(1, 1, 1)
        ),
        log_path=None if tmp_path is None else tmp_path / "iiwa.jsonl",
        **changes,
    )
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
    with pytest.raises(IiwaConnectionError, match="closed"):
        robot.stop()
    robot.close()
    app.close()


def test_no_connection_is_a_clear_error():
    config = SunriseConfig(listen_host="127.0.0.1", port=free_port(), connect_timeout_s=0.2)
    with pytest.raises(IiwaConnectionError, match="did not connect"):
        KukaSunriseIIWA(config, FakeFrameSource())


def test_dry_run_logs_commands_and_integrates_the_pose():
    with KukaSunriseIIWA(SunriseConfig(dry_run=True), FakeFrameSource()) as robot:
        start = robot.T_base_tcp()
        robot.move_tcp([0.01, 0, 0, 0])
        np.testing.assert_allclose((se3.invert(start) @ robot.T_base_tcp())[:3, 3], [0.01, 0, 0], atol=1e-12)
    assert [entry["command"].split()[0] for entry in robot.log if entry["event"] == "send"] == [
        "MoveXYZABC",
        "forceStop",
    ]
