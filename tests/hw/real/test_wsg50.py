import json
import socket
import time

import pytest

from fcbt.hw.real.wsg50 import (
    WSG50,
    GraspingState,
    WsgCommand,
    WsgConfig,
    WsgConnectionError,
    WsgProtocolError,
    WsgStatus,
    WsgStatusError,
    WsgTimeoutError,
    checksum,
    decode_packet,
    encode_packet,
)
from tests.hw.real.fake_wsg50 import FakeWsg50Server, Fault


@pytest.fixture
def server_factory():
    servers = []

    def make(fault: Fault | None = None) -> FakeWsg50Server:
        servers.append(FakeWsg50Server(fault))
        return servers[-1]

    yield make
    for server in servers:
        server.close()


def config_for(server: FakeWsg50Server, **changes) -> WsgConfig:
    return WsgConfig(
        **{"host": "127.0.0.1", "port": server.port, "reply_timeout_s": 0.5, "motion_timeout_s": 0.5, **changes}
    )


def test_packet_format_round_trips_and_checks_its_checksum():
    packet = encode_packet(WsgCommand.GRASP, b"\x01\x02")
    assert packet[:3] == b"\xaa\xaa\xaa" and packet[3] == 0x25 and packet[4:6] == b"\x02\x00"
    assert decode_packet(packet) == (0x25, b"\x01\x02")
    assert checksum(b"") == 0xFFFF
    corrupted = packet[:-1] + bytes([packet[-1] ^ 1])
    with pytest.raises(WsgProtocolError, match="checksum"):
        decode_packet(corrupted)


def test_normal_operation(server_factory, tmp_path):
    server = server_factory()
    log_path = tmp_path / "wsg.jsonl"
    with WSG50(config_for(server, log_path=log_path)) as gripper:
        gripper.homing()
        gripper.move(0.05)
        assert gripper.width_m() == pytest.approx(0.05, abs=1e-6)
        gripper.grasp(0.025)
        assert gripper.grasping_state() is GraspingState.HOLDING
        gripper.release(0.06)
        assert gripper.width_m() == pytest.approx(0.06, abs=1e-6)
    assert server.received[-1] == WsgCommand.STOP
    events = [json.loads(line)["event"] for line in log_path.read_text().splitlines()]
    assert events[0] == "connect" and events[-1] == "close" and events.count("reply") >= 10


@pytest.mark.parametrize(
    "fault, error, message",
    [
        (Fault(WsgCommand.GRASP, "disconnect"), WsgConnectionError, "GRASP: connection lost"),
        (Fault(WsgCommand.GRASP, "silent"), WsgTimeoutError, "GRASP: no reply in time"),
        (Fault(WsgCommand.GRASP, "bad_checksum"), WsgProtocolError, "bad checksum"),
        (Fault(WsgCommand.GRASP, "wrong_id"), WsgProtocolError, "answered 0x22 to GRASP"),
        (Fault(WsgCommand.GRASP, "status", WsgStatus.E_AXIS_BLOCKED), WsgStatusError, "GRASP failed: E_AXIS_BLOCKED"),
    ],
)
def test_faults_end_in_a_stop_a_clear_error_and_an_intact_log(server_factory, tmp_path, fault, error, message):
    server = server_factory(fault)
    log_path = tmp_path / "wsg.jsonl"
    gripper = WSG50(config_for(server, log_path=log_path))
    gripper.homing()
    with pytest.raises(error, match=message):
        gripper.grasp(0.02)
    events = [entry["event"] for entry in gripper.log]
    assert events[:2] == ["connect", "send"] and "fault" in events
    assert [json.loads(line) for line in log_path.read_text().splitlines()] == gripper.log
    with pytest.raises(WsgConnectionError, match="closed"):
        gripper.move(0.05)
    gripper.close()


def test_fake_gripper_pending_forever_cannot_stretch_the_motion_timeout(server_factory):
    """Endless E_CMD_PENDING replies must not restart the deadline: the MOVE fails within its own timeout."""
    server = server_factory(Fault(WsgCommand.MOVE, "pending_forever"))
    gripper = WSG50(config_for(server, reply_timeout_s=1.0, motion_timeout_s=2.0))
    start = time.monotonic()
    with pytest.raises(WsgTimeoutError, match="MOVE: still pending after its 2.0 s motion timeout"):
        gripper.move(0.05)
    elapsed = time.monotonic() - start
    assert elapsed < 5.0, f"MOVE waited {elapsed:.1f} s past its 2 s motion timeout"
    assert server.pending_sent >= 5  # the gripper kept answering PENDING all along
    assert [entry["command"] for entry in gripper.log if entry["event"] == "send"][-1] == "STOP"


def test_fake_gripper_trickling_garbage_cannot_stretch_the_reply_timeout(server_factory):
    """Bytes that never form a packet end in a timeout, not an endless wait or an ever-growing buffer."""
    server = server_factory(Fault(WsgCommand.GRASP, "garbage_forever"))
    gripper = WSG50(config_for(server, reply_timeout_s=1.0, motion_timeout_s=2.0))
    start = time.monotonic()
    with pytest.raises(WsgTimeoutError, match="GRASP: no reply in time"):
        gripper.grasp(0.02)
    assert time.monotonic() - start < 4.0
    assert len(gripper._buffer) < 8


@pytest.mark.parametrize("changes", [{"reply_timeout_s": 0.0}, {"motion_timeout_s": float("nan")}, {"speed_m_s": -1}])
def test_timeouts_and_speed_must_be_positive_and_finite(changes):
    with pytest.raises(ValueError, match="positive finite"):
        WsgConfig(host="127.0.0.1", **changes)


def test_refused_connection_is_a_clear_error():
    with socket.socket() as unused:
        unused.bind(("127.0.0.1", 0))
        port = unused.getsockname()[1]
    with pytest.raises(WsgConnectionError, match=f"127.0.0.1:{port}"):
        WSG50(WsgConfig(host="127.0.0.1", port=port, reply_timeout_s=0.2))


def test_dry_run_logs_without_a_connection():
    with WSG50(WsgConfig(host="127.0.0.1", port=9, dry_run=True)) as gripper:
        gripper.move(0.04)
        assert gripper.width_m() == 0.04
        with pytest.raises(ValueError, match="outside"):
            gripper.grasp(0.5)
    assert [entry.get("command") for entry in gripper.log if entry["event"] == "send"] == ["MOVE", "GET_OPENING_WIDTH"]
