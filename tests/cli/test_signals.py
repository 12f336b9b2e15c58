"""SIGINT and SIGTERM sent to the real ``fcbt run``, at start-up and while it ticks: exit 4, no traceback, a
report whose outcome is ``interrupted`` and a run log that ends with its ``end`` line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FCBT = str(Path(sys.executable).parent / "fcbt")  # the console script installed beside this interpreter

pytestmark = pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="reads signal handlers from /proc")


def handles_sigterm(pid: int) -> bool:
    """Whether the process has installed its SIGTERM handler (fcbt does so first thing)."""
    status = Path(f"/proc/{pid}/status").read_text()
    caught = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught, 16) >> (signal.SIGTERM - 1) & 1)


def start(command: list[str]) -> subprocess.Popen:
    env = {**os.environ, "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1"}
    return subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(condition, process: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if process.poll() is not None:
            pytest.fail(f"fcbt ended before the signal: {process.communicate()}")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail("fcbt did not get there in time")
        time.sleep(0.01)


def interrupted(process: subprocess.Popen, out: Path, reason: str) -> tuple[str, str, list[dict]]:
    """Wait for the stopped run; check its exit code, stderr, report and log; its output and log entries."""
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 4, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    report = json.loads((out / "report.json").read_text())
    assert report["summary"]["outcome"] == "interrupted" and reason in report["summary"]["reason"]
    entries = [json.loads(line) for line in (out / "run.jsonl").read_text().splitlines()]
    assert entries[-1]["event"] == "end" and entries[-1]["summary"]["outcome"] == "interrupted"
    return stdout, stderr, entries


@pytest.mark.parametrize(
    ("command", "number", "reason"),
    [([FCBT], signal.SIGINT, "Ctrl-C"), ([sys.executable, "-m", "fcbt.cli"], signal.SIGTERM, "SIGTERM")],
    ids=["fcbt-sigint", "python-m-sigterm"],
)
def test_a_signal_at_start_up_ends_the_run_with_its_report_and_log(tmp_path, command, number, reason):
    out = tmp_path / "run"
    process = start([*command, "run", "tasks/grasp.yaml", "--sim", "--no-live", "--out", str(out)])
    wait_for(lambda: handles_sigterm(process.pid), process, 60)
    process.send_signal(number)
    _, stderr, entries = interrupted(process, out, f"{reason} before the run started")
    assert f"fcbt run: interrupted ({reason}); wrote {out / 'report.json'}" in stderr
    assert len(entries) == 1


@pytest.mark.render
def test_sigterm_while_ticking_stops_the_run_like_ctrl_c(tmp_path):
    out = tmp_path / "run"
    log = out / "run.jsonl"
    process = start([FCBT, "run", "tasks/grasp.yaml", "--sim", "--no-live", "--max-ticks", "500", "--out", str(out)])
    wait_for(lambda: log.is_file() and '"event": "tick"' in log.read_text(), process, 300)
    process.send_signal(signal.SIGTERM)
    stdout, _, entries = interrupted(process, out, "SIGTERM")
    assert "outcome: interrupted" in stdout and "reason: SIGTERM" in stdout
    assert entries[0]["event"] == "start" and any(entry["event"] == "tick" for entry in entries)
