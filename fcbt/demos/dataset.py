"""Demonstrations as LeRobot datasets, read and written with the lerobot library (the schema:
``fcbt.demos.schema``): the demo's info, one episode's typed frames, a whole new dataset; ``demo_reader``
chooses the reader for commands that must not import lerobot."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

import numpy as np

from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    TIME,
    DemoDatasetError,
    DemoFrame,
    DemoInfo,
    demo_features,
    demo_metadata,
)
from fcbt.perception.camera import CameraModel


def read_info(root: Path, episode: int = 0) -> DemoInfo:
    """The demo's size and ``episode``'s camera model, object names and keyframes; DemoDatasetError naming
    the file and the field if it is not an fcbt demo or a field is missing or malformed (an old-layout
    dataset: naming ``fcbt demo upgrade``)."""
    from fcbt.demos.validate_info import demo_info

    return demo_info(Path(root), episode)


def load_demo_lerobot(root: str | Path, episode: int = 0) -> tuple[DemoInfo, list[DemoFrame]]:
    """The typed frames of one episode, read back with lerobot's ``LeRobotDataset`` (imports torch).

    Every file the episode needs is checked first ("file missing: PATH") and lerobot reads with the
    Hugging Face Hub switched off, so a local dataset is never looked up or downloaded.
    """
    from fcbt.demos.frame_checks import typed_frames
    from fcbt.demos.local_files import hub_offline, require_local_files

    root = Path(root)
    info = read_info(root, episode)
    require_local_files(root, episode)
    from huggingface_hub.errors import OfflineModeIsEnabled
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    try:
        with hub_offline():
            dataset = LeRobotDataset(f"fcbt/{root.name}", root=root, episodes=[episode], depth_output_unit="m")
            rows = [_lerobot_row(dataset[i], info.schema_version) for i in range(len(dataset))]
    except OfflineModeIsEnabled as error:
        raise DemoDatasetError(
            f"{root}: cannot read episode {episode}: lerobot misses a file of it and would fetch the dataset "
            "from the Hugging Face Hub (fcbt reads local datasets only)"
        ) from error
    except Exception as error:
        raise DemoDatasetError(f"{root}: cannot read episode {episode} ({type(error).__name__}: {error})") from error
    return info, typed_frames(root, info, episode, rows)


def _lerobot_row(item: dict, schema_version: int) -> tuple:
    """One item of a ``LeRobotDataset`` as the row ``typed_frames`` takes (RGB back to (H, W, C) uint8,
    the mask from LeRobot's codes / 255 back to uint8 ids (schema 2: ids / 255), depth in metres)."""
    from fcbt.demos.frame_codec import ids_of_codes

    for key in (RGB, DEPTH, MASK):
        if item.get(key) is None:
            raise ValueError(f"an image of {key} is missing")
    stored = (item[MASK].numpy()[0] * 255.0).round().astype(np.uint8)
    return (
        (item[RGB].permute(1, 2, 0).numpy() * 255.0).round().astype(np.uint8),
        item[DEPTH].numpy()[0],
        stored if schema_version == 2 else ids_of_codes(stored),
        item[STATE].numpy(),
        item[ACTION].numpy(),
        item[TIME],
        item["task"],
    )


DemoReader = Callable[[str | Path, int], tuple[DemoInfo, list[DemoFrame]]]
_reader: ContextVar[DemoReader] = ContextVar("fcbt_demo_reader", default=load_demo_lerobot)


@contextmanager
def demo_reader(reader: DemoReader) -> Iterator[None]:
    """Within the block, ``load_demo`` reads with ``reader`` (e.g. the torch-free
    ``fcbt.demos.parquet_reader.load_demo_parquet`` for commands that only validate)."""
    token = _reader.set(reader)
    try:
        yield
    finally:
        _reader.reset(token)


def current_demo_reader() -> DemoReader:
    """The reader ``load_demo`` uses here (a cache of its results should key on it)."""
    return _reader.get()


def load_demo(root: str | Path, episode: int = 0) -> tuple[DemoInfo, list[DemoFrame]]:
    """The typed frames of one episode, read with lerobot unless a ``demo_reader`` block chose another."""
    return _reader.get()(root, episode)


def write_demo(
    out: str | Path,
    camera: CameraModel,
    object_names: tuple[str, ...],
    fps: int,
    episodes: Iterable[Iterable[dict]],
    overwrite: bool = False,
    keyframes: tuple[int, ...] = (),
    sources: tuple[Path, ...] = (),
    rgb_video: bool = False,
) -> DemoInfo:
    """Write episodes of frames (dicts of RGB, depth, mask, state and action arrays plus ``"task"``) as
    a new demo dataset; the frames are ``1 / fps`` apart.

    ``keyframes`` are the source's own servo keyframes, if it chose them; ``rgb_video``: RGB as LeRobot's
    (lossy) video instead of PNG frames. An existing ``out`` is an
    error unless ``overwrite``; ``out`` may not be, contain or lie inside one of ``sources`` (what the
    episodes are read from). All or nothing: if anything fails, before or while writing (an error the
    frames raise as they are produced included), nothing is left at ``out`` and an existing dataset
    there stays as it was.
    """
    from fcbt.demos.atomic_write import staged_folder
    from fcbt.demos.dataset_writer import check_fps, checked_frame, lerobot_frame, staged_dataset

    out = Path(out)
    fps = check_fps(fps)
    metadata = demo_metadata(camera, object_names, keyframes)
    with (
        staged_folder(out, overwrite, sources) as staged,
        staged_dataset(staged, demo_features(camera, rgb_video), fps) as dataset,
    ):
        for number, frames in enumerate(episodes):
            for index, frame in enumerate(frames):
                checked = checked_frame(frame, f"{out}: episode {number}, frame {index}")
                dataset.add_frame(lerobot_frame(checked, metadata, index / fps))
            if not dataset.has_pending_frames():
                raise DemoDatasetError(f"{out}: episode {number} has no frames")
            dataset.save_episode()
    return read_info(out)
