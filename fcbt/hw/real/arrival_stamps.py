"""Receiving from a socket with the time the bytes arrived, taken by the kernel.

A driver that stamps a record with ``time.time()`` after ``recv`` returns stamps it late by however long
its reading thread waited for the interpreter and the CPU (on a busy servo loop, milliseconds). Linux
stamps every packet as it arrives (``SO_TIMESTAMPNS``) and hands that time to ``recvmsg``; where the
platform has no such stamps, or a read brings none (the kernel turns stamping on a moment after the first
socket asks, so the first packets may come unstamped), the time after ``recv`` returns stands in. The stamp
of a read belongs to the last packet it took, on ``time.time``'s clock.
"""

from __future__ import annotations

import platform
import socket
import struct
import sys
import time
from typing import NamedTuple

GENERIC_LINUX = sys.platform.startswith("linux") and platform.machine() in ("x86_64", "aarch64", "i686", "armv7l")
"""Linux on an architecture whose socket option numbers are the generic ones (others number them apart)."""
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35 if GENERIC_LINUX else None)
TIMESPEC = struct.Struct("@ll")  # struct timespec as the kernel hands it: seconds, nanoseconds (C longs)


def enable(connection: socket.socket) -> bool:
    """Ask the kernel to stamp what ``connection`` receives; whether it will."""
    if SO_TIMESTAMPNS is None:
        return False
    try:
        connection.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    except OSError:
        return False
    return True


class Arrival(NamedTuple):
    """What one read brought and when it arrived (``time.time``'s clock); ``by_kernel``: the kernel's stamp,
    not the time the read returned."""

    data: bytes
    time_s: float
    by_kernel: bool


def receive(connection: socket.socket, size: int, stamped: bool) -> Arrival:
    """Up to ``size`` bytes and the time they arrived: the kernel's stamp where ``stamped`` (``enable`` said
    yes) and the read brought one, else the time the read returned."""
    if not stamped:
        data = connection.recv(size)
        return Arrival(data, time.time(), by_kernel=False)
    data, ancillary, _, _ = connection.recvmsg(size, socket.CMSG_SPACE(TIMESPEC.size))
    returned_s = time.time()
    for level, kind, payload in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= TIMESPEC.size:
            seconds, nanoseconds = TIMESPEC.unpack_from(payload)
            return Arrival(data, seconds + nanoseconds * 1e-9, by_kernel=True)
    return Arrival(data, returned_s, by_kernel=False)
