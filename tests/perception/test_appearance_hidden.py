"""The colour check leaves out the pixels the fit maps behind a nearer live surface (an occluder)."""

import numpy as np

from fcbt.perception import se3
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.appearance import AppearanceCheck
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.rgbd import RGBDFrame
from tests.look_alike_scene import CAMERA, with_blocks

GREY = (90, 120, 160)


def occluded(frame: RGBDFrame, columns: slice, depth_m: float) -> RGBDFrame:
    """The frame with a blue-grey box standing in front, over the given columns of every row."""
    rgb, depth = frame.rgb.copy(), frame.depth.copy()
    rgb[:, columns] = GREY
    depth[:, columns] = depth_m
    return RGBDFrame(rgb, depth, CAMERA)


def half_hidden_block():
    demo, mask = with_blocks([(80, 60, 10)])
    live, _ = with_blocks([(80, 60, 10)], seed=1)
    target = FrameAlign().prepare(demo, mask)
    return target, live


def test_an_occluder_in_front_does_not_count_against_the_fit():
    target, live = half_hidden_block()
    hiding = occluded(live, slice(0, 80), 0.20)  # the left half of the block behind a box 7.5 cm nearer
    config = FrameAlignConfig()
    blind = AppearanceCheck(1.0, 2.0, 20)
    seeing = AppearanceCheck(1.0, 2.0, 20, config.surface_gap_m)
    assert blind.chroma_shift(target, hiding, np.eye(4)) > 0.2
    assert seeing.chroma_shift(target, hiding, np.eye(4)) < 0.02


def test_a_surface_behind_the_object_still_counts():
    """Another colour farther than the mapped points (the fit put the object where the table shows) is evidence
    against the fit."""
    target, live = half_hidden_block()
    behind = occluded(live, slice(0, 80), 0.40)
    seeing = AppearanceCheck(1.0, 2.0, 20, FrameAlignConfig().surface_gap_m)
    assert seeing.chroma_shift(target, behind, np.eye(4)) > 0.2


def test_a_fit_that_puts_the_object_behind_everything_gets_no_colour_score():
    target, live = half_hidden_block()
    below_the_table = se3.make_transform(np.eye(3), [0.0, 0.0, 0.05])
    seeing = AppearanceCheck(1.0, 2.0, 20, FrameAlignConfig().surface_gap_m)
    assert np.isnan(seeing.chroma_shift(target, live, below_the_table))


def test_the_gap_is_the_depth_edges_rule():
    config = FrameAlignConfig()
    near, far = config.surface_gap_m(np.array([0.3, 3.0]))
    assert near == config.edge_min_jump_m
    assert far == config.edge_jump_sigmas * config.noise.sigma_m(3.0)
