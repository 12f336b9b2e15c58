"""The mask editor's server as a local web service: it serves its own page only (Host, Origin, the session's
token), reads a request within its limits, answers every malformed one with a 4xx and a message, and serves
a real client while many idle connections are open. Driven over raw sockets (the browser: its own test)."""

import dataclasses
import hashlib
import json
import shutil
import socket
from pathlib import Path

import numpy as np
import pytest

from fcbt.demos.dataset import load_demo
from fcbt.demos.masking.editor import MaskEditor
from fcbt.demos.masking.editor_server import EditorSession, ServerLimits, dataset_saver, start_editor

GRASP = Path(__file__).parents[3] / "datasets" / "grasp"
WAIT_S = 10.0  # how long a client waits for any answer (a hang guard, not a measure)


def digest(root: Path) -> dict:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in root.rglob("*") if p.is_file()
    }


def serve(tmp_path: Path, limits: ServerLimits = ServerLimits()):
    dataset = tmp_path / "grasp"
    shutil.copytree(GRASP, dataset)
    info, frames = load_demo(dataset, 0)
    masks = np.stack([frame.mask for frame in frames])
    editor = MaskEditor(info, frames, masks, list(info.object_names))
    session = EditorSession(editor, dataset_saver(dataset, 0, {}), "grasp, episode 0", limits)
    return dataset, session, start_editor(session)


@pytest.fixture(scope="module")
def editor(tmp_path_factory):
    dataset, session, server = serve(tmp_path_factory.mktemp("editor"))
    yield dataset, session, server
    server.shutdown()


def exchange(port: int, raw: bytes) -> tuple[int, dict]:
    """Send raw bytes, read the answer to the end; its status and JSON body (``{}`` if it is not JSON)."""
    with socket.create_connection(("127.0.0.1", port), timeout=WAIT_S) as connection:
        connection.sendall(raw)
        answer = b""
        while chunk := connection.recv(65536):
            answer += chunk
    head, _, body = answer.partition(b"\r\n\r\n")
    status = int(head.split()[1])
    try:
        return status, json.loads(body)
    except ValueError:
        return status, {}


def request(port: int, method: str, path: str, body: bytes = b"", **headers: str) -> bytes:
    """A request with the editor's Host unless ``headers`` give another (``None`` leaves a header out)."""
    fields = {"Host": f"127.0.0.1:{port}", "Content-Length": str(len(body)) if method == "POST" else None}
    fields |= {name.replace("_", "-"): value for name, value in headers.items()}
    lines = [f"{method} {path} HTTP/1.1"] + [f"{name}: {value}" for name, value in fields.items() if value is not None]
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + body


def edit(port: int, token: str, body: bytes, **headers: str) -> tuple[int, dict]:
    headers = {"Content_Type": "application/json", "X_FCBT_Token": token} | headers
    return exchange(port, request(port, "POST", "/api/edit", body, **headers))


def test_the_page_holds_the_token_the_api_requires(editor):
    _, session, server = editor
    port, token = server.server_address[1], server.guard.token
    with socket.create_connection(("127.0.0.1", port), timeout=WAIT_S) as connection:
        connection.sendall(request(port, "GET", "/"))
        page = b"".join(iter(lambda: connection.recv(65536), b""))
    assert f'content="{token}"'.encode() in page and len(token) >= 40
    assert exchange(port, request(port, "GET", "/api/state"))[0] == 403
    status, state = exchange(port, request(port, "GET", "/api/state", X_FCBT_Token=token))
    assert status == 200 and state["frames"] == len(session.editor.frames)
    assert exchange(port, request(port, "GET", f"/api/mask/0.png?token={token}"))[0] == 200
    assert exchange(port, request(port, "GET", "/api/mask/0.png?token=guess"))[0] == 403


