"""The mask editor in a browser: a page served on this machine only (127.0.0.1), an edit API over the
``MaskEditor``, and saving into the dataset.

The server serves its own page only (``editor_guard``: Host, Origin and a per-session token). Each
connection carries one request, read within a time limit and a size limit (request line, headers, body),
on a thread of its own among a bounded number; every refusal is an HTTP 4xx whose JSON body says why."""

from __future__ import annotations

import contextlib
import io
import json
import re
import select
import socket
import socketserver
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import urlsplit

import cv2
import numpy as np

from fcbt.demos.masking.edit_requests import EditLimits, RequestError, edit_request, read_body
from fcbt.demos.masking.editor import EditError, MaskEditor, checked_name
from fcbt.demos.masking.editor_guard import RequestGuard, content_length, request_line
from fcbt.errors import FcbtError

HOST = "127.0.0.1"
LINGER_BYTES = 4 * 1024 * 1024  # what a refused request may still send before its connection is closed
TOKEN_MARK = b"__FCBT_TOKEN__"
IMAGE_PATH = re.compile(r"/api/(?P<image>rgb|mask)/(?P<frame>[0-9]{1,6})\.png")
SECURITY_HEADERS = {
    "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
    "Connection": "close",
}


@dataclass(frozen=True)
class ServerLimits:
    """A connection that sends nothing for ``idle_s`` is closed; a request must arrive whole within
    ``request_s`` of its first byte, its request line and headers within ``head_bytes`` (its target within
    ``target_chars``); at most ``connections`` are served at once; an edit waits at most ``busy_s`` for the
    one before it; ``edit``: what one request may ask."""

    idle_s: float = 10.0
    request_s: float = 0.5
    head_bytes: int = 16 * 1024
    target_chars: int = 2048
    connections: int = 128
    busy_s: float = 5.0
    edit: EditLimits = field(default_factory=EditLimits)


class EditorSession:
    """The editor of one episode of a dataset, how to save it (``save(editor)`` writes the dataset) and the
    proposal's confidence in each object per frame (by the name it proposed), which the page shows."""

    def __init__(
        self,
        editor: MaskEditor,
        save: Callable[[MaskEditor], None],
        title: str,
        limits: ServerLimits = ServerLimits(),
        confidence: dict[str, list] | None = None,
    ) -> None:
        self.editor = editor
        self.save = save
        self.title = title
        self.limits = limits
        self.confidence = confidence or {}
        self.lock = threading.Lock()
        self.saved_version = 0
        self.refused = 0  # requests refused (from another page, malformed, too large, too slow)
        self.finished = threading.Event()
        self._counting = threading.Lock()

    def count_refusal(self) -> None:
        with self._counting:
            self.refused += 1

    def state(self) -> dict:
        editor = self.editor
        height, width = editor.masks.shape[1:]
        return {
            "title": self.title,
            "frames": len(editor.frames),
            "width": width,
            "height": height,
            "objects": [
                {
                    "id": i,
                    "name": name,
                    "kept": name in editor.kept,
                    "frames": int((editor.masks == i).any(axis=(1, 2)).sum()),
                    "confidence": self._confidence(origin),
                }
                for i, (name, origin) in enumerate(zip(editor.names, editor.origins, strict=True), start=1)
            ],
            "holding": [
                bool(next(i for i in editor.intervals if f in i.frames).holding) for f in range(len(editor.frames))
            ],
            "edits": len(editor.log),
            "version": editor.version,
            "unsaved": self.unsaved,
            "can_undo": editor.can_undo,
            "can_redo": editor.can_redo,
        }

    @property
    def unsaved(self) -> int:
        """The changes (edits, undos, redos) since the last save."""
        return self.editor.version - self.saved_version

    def _confidence(self, origin: str | None) -> list[float | None] | None:
        """The proposal's confidence per frame in the object it proposed as ``origin`` (None: not proposed)."""
        values = self.confidence.get(origin) if origin is not None else None
        return values if values is not None and len(values) == len(self.editor.frames) else None

    def edit(self, request: dict) -> str:
        """Make the edit a request asks for (its fields checked first); RequestError or EditError if it cannot be."""
        editor = self.editor
        kind, fields = edit_request(request, self.limits.edit)
        if kind in ("keep", "drop"):
            return getattr(editor, kind)(fields["frame"], fields["x"], fields["y"])
        if kind == "merge":
            return editor.merge(fields["frame"], fields["x"], fields["y"], fields["into"])
        if kind == "rename":
            return editor.rename(fields["object"], fields["name"])
        if kind in ("undo", "redo"):
            return getattr(editor, kind)()
        if kind == "add":
            object_id = editor.add_object(fields.get("name", ""))
            return f"added {editor.names[object_id - 1]} (id {object_id}): paint its pixels"
        return editor.paint(fields["frame"], fields["points"], fields.get("radius", 4.0), fields["object"])


