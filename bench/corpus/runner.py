"""One case of the bad-input corpus run through the real ``fcbt`` command line, and what was wrong with it.

A case runs in a fresh folder of its own, in a child process with a timeout, the network blocked (a
``sitecustomize`` that refuses and records every attempt) and ``HF_HUB_OFFLINE`` unset, so that a
reach for the Hub shows. The folder is compared before and after: a failed command must leave it
exactly as it was (nothing partial written, nothing existing destroyed).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NETBLOCK = Path(__file__).resolve().parent / "netblock"
FCBT = [sys.executable, "-c", "import sys; from fcbt.cli import main; sys.argv[0] = 'fcbt'; sys.exit(main())"]

# The kinds of unclean outcome, in the order of the table's columns.
PROBLEMS = ("traceback", "unlocated", "accepted", "partial", "hang", "code", "network", "over_step", "other")


@dataclass
class Outcome:
    """What a case did wrong (empty: handled cleanly) and what to show for it."""

    cls: str
    name: str
    command: str
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def flag(self, problem: str, note: str) -> None:
        """Counts ``problem`` (one of PROBLEMS) once and keeps why."""
        if problem not in self.problems:
            self.problems.append(problem)
        self.notes.append(f"{problem}: {note}")


@dataclass
class Case:
    """A bad input given to ``fcbt``: ``argv`` after the program name, ``{w}`` standing for the case's folder.

    ``setup(work, marker)`` builds the input there (``marker``: the file a malicious pickle would create).
    ``expect``: "error" (a non-zero exit), "any" (either, but cleanly) or "interrupted" (exit 4).
    ``locate``: strings of which a failure's message must name one (default: the case's folder).
    ``outputs``: names under the folder a successful or interrupted command may create or change.
    ``kept``: names a failed command may change too (the other datasets of a batch that goes on past one).
    ``check(work, outcome, stdout, stderr)`` adds problems of its own.
    ``signal_after_s``: (signal, seconds) sent that long after fcbt installed its handlers and, with
    ``signal_on``, printed that text.
    ``codes``: the documented exit codes for the case, where it has them (another code is "other").
    """

    cls: str
    name: str
    argv: list[str]
    setup: Callable[[Path, Path], None] | None = None
    expect: str = "error"
    locate: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    kept: tuple[str, ...] = ()
    cwd: Path | None = None
    watch: Path | None = None
    timeout_s: float = 90.0
    signal_after_s: tuple[int, float] | None = None
    signal_on: str | None = None
    check: Callable[[Path, Outcome, str, str], None] | None = None
    codes: tuple[int, ...] = ()


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under ``root``: a file's digest, a folder's or other entry's kind."""
    entries = {}
    for path in sorted(root.rglob("*")):
        name = str(path.relative_to(root))
        if path.is_symlink():
            entries[name] = "link"
        elif path.is_file():
            entries[name] = hashlib.sha1(path.read_bytes()).hexdigest()
        else:
            entries[name] = "folder" if path.is_dir() else "special"
    return entries


def changed(before: dict[str, str], after: dict[str, str], allowed: tuple[str, ...]) -> list[str]:
    """The entries added, removed or changed, but those under an allowed name."""

    def free(name: str) -> bool:
        return any(name == a or name.startswith(a + "/") for a in allowed)

    names = set(before) | set(after)
    return sorted(n for n in names if before.get(n) != after.get(n) and not free(n))


def child_env(probe: Path) -> dict[str, str]:
    """The child's environment: the worktree's fcbt, the network blocked and recorded, the Hub not switched off."""
    env = {k: v for k, v in os.environ.items() if k not in ("HF_HUB_OFFLINE", "HF_DATASETS_OFFLINE")}
    env["PYTHONPATH"] = os.pathsep.join([str(NETBLOCK), str(ROOT)])
    env["FCBT_CORPUS_NET_LOG"] = str(probe / "network.log")
    env["HF_HOME"] = str(probe / "hf_home")
    env.setdefault("MUJOCO_GL", "egl")
    return env


