"""Look at a demo dataset: a text summary (read without lerobot, so it starts fast) and a contact sheet
of its keyframes (read back with lerobot)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from fcbt.demos.dataset import DemoInfo, load_demo, read_info
from fcbt.demos.keyframes import keyframes, segments
from fcbt.demos.parquet_reader import load_demo_parquet


def _state(command: float) -> str:
    return "closed" if command > 0 else "open" if command < 0 else "held"


def describe(root: Path, episode: int = 0) -> str:
    """Episodes, frames, fps, features, camera, objects and the episode's segments, as text."""
    import json

    info: DemoInfo = read_info(root)
    features = json.loads((Path(root) / "meta" / "info.json").read_text())["features"]
    _, frames = load_demo_parquet(root, episode)
    camera = info.camera
    lines = [
        f"dataset {root}: {info.n_episodes} episodes, {info.n_frames} frames at {info.fps} fps",
        f"  sensor: {info.sensor or 'not recorded'}",
        f"task: {frames[0].task!r}; objects (mask ids 1..): {list(info.object_names)}",
        f"camera: {camera.width}x{camera.height}, fx {camera.fx:.2f} fy {camera.fy:.2f} cx {camera.cx:.2f} "
        f"cy {camera.cy:.2f}; T_tcp_cam translation {np.round(camera.T_tcp_cam[:3, 3], 4).tolist()} m",
        "features:",
        *(f"  {name}: {spec['dtype']} {list(spec['shape'])}" for name, spec in features.items()),
        f"episode {episode}: {len(frames)} frames, segments at gripper changes:",
        *(
            f"  frames {s.start}..{s.stop - 1}: gripper {'closed' if s.gripper > 0 else 'open'}"
            for s in segments(frames)
        ),
        f"  keyframes: {keyframes(frames)}",
    ]
    return "\n".join(lines)


def contact_sheet(root: Path, out: Path, episode: int = 0, max_frames: int = 12, columns: int = 4) -> Path:
    """A PNG of the episode's keyframes: RGB with the object mask overlaid, and the depth colourised."""
    _, frames = load_demo(root, episode)
    picks = keyframes(frames)
    if len(picks) > max_frames:
        picks = [picks[i] for i in np.linspace(0, len(picks) - 1, max_frames).round().astype(int)]
    tiles = []
    valid_depths = np.concatenate([f.depth[f.depth > 0] for f in frames]) if frames else np.array([1.0])
    near, far = np.percentile(valid_depths, [1, 99]) if valid_depths.size else (0.0, 1.0)
    for index in picks:
        frame = frames[index]
        overlay = frame.rgb.copy()
        colours = np.array([[0, 0, 0], [255, 60, 60], [60, 255, 60], [60, 60, 255], [255, 255, 60]], np.uint8)
        tinted = colours[np.minimum(frame.mask, len(colours) - 1)]
        on_object = frame.mask > 0
        overlay[on_object] = (0.5 * overlay[on_object] + 0.5 * tinted[on_object]).astype(np.uint8)
        scaled = np.clip((frame.depth - near) / max(far - near, 1e-6), 0, 1)
        depth = cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
        depth[frame.depth <= 0] = 0
        tile = np.hstack([cv2.cvtColor(overlay, cv2.COLOR_RGB2BGR), depth])
        label = f"#{index} gripper {_state(frame.gripper_command)}"
        cv2.putText(tile, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    while len(tiles) % columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i : i + columns]) for i in range(0, len(tiles), columns)]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), np.vstack(rows))
    return out