def test_a_state_change_from_another_origin_host_or_without_the_token_is_refused(editor):
    dataset, session, server = editor
    port, token = server.server_address[1], server.guard.token
    before, names = digest(dataset), list(session.editor.names)
    rename = json.dumps({"edit": "rename", "object": 1, "name": "stolen"}).encode()
    attacks = [
        request(port, "POST", "/api/edit", rename, Content_Type="application/json"),
        request(port, "POST", "/api/edit", rename, Content_Type="application/json", X_FCBT_Token="x" * 43),
        request(port, "POST", "/api/save", b"{}", Content_Type="text/plain", Origin="http://evil.example"),
        request(
            port,
            "POST",
            "/api/edit",
            rename,
            Content_Type="application/json",
            X_FCBT_Token=token,
            Origin="http://evil.example",
        ),
        request(port, "POST", "/api/quit", b"{}", Content_Type="application/json", X_FCBT_Token=token, Origin="null"),
        request(
            port,
            "POST",
            "/api/quit",
            b"{}",
            Content_Type="application/json",
            X_FCBT_Token=token,
            Sec_Fetch_Site="cross-site",
        ),
        request(
            port,
            "POST",
            "/api/save",
            b"{}",
            Content_Type="application/json",
            X_FCBT_Token=token,
            Host=f"rebound.example:{port}",
        ),
        request(port, "GET", "/", Host="rebound.example"),
        request(port, "GET", "/api/state", X_FCBT_Token=token, Host=None),
        request(port, "OPTIONS", "/api/edit", Origin="http://evil.example", Access_Control_Request_Method="POST"),
        request(port, "POST", "/api/save", b"{}", Content_Type="text/plain", X_FCBT_Token=token),
    ]
    for attack in attacks:
        status, body = exchange(port, attack)
        assert 400 <= status < 500 and body["error"], attack
    assert session.editor.names == names and not session.editor.log and not session.finished.is_set()
    assert digest(dataset) == before


def test_the_api_does_not_answer_with_cors_headers(editor):
    _, _, server = editor
    port = server.server_address[1]
    for origin, status in (("http://evil.example", b"403"), (None, b"405")):
        with socket.create_connection(("127.0.0.1", port), timeout=WAIT_S) as connection:
            connection.sendall(request(port, "OPTIONS", "/api/edit", Origin=origin))
            answer = b"".join(iter(lambda: connection.recv(65536), b""))
        assert answer.startswith(b"HTTP/1.0 " + status) and b"access-control" not in answer.lower()


MALFORMED_BODIES = {
    "not JSON": b"{edit",
    "not UTF-8": b'{"edit": "\xff"}',
    "a list": b"[1, 2]",
    "deeply nested": b'{"a": ' + b"[" * 5000 + b"]" * 5000 + b"}",
    "NaN": b'{"edit": "keep", "frame": NaN, "x": 1, "y": 1}',
    "frame 1e400": b'{"edit": "keep", "frame": 1e400, "x": 1, "y": 1}',
    "frame a string": b'{"edit": "keep", "frame": "0", "x": 1, "y": 1}',
    "frame true": b'{"edit": "keep", "frame": true, "x": 1, "y": 1}',
    "frame huge": b'{"edit": "keep", "frame": ' + b"9" * 5000 + b', "x": 1, "y": 1}',
    "frame out of the episode": b'{"edit": "keep", "frame": 9999, "x": 1, "y": 1}',
    "unknown edit": b'{"edit": "format_disk"}',
    "unknown field": b'{"edit": "add", "name": "a", "path": "/etc"}',
    "missing field": b'{"edit": "merge", "frame": 0, "x": 1, "y": 1}',
    "radius 1e308": b'{"edit": "paint", "frame": 0, "points": [[1, 2]], "radius": 1e308, "object": 1}',
    "radius negative": b'{"edit": "paint", "frame": 0, "points": [[1, 2]], "radius": -3, "object": 1}',
    "100000 points": json.dumps({"edit": "paint", "frame": 0, "points": [[1, 2]] * 10**5, "object": 1}).encode(),
    "3000 points": json.dumps({"edit": "paint", "frame": 0, "points": [[1, 2]] * 3000, "object": 1}).encode(),
    "a point of three": b'{"edit": "paint", "frame": 0, "points": [[1, 2, 3]], "object": 1}',
    "a name of 1 MiB": json.dumps({"edit": "rename", "object": 1, "name": "n" * 2**20}).encode(),
    "a name of 65": json.dumps({"edit": "add", "name": "n" * 65}).encode(),
    "a name with a line break": json.dumps({"edit": "add", "name": "a\nb"}).encode(),
    "object id 300": b'{"edit": "rename", "object": 300, "name": "x"}',
}


