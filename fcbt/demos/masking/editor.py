"""Corrections a person makes to one episode's masks: keep, drop or merge an object, paint or erase pixels
(carried to the other frames of the same gripper interval through the depth and the TCP poses), rename,
add an object. Every edit is logged and can be undone and redone; ``fcbt.demos.masking.editor_server`` serves
it in a browser."""

from __future__ import annotations

import functools
import unicodedata
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from fcbt.demos.masking.phases import gripper_intervals
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.perception import se3

NAME_CHARS = 64  # the longest object name an edit gives
UNDO_STEPS = 100  # the edits that can be undone, the oldest forgotten first


class EditError(ValueError):
    """An edit that cannot be made (no object there, an unknown id, a taken or malformed name)."""


def checked_name(name: str) -> str:
    """``name`` without surrounding blanks; EditError if it is empty, over ``NAME_CHARS`` or holds a control
    character (a line break, a NUL)."""
    name = name.strip()
    if not name or len(name) > NAME_CHARS:
        raise EditError(f"an object name has 1..{NAME_CHARS} characters, got {len(name)}")
    if any(unicodedata.category(c).startswith("C") for c in name):
        raise EditError(f"an object name holds no control characters, got {name!r}")
    return name


def brush(shape: tuple[int, int], points_px: list[tuple[float, float]], radius_px: float) -> np.ndarray:
    """The pixels of an image of ``shape`` within ``radius_px`` of any of the points (work per point bounded by
    the brush's area, not the image's)."""
    height, width = shape
    brushed = np.zeros((height, width), bool)
    reach = int(np.ceil(radius_px))
    for x, y in dict.fromkeys(points_px):
        left, right = max(0, int(np.floor(x)) - reach), min(width, int(np.ceil(x)) + reach + 1)
        top, bottom = max(0, int(np.floor(y)) - reach), min(height, int(np.ceil(y)) + reach + 1)
        if left >= right or top >= bottom:
            continue
        v, u = np.mgrid[top:bottom, left:right]
        brushed[top:bottom, left:right] |= (u - x) ** 2 + (v - y) ** 2 <= radius_px**2
    return brushed


@dataclass(frozen=True)
class EditorConfig:
    """Painted pixels with depth carry to the other frames of their gripper interval where those frames see a
    point within ``carry_radius_m`` of a painted one: in the TCP frame for points within ``held_radius_m`` of
    the TCP while the gripper is closed (what it holds moves with it), in the base frame otherwise."""

    carry_radius_m: float = 0.004
    held_radius_m: float = 0.05


@dataclass(frozen=True)
class _Labels:
    """What an edit may change besides the masks: the names, where each came from, the kept ones, the log."""

    names: tuple[str, ...]
    origins: tuple[str | None, ...]
    kept: frozenset[str]
    log: tuple[dict, ...]


@dataclass(frozen=True)
class _Step:
    """One edit, to undo or redo: the frames whose masks it changed, those masks before and after it, and the
    labels before and after it."""

    frames: np.ndarray
    masks_before: np.ndarray
    masks_after: np.ndarray
    before: _Labels
    after: _Labels


def _undoable(edit):
    """Makes an edit of ``MaskEditor`` one step that ``undo`` takes back (an edit that fails changes nothing)."""

    @functools.wraps(edit)
    def recorded(self: MaskEditor, *args, **kwargs):
        masks, labels = self.masks.copy(), self._labels()
        result = edit(self, *args, **kwargs)
        frames = np.flatnonzero((masks != self.masks).any(axis=(1, 2)))
        self._done.append(_Step(frames, masks[frames], self.masks[frames].copy(), labels, self._labels()))
        del self._done[:-UNDO_STEPS]
        self._undone.clear()
        self.version += 1
        return result

    return recorded


