import socket
import sys
import time

import pytest

from fcbt.hw.real import arrival_stamps

LINUX = sys.platform.startswith("linux")


@pytest.fixture
def connected_pair():
    with socket.create_server(("127.0.0.1", 0)) as server:
        sender = socket.create_connection(server.getsockname())
        receiver, _ = server.accept()
    yield sender, receiver
    sender.close()
    receiver.close()


def stamping_started(sender: socket.socket, receiver: socket.socket, timeout_s: float = 2.0) -> bool:
    """Whether the kernel stamps what ``receiver`` gets within the timeout (it turns stamping on a moment
    after the first socket asks)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        sender.sendall(b">isFinished true")
        if arrival_stamps.receive(receiver, 4096, stamped=True).by_kernel:
            return True
        time.sleep(0.01)
    return False


@pytest.mark.skipif(not LINUX, reason="the kernel's receive stamps are Linux's")
def test_a_record_read_late_keeps_the_time_it_arrived(connected_pair):
    sender, receiver = connected_pair
    assert arrival_stamps.enable(receiver)
    assert stamping_started(sender, receiver)
    before_s = time.time()
    sender.sendall(b">Tool_Pos 1, 2, 3, 0, 0, 180")
    after_s = time.time()
    time.sleep(0.2)  # a reading thread kept busy
    data, arrived_s, by_kernel = arrival_stamps.receive(receiver, 4096, stamped=True)
    returned_s = time.time()
    assert data == b">Tool_Pos 1, 2, 3, 0, 0, 180" and by_kernel
    assert before_s - 0.001 <= arrived_s <= after_s + 0.05
    assert returned_s - arrived_s >= 0.15


def test_without_kernel_stamps_a_read_is_stamped_when_it_returns(connected_pair):
    sender, receiver = connected_pair
    sender.sendall(b">isFinished true")
    time.sleep(0.1)
    sent_then_waited_s = time.time()
    data, arrived_s, by_kernel = arrival_stamps.receive(receiver, 4096, stamped=False)
    assert data == b">isFinished true" and not by_kernel
    assert arrived_s >= sent_then_waited_s


@pytest.mark.skipif(not LINUX, reason="the kernel's receive stamps are Linux's")
def test_the_end_of_a_stream_reads_empty_with_a_stamp(connected_pair):
    sender, receiver = connected_pair
    arrival_stamps.enable(receiver)
    sender.close()
    data, arrived_s, _ = arrival_stamps.receive(receiver, 4096, stamped=True)
    assert data == b"" and abs(arrived_s - time.time()) < 1.0
