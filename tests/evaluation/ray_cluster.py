"""A Ray cluster for the tests: a head node on the loopback interface (2 CPUs, a small object store, no
dashboard) in a session of its own, and every process of that session ended, by id, when it is stopped.
Ray (2.61 and later) authenticates every client with a token: the cluster gets a fresh one, which this
process and the processes it starts use while it runs."""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RAY = str(Path(sys.executable).parent / "ray")
TOKEN_VARIABLE = "RAY_AUTH_TOKEN"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def session_processes(session_id: int) -> list[int]:
    """The processes of a session (its id: the process that began it), this one excluded."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == session_id and fields[0] != "Z":
            found.append(int(entry.name))
    return found


def command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


class LoopbackRayCluster:
    """``ray start --head`` on 127.0.0.1 with 2 CPUs, started in a session of its own."""

    def __init__(self) -> None:
        self.temp_dir = tempfile.mkdtemp(prefix="fcbt-ray-")  # short: Ray's socket paths must fit
        self.address = f"127.0.0.1:{free_port()}"
        self._token_before = os.environ.get(TOKEN_VARIABLE)
        os.environ[TOKEN_VARIABLE] = secrets.token_hex(32)
        command = [
            RAY, "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={self.address.split(':')[1]}",
            "--num-cpus=2", "--include-dashboard=false", "--object-store-memory=100000000",
            f"--temp-dir={self.temp_dir}", "--disable-usage-stats",
        ]  # fmt: skip
        self.head = subprocess.Popen(
            command,
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            stdin=subprocess.DEVNULL,
        )

    def connect(self, timeout_s: float = 120.0) -> None:
        """Connect this process to the cluster once it answers."""
        import ray

        deadline = time.monotonic() + timeout_s
        while True:
            try:
                ray.init(address=self.address, logging_level="WARNING")
                return
            except ConnectionError:
                if time.monotonic() > deadline or self.head.poll() is not None:
                    raise
                time.sleep(1.0)

    def worker_running(self, function: str) -> int | None:
        """The id of a worker process of the cluster running ``function`` now, or None."""
        for pid in session_processes(self.head.pid):
            if command_line(pid).startswith(f"ray::{function}"):
                return pid
        return None

    def stop(self) -> list[int]:
        """Disconnect, stop the head and kill what is left of its session; the ids still alive after (none)."""
        import ray

        ray.shutdown()
        self.head.send_signal(signal.SIGTERM)
        try:
            self.head.wait(30)
        except subprocess.TimeoutExpired:
            self.head.kill()
            self.head.wait(10)
        for pid in session_processes(self.head.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 10
        while session_processes(self.head.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        shutil.rmtree(self.temp_dir, ignore_errors=True)
        if self._token_before is None:
            os.environ.pop(TOKEN_VARIABLE, None)
        else:
            os.environ[TOKEN_VARIABLE] = self._token_before
        return session_processes(self.head.pid)
