import numpy as np

from fcbt.perception.rgbd import with_region_hidden
from tests.look_alike_scene import BLOCK_TOP_M, RED, TABLE_M, with_blocks


def test_a_hidden_region_loses_its_depth_and_its_colour_and_nothing_else_changes():
    frame, block = with_blocks([(60, 60, 8), (120, 60, 8)])
    hidden = with_region_hidden(frame, block, margin_px=3)
    grown = np.zeros_like(block)
    grown[49:72, 49:72] = True
    assert (hidden.depth[grown] == 0).all()
    np.testing.assert_array_equal(hidden.depth[~grown], frame.depth[~grown])
    np.testing.assert_array_equal(hidden.rgb[~grown], frame.rgb[~grown])
    painted = hidden.rgb[52:69, 52:69].reshape(-1, 3).astype(float)
    assert np.abs(painted.mean(axis=0) - np.array(RED)).sum() > 150, "the block's red is painted over"
    assert (hidden.depth[52:69, 112:129] == BLOCK_TOP_M).all() and hidden.depth[5, 5] == TABLE_M