def _png(image: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("cannot encode PNG")
    return encoded.tobytes()


class _Head:
    """A request's line, headers and the body bytes that came with them, read within the limits."""

    def __init__(self, connection: socket.socket, limits: ServerLimits, deadline: float) -> None:
        self.connection, self.limits, self.deadline = connection, limits, deadline
        data = b""
        while b"\r\n\r\n" not in data and b"\n\n" not in data:
            if len(data) > limits.head_bytes:
                raise RequestError(
                    HTTPStatus.REQUEST_HEADER_FIELDS_TOO_LARGE,
                    f"request line and headers over {limits.head_bytes} bytes",
                )
            chunk = self.receive(limits.head_bytes + 4 - len(data))
            if not chunk and not data:
                raise ConnectionAbortedError("closed before a request")
            if not chunk:
                raise RequestError(HTTPStatus.BAD_REQUEST, "the request ended before its headers did")
            data += chunk
        ends = [i for i in (data.find(b"\r\n\r\n") + 4, data.find(b"\n\n") + 2) if i > 1]
        end = min(ends)
        self.head, self.rest = data[:end], data[end:]

    def receive(self, most: int) -> bytes:
        """What the client sends next (at most ``most`` bytes); RequestError 408 once the deadline has passed."""
        late = RequestError(
            HTTPStatus.REQUEST_TIMEOUT, f"the request was not complete within {self.limits.request_s:g} s"
        )
        remaining = self.deadline - time.monotonic()
        if remaining <= 0:
            raise late
        self.connection.settimeout(remaining)
        try:
            return self.connection.recv(max(1, most))
        except TimeoutError:
            raise late from None

    def body(self, length: int) -> bytes:
        data = self.rest[:length]
        while len(data) < length:
            chunk = self.receive(length - len(data))
            if not chunk:
                raise RequestError(HTTPStatus.BAD_REQUEST, f"the body ended after {len(data)} of {length} bytes")
            data += chunk
        return data


def _handler(session: EditorSession, guard: RequestGuard) -> type[BaseHTTPRequestHandler]:
    page = resources.files("fcbt.demos.masking").joinpath("editor_page.html").read_bytes()
    page = page.replace(TOKEN_MARK, guard.token.encode())
    limits = session.limits

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.0"
        default_request_version = "HTTP/1.0"

        def log_message(self, format: str, *args) -> None:  # noqa: A002  (the base class's name)
            """Quiet: the command prints what matters."""

        def handle(self) -> None:
            """One request per connection; a refusal answered with its status, a client gone away ignored."""
            self.close_connection = True
            self.request_version, self.command, self.requestline = "HTTP/1.0", "", ""
            try:
                self._serve()
            except RequestError as refusal:
                session.count_refusal()
                self._reply(refusal.status, {"error": str(refusal)})
                self._linger()
            except OSError:  # the client went away, or stopped reading
                pass
            except Exception as error:  # noqa: BLE001  (a bug: said in one line and answered, not a traceback)
                print(f"fcbt mask editor: internal error ({type(error).__name__}: {error})", file=sys.stderr)
                self._reply(HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"internal error of the editor: {error}"})

        def _linger(self) -> None:
            """Read (and drop) what the client still sends, briefly, so that closing does not reset the
            connection before it has read the refusal."""
            with contextlib.suppress(OSError):
                self.connection.shutdown(socket.SHUT_WR)
                self.connection.settimeout(limits.request_s)
                drained = 0
                while drained < LINGER_BYTES and (chunk := self.connection.recv(65536)):
                    drained += len(chunk)

        def _reply(self, status: HTTPStatus, value: dict) -> None:
            with contextlib.suppress(OSError):
                self._send(json.dumps(value).encode(), "application/json", status)

        def _send(self, body: bytes, content_type: str, status: HTTPStatus = HTTPStatus.OK) -> None:
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            for name, value in SECURITY_HEADERS.items():
                self.send_header(name, value)
            self.end_headers()
            self.wfile.write(body)
            self.wfile.flush()

        def send_error(self, code: int, message: str | None = None, explain: str | None = None) -> None:
            """An error the base class finds (a malformed header) as the editor's JSON refusal."""
            raise RequestError(HTTPStatus(code), message or HTTPStatus(code).phrase)

        def _serve(self) -> None:
            ready, _, _ = select.select([self.connection], [], [], limits.idle_s)
            if not ready:
                return
            head = _Head(self.connection, limits, time.monotonic() + limits.request_s)
            line, _, _ = head.head.partition(b"\n")
            method, target = request_line(line + b"\n", limits.target_chars)
            self.rfile = io.BytesIO(head.head)
            self.raw_requestline = self.rfile.readline()
            if not self.parse_request():
                raise RequestError(HTTPStatus.BAD_REQUEST, "a malformed request")
            self.close_connection = True
            guard.check_host(self.headers)
            guard.check_origin(self.headers)
            path, query = urlsplit(target).path, urlsplit(target).query
            if method == "GET":
                return self._get(path, query)
            if method == "POST":
                guard.check_token(self.headers)
                content_type = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
                if content_type != "application/json":
                    raise RequestError(
                        HTTPStatus.UNSUPPORTED_MEDIA_TYPE, f"a POST body is application/json, got {content_type[:40]!r}"
                    )
                length = content_length(self.headers, limits.edit.body_bytes)
                return self._post(path, read_body(head.body(length), limits.edit))
            raise RequestError(HTTPStatus.METHOD_NOT_ALLOWED, f"{method} is not served (GET and POST are)")

        @contextlib.contextmanager
        def _locked(self) -> Iterator[None]:
            if not session.lock.acquire(timeout=limits.busy_s):
                raise RequestError(HTTPStatus.SERVICE_UNAVAILABLE, f"the editor was busy for {limits.busy_s:g} s")
            try:
                yield
            finally:
                session.lock.release()

        def _get(self, path: str, query: str) -> None:
            if path == "/":
                return self._send(page, "text/html; charset=utf-8")
            guard.check_token(self.headers, query)
            image = IMAGE_PATH.fullmatch(path)
            with self._locked():
                if path == "/api/state":
                    return self._send(json.dumps(session.state()).encode(), "application/json")
                if image is not None:
                    frame = int(image["frame"])
                    try:
                        session.editor.check_frame(frame)
                    except EditError as error:
                        raise RequestError(HTTPStatus.NOT_FOUND, str(error)) from None
                    if image["image"] == "rgb":
                        rgb = cv2.cvtColor(session.editor.frames[frame].rgb, cv2.COLOR_RGB2BGR)
                        return self._send(_png(rgb), "image/png")
                    return self._send(_png(session.editor.masks[frame]), "image/png")
            raise RequestError(HTTPStatus.NOT_FOUND, f"no page {path[:80]}")

        def _post(self, path: str, request: dict) -> None:
            if path not in ("/api/edit", "/api/save", "/api/quit"):
                raise RequestError(HTTPStatus.NOT_FOUND, f"no action {path[:80]}")
            with self._locked():
                try:
                    message = self._act(path, request)
                except EditError as error:
                    raise RequestError(HTTPStatus.BAD_REQUEST, str(error)) from None
                self._send(json.dumps({"message": message, "state": session.state()}).encode(), "application/json")

        def _act(self, path: str, request: dict) -> str:
            if path == "/api/edit":
                return session.edit(request)
            if request:
                raise RequestError(HTTPStatus.BAD_REQUEST, f"{path} takes no fields, got {sorted(request)[:3]}")
            if path == "/api/save":
                try:
                    session.save(session.editor)
                except (FcbtError, OSError) as error:
                    raise RequestError(HTTPStatus.CONFLICT, f"the dataset could not be saved: {error}") from None
                session.saved_version = session.editor.version
                return f"saved {len(session.editor.names)} objects into the dataset"
            session.finished.set()
            return "the editor has stopped; close this page"

    return Handler