def handles_sigterm(pid: int) -> bool:
    """Whether the process has installed its SIGTERM handler (fcbt does so first thing)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught, 16) >> (signal.SIGTERM - 1) & 1)


def _reader(stream, into: list[str]) -> threading.Thread:
    thread = threading.Thread(target=lambda: into.extend(iter(lambda: stream.read(1), "")), daemon=True)
    thread.start()
    return thread


def communicate(case: Case, command: list[str], cwd: Path, env: dict[str, str]) -> tuple[int | None, str, str]:
    """Runs the child (signalled as the case says); its exit code (None: it hung and was killed) and output."""
    process = subprocess.Popen(
        command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    out: list[str] = []
    err: list[str] = []
    readers = [_reader(process.stdout, out), _reader(process.stderr, err)]
    deadline = time.monotonic() + case.timeout_s

    def waiting() -> bool:
        ready = handles_sigterm(process.pid) and (case.signal_on is None or case.signal_on in "".join(err + out))
        return not ready and process.poll() is None and time.monotonic() < deadline

    if case.signal_after_s is not None:
        number, delay = case.signal_after_s
        while waiting():
            time.sleep(0.01)
        time.sleep(delay)
        if process.poll() is None:
            process.send_signal(number)
    try:
        code = process.wait(timeout=max(1.0, deadline - time.monotonic()))
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        code = None
    for reader in readers:
        reader.join(timeout=5)
    return code, "".join(out), "".join(err)


def judge(case: Case, outcome: Outcome, code: int | None, stdout: str, stderr: str, work: Path) -> None:
    """Flags what the exit code and the messages say went wrong."""
    if code is None:
        outcome.flag("hang", f"no exit within {case.timeout_s:.0f} s")
        return
    if "Traceback (most recent call last)" in stderr or "internal error" in stderr or code < 0:
        outcome.flag("traceback", f"exit {code}: {last_line(stderr)}")
    if case.expect == "error" and code == 0:
        outcome.flag("accepted", f"exit 0: {last_line(stdout)}")
    if case.codes and code not in case.codes and code != 0:
        outcome.flag("other", f"exit {code}, documented {list(case.codes)}: {last_line(stdout + stderr)}")
    if case.expect == "interrupted" and code != 4:
        outcome.flag("other", f"exit {code}, expected 4: {last_line(stderr)}")
    if code not in (0, 4) or (code == 4 and case.expect != "interrupted"):
        names = tuple(name.replace("{w}", str(work)) for name in case.locate) or (str(work),)
        if not any(name in stdout + stderr for name in names):
            outcome.flag("unlocated", f"names none of {list(names)}: {last_line(stdout + stderr)}")


def last_line(text: str) -> str:
    """The line that says what went wrong (an error's first line, else the last line), shortened."""
    lines = [line.strip() for line in text.replace("\r", "\n").splitlines() if line.strip()]
    errors = [line for line in lines if "error" in line.lower() or line.startswith("fcbt ")]
    return (errors or lines or ["(nothing)"])[-1 if not errors else 0][:300]


def run_case(case: Case, keep: bool = False) -> Outcome:
    """Runs one case in a fresh folder and says what it did wrong."""
    base = Path(tempfile.mkdtemp(prefix="fcbt-corpus-"))
    work, probe = base / "work", base / "probe"
    work.mkdir()
    probe.mkdir()
    marker = probe / "ran"
    argv = [arg.replace("{w}", str(work)) for arg in case.argv]
    outcome = Outcome(case.cls, case.name, "fcbt " + " ".join(argv))
    start = time.monotonic()
    try:
        if case.setup is not None:
            case.setup(work, marker)
        watched = case.watch or work
        before = snapshot(watched)
        code, stdout, stderr = communicate(case, [*FCBT, *argv], case.cwd or work, child_env(probe))
        judge(case, outcome, code, stdout, stderr, work)
        allowed = case.outputs if code in (0, 4) else case.kept
        names = changed(before, snapshot(watched), allowed)
        if names:
            more = f" and {len(names) - 3} more" if len(names) > 3 else ""
            outcome.flag("partial", f"{', '.join(names[:3])}{more} written, changed or removed (exit {code})")
        if marker.exists():
            outcome.flag("code", f"{marker.name} created: a pickled call ran")
        if (probe / "network.log").exists():
            outcome.flag("network", (probe / "network.log").read_text().splitlines()[0])
        if case.check is not None and code is not None:
            case.check(work, outcome, stdout, stderr)
    except Exception as error:  # the corpus itself failed for this case: say so, go on with the others
        outcome.flag("other", f"the corpus could not run the case: {type(error).__name__}: {error}")
    finally:
        outcome.seconds = time.monotonic() - start
        if not keep:
            shutil.rmtree(base, ignore_errors=True)
    return outcome
