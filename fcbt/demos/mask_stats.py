"""The statistics of a demo's mask feature, as fcbt has LeRobot store them: LeRobot's own would be of the
palette PNG converted to RGB, three channels of colours; these are one channel, shape (1, 1, 1), of what
LeRobot's items give the mask (each pixel's code / 255, ``fcbt.demos.frame_codec``), computed as LeRobot
computes an image's (``get_feature_stats`` over the pixels of every frame of the episode: min, max, mean,
std and quantiles; count, the frames)."""

from __future__ import annotations

import numpy as np

from fcbt.demos.schema import MASK


def mask_stats(codes: np.ndarray) -> dict[str, np.ndarray]:
    """The statistics of an episode's stored mask codes (N, H, W)."""
    from lerobot.datasets.compute_stats import DEFAULT_QUANTILES, get_feature_stats

    stats = get_feature_stats(
        np.asarray(codes, np.uint8)[:, None], axis=(0, 2, 3), keepdims=True, quantile_list=DEFAULT_QUANTILES
    )
    return {key: value if key == "count" else np.squeeze(value / 255.0, axis=0) for key, value in stats.items()}


def keep_mask_stats(dataset) -> None:
    """Have ``dataset`` (a ``LeRobotDataset`` being written) store ``mask_stats`` for each episode it saves,
    in place of LeRobot's, from the mask frames (palette images of codes) added since the last one."""
    codes: list[np.ndarray] = []
    add_frame, clear_episode_buffer, save_episode = (
        dataset.add_frame,
        dataset.clear_episode_buffer,
        dataset.meta.save_episode,
    )

    def adding(frame: dict) -> None:
        add_frame(frame)
        codes.append(np.asarray(frame[MASK], np.uint8))

    def clearing(*args, **kwargs) -> None:
        codes.clear()
        clear_episode_buffer(*args, **kwargs)

    def saving(episode_index, episode_length, episode_tasks, episode_stats, episode_metadata) -> None:
        stats = {**episode_stats, MASK: mask_stats(np.stack(codes))}
        codes.clear()
        save_episode(episode_index, episode_length, episode_tasks, stats, episode_metadata)

    dataset.add_frame, dataset.clear_episode_buffer, dataset.meta.save_episode = adding, clearing, saving
