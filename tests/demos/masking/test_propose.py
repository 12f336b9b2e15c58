"""Masks proposed from a shipped demo with its masks removed, against the simulator's segmentation."""

import dataclasses
from pathlib import Path

import numpy as np

from fcbt.demos.masking.propose import propose_masks
from fcbt.demos.parquet_reader import load_demo_parquet

DATASETS = Path(__file__).parents[3] / "datasets"


def unmasked(name: str):
    info, frames = load_demo_parquet(DATASETS / name, 0)
    blank = [dataclasses.replace(frame, mask=np.zeros_like(frame.mask)) for frame in frames]
    return info, frames, propose_masks(dataclasses.replace(info, object_names=()), blank)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return np.count_nonzero(a & b) / max(1, np.count_nonzero(a | b))


def test_the_grasped_block_keeps_its_id_from_the_table_into_the_fingers():
    _, frames, proposal = unmasked("grasp")
    assert proposal.object_names == ("object_1",)
    for index in (0, 2, 4):  # the frames grasp.yaml servos on
        assert iou(frames[index].mask == 1, proposal.masks[index] == 1) > 0.9
    assert [interval.holding for interval in proposal.intervals] == [False, True]
    lifted = len(frames) - 1  # held, lifted: only the block moves with the TCP that is not the fingers
    assert iou(frames[lifted].mask == 1, proposal.masks[lifted] == 1) > 0.7
    assert np.nanmin(proposal.confidence) > 0.5


def test_two_objects_get_two_ids_and_the_box_is_masked_while_the_block_is_carried_over_it():
    info, frames, proposal = unmasked("pick_and_stow")
    assert len(proposal.object_names) == 2
    truth = {name: number for number, name in enumerate(info.object_names, start=1)}
    cube = np.bincount(proposal.masks[0][frames[0].mask == truth["cube_main"]], minlength=3)[1:].argmax() + 1
    box = 3 - cube
    assert iou(frames[5].mask == truth["cube_main"], proposal.masks[5] == cube) > 0.9
    assert iou(frames[41].mask == truth["box_root"], proposal.masks[41] == box) > 0.9
    held_block = frames[41].mask == truth["cube_main"]
    assert np.count_nonzero(proposal.masks[41][held_block] == box) < 0.05 * np.count_nonzero(held_block)


def test_a_flat_plate_a_centimetre_high_is_found_from_a_nearly_still_camera():
    _, frames, proposal = unmasked("localise")
    assert len(proposal.object_names) == 1
    assert min(iou(f.mask == 1, m == 1) for f, m in zip(frames, proposal.masks, strict=True)) > 0.9
