"""The shipped trees' grasps search as grasp_checked.yaml's parameters set: the blocks' trees (turned grasps
follow) look only around the start view in the first grasp and search all round in the second; the wheel's
first grasp searches all round."""

from pathlib import Path

import pytest

from fcbt.tree.loader import load_tree

TASKS = Path(__file__).resolve().parents[2] / "tasks"
AROUND_WHERE_IT_IS = (0.0, 0)
ALL_ROUND = (50.0, 6)
BACKED_OFF = (50.0, 0)


def grasp_searches(task: str) -> list[tuple[float, int]]:
    """The back-off and ring of each grasp's search, in the order the grasps come, of the first pick."""
    root = load_tree(TASKS / task).root
    searches = [
        node.params
        for node in root.walk()
        if node.kind == "search" and "grasp_attempt.yaml" in node.path and node.path.count("grasp_checked.yaml") == 1
    ]
    return [(params.back_off_mm, params.scan_views) for params in searches[:3]]


@pytest.mark.parametrize("task", ["grasp.yaml", "grasp_any_colour.yaml", "pick_and_stow.yaml"])
def test_the_blocks_first_grasp_looks_around_where_it_is_and_the_second_searches_all_round(task):
    assert grasp_searches(task) == [AROUND_WHERE_IT_IS, ALL_ROUND, BACKED_OFF]


def test_the_wheels_first_grasp_searches_all_round():
    assert grasp_searches("wheel_insertion.yaml") == [ALL_ROUND, BACKED_OFF, BACKED_OFF]
