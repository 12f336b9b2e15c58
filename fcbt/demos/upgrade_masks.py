"""Upgrade a demo dataset of schema 2 to schema 3 in place: its masks, 8-bit grey PNGs of object ids, become
palette PNGs of the ids' codes (``fcbt.demos.frame_codec``), their statistics fcbt's one channel
(``fcbt.demos.mask_stats``), and every frame's ``fcbt.metadata`` says schema 3. Nothing else changes: the
other columns and files are copied as they are (RGB, video included, depth, states, actions, times). The
upgraded copy is built next to the dataset and renamed into place only when complete."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from fcbt.demos.frame_codec import MASK_CODE, decode_mask, mask_frame
from fcbt.demos.mask_stats import mask_stats
from fcbt.demos.schema import MASK, METADATA, SCHEMA_VERSION, DemoDatasetError

STATS_FILE = Path("meta") / "stats.json"


def _png(image) -> bytes:
    import io

    packed = io.BytesIO()
    image.save(packed, format="PNG")
    return packed.getvalue()


def _upgraded_metadata(cell: str) -> str:
    metadata = json.loads(cell)
    return json.dumps({**metadata, "fcbt_schema_version": SCHEMA_VERSION})


def _upgrade_data_file(path: Path, codes: dict[int, list[np.ndarray]]) -> None:
    """One data file's masks as codes and its metadata as schema 3; each episode's codes added to ``codes``."""
    table = pq.read_table(path)
    cells = table.column(MASK).to_pylist()
    episodes = table.column("episode_index").to_pylist()
    packed = []
    for cell, episode in zip(cells, episodes, strict=True):
        if not isinstance(cell, dict) or not isinstance(cell.get("bytes"), bytes):
            raise DemoDatasetError(f"{path}: a mask frame of episode {episode} holds no PNG bytes")
        ids = decode_mask(cell["bytes"])
        codes.setdefault(int(episode), []).append(MASK_CODE[ids])
        packed.append({"bytes": _png(mask_frame(ids)), "path": cell.get("path")})
    mask_field, metadata_field = table.schema.field(MASK), table.schema.field(METADATA)
    table = table.set_column(table.column_names.index(MASK), mask_field, pa.array(packed, mask_field.type))
    metadata = [_upgraded_metadata(cell) for cell in table.column(METADATA).to_pylist()]
    table = table.set_column(table.column_names.index(METADATA), metadata_field, pa.array(metadata, pa.string()))
    pq.write_table(table, path, compression="zstd")


def _upgrade_episode_stats(path: Path, stats: dict[int, dict[str, np.ndarray]]) -> None:
    """The mask statistics of every episode one ``meta/episodes`` file lists, replaced by ``stats``."""
    table = pq.read_table(path)
    episodes = table.column("episode_index").to_pylist()
    for name in stats[episodes[0]]:
        column = f"stats/{MASK}/{name}"
        values = [np.asarray(stats[episode][name]).tolist() for episode in episodes]
        field = table.schema.field(column)
        table = table.set_column(table.column_names.index(column), field, pa.array(values, field.type))
    pq.write_table(table, path)


def upgrade_masks(root: Path) -> None:
    """Rewrite the schema-2 dataset at ``root`` in schema 3 (see the module); DemoDatasetError naming the file
    if a mask cannot be read (the dataset stays as it was)."""
    from lerobot.datasets.compute_stats import aggregate_feature_stats

    from fcbt.demos.atomic_write import staged_folder

    with staged_folder(root, overwrite=True) as staged:
        shutil.copytree(root, staged.path)
        codes: dict[int, list[np.ndarray]] = {}
        for path in sorted((staged.path / "data").glob("*/*.parquet")):
            try:
                _upgrade_data_file(path, codes)
            except (OSError, KeyError, TypeError, ValueError, pa.ArrowException) as error:
                where = root / path.relative_to(staged.path)
                raise DemoDatasetError(f"{where}: cannot upgrade its masks ({type(error).__name__}: {error})") from None
        stats = {episode: mask_stats(np.stack(frames)) for episode, frames in codes.items()}
        for path in sorted((staged.path / "meta" / "episodes").glob("*/*.parquet")):
            _upgrade_episode_stats(path, stats)
        every = json.loads((staged.path / STATS_FILE).read_text())
        aggregated = aggregate_feature_stats([stats[episode] for episode in sorted(stats)])
        every[MASK] = {name: np.asarray(value).tolist() for name, value in aggregated.items()}
        (staged.path / STATS_FILE).write_text(json.dumps(every, indent=4))
        staged.commit()
