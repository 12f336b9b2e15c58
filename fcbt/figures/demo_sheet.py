"""The contact sheet of a demo episode (``fcbt demo show``), drawn with matplotlib: each keyframe's RGB
with every object's mask outlined in a colour that stands out from the object, beside its depth, with
one depth colour bar in metres for the whole sheet."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from fcbt.demos.dataset import load_demo
from fcbt.demos.inspection import check_sheet_path, sheet_keyframes, write_sheet
from fcbt.demos.schema import DemoFrame

OUTLINE_COLOURS = {"cyan": (0, 255, 255), "magenta": (255, 0, 255), "yellow": (255, 255, 0), "white": (255, 255, 255)}
DEPTH_COLOURMAP = "turbo"


def object_colours(frames: list[DemoFrame], n_objects: int) -> dict[int, tuple[int, int, int]]:
    """One outline colour per object id seen in ``frames``, the same in every frame: the one of
    ``OUTLINE_COLOURS`` farthest from the object's mean colour over all of them, each object taking one no
    other has taken while there are colours left (in id order)."""
    colours: dict[int, tuple[int, int, int]] = {}
    for object_id in range(1, n_objects + 1):
        pixels = [frame.rgb[frame.mask == object_id] for frame in frames]
        pixels = np.concatenate([p.reshape(-1, 3) for p in pixels]) if pixels else np.zeros((0, 3))
        if not len(pixels):
            continue
        mean = pixels.mean(axis=0)
        free = [c for c in OUTLINE_COLOURS.values() if c not in colours.values()] or list(OUTLINE_COLOURS.values())
        colours[object_id] = max(free, key=lambda colour: float(np.linalg.norm(np.subtract(colour, mean))))
    return colours


def outlined_objects(frame: DemoFrame, colours: dict[int, tuple[int, int, int]]) -> np.ndarray:
    """The frame's RGB with each object's outline drawn over a dark halo, in its colour of ``colours``."""
    image = np.ascontiguousarray(frame.rgb).copy()
    for object_id, colour in colours.items():
        mask = frame.mask == object_id
        if not mask.any():
            continue
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        thickness = max(2, round(image.shape[1] / 160))
        cv2.drawContours(image, contours, -1, (0, 0, 0), thickness + 2)
        cv2.drawContours(image, contours, -1, colour, thickness)
    return image


def _state(command: float) -> str:
    return "closed" if command > 0 else "open" if command < 0 else "held"


def _depth_range(frames: list[DemoFrame]) -> tuple[float, float]:
    """The 1st and 99th percentile of the valid depth over the episode (metres)."""
    valid = np.concatenate([f.depth[f.depth > 0] for f in frames]) if frames else np.array([])
    if not valid.size:
        return 0.0, 1.0
    near, far = np.percentile(valid, [1, 99])
    return float(near), float(max(far, near + 1e-3))


def demo_sheet(root: Path, out: Path, episode: int = 0, max_frames: int = 12, columns: int = 4) -> Path:
    """A PNG of the episode's keyframes (``sheet_keyframes``): RGB with outlined masks beside depth, a
    depth colour bar and a key of the outlines; SheetOutputError if ``out`` is not a PNG path that can be
    written (checked before the demo is read)."""
    from matplotlib import patheffects
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    out = Path(out)
    check_sheet_path(out)
    info, frames = load_demo(root, episode)
    picks = sheet_keyframes(info, frames, max_frames)
    near, far = _depth_range(frames)
    columns = min(columns, len(picks))
    rows = -(-len(picks) // columns)
    aspect = info.camera.height / info.camera.width
    figure = Figure(
        figsize=(2 * columns * 2.4 + 0.8, rows * (2.4 * aspect + 0.45) + 0.7),
        dpi=max(80, min(200, info.camera.width / 2.4)),  # a tile about the frames' own size
        layout="constrained",
    )
    axes = figure.subplots(rows, 2 * columns, squeeze=False)
    figure.suptitle(f"{Path(root).name}, episode {episode}: keyframes {picks}", fontsize=10)
    colours = object_colours([frames[index] for index in picks], len(info.object_names))
    depth_image = None
    for slot, index in enumerate(picks):
        frame = frames[index]
        rgb_axes, depth_axes = (
            axes[slot // columns, 2 * (slot % columns)],
            axes[slot // columns, 2 * (slot % columns) + 1],
        )
        rgb_axes.imshow(outlined_objects(frame, colours))
        rgb_axes.set_title(f"#{index} gripper {_state(frame.gripper_command)}", fontsize=8)
        depth = np.ma.masked_where(frame.depth <= 0, frame.depth)
        depth_image = depth_axes.imshow(depth, cmap=DEPTH_COLOURMAP, vmin=near, vmax=far)
        depth_axes.set_facecolor("black")
        depth_axes.set_title(f"#{index} depth", fontsize=8)
    for row in axes:
        for cell in row:
            cell.set_xticks([])
            cell.set_yticks([])
            if not cell.images:
                cell.set_axis_off()
    if depth_image is not None:
        bar = figure.colorbar(depth_image, ax=axes, location="right", shrink=0.9, pad=0.01)
        bar.set_label("depth (m); black: no depth")
    if colours:
        halo = [patheffects.Stroke(linewidth=6, foreground="black"), patheffects.Normal()]  # as on the images
        handles = [
            Line2D(
                [], [], color=np.divide(colour, 255), lw=3, label=info.object_names[object_id - 1], path_effects=halo
            )
            for object_id, colour in colours.items()
        ]
        figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8, title="mask outline")
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    write_sheet(out, cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGR))
    return out
