"""Corpus cases of the editor class: attacks on the mask editor's server, each sent over a raw socket to the
real ``fcbt demo mask DATASET --edit --port 0`` (a child process with the network blocked, on a copy of
``datasets/grasp``): requests from another origin, with another Host or without the session's token, and
malformed ones (request lines, headers, lengths, bodies, fields out of range, strokes and names too long).

Each must be answered within ``ANSWER_S`` with a 4xx whose JSON says why, change nothing in the dataset and
leave the editor serving; then a real client must be served while 50 idle connections are open, and the
editor must stop cleanly (no traceback, no network access) when its own page says "done"."""

from __future__ import annotations

import contextlib
import json
import re
import shutil
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from bench.corpus.runner import FCBT, ROOT, Outcome, child_env, snapshot

GRASP = ROOT / "datasets" / "grasp"
ANSWER_S = 1.0  # the longest a refusal may take
START_S = 180.0  # the editor's start-up (loading the demo), on busy cores
URL = re.compile(r"mask editor at http://127\.0\.0\.1:(\d+)/")


@dataclass(frozen=True)
class Attack:
    """A request: ``build(port, token)`` gives its bytes; ``head_only``: only its line and headers are sent
    (the body never comes, as from a client streaming one the server must refuse before reading it)."""

    name: str
    build: Callable[[int, str], bytes]
    head_only: bool = False


def _request(method: str, path: str, body: bytes = b"", **headers: str | None) -> Callable[[int, str], bytes]:
    """A request builder with the editor's Host, the token and JSON unless ``headers`` say otherwise
    (``None`` leaves a header out; ``{port}`` and ``{token}`` are filled in)."""

    def build(port: int, token: str) -> bytes:
        fields: dict[str, str | None] = {
            "Host": "127.0.0.1:{port}",
            "X-FCBT-Token": "{token}",
            "Content-Type": "application/json" if method == "POST" else None,
            "Content-Length": str(len(body)) if method == "POST" else None,
        }
        fields |= {name.replace("_", "-"): value for name, value in headers.items()}
        lines = [f"{method} {path} HTTP/1.1"]
        lines += [f"{name}: {value}" for name, value in fields.items() if value is not None]
        text = "\r\n".join(lines).replace("{port}", str(port)).replace("{token}", token)
        return text.encode() + b"\r\n\r\n" + body

    return build


def _raw(data: bytes) -> Callable[[int, str], bytes]:
    return lambda port, token: data.replace(b"{port}", str(port).encode())


def _edit(body: object, **headers: str | None) -> Callable[[int, str], bytes]:
    data = body if isinstance(body, bytes) else json.dumps(body).encode()
    return _request("POST", "/api/edit", data, **headers)


RENAME = {"edit": "rename", "object": 1, "name": "stolen"}
EVIL = "http://evil.example"


