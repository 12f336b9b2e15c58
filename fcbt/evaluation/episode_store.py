"""Finished evaluation episodes kept on disk, one JSON file per episode named by its key's digest.

The store only ever adds files, each written whole or not at all (a temporary sibling, flushed, then
renamed into place), so a crash, Ctrl-C or a killed process leaves every finished episode readable and
nothing half-written. Only episodes that produced a result are stored: one that failed for want of a
worker (it died, hung past its timeout or raised) is computed again by the next run.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from fcbt import __version__
from fcbt.errors import FcbtError
from fcbt.evaluation.episode_key import EpisodeKey

STORE_FORMAT = 1


class EpisodeStoreError(FcbtError):
    """A stored episode cannot be used (unreadable, not one, or of another key); the message names the file."""


class EpisodeStore:
    """The folder ``root`` of stored episodes (created when the first is stored)."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise EpisodeStoreError(f"{self.root}: the episode store is a file, not a folder")

    def path(self, key: EpisodeKey) -> Path:
        return self.root / f"{key.digest}.json"

    def get(self, key: EpisodeKey) -> dict | None:
        """The stored episode of ``key``, or None if it was never finished."""
        path = self.path(key)
        try:
            text = path.read_text()
        except FileNotFoundError:
            return None
        except OSError as error:
            raise EpisodeStoreError(f"{path}: cannot read a stored episode ({error.strerror or error})") from None
        try:
            stored = json.loads(text)
        except json.JSONDecodeError as error:
            raise EpisodeStoreError(
                f"{path}: a stored episode that is not JSON ({error.msg}, line {error.lineno}); delete it to compute "
                "the episode again"
            ) from None
        usable = isinstance(stored, dict) and isinstance(stored.get("episode"), dict)
        if not usable or stored.get("key") != key.as_dict():
            raise EpisodeStoreError(f"{path}: not the stored episode of its key; delete it to compute it again")
        return stored["episode"]

    def put(self, key: EpisodeKey, episode: dict) -> Path:
        """Store a finished episode (replacing one of the same key), whole or not at all."""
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
