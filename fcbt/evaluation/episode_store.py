"""Finished evaluation episodes kept on disk, one JSON file per episode named by its key's digest.

The store only ever adds files, each written whole or not at all (a temporary sibling, flushed, then
renamed into place), so a crash, Ctrl-C or a killed process leaves every finished episode readable and
nothing half-written. Only episodes that produced a result are stored: one that failed for want of a
worker (it died, hung past its timeout or raised) is computed again by the next run. Every file read
back is checked against the schema the store writes (``fcbt.evaluation.episode_schema``): one that does
not fit is named in a warning and its episode computed again, as if it were missing.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from fcbt import __version__
from fcbt.errors import FcbtError
from fcbt.evaluation.episode_key import EpisodeKey
from fcbt.evaluation.episode_schema import StoreLimits, episode_problem, stored_problem

STORE_FORMAT = 1


class EpisodeStoreError(FcbtError):
    """The store cannot be used (a file, an unreadable episode file) or an episode not stored; the message
    names the file."""


def _warn(text: str) -> None:
    print(f"warning: {text}", file=sys.stderr)


class EpisodeStore:
    """The folder ``root`` of stored episodes (created when the first is stored); ``limits`` bound what a
    stored file may hold, ``warn(text)`` says that one is not used (default: on stderr)."""

    def __init__(
        self, root: str | Path, limits: StoreLimits = StoreLimits(), warn: Callable[[str], None] | None = None
    ) -> None:
        self.root = Path(root)
        self.limits = limits
        self.warn = warn or _warn
        if self.root.exists() and not self.root.is_dir():
            raise EpisodeStoreError(f"{self.root}: the episode store is a file, not a folder")

    def path(self, key: EpisodeKey) -> Path:
        return self.root / f"{key.digest}.json"

    def get(self, key: EpisodeKey) -> dict | None:
        """The stored episode of ``key``, or None if it was never finished or its file is not one the store
        writes (too large, not UTF-8 JSON, nested too deep, of other fields or types, another key's): such a
        file is named in a warning and its episode computed again."""
        path = self.path(key)
        try:
            with path.open("rb") as handle:
                data = handle.read(self.limits.file_bytes + 1)
        except FileNotFoundError:
            return None
        except OSError as error:
            raise EpisodeStoreError(f"{path}: cannot read a stored episode ({error.strerror or error})") from None
        stored, problem = self._read(data, key)
        if problem is not None:
            self.warn(f"{path}: not a stored episode ({problem}); computing the episode again")
            return None
        return stored["episode"]

    def _read(self, data: bytes, key: EpisodeKey) -> tuple[dict | None, str | None]:
        """The stored file's content and None, or None and what makes it not a stored episode of ``key``."""
        if len(data) > self.limits.file_bytes:
            return None, f"over {self.limits.file_bytes} bytes"
        try:
            stored = json.loads(data.decode("utf-8"))
        except UnicodeDecodeError as error:
            return None, f"not UTF-8 text, byte {error.start}"
        except json.JSONDecodeError as error:
            return None, f"not JSON: {error.msg}, line {error.lineno}"
        except RecursionError:
            return None, f"nested more than {self.limits.depth} deep"
        except ValueError as error:  # a number of too many digits
            return None, f"not JSON fcbt reads: {error}"
        problem = stored_problem(stored, key.as_dict(), STORE_FORMAT, self.limits)
        return (None, problem) if problem else (stored, None)

    def put(self, key: EpisodeKey, episode: dict) -> Path:
        """Store a finished episode (replacing one of the same key), whole or not at all; EpisodeStoreError if
        it is not an episode record of the schema (the store writes only what it reads back)."""
        problem = episode_problem(episode, self.limits)
        if problem is not None:
            raise EpisodeStoreError(
                f"{self.path(key)}: not storing an episode that does not fit the schema ({problem})"
            )
        self.root.mkdir(parents=True, exist_ok=True)
        path = self.path(key)
        stored = {
            "format": STORE_FORMAT,
            "key": key.as_dict(),
            "fcbt_version": __version__,
            "stored_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "episode": episode,
        }
        descriptor, partial = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".partial", dir=self.root)
        try:
            with os.fdopen(descriptor, "w") as handle:
                json.dump(stored, handle, indent=1)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(partial, path)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
        folder = os.open(self.root, os.O_RDONLY)
        try:
            os.fsync(folder)
        finally:
            os.close(folder)
        return path

    def __len__(self) -> int:
        return sum(1 for _ in self.root.glob("*.json")) if self.root.is_dir() else 0