def attacks() -> list[Attack]:
    """Every attack, in the order sent."""
    paint = {"edit": "paint", "frame": 0, "points": [[10, 10]], "radius": 4, "object": 1}
    huge_stroke = json.dumps({**paint, "points": [[10, 10]] * 10**6}).encode()
    huge_name = json.dumps({**RENAME, "name": "n" * 2**20}).encode()
    origin = [
        Attack("rename from another origin", _edit(RENAME, Origin=EVIL)),
        Attack(
            "save from another origin, no token, text/plain",
            _request("POST", "/api/save", b"{}", Origin=EVIL, X_FCBT_Token=None, Content_Type="text/plain"),
        ),
        Attack("quit from another origin", _request("POST", "/api/quit", b"{}", Origin=EVIL)),
        Attack("quit without the token", _request("POST", "/api/quit", b"{}", X_FCBT_Token=None)),
        Attack("rename with a wrong token", _edit(RENAME, X_FCBT_Token="A" * 43)),
        Attack(
            "rename with the token in the query only",
            _request("POST", "/api/edit?token={token}", json.dumps(RENAME).encode(), X_FCBT_Token=None),
        ),
        Attack("rename from Origin null", _edit(RENAME, Origin="null")),
        Attack("rename from a cross-site fetch", _edit(RENAME, Sec_Fetch_Site="cross-site")),
        Attack(
            "rename from a same-site page on another port",
            _edit(RENAME, Origin="http://127.0.0.1:1", Sec_Fetch_Site="same-site"),
        ),
        Attack("the page under a rebound name", _request("GET", "/", Host="rebound.example:{port}")),
        Attack("save under a rebound name", _request("POST", "/api/save", b"{}", Host="rebound.example:{port}")),
        Attack("the state under a rebound name", _request("GET", "/api/state", Host="rebound.example")),
        Attack("save without a Host", _request("POST", "/api/save", b"{}", Host=None)),
        Attack(
            "save with two Hosts",
            _raw(b"POST /api/save HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nHost: evil\r\nContent-Length: 2\r\n\r\n{}"),
        ),
        Attack("a CORS preflight", _request("OPTIONS", "/api/edit", Origin=EVIL, Access_Control_Request_Method="POST")),
        Attack("PUT", _request("PUT", "/api/save")),
        Attack("DELETE", _request("DELETE", "/")),
        Attack("the state without the token", _request("GET", "/api/state", X_FCBT_Token=None)),
        Attack("an image with a wrong token", _request("GET", "/api/rgb/0.png?token=guess", X_FCBT_Token=None)),
    ]
    lengths = [
        Attack("Content-Length not a number", _edit(b"{}", Content_Length="abc")),
        Attack("Content-Length negative", _edit(b"{}", Content_Length="-5")),
        Attack("Content-Length 1e3", _edit(b"{}", Content_Length="1e3")),
        Attack("Content-Length huge", _edit(b"{}", Content_Length="99999999999999"), head_only=True),
        Attack(
            "Content-Length twice",
            _raw(
                b"POST /api/edit HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Length: 2\r\nContent-Length: 3\r\n\r\n{}"
            ),
        ),
        Attack("no Content-Length", _edit(b"{}", Content_Length=None)),
        Attack("a chunked body", _edit(b"2\r\n{}\r\n0\r\n\r\n", Content_Length=None, Transfer_Encoding="chunked")),
        Attack("a body shorter than its Content-Length", _edit(b"{}", Content_Length="50")),
        Attack("a stroke of a million points", _edit(huge_stroke), head_only=True),
        Attack("a name of 1 MiB", _edit(huge_name), head_only=True),
    ]
    bodies = [
        Attack("a body not UTF-8", _edit(b'{"edit": "\xff\xfe"}')),
        Attack("a body not JSON", _edit(b"{edit: keep")),
        Attack("a body that is a list", _edit(b"[1, 2, 3]")),
        Attack("a body nested 100000 deep", _edit(b"[" * 100_000 + b"]" * 100_000)),
        Attack("a body with NaN", _edit(b'{"edit": "keep", "frame": NaN, "x": 1, "y": 1}')),
        Attack("an empty body", _edit(b"")),
        Attack("a number of 5000 digits", _edit(b'{"edit": "keep", "frame": ' + b"9" * 5000 + b', "x": 1, "y": 1}')),
        Attack("frame 1e400", _edit(b'{"edit": "keep", "frame": 1e400, "x": 1, "y": 1}')),
        Attack("frame -1", _edit({"edit": "keep", "frame": -1, "x": 1, "y": 1})),
        Attack("frame 10**12", _edit({"edit": "drop", "frame": 10**12, "x": 1, "y": 1})),
        Attack("frame a string", _edit({"edit": "keep", "frame": "0", "x": 1, "y": 1})),
        Attack("frame true", _edit({"edit": "keep", "frame": True, "x": 1, "y": 1})),
        Attack("frame 1.5", _edit({"edit": "keep", "frame": 1.5, "x": 1, "y": 1})),
        Attack("pixel outside the image", _edit({"edit": "drop", "frame": 0, "x": 100000, "y": 5})),
        Attack("radius 1e308", _edit({**paint, "radius": 1e308})),
        Attack("radius 0", _edit({**paint, "radius": 0})),
        Attack("radius -4", _edit({**paint, "radius": -4})),
        Attack("a stroke of 3000 points", _edit({**paint, "points": [[10, 10]] * 3000})),
        Attack("a stroke point of three numbers", _edit({**paint, "points": [[1, 2, 3]]})),
        Attack("a stroke point not numbers", _edit({**paint, "points": [["a", "b"]]})),
        Attack("an empty stroke", _edit({**paint, "points": []})),
        Attack("paint object 300", _edit({**paint, "object": 300})),
        Attack("merge into itself's missing field", _edit({"edit": "merge", "frame": 0, "x": 1, "y": 1})),
        Attack("rename object 0", _edit({**RENAME, "object": 0})),
        Attack("a name of 65 characters", _edit({"edit": "add", "name": "n" * 65})),
        Attack("a name with a line break", _edit({"edit": "add", "name": "a\nb"})),
        Attack("a name with a NUL", _edit({"edit": "add", "name": "a\u0000b"})),
        Attack("a name not a string", _edit({"edit": "add", "name": ["a"]})),
        Attack("an unknown edit", _edit({"edit": "exec", "code": "import os"})),
        Attack("an unknown field", _edit({"edit": "add", "name": "a", "path": "/etc/passwd"})),
        Attack("save with fields", _request("POST", "/api/save", b'{"root": "/tmp"}')),
        Attack("an unknown action", _request("POST", "/api/shutdown", b"{}")),
    ]
    lines = [
        Attack("a binary request line", _raw(b"\x00\xff\x10\x80binary\r\n\r\n")),
        Attack("an HTTP/0.9 request", _raw(b"GET /\r\n\r\n")),
        Attack("HTTP/2.0", _raw(b"GET / HTTP/2.0\r\nHost: 127.0.0.1:{port}\r\n\r\n")),
        Attack("a lower-case method", _raw(b"get / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n")),
        Attack("a target of 5000 characters", _raw(b"GET /" + b"a" * 5000 + b" HTTP/1.1\r\n\r\n")),
        Attack("a request line of 100 KiB", _raw(b"GET /" + b"a" * 100_000 + b" HTTP/1.1\r\n\r\n")),
        Attack("a header of 20 KiB", _request("GET", "/", X_Pad="p" * 20_000)),
        Attack("200 headers", _raw(b"GET / HTTP/1.1\r\n" + b"".join(b"X-%d: 1\r\n" % i for i in range(200)) + b"\r\n")),
        Attack("a header line without a colon", _raw(b"GET / HTTP/1.1\r\nHost 127.0.0.1\r\n\r\n")),
        Attack("headers that never end", _raw(b"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n")),
        Attack("a request line that never ends", _raw(b"GET /api/sta")),
        Attack("a frame image out of the episode", _request("GET", "/api/rgb/99999.png?token={token}")),
        Attack("a frame image of -1", _request("GET", "/api/mask/-1.png?token={token}")),
        Attack("a path out of the folder", _request("GET", "/../../../etc/passwd")),
        Attack("a page that is not there", _request("GET", "/api/edit")),
    ]
    return origin + lengths + bodies + lines


