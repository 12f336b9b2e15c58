"""The mask editor in a browser: a page served on this machine only (127.0.0.1), an edit API over the
``MaskEditor``, and saving into the dataset."""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from fcbt.demos.masking.editor import EditError, MaskEditor

HOST = "127.0.0.1"


class EditorSession:
    """The editor of one episode of a dataset, and how to save it (``save(editor)`` writes the dataset)."""

    def __init__(self, editor: MaskEditor, save: Callable[[MaskEditor], None], title: str) -> None:
        self.editor = editor
        self.save = save
        self.title = title
        self.lock = threading.Lock()
        self.saved_edits = 0
        self.finished = threading.Event()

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
                }
                for i, name in enumerate(editor.names, start=1)
            ],
            "holding": [
                bool(next(i for i in editor.intervals if f in i.frames).holding) for f in range(len(editor.frames))
            ],
            "edits": len(editor.log),
            "unsaved": len(editor.log) - self.saved_edits,
        }

    def edit(self, request: dict) -> str:
        editor = self.editor
        kind = request.get("edit")
        frame, x, y = int(request.get("frame", 0)), int(request.get("x", -1)), int(request.get("y", -1))
        if kind == "keep":
            return editor.keep(frame, x, y)
        if kind == "drop":
            return editor.drop(frame, x, y)
        if kind == "merge":
            return editor.merge(frame, x, y, int(request["into"]))
        if kind == "rename":
            return editor.rename(int(request["object"]), str(request["name"]))
        if kind == "add":
            object_id = editor.add_object(str(request.get("name", "")))
            return f"added {editor.names[object_id - 1]} (id {object_id}): paint its pixels"
        if kind == "paint":
            points = [(float(px), float(py)) for px, py in request["points"]]
            return editor.paint(frame, points, float(request.get("radius", 4)), int(request["object"]))
        raise EditError(f"unknown edit {kind!r}")


def _png(image: np.ndarray) -> bytes:
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("cannot encode PNG")
    return encoded.tobytes()


def _handler(session: EditorSession) -> type[BaseHTTPRequestHandler]:
    page = resources.files("fcbt.demos.masking").joinpath("editor_page.html").read_bytes()

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, format: str, *args) -> None:  # noqa: A002  (the base class's name)
            """Quiet: the command prints what matters."""

        def _send(self, body: bytes, content_type: str, status: HTTPStatus = HTTPStatus.OK) -> None:
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _json(self, value: dict, status: HTTPStatus = HTTPStatus.OK) -> None:
            self._send(json.dumps(value).encode(), "application/json", status)

        def do_GET(self) -> None:  # noqa: N802  (the base class's name)
            path = self.path.split("?")[0]
            with session.lock:
                if path == "/":
                    return self._send(page, "text/html; charset=utf-8")
                if path == "/api/state":
                    return self._json(session.state())
                for prefix, image in (("/api/rgb/", "rgb"), ("/api/mask/", "mask")):
                    if path.startswith(prefix) and path.endswith(".png"):
                        try:
                            frame = int(path[len(prefix) : -4])
                            session.editor.check_frame(frame)
                        except (ValueError, EditError) as error:
                            return self._json({"error": str(error)}, HTTPStatus.NOT_FOUND)
                        if image == "rgb":
                            return self._send(
                                _png(cv2.cvtColor(session.editor.frames[frame].rgb, cv2.COLOR_RGB2BGR)), "image/png"
                            )
                        return self._send(_png(session.editor.masks[frame]), "image/png")
            return self._json({"error": f"no page {path}"}, HTTPStatus.NOT_FOUND)

        def do_POST(self) -> None:  # noqa: N802  (the base class's name)
            length = int(self.headers.get("Content-Length", 0))
            try:
                request = json.loads(self.rfile.read(length) or b"{}")
            except json.JSONDecodeError as error:
                return self._json({"error": f"not JSON: {error}"}, HTTPStatus.BAD_REQUEST)
            with session.lock:
                try:
                    if self.path == "/api/edit":
                        message = session.edit(request)
                    elif self.path == "/api/save":
                        session.save(session.editor)
                        session.saved_edits = len(session.editor.log)
                        message = f"saved {len(session.editor.names)} objects into the dataset"
                    elif self.path == "/api/quit":
                        session.finished.set()
                        message = "the editor has stopped; close this page"
                    else:
                        return self._json({"error": f"no action {self.path}"}, HTTPStatus.NOT_FOUND)
                except (EditError, KeyError, TypeError, ValueError) as error:
                    return self._json({"error": str(error)}, HTTPStatus.BAD_REQUEST)
                return self._json({"message": message, "state": session.state()})

    return Handler


def start_editor(session: EditorSession, port: int = 0) -> ThreadingHTTPServer:
    """The editor's server, listening on 127.0.0.1 (``port`` 0: a free one) and serving in a thread."""
    server = ThreadingHTTPServer((HOST, port), _handler(session))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def editor_url(server: ThreadingHTTPServer) -> str:
    return f"http://{HOST}:{server.server_address[1]}/"


def dataset_saver(root: Path, episode: int, confidence: dict[str, list]) -> Callable[[MaskEditor], None]:
    """``save(editor)``: the editor's masks and names into the dataset's episode, with its edits in the report
    (the proposal's confidence kept for the objects it named; a person's objects, and kept ones, 1)."""
    from fcbt.demos.masking.store import write_masks

    def save(editor: MaskEditor) -> None:
        count = len(editor.frames)
        objects = {}
        for number, (name, origin) in enumerate(zip(editor.names, editor.origins, strict=True), start=1):
            present = (editor.masks == number).any(axis=(1, 2))
            known = confidence.get(origin) if origin is not None and name not in editor.kept else None
            values = known if known is not None and len(known) == count else [1.0] * count
            objects[name] = [v if present[i] else None for i, v in enumerate(values)]
        report = {"episode": episode, "objects": objects, "edits": list(editor.log)}
        write_masks(root, {episode: (editor.masks, tuple(editor.names))}, {episode: report})

    return save
