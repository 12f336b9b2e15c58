"""Each leaf declares its node type in its own file: parameters with docs and ranges, checks, label,
colour, what it provides and requires, and the blackboard keys it reads and writes."""

import py_trees
import pytest

from fcbt.behaviours.gripper import GripperParams, WaitParams
from fcbt.behaviours.measure import MeasureParams
from fcbt.behaviours.motion import MoveParams, ReplayParams, TurnParams
from fcbt.behaviours.servo import ServoParams
from fcbt.tree import registry
from fcbt.tree.params import fields_of
from fcbt.tree.registry import Provision

LEAVES = ("servo", "measure", "gripper", "wait_for_close", "wait", "focus", "replay", "move", "turn")
EXAMPLES = {
    "servo": {"frame": 0},
    "measure": {"frame": 0, "key": "box"},
    "gripper": {"command": "open"},
    "wait_for_close": {},
    "wait": {"ticks": 3},
    "focus": {"object": "box"},
    "replay": {"start": 0, "stop": 1},
    "move": {},
    "turn": {"frame": 0, "about": 1, "turn_deg": 90.0},
}


def leaf(name, context, **values):
    node_type = registry.get(name)
    params = node_type.params(**{**EXAMPLES[name], **values})
    return node_type.build(node_type.display_name(params), params, [], context)


def test_the_registry_holds_the_motion_and_servo_leaves_with_a_summary_and_a_doc_for_every_parameter():
    assert set(LEAVES) <= set(registry.names("leaf"))
    for name in LEAVES:
        node_type = registry.get(name)
        assert node_type.summary, name
        assert node_type.colour != "#ffffff", name
        undocumented = [field.name for field in fields_of(node_type.params).values() if not field.doc]
        assert undocumented == [], name


def test_labels_name_a_leaf_by_what_it_does():
    labels = {
        "servo": ServoParams(frame=3, object="box"),
        "measure": MeasureParams(frame=2, key="stand"),
        "gripper": GripperParams(command="demo", frame=4),
        "wait": WaitParams(seconds=0.5),
        "replay": ReplayParams(start=1, stop=5),
        "move": MoveParams(),
        "turn": TurnParams(frame=0, about=10, turn_deg=-90.0),
    }
    assert {name: registry.get(name).display_name(params) for name, params in labels.items()} == {
        "servo": "servo 3 box",
        "measure": "measure stand @2",
        "gripper": "gripper demo @4",
        "wait": "wait 0.5 s",
        "replay": "replay 1->5",
        "move": "move",
        "turn": "turn -90 deg about 10",
    }


def test_measure_provides_its_placement_and_replay_relative_to_requires_one():
    assert list(registry.get("measure").provides(MeasureParams(frame=0, key="box"))) == [Provision("placement", "box")]
    replay = registry.get("replay")
    assert list(replay.requires(ReplayParams(start=0, stop=1))) == []
    (needed,) = replay.requires(ReplayParams(start=0, stop=1, reference="base", relative_to="box"))
    assert (needed.resource, needed.key) == ("placement", "box")
    assert needed.problem({"block"}) == "no measure leaf keeps a placement under 'box' (measured: block)"
    assert needed.problem(set()) == "no measure leaf keeps a placement under 'box' (measured: none)"


@pytest.mark.parametrize("name", LEAVES)
def test_a_leaf_client_has_exactly_the_access_its_node_type_declares(name, context):
    node_type = registry.get(name)
    behaviour = leaf(name, context)
    assert behaviour.blackboard.read == set(node_type.reads)
    assert behaviour.blackboard.write == set(node_type.writes)
    assert behaviour.blackboard in behaviour.blackboards


def test_servo_writes_the_alignment_and_focus_writes_the_focus():
    assert {"/fcbt/alignment", "/fcbt/demo_frame"} <= set(registry.get("servo").writes)
    assert registry.get("focus").writes == ("/fcbt/focus",)
    assert registry.get("measure").writes == ("/fcbt/placements",)
    assert "/fcbt/placements" in registry.get("replay").reads


def test_a_leaf_cannot_write_a_key_it_does_not_declare(context):
    wait = leaf("wait", context)
    with pytest.raises(AttributeError, match="does not have write access"):
        wait.blackboard.set("/fcbt/focus", "box")
    focus = leaf("focus", context)
    with pytest.raises(AttributeError, match="does not have write access"):
        focus.blackboard.set("/fcbt/alignment", {})


def test_the_blackboard_says_which_leaf_wrote_the_focus(context):
    py_trees.blackboard.Blackboard.enable_activity_stream()
    try:
        focus = leaf("focus", context, object="box")
        focus.tick_once()
        writes = [
            item
            for item in py_trees.blackboard.Blackboard.activity_stream.data
            if item.key == "/fcbt/focus" and item.activity_type == "WRITE"
        ]
    finally:
        py_trees.blackboard.Blackboard.disable_activity_stream()
    assert focus.status == py_trees.common.Status.SUCCESS
    assert context.blackboard.get("/fcbt/focus") == "box"
    assert [item.client_name for item in writes] == ["focus box"]


def test_the_runner_client_reads_every_key_and_writes_none(context):
    assert context.blackboard.get("/fcbt/focus") == "block"
    assert context.blackboard.get("/fcbt/demo_frame") == 0
    assert context.blackboard.get("/fcbt/alignment") == {} and context.placements == {}
    with pytest.raises(AttributeError):
        context.blackboard.set("/fcbt/focus", "box")
