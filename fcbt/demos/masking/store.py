"""Write proposed masks into a demo dataset in place, with the object names and a report of the confidence
per object and frame (``meta/fcbt_masks.json``); all or nothing, like every dataset fcbt writes."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fcbt.demos.dataset import load_demo, read_info
from fcbt.demos.masking.editor import EditError, checked_name
from fcbt.demos.masking.propose import MaskConfig, MaskProposal, propose_masks
from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoDatasetError,
    demo_features,
    demo_metadata,
    state_vector,
)

REPORT_FILE = "meta/fcbt_masks.json"


class DemoHasMasksError(DemoDatasetError):
    """The dataset already has masks, and replacing them was not asked for."""


@dataclass(frozen=True)
class EpisodeMasks:
    """One episode's proposal and the names its objects get."""

    episode: int
    proposal: MaskProposal
    object_names: tuple[str, ...]


def _names(proposal: MaskProposal, names: tuple[str, ...], episode: int, root: Path) -> tuple[str, ...]:
    if not names:
        return proposal.object_names
    if len(names) != len(proposal.object_names):
        raise DemoDatasetError(
            f"{root}: episode {episode} has {len(proposal.object_names)} proposed objects, {len(names)} names given"
        )
    return names


def _check_names(names: tuple[str, ...], root: Path) -> None:
    """DemoDatasetError naming ``--names`` if the names repeat, are empty, too long or hold control characters."""
    if len(set(names)) != len(names):
        raise DemoDatasetError(f"{root}: --names: object names must be distinct, got {list(names)[:10]}")
    for name in names:
        try:
            checked_name(name)
        except EditError as error:
            raise DemoDatasetError(f"{root}: --names: {error}") from None


def proposed(root: str | Path, episode: int, info, frames, config: MaskConfig = MaskConfig()) -> MaskProposal:
    """The masks proposed for one episode of the dataset at ``root``; DemoDatasetError naming the dataset and
    episode when none can be (no table found: too few pixels with depth)."""
    from fcbt.perception.support_plane import NoSupportPlaneError

    try:
        return propose_masks(info, frames, config)
    except NoSupportPlaneError as error:
        raise DemoDatasetError(
            f"{root}: episode {episode}: {error} (masks are proposed from the demo's depth; does it have any?)"
        ) from None


def mask_demo(
    root: str | Path, names: tuple[str, ...] = (), replace: bool = False, config: MaskConfig = MaskConfig()
) -> list[EpisodeMasks]:
    """Propose masks for every episode of the dataset at ``root`` and write them in; ``names`` (in proposal
    order, the same for every episode) replace ``object_1``, ``object_2``, ... A dataset whose masks are not
    all empty is refused unless ``replace``. On any failure the dataset stays as it was."""
    root = Path(root)
    _check_names(names, root)
    info = read_info(root)
    episodes = []
    for episode in range(info.n_episodes):
        episode_info, frames = load_demo(root, episode)
        if not replace and any(frame.mask.any() for frame in frames):
            raise DemoHasMasksError(
                f"{root}: episode {episode} has masks already (objects {list(episode_info.object_names)}); "
                "--replace proposes new ones in their place"
            )
        proposal = proposed(root, episode, episode_info, frames, config)
        episodes.append(EpisodeMasks(episode, proposal, _names(proposal, names, episode, root)))
    write_masks(
        root,
        {masked.episode: (masked.proposal.masks, masked.object_names) for masked in episodes},
        {masked.episode: proposal_report(masked) for masked in episodes},
    )
    return episodes


def write_masks(
    root: str | Path, masks: dict[int, tuple[np.ndarray, tuple[str, ...]]], reports: dict[int, dict]
) -> None:
    """Rewrite the dataset at ``root`` with new (masks, object names) for the episodes in ``masks`` (every other
    episode as it is) and their ``reports`` in ``REPORT_FILE`` (other episodes' entries kept); all or nothing."""
    from fcbt.demos.atomic_write import staged_folder
    from fcbt.demos.dataset_writer import checked_frame, lerobot_frame, staged_dataset

    root = Path(root)
    info = read_info(root)
    raw_info = json.loads((root / "meta" / "info.json").read_text())
    episodes = [load_demo(root, episode) for episode in range(info.n_episodes)]
    kept = read_report(root)
    entries = {entry["episode"]: entry for entry in kept.get("episodes", [])} | reports
    rgb_video = raw_info["features"][RGB]["dtype"] == "video"
    with (
        staged_folder(root, overwrite=True) as staged,
        staged_dataset(staged, demo_features(info.camera, rgb_video), info.fps, raw_info.get("robot_type")) as dataset,
    ):
        for number, (episode_info, frames) in enumerate(episodes):
            new_masks, names = masks.get(number, (np.stack([f.mask for f in frames]), episode_info.object_names))
            metadata = demo_metadata(episode_info.camera, names, episode_info.keyframes, episode_info.sensor)
            for index, (frame, mask) in enumerate(zip(frames, new_masks, strict=True)):
                row = {
                    RGB: frame.rgb,
                    DEPTH: frame.depth,
                    MASK: mask,
                    STATE: state_vector(frame.T_base_tcp, frame.gripper_width_m),
                    ACTION: frame.action.astype(np.float32),
                    "task": frame.task,
                }
                checked = checked_frame(row, f"{root}: episode {number}, frame {index}")
                dataset.add_frame(lerobot_frame(checked, metadata, frame.timestamp_s))
            dataset.save_episode()
        report = {"made_by": "fcbt demo mask", "episodes": [entries[k] for k in sorted(entries)]}
        (staged.path / REPORT_FILE).write_text(json.dumps(report, indent=1))


def read_report(root: str | Path) -> dict:
    """The dataset's mask report (empty if it has none)."""
    path = Path(root) / REPORT_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def proposal_report(masked: EpisodeMasks) -> dict:
    """How an episode's masks were proposed and, per object, its confidence in each frame (null: not in it)."""
    proposal = masked.proposal
    return {
        "episode": masked.episode,
        "support_plane_noise_mm": round(proposal.plane.noise_m * 1000, 3),
        "gripper_intervals": [[i.start, i.stop, i.holding] for i in proposal.intervals],
        "objects": {
            name: [None if np.isnan(c) else round(float(c), 3) for c in proposal.confidence[:, number]]
            for number, name in enumerate(masked.object_names)
        },
        "edits": [],
    }