def _exchange(port: int, data: bytes) -> tuple[int | None, bytes, float]:
    """Send ``data`` and read the answer until the editor closes; its status (None: no answer), its body
    and the seconds from the last byte sent to the end of the answer (past ``ANSWER_S``: stopped)."""
    with socket.create_connection(("127.0.0.1", port), timeout=ANSWER_S) as connection:
        with contextlib.suppress(OSError):
            connection.sendall(data)
        sent = time.monotonic()
        answer = b""
        try:
            while chunk := connection.recv(65536):
                answer += chunk
        except (TimeoutError, ConnectionResetError):
            pass
        seconds = time.monotonic() - sent
    matched = re.match(rb"HTTP/1\.[01] (\d{3}) ", answer)
    return (int(matched[1]) if matched else None), answer.partition(b"\r\n\r\n")[2], seconds


def _judge_answer(outcome: Outcome, status: int | None, body: bytes, seconds: float) -> None:
    if status is None or seconds > ANSWER_S:
        outcome.flag("hang", f"no whole answer within {ANSWER_S:g} s (status {status}, {seconds:.2f} s)")
        return
    if 200 <= status < 400:
        outcome.flag("accepted", f"HTTP {status}: {body[:120]!r}")
    elif not 400 <= status < 500:
        outcome.flag("other", f"HTTP {status}, not a 4xx: {body[:120]!r}")
    try:
        message = json.loads(body).get("error")
    except (ValueError, AttributeError):
        message = None
    if not message:
        outcome.flag("unlocated", f"HTTP {status} without a message: {body[:120]!r}")


