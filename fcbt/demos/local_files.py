"""The files a demo dataset needs on disk to be read, checked before any reader opens them, and reading
without the network: a local dataset is never looked up on (or downloaded from) the Hugging Face Hub.

lerobot treats a missing data, episodes or tasks file as "not downloaded yet" and fetches the dataset
from the Hub under its repo id; fcbt reads only local datasets, so a missing file is an error
("file missing: PATH") and lerobot runs with the Hub switched off.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from fcbt.demos.dataset import DemoDatasetError
from fcbt.demos.validate_info import DEFAULT_DATA_PATH, info_json

TASKS_FILE = Path("meta") / "tasks.parquet"
EPISODES_DIR = Path("meta") / "episodes"
EPISODE_COLUMNS = ("episode_index", "data/chunk_index", "data/file_index")


def _missing(path: Path) -> DemoDatasetError:
    return DemoDatasetError(f"file missing: {path}")


def _parquet_files(folder: Path) -> list[Path]:
    """The ``chunk-*/file-*.parquet`` files lerobot reads from ``folder``; "file missing" if there are none."""
    paths = sorted(folder.glob("*/*.parquet"))
    if not paths:
        raise _missing(folder / "chunk-000" / "file-000.parquet")
    return paths


def _read_columns(path: Path, columns: tuple[str, ...]) -> dict[str, list]:
    try:
        table = pq.read_table(path, columns=list(columns))
    except (OSError, pa.ArrowException) as error:
        raise DemoDatasetError(f"{path}: not a readable parquet file with {list(columns)} ({error})") from error
    return {name: table.column(name).to_pylist() for name in columns}


def episode_data_file(root: Path, episode: int, data_path: str) -> Path:
    """The data file ``meta/episodes`` names for ``episode``."""
    for path in _parquet_files(root / EPISODES_DIR):
        rows = _read_columns(path, EPISODE_COLUMNS)
        for index, chunk, file in zip(*rows.values(), strict=True):
            if index != episode:
                continue
            if not isinstance(chunk, int) or not isinstance(file, int) or chunk < 0 or file < 0:
                raise DemoDatasetError(f"{path}: episode {episode} has no data file index ({chunk!r}, {file!r})")
            return root / data_path.format(chunk_index=chunk, file_index=file)
    raise DemoDatasetError(f"{root}: episode {episode} is not listed in {root / EPISODES_DIR}")


def require_local_files(root: Path, episode: int) -> None:
    """DemoDatasetError ("file missing: PATH") unless every file a reader needs for ``episode`` is on disk,
    the metadata files and the episode's data file are readable parquet, and the data file holds frames
    of the episode."""
    root = Path(root)
    info = info_json(root)
    if not (root / TASKS_FILE).is_file():
        raise _missing(root / TASKS_FILE)
    _read_columns(root / TASKS_FILE, ("task",))
    data_file = episode_data_file(root, episode, info.get("data_path", DEFAULT_DATA_PATH))
    if not data_file.is_file():
        raise _missing(data_file)
    if episode not in _read_columns(data_file, ("episode_index",))["episode_index"]:
        raise DemoDatasetError(f"{root}: episode {episode} has no frames in {data_file}")


@contextmanager
def hub_offline() -> Iterator[None]:
    """Within the block, the Hugging Face libraries (huggingface_hub, datasets) make no network request:
    each one is an ``OfflineModeIsEnabled`` error."""
    import datasets.config
    import huggingface_hub.constants

    switches = [(huggingface_hub.constants, "HF_HUB_OFFLINE"), (datasets.config, "HF_HUB_OFFLINE")]
    saved = [getattr(module, name) for module, name in switches], os.environ.get("HF_HUB_OFFLINE")
    for module, name in switches:
        setattr(module, name, True)
    os.environ["HF_HUB_OFFLINE"] = "1"
    try:
        yield
    finally:
        for (module, name), value in zip(switches, saved[0], strict=True):
            setattr(module, name, value)
        if saved[1] is None:
            os.environ.pop("HF_HUB_OFFLINE", None)
        else:
            os.environ["HF_HUB_OFFLINE"] = saved[1]
