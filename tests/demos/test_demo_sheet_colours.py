"""``fcbt demo show`` outlines each object in one colour on every keyframe, and no two objects alike."""

import dataclasses
from pathlib import Path

import numpy as np

from fcbt.demos.parquet_reader import load_demo_parquet
from fcbt.figures.demo_sheet import OUTLINE_COLOURS, object_colours, outlined_objects

DATASETS = Path(__file__).parents[2] / "datasets"


def test_each_object_keeps_one_colour_on_every_frame_and_objects_differ():
    info, frames = load_demo_parquet(DATASETS / "pick_and_stow", 0)
    colours = object_colours(frames, len(info.object_names))
    assert set(colours) == {1, 2} and colours[1] != colours[2]
    assert set(colours.values()) <= set(OUTLINE_COLOURS.values())
    for index in (0, 13, 60):  # the block on the table, held, in the box
        frame = frames[index]
        drawn = outlined_objects(frame, colours)
        for object_id, colour in colours.items():
            if (frame.mask == object_id).any():
                assert (drawn == colour).all(axis=2).sum() > 10, (index, object_id)
    one_object = [dataclasses.replace(frame, mask=np.where(frame.mask == 1, 1, 0).astype(np.uint8)) for frame in frames]
    assert object_colours(one_object, 2) == {1: colours[1]}  # an id seen in no frame gets no colour