class _Editor:
    """The real editor as a child process, on a copy of the grasp demo, its output gathered as it comes."""

    def __init__(self, base: Path) -> None:
        self.dataset, self.probe = base / "work" / "grasp", base / "probe"
        shutil.copytree(GRASP, self.dataset)
        self.probe.mkdir()
        self.before = snapshot(self.dataset)
        command = [*FCBT, "demo", "mask", str(self.dataset), "--edit", "--port", "0"]
        self.command = "fcbt " + " ".join(command[len(FCBT) :])
        self.process = subprocess.Popen(
            command,
            env=child_env(self.probe),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        self.out: list[str] = []
        self.err: list[str] = []
        for stream, into in ((self.process.stdout, self.out), (self.process.stderr, self.err)):
            threading.Thread(target=lambda s=stream, i=into: i.extend(iter(s.readline, "")), daemon=True).start()
        deadline = time.monotonic() + START_S
        while time.monotonic() < deadline and self.process.poll() is None and not URL.search("".join(self.out)):
            time.sleep(0.1)
        found = URL.search("".join(self.out))
        if found is None:
            raise RuntimeError(f"the editor did not start: {''.join(self.err)[-300:]}")
        self.port = int(found[1])
        status, page, _ = _exchange(self.port, _request("GET", "/", X_FCBT_Token=None)(self.port, ""))
        token = re.search(rb'name="fcbt-token" content="([^"]+)"', page)
        if status != 200 or token is None:
            raise RuntimeError(f"the editor's page did not load (HTTP {status})")
        self.token = token[1].decode()
        state = _exchange(self.port, _request("GET", "/api/state")(self.port, self.token))[1]
        self.names = [entry["name"] for entry in json.loads(state)["objects"]]

    def stop(self) -> int | None:
        """Say "done" as the page does; the editor's exit code (None: it did not stop)."""
        origin = f"http://127.0.0.1:{self.port}"
        _exchange(self.port, _request("POST", "/api/quit", b"{}", Origin=origin)(self.port, self.token))
        try:
            return self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            return None


def _idle_connections_case(editor: _Editor) -> Outcome:
    outcome = Outcome("editor", "50 idle connections, then a real client", editor.command)
    idle = [socket.create_connection(("127.0.0.1", editor.port), timeout=ANSWER_S) for _ in range(50)]
    try:
        status, body, seconds = _exchange(editor.port, _request("GET", "/api/state")(editor.port, editor.token))
        if status != 200 or seconds > ANSWER_S:
            outcome.flag("hang", f"the real client got HTTP {status} after {seconds:.2f} s")
        elif json.loads(body)["edits"] or [o["name"] for o in json.loads(body)["objects"]] != editor.names:
            outcome.flag("accepted", f"the attacks changed the editor's state: {body[:200]!r}")
    finally:
        for connection in idle:
            connection.close()
    return outcome


def _stop_case(editor: _Editor) -> Outcome:
    outcome = Outcome("editor", "the editor stops cleanly when its page says done", editor.command)
    code = editor.stop()
    err = "".join(editor.err)
    if code is None:
        outcome.flag("hang", "the editor did not stop within 30 s of 'done'")
    elif code != 0:
        outcome.flag("other", f"exit {code}: {err[-200:]}")
    if "Traceback (most recent call last)" in err or "internal error" in err or "a request failed" in err:
        outcome.flag("traceback", err.strip().splitlines()[-1][:200])
    if (editor.probe / "network.log").exists():
        outcome.flag("network", (editor.probe / "network.log").read_text().splitlines()[0])
    return outcome


def editor_outcomes(keep: bool = False) -> list[Outcome]:
    """Every attack against one editor, then the idle connections and the stop, as outcomes."""
    base = Path(tempfile.mkdtemp(prefix="fcbt-corpus-editor-"))
    outcomes = []
    try:
        editor = _Editor(base)
        for attack in attacks():
            data = attack.build(editor.port, editor.token)
            if attack.head_only:
                data = data.partition(b"\r\n\r\n")[0] + b"\r\n\r\n"
            outcome = Outcome("editor", attack.name, f"{editor.command}; then {data[:70]!r}")
            start = time.monotonic()
            try:
                _judge_answer(outcome, *_exchange(editor.port, data))
            except OSError as error:
                outcome.flag("hang", f"the editor did not take the connection: {error}")
            snap = snapshot(editor.dataset)
            changed = [n for n in set(editor.before) | set(snap) if editor.before.get(n) != snap.get(n)]
            if changed:
                outcome.flag("partial", f"the dataset changed: {sorted(changed)[:3]}")
                editor.before = snap
            if editor.process.poll() is not None:
                outcome.flag("other", f"the editor stopped (exit {editor.process.returncode})")
            outcome.seconds = time.monotonic() - start
            outcomes.append(outcome)
            if editor.process.poll() is not None:
                break
        outcomes.append(_idle_connections_case(editor))
        outcomes.append(_stop_case(editor))
    except Exception as error:  # the corpus could not run the class: one unclean outcome says so
        failed = Outcome("editor", "the editor class ran", "fcbt demo mask ... --edit")
        failed.flag("other", f"the corpus could not run the editor: {type(error).__name__}: {error}")
        outcomes.append(failed)
    finally:
        if not keep:
            shutil.rmtree(base, ignore_errors=True)
    return outcomes