@dataclass
class MaskEditor:
    """One episode's frames, its masks (N, H, W object ids) and object names, and the edits made so far;
    ``version`` counts every change (an edit, an undo, a redo)."""

    info: DemoInfo
    frames: list[DemoFrame]
    masks: np.ndarray
    names: list[str]
    config: EditorConfig = field(default_factory=EditorConfig)
    log: list[dict] = field(default_factory=list)
    kept: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.masks = np.array(self.masks, np.uint8)
        self.origins: list[str | None] = list(self.names)  # each object's name as proposed (None: added here)
        self.intervals = gripper_intervals(np.array([frame.gripper_command for frame in self.frames]))
        self.version = 0
        self._done: list[_Step] = []
        self._undone: list[_Step] = []

    def _labels(self) -> _Labels:
        return _Labels(tuple(self.names), tuple(self.origins), frozenset(self.kept), tuple(self.log))

    def _restore(self, frames: np.ndarray, masks: np.ndarray, labels: _Labels) -> None:
        self.masks[frames] = masks
        self.names, self.origins = list(labels.names), list(labels.origins)
        self.kept, self.log = set(labels.kept), list(labels.log)
        self.version += 1

    def undo(self) -> str:
        """Take back the last edit (its masks, names and log line); EditError if there is none."""
        if not self._done:
            raise EditError("nothing to undo")
        step = self._done.pop()
        self._restore(step.frames, step.masks_before, step.before)
        self._undone.append(step)
        return f"undid {step.after.log[-1]['edit']} ({len(step.frames)} frames changed back)"

    def redo(self) -> str:
        """Make the last undone edit again; EditError if there is none (or an edit came since)."""
        if not self._undone:
            raise EditError("nothing to redo")
        step = self._undone.pop()
        self._restore(step.frames, step.masks_after, step.after)
        self._done.append(step)
        return f"redid {step.after.log[-1]['edit']} ({len(step.frames)} frames changed again)"

    @property
    def can_undo(self) -> bool:
        return bool(self._done)

    @property
    def can_redo(self) -> bool:
        return bool(self._undone)

    def object_at(self, frame: int, x: int, y: int) -> int:
        """The object id at a pixel; EditError if there is none or the pixel is outside the image."""
        self.check_frame(frame)
        height, width = self.masks.shape[1:]
        if not (0 <= x < width and 0 <= y < height):
            raise EditError(f"pixel ({x}, {y}) is outside the {width}x{height} image")
        object_id = int(self.masks[frame, y, x])
        if object_id == 0:
            raise EditError(f"no object at ({x}, {y}) in frame {frame}")
        return object_id

    @_undoable
    def keep(self, frame: int, x: int, y: int) -> str:
        name = self.names[self.object_at(frame, x, y) - 1]
        self.kept.add(name)
        return self._logged({"edit": "keep", "object": name}, f"kept {name}")

    @_undoable
    def drop(self, frame: int, x: int, y: int) -> str:
        """Remove the object under the pixel from every frame."""
        object_id = self.object_at(frame, x, y)
        name = self.names[object_id - 1]
        self._remove(object_id)
        return self._logged({"edit": "drop", "object": name}, f"dropped {name} from every frame")

    @_undoable
    def merge(self, frame: int, x: int, y: int, into: int) -> str:
        """Make the object under the pixel part of object ``into``, in every frame."""
        object_id = self.object_at(frame, x, y)
        self._check_id(into)
        if into == object_id:
            raise EditError(f"{self.names[into - 1]} cannot be merged into itself")
        name, target = self.names[object_id - 1], self.names[into - 1]
        self.masks[self.masks == object_id] = into
        self._remove(object_id)
        return self._logged({"edit": "merge", "object": name, "into": target}, f"merged {name} into {target}")

    @_undoable
    def rename(self, object_id: int, name: str) -> str:
        self._check_id(object_id)
        name = checked_name(name)
        if name in self.names[: object_id - 1] + self.names[object_id:]:
            raise EditError(f"object names must be distinct, got {name!r} twice")
        old = self.names[object_id - 1]
        self.names[object_id - 1] = name
        if old in self.kept:
            self.kept.discard(old)
            self.kept.add(name)
        return self._logged({"edit": "rename", "object": old, "to": name}, f"renamed {old} to {name}")

    @_undoable
    def add_object(self, name: str) -> int:
        """A new object with no pixels yet (paint them); its id."""
        name = checked_name(name) if name.strip() else f"object_{len(self.names) + 1}"
        if name in self.names:
            raise EditError(f"there is an object named {name!r} already")
        if len(self.names) >= 255:
            raise EditError("at most 255 objects fit a mask")
        self.names.append(name)
        self.origins.append(None)
        self._logged({"edit": "add", "object": name}, f"added {name}")
        return len(self.names)

    @_undoable
    def paint(self, frame: int, points_px: list[tuple[float, float]], radius_px: float, object_id: int) -> str:
        """Give the pixels within ``radius_px`` of the stroke's points to ``object_id`` (0 erases them), in this
        frame and, where they have depth, in the other frames of its gripper interval."""
        self.check_frame(frame)
        if object_id:
            self._check_id(object_id)
        brushed = brush(self.masks.shape[1:], points_px, radius_px)
        erased = np.unique(self.masks[frame][brushed]) if object_id == 0 else np.array([], np.uint8)
        self.masks[frame][brushed] = object_id
        carried = self._carry(frame, brushed, object_id, erased[erased > 0])
        what = self.names[object_id - 1] if object_id else "background"
        return self._logged(
            {"edit": "paint", "frame": frame, "pixels": int(brushed.sum()), "object": what, "carried_to": carried},
            f"painted {int(brushed.sum())} pixels of frame {frame} as {what}, carried to {len(carried)} other frames",
        )

    def _carry(self, frame: int, brushed: np.ndarray, object_id: int, erased: np.ndarray) -> list[int]:
        """Apply a stroke to the other frames of its interval where they see the stroke's points again."""
        interval = next(i for i in self.intervals if frame in i.frames)
        points = self._points(frame, brushed, interval.holding)
        carried = []
        for other in interval.frames:
            if other == frame or not any(len(p) for p in points):
                continue
            hit = np.zeros(self.masks.shape[1:], bool)
            for in_tcp, chosen in ((False, points[0]), (True, points[1])):
                if len(chosen) == 0:
                    continue
                pixels, coordinates = self._frame_points(other, in_tcp, interval.holding)
                if len(pixels) == 0:
                    continue
                distances, _ = cKDTree(chosen).query(coordinates, distance_upper_bound=self.config.carry_radius_m)
                hit.reshape(-1)[pixels[np.isfinite(distances)]] = True
            if object_id == 0:
                hit &= np.isin(self.masks[other], erased)
            if hit.any():
                self.masks[other][hit] = object_id
                carried.append(other)
        return carried

    def _points(self, frame: int, chosen: np.ndarray, holding: bool) -> tuple[np.ndarray, np.ndarray]:
        """The chosen pixels' points with depth: (base-frame points, TCP-frame points of what is held)."""
        return self._frame_points(frame, False, holding, chosen)[1], self._frame_points(frame, True, holding, chosen)[1]

    def _frame_points(
        self, frame: int, in_tcp: bool, holding: bool, chosen: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Flat pixel indices and points of a frame's pixels with depth (within ``chosen``), in the TCP frame
        (``in_tcp``: those near the TCP while holding) or in the base frame (the others)."""
        camera = self.info.camera
        depth = self.frames[frame].depth.reshape(-1)
        valid = np.isfinite(depth) & (depth > 0)
        if chosen is not None:
            valid &= chosen.reshape(-1)
        pixels = np.flatnonzero(valid)
        v, u = np.divmod(pixels, camera.width)
        points_tcp = se3.transform_points(camera.T_tcp_cam, camera.unproject(u, v, depth[pixels]))
        near = (
            np.linalg.norm(points_tcp, axis=1) <= self.config.held_radius_m if holding else np.zeros(len(pixels), bool)
        )
        if in_tcp:
            return pixels[near], points_tcp[near]
        T_base_tcp = self.frames[frame].T_base_tcp
        return pixels[~near], se3.transform_points(T_base_tcp, points_tcp[~near])

    def _remove(self, object_id: int) -> None:
        self.masks[self.masks == object_id] = 0
        self.masks[self.masks > object_id] -= 1
        self.kept.discard(self.names.pop(object_id - 1))
        self.origins.pop(object_id - 1)

    def check_frame(self, frame: int) -> None:
        if not 0 <= frame < len(self.frames):
            raise EditError(f"frame {frame} is not in the episode (0..{len(self.frames) - 1})")

    def _check_id(self, object_id: int) -> None:
        if not 1 <= object_id <= len(self.names):
            raise EditError(f"no object {object_id} (objects 1..{len(self.names)})")

    def _logged(self, entry: dict, message: str) -> str:
        self.log.append(entry)
        return message
