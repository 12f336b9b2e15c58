"""Write an fcbt demo dataset with lerobot into a staged folder, so that only a complete one appears.

Every frame is checked (finite state, action and depth) before lerobot sees it. Leaving the writer
normally commits the dataset; leaving it by an exception (Ctrl-C and SIGTERM included) commits
nothing. A recorder that wants each finished episode kept commits one episode at a time, each time
extending (``resume``) the dataset the last commit left.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from numbers import Integral
from pathlib import Path

import numpy as np

from fcbt.demos.atomic_write import StagedFolder
from fcbt.demos.frame_codec import compact_depth_tiff, depth_frame, mask_frame
from fcbt.demos.local_files import hub_offline
from fcbt.demos.mask_stats import keep_mask_stats
from fcbt.demos.schema import ACTION, DEPTH, MASK, METADATA, RGB, STATE, TIME, DemoDatasetError


def check_fps(fps: object) -> int:
    """``fps`` as an int; DemoDatasetError unless it is a whole number of at least 1."""
    if isinstance(fps, bool) or not isinstance(fps, Integral) or fps < 1:
        raise DemoDatasetError(f"fps must be a whole number of at least 1, got {fps!r}")
    return int(fps)


def checked_frame(frame: dict, where: str) -> dict:
    """``frame`` unchanged; DemoDatasetError naming ``where`` if its state, action or depth is not finite."""
    for key in (STATE, ACTION, DEPTH):
        values = np.asarray(frame[key])
        if not np.issubdtype(values.dtype, np.number) or not np.isfinite(values).all():
            raise DemoDatasetError(f"{where}: {key} holds NaN, infinite or non-numeric values")
    return frame


def lerobot_frame(frame: dict, metadata: str, time_s: float) -> dict:
    """A checked frame (RGB, depth (H, W), mask (H, W), state, action, task) as the frame LeRobot's
    ``add_frame`` takes, with the episode's ``metadata`` and the frame's time."""
    return {
        **frame,
        DEPTH: depth_frame(frame[DEPTH]),
        MASK: mask_frame(frame[MASK]),
        TIME: np.array([time_s], np.float32),
        METADATA: metadata,
    }


@contextmanager
def staged_dataset(
    staged: StagedFolder, features: dict, fps: int, robot_type: str | None = None, resume: bool = False
) -> Iterator[object]:
    """A lerobot dataset (``LeRobotDataset``) at ``staged.path``: new, or with ``resume`` a copy of the
    dataset at ``staged.out`` to add episodes to; the statistics it stores of the masks are fcbt's
    (``fcbt.demos.mask_stats``). Leaving the block finalises it; then, unless an
    exception left it, the dataset is compacted and committed."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    repo_id = f"fcbt/{staged.out.name}"
    if resume:
        shutil.copytree(staged.out, staged.path)
        with hub_offline():
            dataset = LeRobotDataset.resume(repo_id, root=staged.path)
    else:
        dataset = LeRobotDataset.create(
            repo_id,
            fps=check_fps(fps),
            features=features,
            root=staged.path,
            robot_type=robot_type,
            use_videos=features[RGB]["dtype"] == "video",
        )
    keep_mask_stats(dataset)
    complete = False
    try:
        yield dataset
        complete = True
    finally:
        if dataset.has_pending_frames():
            dataset.clear_episode_buffer()
        dataset.finalize()
    if complete:
        _remove_empty_folders(staged.path / "images")
        compact_data_files(staged.path)
        staged.commit()


def compact_data_files(root: str | Path) -> None:
    """Recompress the dataset's frame files losslessly: each depth frame as a deflate TIFF with the
    floating-point predictor (about a 25th of LeRobot's raw TIFF, bit-exact), the file with zstd. Each
    file is replaced atomically, so an interruption leaves the old file in place; lerobot reads either."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    for path in sorted((Path(root) / "data").glob("**/*.parquet")):
        table = pq.read_table(path)
        if DEPTH in table.column_names and pa.types.is_struct(table.schema.field(DEPTH).type):
            cells = table.column(DEPTH).to_pylist()
            packed = [{"bytes": compact_depth_tiff(cell["bytes"]), "path": cell["path"]} for cell in cells]
            index = table.column_names.index(DEPTH)
            table = table.set_column(index, table.schema.field(DEPTH), pa.array(packed, table.schema.field(DEPTH).type))
        partial = path.with_suffix(".parquet.partial")
        pq.write_table(table, partial, compression="zstd")
        partial.replace(path)


def _remove_empty_folders(folder: Path) -> None:
    """Remove ``folder`` if no file is left under it (lerobot leaves its emptied frame folders behind)."""
    if folder.is_dir() and not any(path.is_file() for path in folder.rglob("*")):
        shutil.rmtree(folder)
