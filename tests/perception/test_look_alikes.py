"""Look-alikes: regions of a live frame in the demo object's colours, and the one nearest the demo's placement."""

import numpy as np
import pytest

from fcbt.perception import se3
from fcbt.perception.look_alikes import LookAlikeConfig, demo_colours, find_look_alikes, object_colours
from fcbt.perception.rgbd import RGBDFrame
from tests.look_alike_scene import CAMERA, RED, centre_cam, with_blocks


def test_the_object_colours_are_the_masks_and_not_the_tables():
    demo, mask = with_blocks([(80, 60, 8)])
    colours = object_colours(demo.rgb, mask, 32)
    total = RED[0] + RED[1] + RED[2]
    red_bin = int(RED[0] / total * 32) * 32 + int(RED[1] / total * 32)
    assert colours[red_bin]
    assert colours.sum() == 1


def test_two_look_alikes_are_found_where_they_are():
    demo, mask = with_blocks([(80, 60, 8)])
    live, _ = with_blocks([(60, 50, 8), (120, 70, 9)], seed=1)
    found = find_look_alikes(demo_colours(demo, mask), live)
    assert len(found.live) == 2
    np.testing.assert_allclose(found.demo_object.centre_cam, centre_cam(80, 60), atol=1e-4)
    centres = sorted((tuple(region.centre_cam) for region in found.live), key=lambda c: c[0])
    np.testing.assert_allclose(centres[0], centre_cam(60, 50), atol=1e-4)
    np.testing.assert_allclose(centres[1], centre_cam(120, 70), atol=1e-4)


def test_fragments_under_the_area_share_do_not_count():
    demo, mask = with_blocks([(80, 60, 8)])
    live, _ = with_blocks([(60, 50, 8), (120, 70, 2)], seed=1)
    found = find_look_alikes(demo_colours(demo, mask), live, LookAlikeConfig(min_area_share=1 / 3))
    assert len(found.live) == 1


def test_the_nearest_is_taken_where_the_demo_had_it_seen_from_the_live_camera():
    demo, mask = with_blocks([(80, 60, 8)])
    live, _ = with_blocks([(60, 60, 8), (110, 60, 8)], seed=1)
    found = find_look_alikes(demo_colours(demo, mask), live)
    same_pose = np.eye(4)
    assert found.nearest(same_pose).centre_cam[0] == pytest.approx(centre_cam(60, 60)[0], abs=1e-4)
    # the live camera stands 4 cm along the demo camera's -x: the object, had it stayed, would appear 4 cm
    # to the right in the live image, where the block at u=110 (2.9 cm right of the image centre) is
    camera_to_the_left = se3.make_transform(np.eye(3), [-0.04, 0.0, 0.0])
    assert found.nearest(camera_to_the_left).centre_cam[0] == pytest.approx(centre_cam(110, 60)[0], abs=1e-4)


def test_the_others_are_hidden_and_the_nearest_kept():
    demo, mask = with_blocks([(80, 60, 8)])
    live, _ = with_blocks([(70, 55, 8), (125, 75, 8)], seed=1)
    found = find_look_alikes(demo_colours(demo, mask), live)
    assert len(found.live) == 2
    hidden = found.others_hidden(live, np.eye(4))
    assert (hidden.depth[67:84, 117:134] == 0).all()
    np.testing.assert_array_equal(hidden.depth[47:64, 62:79], live.depth[47:64, 62:79])
    np.testing.assert_array_equal(hidden.rgb[47:64, 62:79], live.rgb[47:64, 62:79])
    again = find_look_alikes(demo_colours(demo, mask), hidden)
    assert len(again.live) == 1
    np.testing.assert_allclose(again.live[0].centre_cam, centre_cam(70, 55), atol=1e-4)


def test_a_mask_without_the_objects_colours_finds_nothing():
    demo, _ = with_blocks([(80, 60, 8)])
    assert demo_colours(demo, np.zeros(demo.depth.shape, bool)) is None


def test_a_look_alike_needs_depth():
    demo, mask = with_blocks([(80, 60, 8)])
    live, _ = with_blocks([(60, 50, 8), (120, 70, 8)], seed=1)
    depth = live.depth.copy()
    depth[60:80, 110:130] = 0.0
    found = find_look_alikes(demo_colours(demo, mask), RGBDFrame(live.rgb, depth, CAMERA))
    assert len(found.live) == 1
