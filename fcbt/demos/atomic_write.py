"""Write a folder atomically: build it in a temporary sibling and rename it into place only when complete.

A failure (any exception, Ctrl-C included) before the commit leaves nothing at the output and an
existing folder there untouched; the parent folders created for it are removed again. The commit
flushes the new folder to disk before renaming it, so a crash after it keeps a complete folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from fcbt.errors import FcbtError

MARKER = "meta/info.json"


class OutputPathError(FcbtError, FileExistsError):
    """The output path cannot take the new folder (it exists, is a file, or overlaps a source); the
    message names the path and the problem."""


def _overlaps(out: Path, source: Path) -> str:
    """How ``out`` overlaps ``source`` ("" if it does not), both resolved."""
    if out == source:
        return "is"
    if source in out.parents:
        return "is inside"
    if out in source.parents:
        return "contains"
    return ""


def check_output_path(out: Path, overwrite: bool, sources: Iterable[Path] = ()) -> None:
    """OutputPathError unless a new dataset may be written at ``out``: not a file, not under a file, not
    overlapping any of ``sources``, and absent unless ``overwrite`` (then a dataset or an empty folder)."""
    resolved = out.resolve()
    for source in sources:
        relation = _overlaps(resolved, Path(source).resolve())
        if relation:
            raise OutputPathError(f"{out}: the output {relation} the source {source}; choose another --out")
    blocking = next((p for p in (resolved, *resolved.parents) if p.exists() and not p.is_dir()), None)
    if blocking is not None:
        raise OutputPathError(f"{out}: {blocking} is a file, not a folder; choose another --out")
    if not resolved.exists():
        return
    if not overwrite:
        raise OutputPathError(f"{out} exists; pass overwrite=True (--overwrite) to replace it")
    if not (resolved / MARKER).is_file() and any(resolved.iterdir()):
        raise OutputPathError(f"{out}: a folder that is not a dataset (no {MARKER}); refusing to replace it")


def _sync_tree(root: Path) -> None:
    """Flush every file and folder under ``root`` (and ``root`` itself) to disk."""
    for folder, _, names in os.walk(root):
        for name in names:
            with open(os.path.join(folder, name), "rb") as handle:
                os.fsync(handle.fileno())
        _sync_folder(Path(folder))


def _sync_folder(folder: Path) -> None:
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


class StagedFolder:
    """A folder being built at ``path`` (which does not exist yet) that ``commit`` renames to ``out``."""

    def __init__(self, out: Path, scratch: Path) -> None:
        self.out = out
        self.path = scratch / out.name
        self._scratch = scratch
        self.committed = False

    def commit(self) -> None:
        """Put the finished folder in place of ``out``; an existing ``out`` is removed only after."""
        _sync_tree(self.path)
        replaced = self._scratch / ".replaced"
        if self.out.exists():
            self.out.rename(replaced)
        try:
            self.path.rename(self.out)
        except BaseException:
            if replaced.exists():
                replaced.rename(self.out)
            raise
        _sync_folder(self.out.parent)
        self.committed = True

    def discard(self) -> None:
        """Remove the staging folder (and, after a commit, the folder it replaced)."""
        shutil.rmtree(self._scratch, ignore_errors=True)


@contextmanager
def staged_folder(out: str | Path, overwrite: bool = False, sources: Iterable[Path] = ()) -> Iterator[StagedFolder]:
    """A ``StagedFolder`` for ``out`` after ``check_output_path``; leaving the block removes what was not
    committed (the staging folder, parents created for it) and the folder a commit replaced."""
    out = Path(out)
    check_output_path(out, overwrite, tuple(sources))
    created = [p for p in (out.parent, *out.parent.parents) if not p.exists()]
    out.parent.mkdir(parents=True, exist_ok=True)
    staged = StagedFolder(out, Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent)))
    try:
        yield staged
    finally:
        staged.discard()
        if not staged.committed:
            for folder in created:
                if folder.is_dir() and not any(folder.iterdir()):
                    folder.rmdir()
