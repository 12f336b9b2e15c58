"""Corrections to proposed masks: drop, merge, rename, add and paint, a stroke carried to the other frames of
its gripper interval through depth and poses, and bad edits refused."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fcbt.demos.masking.editor import EditError, MaskEditor
from fcbt.demos.masking.propose import propose_masks
from fcbt.demos.parquet_reader import load_demo_parquet

DATASETS = Path(__file__).parents[3] / "datasets"


@pytest.fixture(scope="module")
def pick_and_stow():
    info, frames = load_demo_parquet(DATASETS / "pick_and_stow", 0)
    blank = [dataclasses.replace(frame, mask=np.zeros_like(frame.mask)) for frame in frames]
    proposal = propose_masks(dataclasses.replace(info, object_names=()), blank)
    return info, frames, proposal


def editor_of(pick_and_stow) -> MaskEditor:
    info, frames, proposal = pick_and_stow
    return MaskEditor(info, frames, proposal.masks.copy(), list(proposal.object_names))


def pixel_of(mask: np.ndarray) -> tuple[int, int]:
    ys, xs = np.nonzero(mask)
    return int(xs[len(xs) // 2]), int(ys[len(ys) // 2])


def test_merge_and_drop_act_on_every_frame_and_keep_ids_contiguous(pick_and_stow):
    editor = editor_of(pick_and_stow)
    x, y = pixel_of(editor.masks[0] == 2)
    pixels_of_both = np.count_nonzero(editor.masks > 0)
    editor.merge(0, x, y, into=1)
    assert editor.names == ["object_1"] and editor.masks.max() == 1
    assert np.count_nonzero(editor.masks == 1) == pixels_of_both
    editor.drop(0, x, y)
    assert editor.names == [] and not editor.masks.any()
    assert [entry["edit"] for entry in editor.log] == ["merge", "drop"]


def test_a_painted_object_is_carried_to_the_frames_that_see_its_points_again(pick_and_stow):
    info, frames, _ = pick_and_stow
    editor = MaskEditor(info, frames, np.zeros((len(frames), info.camera.height, info.camera.width), np.uint8), [])
    block = editor.add_object("block")
    truth = frames[0].mask == info.object_names.index("cube_main") + 1
    ys, xs = np.nonzero(truth)
    centre = (float(xs.mean()), float(ys.mean()))
    message = editor.paint(0, [centre], radius_px=3, object_id=block)
    assert "carried to" in message
    carried = editor.log[-1]["carried_to"]
    assert 2 in carried and 5 in carried  # the same open interval: the block seen from nearer
    later = frames[5].mask == info.object_names.index("cube_main") + 1
    assert np.count_nonzero(editor.masks[5] == block) > 0
    assert np.count_nonzero((editor.masks[5] == block) & ~later) < 0.1 * np.count_nonzero(editor.masks[5] == block)
    editor.paint(0, [centre], radius_px=3, object_id=0)
    assert not (editor.masks[5] == block).any()


def test_bad_edits_are_refused_with_what_is_wrong(pick_and_stow):
    editor = editor_of(pick_and_stow)
    with pytest.raises(EditError, match="no object at"):
        editor.drop(0, 0, 0)
    with pytest.raises(EditError, match="outside"):
        editor.keep(0, 10_000, 0)
    with pytest.raises(EditError, match="distinct"):
        editor.rename(1, editor.names[1])
    with pytest.raises(EditError, match="not in the episode"):
        editor.paint(999, [(1, 1)], 2, 1)
    editor.rename(1, "box")
    assert editor.names[0] == "box" and editor.origins[0] == "object_1"


def test_undo_takes_back_each_edit_and_redo_makes_it_again(pick_and_stow):
    editor = editor_of(pick_and_stow)
    original, names = editor.masks.copy(), list(editor.names)
    with pytest.raises(EditError, match="nothing to undo"):
        editor.undo()
    x, y = pixel_of(editor.masks[0] == 2)
    editor.drop(0, x, y)
    editor.paint(3, [(40.0, 40.0), (60.0, 40.0)], 5.0, 1)  # a slipped stroke, carried to other frames
    painted = editor.masks.copy()
    assert not np.array_equal(painted, original) and editor.version == 2
    assert editor.undo().startswith("undid paint")
    assert editor.names == names[:1] and [entry["edit"] for entry in editor.log] == ["drop"]
    assert editor.undo().startswith("undid drop")
    assert np.array_equal(editor.masks, original) and editor.names == names and not editor.log
    assert editor.redo().startswith("redid drop") and editor.redo().startswith("redid paint")
    assert np.array_equal(editor.masks, painted) and [entry["edit"] for entry in editor.log] == ["drop", "paint"]
    editor.undo()
    editor.rename(1, "block")  # a new edit: what was undone cannot be redone any more
    assert not editor.can_redo and editor.version == 8  # 2 edits, 3 undos, 2 redos, 1 edit
    with pytest.raises(EditError, match="nothing to redo"):
        editor.redo()
    with pytest.raises(EditError):
        editor.rename(5, "x")  # a refused edit is no step
    assert editor.undo().startswith("undid rename") and editor.names == names[:1]