class EditorServer(ThreadingHTTPServer):
    """A threading HTTP server that serves at most ``connections`` at once (the others get a 503 at once) and
    says a failure of its own in one line, without a traceback."""

    daemon_threads = True
    block_on_close = False
    request_queue_size = 128  # connections waiting to be accepted (the base class's 5 turns the sixth away)

    def __init__(self, address: tuple[str, int], handler: type[BaseHTTPRequestHandler], connections: int) -> None:
        self.slots = threading.BoundedSemaphore(connections)
        super().__init__(address, handler)

    def server_bind(self) -> None:
        """Bind without looking this machine's name up (the base class asks for its fully qualified name)."""
        socketserver.TCPServer.server_bind(self)
        self.server_name, self.server_port = HOST, self.server_address[1]

    def process_request(self, request, client_address) -> None:
        if not self.slots.acquire(blocking=False):
            with contextlib.suppress(OSError):
                request.sendall(b"HTTP/1.0 503 Service Unavailable\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self.slots.release()
            raise

    def process_request_thread(self, request, client_address) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self.slots.release()

    def handle_error(self, request, client_address) -> None:
        error = sys.exc_info()[1]
        print(f"fcbt mask editor: a request failed ({type(error).__name__}: {error})", file=sys.stderr)


def start_editor(session: EditorSession, port: int = 0) -> EditorServer:
    """The editor's server, listening on 127.0.0.1 (``port`` 0: a free one) and serving in a thread; OSError
    if the port cannot be had (in use, or reserved)."""
    server = EditorServer((HOST, port), BaseHTTPRequestHandler, session.limits.connections)
    server.guard = RequestGuard(server.server_address[1])
    server.RequestHandlerClass = _handler(session, server.guard)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def editor_url(server: EditorServer) -> str:
    return f"http://{HOST}:{server.server_address[1]}/"


def dataset_saver(root: Path, episode: int, confidence: dict[str, list]) -> Callable[[MaskEditor], None]:
    """``save(editor)``: the editor's masks and names into the dataset's episode, with its edits in the report
    (the proposal's confidence kept for the objects it named; a person's objects, and kept ones, 1); every
    name checked again before it is written."""
    from fcbt.demos.masking.store import write_masks

    def save(editor: MaskEditor) -> None:
        count = len(editor.frames)
        objects = {}
        for number, (name, origin) in enumerate(zip(editor.names, editor.origins, strict=True), start=1):
            present = (editor.masks == number).any(axis=(1, 2))
            known = confidence.get(origin) if origin is not None and name not in editor.kept else None
            values = known if known is not None and len(known) == count else [1.0] * count
            objects[checked_name(name)] = [v if present[i] else None for i, v in enumerate(values)]
        report = {"episode": episode, "objects": objects, "edits": list(editor.log)}
        write_masks(root, {episode: (editor.masks, tuple(editor.names))}, {episode: report})

    return save
