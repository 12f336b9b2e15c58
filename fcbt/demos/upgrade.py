"""Upgrade a demo dataset of an older schema to the current one (3), in place and losslessly: schema 2 by
``fcbt.demos.upgrade_masks`` (its masks), schema 1, the old layout, as follows.

Schema 1 stored depth and masks as float32 / uint8 arrays and the fcbt metadata in the depth feature's
``info``; the current schema (``fcbt.demos.dataset``) stores them as LeRobot's depth and image
features, the metadata in ``fcbt.metadata``. The upgrade rewrites every episode through the current
writer (so LeRobot computes the statistics) with the same pixels, depth values, masks, states,
actions and tasks. Schema 1 did not store the recording's clock, so ``fcbt.time_s`` becomes the
schema-1 timestamp (``frame_index / fps``). The new dataset is built next to the old one and renamed
into place only when complete: on any failure the old dataset stays as it was. A dataset already in
the current schema is left untouched.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    SCHEMA_VERSION,
    STATE,
    DemoDatasetError,
    demo_features,
    demo_metadata,
)
from fcbt.demos.validate_info import INFO_FILE, OldLayoutError, demo_info

OLD_SCHEMA_VERSION = 1


def _old_info(root: Path) -> dict:
    """The old layout's ``info.json``, checked to be schema 1 with the metadata the upgrade needs."""
    from fcbt.demos.validate_info import metadata_fields

    info = json.loads((root / INFO_FILE).read_text())
    depth_info = info["features"][DEPTH].get("info") or {}
    version = depth_info.get("fcbt_schema_version")
    if version != OLD_SCHEMA_VERSION:
        raise DemoDatasetError(f"{root / INFO_FILE}: fcbt schema version {version!r}, cannot upgrade it")
    camera, object_names, keyframes = metadata_fields(
        f"{root / INFO_FILE} ({DEPTH} info)", depth_info, int(info["total_frames"])
    )
    return {
        "camera": camera,
        "object_names": object_names,
        "keyframes": keyframes,
        "sensor": depth_info.get("sensor", ""),
        "fps": int(info["fps"]),
        "robot_type": info.get("robot_type"),
    }


def _old_rows(root: Path, path: Path, tasks: list, height: int, width: int) -> list[tuple[int, dict]]:
    """One data file of the old layout: each row's episode and frame; DemoDatasetError naming the file if it
    cannot be read (truncated, not parquet, a column missing or of another shape)."""
    from fcbt.demos.parquet_reader import column_array, column_values, decode_rgb

    try:
        table = pq.read_table(path)
        rows = np.arange(table.num_rows)
        depth = column_array(table[DEPTH], rows, (height, width))
        mask = column_array(table[MASK], rows, (height, width))
        state, action = column_array(table[STATE], rows, (8,)), column_array(table[ACTION], rows, (7,))
        episodes = column_values(table["episode_index"])
        timestamps, task_indices = column_values(table["timestamp"]), column_values(table["task_index"])
        return [
            (
                int(episodes[row]),
                {
                    RGB: decode_rgb(root, table[RGB][int(row)].as_py()),
                    DEPTH: depth[row],
                    MASK: mask[row],
                    STATE: state[row],
                    ACTION: action[row],
                    "task": tasks[task_indices[row]],
                    "time_s": float(timestamps[row]),
                },
            )
            for row in rows
        ]
    except (OSError, KeyError, IndexError, TypeError, ValueError, pa.ArrowException) as error:
        raise DemoDatasetError(f"{path}: cannot read the old layout's data ({type(error).__name__}: {error})") from None


def _old_episodes(root: Path, height: int, width: int) -> Iterator[list[dict]]:
    """Every episode's frames of the old layout, in order, as fcbt frames plus their old timestamp."""
    tasks_file = root / "meta" / "tasks.parquet"
    try:
        tasks = pq.read_table(tasks_file, columns=["task"]).column("task").to_pylist()
    except (OSError, KeyError, ValueError, pa.ArrowException) as error:
        raise DemoDatasetError(f"{tasks_file}: cannot read the old layout's tasks ({error})") from None
    episode, frames = None, []
    for path in sorted((root / "data").glob("*/*.parquet")):
        for row_episode, frame in _old_rows(root, path, tasks, height, width):
            if episode is not None and row_episode != episode:
                yield frames
                frames = []
            episode = row_episode
            frames.append(frame)
    if frames:
        yield frames


def upgrade_demo(root: str | Path) -> bool:
    """Upgrade the dataset at ``root`` to the current schema in place; False if it already is (nothing
    is touched). DemoDatasetError if it is not an fcbt demo or cannot be upgraded (it stays as it was)."""
    from fcbt.demos.upgrade_masks import upgrade_masks

    root = Path(root)
    try:
        info = demo_info(root)
    except OldLayoutError:
        _upgrade_old_layout(root)
        return True
    if all(demo_info(root, episode).schema_version == SCHEMA_VERSION for episode in range(info.n_episodes)):
        return False
    upgrade_masks(root)
    demo_info(root)
    return True


def _upgrade_old_layout(root: Path) -> None:
    """Schema 1 to the current schema, through the current writer (see the module)."""
    from fcbt.demos.atomic_write import staged_folder
    from fcbt.demos.dataset_writer import checked_frame, lerobot_frame, staged_dataset

    try:
        old = _old_info(root)
    except (OSError, KeyError, TypeError, ValueError) as error:
        raise DemoDatasetError(f"{root}: cannot read the old layout ({type(error).__name__}: {error})") from error
    camera = old["camera"]
    metadata = demo_metadata(camera, old["object_names"], old["keyframes"], old["sensor"])
    with (
        staged_folder(root, overwrite=True) as staged,
        staged_dataset(staged, demo_features(camera), old["fps"], old["robot_type"]) as dataset,
    ):
        for number, frames in enumerate(_old_episodes(root, camera.height, camera.width)):
            for index, frame in enumerate(frames):
                time_s = frame.pop("time_s")
                checked = checked_frame(frame, f"{root}: episode {number}, frame {index}")
                dataset.add_frame(lerobot_frame(checked, metadata, time_s))
            dataset.save_episode()
    demo_info(root)
