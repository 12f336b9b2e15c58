"""Shared parameter groups are declared and checked once: the same ranges and messages for every leaf
that has them; demo-dependent checks are the parameters' own ``problems``."""

import pytest

from fcbt.behaviours.aligning import AppearanceChecks
from fcbt.behaviours.gripper import GripperParams, WaitParams
from fcbt.behaviours.measure import MeasureParams
from fcbt.behaviours.motion import MoveParams, ReplayParams, StepLimits
from fcbt.behaviours.servo import ServoParams
from fcbt.tree.params import problems_of


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"max_step_mm": 0.0}, [("max_step_mm", "max_step_mm must be positive, got 0.0")]),
        ({"max_steps": -1}, [("max_steps", "max_steps must be positive, got -1")]),
        (
            {"axes": ("x", "yew")},
            [("axes", "axes must be a non-empty list of x, y, z, roll, pitch, yaw; got ['x', 'yew']")],
        ),
    ],
)
def test_step_limits_give_replay_and_move_the_same_problems(values, expected):
    assert issubclass(ReplayParams, StepLimits) and issubclass(MoveParams, StepLimits)
    assert problems_of(ReplayParams(start=0, stop=1, **values), None) == expected
    assert problems_of(MoveParams(**values), None) == expected


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"min_ncc": 1.5}, [("min_ncc", "min_ncc must be in [-1, 1] or null, got 1.5")]),
        ({"max_chroma_shift": 0.0}, [("max_chroma_shift", "max_chroma_shift must be positive, got 0.0")]),
        ({"min_ncc": None, "max_chroma_shift": None}, []),
    ],
)
def test_appearance_checks_give_servo_and_measure_the_same_problems(values, expected):
    assert issubclass(ServoParams, AppearanceChecks) and issubclass(MeasureParams, AppearanceChecks)
    assert problems_of(ServoParams(frame=0, **values), None) == expected
    assert problems_of(MeasureParams(frame=0, key="box", **values), None) == expected


def test_declared_ranges_come_first_then_the_demo_checks(demo):
    params = ServoParams(frame=7, gain=3.0, object="cube")
    assert problems_of(params, demo) == [
        ("gain", "gain must be in (0, 1], got 3.0"),
        ("frame", "frame 7 outside demo (0..2)"),
        ("object", "object 'cube' is not in the demo's masks (objects: block, box)"),
    ]
    assert problems_of(params, None) == [("gain", "gain must be in (0, 1], got 3.0")]


def test_demo_checks_of_the_leaves(demo):
    assert problems_of(ServoParams(frame=2, object="box"), demo) == [
        ("object", "object 'box' is not visible in demo frame 2")
    ]
    assert problems_of(MeasureParams(frame=0, key=""), demo) == [("key", "key must not be empty")]
    assert problems_of(ServoParams(frame=0, held_object="wheel"), demo) == [
        ("held_object", "object 'wheel' is not in the demo's masks (objects: block, box)")
    ]
    assert problems_of(GripperParams(command="demo_width"), demo) == [
        ("frame", "command 'demo_width' needs the frame whose gripper state is copied")
    ]
    assert problems_of(WaitParams(), demo) == [("ticks", "wait needs exactly one of ticks and seconds")]
    assert problems_of(ReplayParams(start=-1, stop=3, relative_to="box"), demo) == [
        ("relative_to", "relative_to needs reference: base"),
        ("start", "start frame -1 outside demo (0..2)"),
        ("stop", "stop frame 3 outside demo (0..2)"),
    ]
    assert problems_of(MoveParams(translation_mm=(1.0, 2.0)), demo) == [
        ("translation_mm", "translation_mm needs 3 values, got 2")
    ]
