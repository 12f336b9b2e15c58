"""The gripper intervals of a demo's commands, and the support plane: the table under a large box top."""

import numpy as np
import pytest

from fcbt.demos.masking.phases import gripper_intervals
from fcbt.perception.support_plane import NoSupportPlaneError, fit_support_plane


def test_intervals_cut_where_the_gripper_closes_and_opens_and_zero_keeps_the_state():
    commands = [0, -1, -1, 1, 0, 0, 1, -1, 0]
    intervals = [(i.start, i.stop, i.holding) for i in gripper_intervals(np.array(commands))]
    assert intervals == [(0, 3, False), (3, 7, True), (7, 9, False)]
    assert [(i.start, i.stop, i.holding) for i in gripper_intervals(np.array([1, 0, 0]))] == [(0, 3, True)]


def test_the_support_is_the_lowest_level_plane_even_under_a_larger_box_top():
    rng = np.random.default_rng(3)
    table = np.column_stack([rng.uniform(-0.5, 0.5, (3000, 2)), np.full(3000, -0.112) + rng.normal(0, 0.001, 3000)])
    box_top = np.column_stack([rng.uniform(-0.2, 0.2, (6000, 2)), np.full(6000, -0.08) + rng.normal(0, 0.001, 6000)])
    plane = fit_support_plane(np.concatenate([table, box_top]))
    assert plane.normal_base[2] > 0.999
    assert plane.height_m(np.array([[0.0, 0.0, -0.112]]))[0] == pytest.approx(0.0, abs=0.001)
    assert plane.height_m(np.array([[0.0, 0.0, -0.08]]))[0] == pytest.approx(0.032, abs=0.001)
    assert 0.0005 < plane.noise_m < 0.002


def test_a_wall_only_is_no_support_plane():
    rng = np.random.default_rng(4)
    wall = np.column_stack([np.zeros(2000) + rng.normal(0, 0.001, 2000), rng.uniform(-0.5, 0.5, (2000, 2))])
    with pytest.raises(NoSupportPlaneError, match="near-horizontal plane"):
        fit_support_plane(wall)
