"""Loaded first by every child of the bad-input corpus: any attempt to reach the network (a name lookup or
a connection other than a local socket file) is refused and recorded in the file FCBT_CORPUS_NET_LOG."""

import os
import socket

_LOG = os.environ.get("FCBT_CORPUS_NET_LOG")
_connect = socket.socket.connect
_connect_ex = socket.socket.connect_ex


def _record(what: str) -> None:
    if _LOG:
        with open(_LOG, "a", encoding="utf-8") as log:
            log.write(what + "\n")


def _refuse(what: str):
    _record(what)
    raise OSError(f"the bad-input corpus allows no network access ({what})")


def _getaddrinfo(host, port, *args, **kwargs):
    _refuse(f"getaddrinfo {host!r} {port!r}")


def _create_connection(address, *args, **kwargs):
    _refuse(f"create_connection {address!r}")


def _guarded(original):
    def connect(self, address):
        if self.family == getattr(socket, "AF_UNIX", None):
            return original(self, address)
        _refuse(f"connect {address!r}")

    return connect


socket.getaddrinfo = _getaddrinfo
socket.create_connection = _create_connection
socket.socket.connect = _guarded(_connect)
socket.socket.connect_ex = _guarded(_connect_ex)