@pytest.mark.parametrize("body", MALFORMED_BODIES.values(), ids=MALFORMED_BODIES.keys())
def test_a_malformed_edit_is_a_4xx_with_a_message_and_changes_nothing(editor, body):
    dataset, session, server = editor
    names = list(session.editor.names)
    status, reply = edit(server.server_address[1], server.guard.token, body)
    assert 400 <= status < 500 and reply["error"]
    assert session.editor.names == names and not session.editor.log


@pytest.mark.parametrize(
    "raw",
    [
        b"\x00\xff\x10binary\r\n\r\n",
        b"GET /\r\n\r\n",
        b"GET / HTTP/2.0\r\nHost: x\r\n\r\n",
        b"GET /" + b"a" * 5000 + b" HTTP/1.1\r\n\r\n",
        b"GET / HTTP/1.1\r\n" + b"X-Pad: " + b"p" * 20000 + b"\r\n\r\n",
        b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n",  # never ends its headers
        b"POST /api/edit HTTP/1.1\r\nContent-Length: 10\r\n\r\n{}",  # a body shorter than said
    ],
    ids=["binary", "HTTP/0.9", "HTTP/2", "long target", "long header", "unended headers", "short body"],
)
def test_a_malformed_request_is_a_4xx_with_a_message(editor, raw):
    _, _, server = editor
    status, reply = exchange(server.server_address[1], raw)
    assert 400 <= status < 500 and reply["error"]


@pytest.mark.parametrize(
    ("length", "answer"),
    [("abc", 400), ("-5", 400), ("1e3", 400), ("99999999999", 413), ("", 400), (None, 411)],
)
def test_a_content_length_that_is_not_a_small_whole_number_is_refused(editor, length, answer):
    _, _, server = editor
    port, token = server.server_address[1], server.guard.token
    raw = request(
        port, "POST", "/api/edit", b"{}", Content_Type="application/json", X_FCBT_Token=token, Content_Length=length
    )
    assert exchange(port, raw)[0] == answer


def test_fifty_idle_connections_do_not_block_a_real_client(tmp_path):
    limits = dataclasses.replace(ServerLimits(), idle_s=120.0)  # the idle ones stay open throughout
    _, _, server = serve(tmp_path, limits)
    port = server.server_address[1]
    idle = [socket.create_connection(("127.0.0.1", port), timeout=WAIT_S) for _ in range(50)]
    try:
        status, state = exchange(port, request(port, "GET", "/api/state", X_FCBT_Token=server.guard.token))
        assert status == 200 and state["frames"] > 0
        for connection in idle:  # still open: the client was not served by closing them
            connection.setblocking(False)
            with pytest.raises(BlockingIOError):
                connection.recv(1)
    finally:
        for connection in idle:
            connection.close()
        server.shutdown()


def test_a_valid_edit_and_save_from_the_page_still_work(tmp_path):
    dataset, session, server = serve(tmp_path)
    port, token = server.server_address[1], server.guard.token
    origin = f"http://127.0.0.1:{port}"
    body = json.dumps({"edit": "rename", "object": 1, "name": "block"}).encode()
    status, reply = edit(port, token, body, Origin=origin, Sec_Fetch_Site="same-origin")
    assert status == 200 and reply["state"]["objects"][0]["name"] == "block"
    save = request(port, "POST", "/api/save", b"{}", Content_Type="application/json", X_FCBT_Token=token, Origin=origin)
    assert exchange(port, save)[0] == 200
    assert load_demo(dataset, 0)[0].object_names == ("block",)
    server.shutdown()


def test_a_request_trickled_byte_by_byte_is_cut_off_with_a_408(editor):
    import time

    _, _, server = editor
    port = server.server_address[1]
    with socket.create_connection(("127.0.0.1", port), timeout=WAIT_S) as connection:
        answer = b""
        for byte in request(port, "GET", "/", X_Pad="p" * 200):  # far more bytes than the time limit lets in
            try:
                connection.sendall(bytes([byte]))
            except OSError:  # the editor has answered and closed
                break
            time.sleep(0.02)
        while chunk := connection.recv(65536):
            answer += chunk
    assert answer.startswith(b"HTTP/1.0 408") and b"not complete within" in answer
