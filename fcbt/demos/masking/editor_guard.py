"""Who the mask editor serves: requests addressed to it by name (Host 127.0.0.1 or localhost at its port, so a
rebound DNS name is refused), sent from its own page (Origin, when a browser sends one) and, for its API,
carrying the session's unguessable token that only its page holds. Each check refuses with a RequestError."""

from __future__ import annotations

import hmac
import re
import secrets
from dataclasses import dataclass, field
from email.message import Message
from http import HTTPStatus
from urllib.parse import parse_qs

from fcbt.demos.masking.edit_requests import RequestError

TOKEN_HEADER = "X-FCBT-Token"
REQUEST_LINE = re.compile(rb"(?P<method>[A-Z]{1,16}) (?P<target>[!-~]+) HTTP/1\.[01]\r?\n")
CONTENT_LENGTH = re.compile(r"[0-9]{1,12}")
LOCAL_NAMES = ("127.0.0.1", "localhost")


@dataclass(frozen=True)
class RequestGuard:
    """The checks for an editor listening on ``port``, with its session's ``token`` (a fresh one by default)."""

    port: int
    token: str = field(default_factory=lambda: secrets.token_urlsafe(32))

    @property
    def hosts(self) -> frozenset[str]:
        """The Host headers the editor answers to."""
        named = {f"{name}:{self.port}" for name in LOCAL_NAMES}
        return frozenset(named | (set(LOCAL_NAMES) if self.port == 80 else set()))

    def check_host(self, headers: Message) -> None:
        """Refuse a request whose Host is not the editor's own (another name rebound to this machine)."""
        hosts = headers.get_all("Host") or []
        host = hosts[0] if len(hosts) == 1 else None
        if host is None or host.lower() not in self.hosts:
            raise RequestError(
                HTTPStatus.MISDIRECTED_REQUEST, f"Host {str(hosts)[:80]} is not this editor's (127.0.0.1:{self.port})"
            )

    def check_origin(self, headers: Message) -> None:
        """Refuse a request a browser sent from another page's origin (or from a sandboxed one, Origin null)."""
        origin = headers.get("Origin")
        if origin is not None and origin.lower() not in {f"http://{host}" for host in self.hosts}:
            raise RequestError(HTTPStatus.FORBIDDEN, f"a request from {origin[:80]!r}, not from the editor's page")
        site = headers.get("Sec-Fetch-Site")
        if site is not None and site not in ("same-origin", "none"):
            raise RequestError(HTTPStatus.FORBIDDEN, f"a {site[:40]} request, not from the editor's page")

    def check_token(self, headers: Message, query: str = "") -> None:
        """Refuse an API request without the session's token (the header, or ``token=`` in a GET's query)."""
        given = headers.get(TOKEN_HEADER)
        if given is None:
            given = next(iter(parse_qs(query).get("token", [])), None)
        if given is None or not hmac.compare_digest(given.encode(), self.token.encode()):
            what = "no" if given is None else "a wrong"
            raise RequestError(HTTPStatus.FORBIDDEN, f"{what} {TOKEN_HEADER}: the editor's API serves only its page")


def request_line(raw: bytes, longest_target: int) -> tuple[str, str]:
    """The method and target of an HTTP/1.x request line; RequestError for any other line."""
    matched = REQUEST_LINE.fullmatch(raw)
    if matched is None:
        raise RequestError(HTTPStatus.BAD_REQUEST, f"not an HTTP/1.x request line: {raw[:60]!r}")
    target = matched["target"].decode("ascii")
    if len(target) > longest_target:
        raise RequestError(
            HTTPStatus.REQUEST_URI_TOO_LONG, f"a target of {len(target)} characters, at most {longest_target}"
        )
    return matched["method"].decode("ascii"), target


def content_length(headers: Message, most: int) -> int:
    """The body's length a POST declares: a whole number of bytes, at most ``most``; RequestError otherwise."""
    if headers.get("Transfer-Encoding") is not None:
        raise RequestError(HTTPStatus.BAD_REQUEST, "Transfer-Encoding is not read: send a Content-Length")
    declared = headers.get_all("Content-Length") or []
    if not declared:
        raise RequestError(HTTPStatus.LENGTH_REQUIRED, "a POST needs a Content-Length")
    if len(declared) > 1 or not CONTENT_LENGTH.fullmatch(declared[0].strip()):
        raise RequestError(
            HTTPStatus.BAD_REQUEST, f"Content-Length must be one whole number of bytes, got {declared[0][:40]!r}"
        )
    length = int(declared[0])
    if length > most:
        raise RequestError(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, f"Content-Length {length} is over {most} bytes")
    return length
