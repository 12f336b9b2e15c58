"""Open a run's Rerun recording in the Rerun viewer (the binary that rerun-sdk ships)."""

from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

from fcbt.errors import FcbtError

RRD_NAME = "run.rrd"


class ViewerError(FcbtError, ValueError):
    """There is no recording to view, or no Rerun viewer to view it with; the message says which."""


def recording_of(path: Path) -> Path:
    """The recording a run folder holds (``run.rrd`` in it), or ``path`` itself if it is an ``.rrd`` file."""
    path = Path(path)
    rrd = path / RRD_NAME if path.is_dir() else path
    if not rrd.is_file():
        where = f"{path} holds no {RRD_NAME}" if path.is_dir() else f"{path} does not exist"
        raise ViewerError(f"{where} (write one with 'fcbt run --sim TREE --out DIR')")
    if rrd.suffix != ".rrd":
        raise ViewerError(f"{rrd} is not a Rerun recording (.rrd)")
    return rrd


def viewer_binary() -> Path:
    """The Rerun viewer that rerun-sdk installs."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or spec.origin is None:
        raise ViewerError("no Rerun viewer: rerun-sdk is not installed (see requirements.lock)")
    binary = Path(spec.origin).parent / "rerun"
    if not binary.is_file():
        raise ViewerError(f"no Rerun viewer: rerun-sdk is installed without its viewer ({binary} is missing)")
    return binary


def viewer_command(path: Path) -> list[str]:
    """The command that opens the recording of ``path`` (a run folder or an .rrd file) in the viewer."""
    rrd = recording_of(path)
    return [str(viewer_binary()), str(rrd.absolute())]  # never read as an option, wherever it is pasted


def open_viewer(command: list[str]) -> int:
    """Run the viewer until it is closed; its exit status."""
    return subprocess.call(command)
