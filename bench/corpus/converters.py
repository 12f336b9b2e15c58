"""Corpus cases of the converters class: malformed recordings through ``fcbt convert folder|robomimic|
flowcontrol`` (the tests' breakers), pickles that would run code, ``--overwrite`` over an existing dataset
that must survive a failing input, and outputs that are, contain or lie inside the source."""

from __future__ import annotations

import builtins
import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from bench.corpus.runner import Case
from tests.demos import test_convert_flowcontrol as fc
from tests.demos import test_convert_flowcontrol_input as fci
from tests.demos import test_convert_folder as fo
from tests.demos import test_convert_robomimic as rm

Breaker = Callable[[Path], None]


def folder_breakers() -> dict[str, Breaker]:
    b = {name.removeprefix("break_"): getattr(fo, name) for name in dir(fo) if name.startswith("break_")}
    b.update(
        {
            "K fx 0": fo.set_camera(K=[[0.0, 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]),
            "K string": fo.set_camera(K=[["30", 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]),
            "K NaN": fo.set_camera(K=[[float("nan"), 0, 15.5], [0, 30.0, 11.5], [0, 0, 1]]),
            "width string": fo.set_camera(width="32"),
            "depth_scale string": fo.set_camera(depth_scale="0.001"),
            "T scaled": fo.set_camera(T_tcp_cam=[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
            "pose x NaN": fo.set_pose("x", "nan"),
            "pose qw NaN": fo.set_pose("qw", "nan"),
            "gripper inf": fo.set_pose("gripper_command", "inf"),
            "camera binary": lambda root: (root / "camera.json").write_bytes(b"\xff\xfe\x00"),
            "poses binary": lambda root: (root / "poses.csv").write_bytes(b"\x89PNG\x00\xff"),
        }
    )
    return b


def flowcontrol_breakers() -> dict[str, Breaker]:
    b = {name.removeprefix("break_"): getattr(fc, name) for name in dir(fc) if name.startswith("break_")}
    b.update(
        {
            "tcp_pos NaN": fc.change_state(tcp_pos=np.array([np.nan, 0, 0.3])),
            "tcp_pos strings": fc.change_state(tcp_pos=["0.5", "0", "0.3"]),
            "width 1e400": fc.change_state(gripper_opening_width=10**400),
            "tcp_orn inf": fc.change_state(tcp_orn=np.array([1.0, 0, 0, np.inf])),
            "width string": fc.change_state(gripper_opening_width="wide"),
            "tcp_pos 3x3": fc.change_state(tcp_pos=np.zeros((3, 3))),
            "state a list": fc.change_frame(robot_state=[1, 2, 3]),
            "action a string": fc.change_frame(action="close"),
            "motion 2 items": fc.change_frame(action={"motion": (1, 2)}),
            "gripper string": fc.change_frame(action={"motion": (0, 0, "open")}),
            "gripper NaN": fc.change_frame(action={"motion": (0, 0, np.nan)}),
            "depth int64": fc.change_frame(depth_gripper=np.zeros((fc.H, fc.W), np.int64)),
            "fx string": fc.change_intrinsics(fx="30"),
            "fx 0": fc.change_intrinsics(fx=0.0),
            "width 31.5": fc.change_intrinsics(width=31.5),
            "height 1e9": fc.change_intrinsics(height=10**9),
            "cx NaN": fc.change_intrinsics(cx=np.nan),
            "keep binary": fc.write_keep(b"\xff\xfe{}"),
            "keep a list": fc.write_keep(b'["1", "2"]'),
            "keep deep": fc.write_keep(b"[" * 100_000),
            "huge gap": fci.huge_gap,
            "nan position": fci.nan_position,
        }
    )
    return b


def evil(call: str) -> Breaker:
    """A frame whose pickle, if run, would create the marker file (the setup gives its path)."""

    def breaker(root: Path, marker: Path) -> None:
        calls = {
            "open": fc.Calls(builtins.open, str(marker), "w"),
            "system": fc.Calls(os.system, f"touch {marker}"),
            "eval": fc.Calls(builtins.eval, f"open({str(marker)!r}, 'w')"),
        }
        fc.rewrite_frame(root, 2, action={"motion": (np.zeros(3), np.array([0, 0, 0, 1.0]), calls[call])})

    return breaker


def robomimic_breakers() -> dict[str, Breaker]:
    edits = {
        "actions 1-D": rm.replace("data/demo_0/actions", np.zeros(4)),
        "actions a group": rm.group_instead("data/demo_0/actions"),
        "eef_pos a group": rm.group_instead("data/demo_1/obs/robot0_eef_pos"),
        "obs a dataset": rm.replace("data/demo_0/obs", np.zeros(3)),
        "demo a dataset": rm.replace("data/demo_0", np.zeros(3)),
        "quaternion NaN": rm.nan_quaternion,
        "quaternion zero": rm.replace("data/demo_0/obs/robot0_eef_quat", np.zeros((4, 4))),
        "positions 4x2": rm.replace("data/demo_0/obs/robot0_eef_pos", np.zeros((4, 2))),
        "actions inf": rm.replace("data/demo_0/actions", np.full((4, 7), np.inf)),
        "image float": rm.replace("data/demo_0/obs/robot0_eye_in_hand_image", np.zeros((4, rm.H, rm.W, 3), np.float32)),
        "image no frames": rm.replace(
            "data/demo_0/obs/robot0_eye_in_hand_image", np.zeros((0, rm.H, rm.W, 3), np.uint8)
        ),
        "image bytes": rm.replace("data/demo_0/obs/robot0_eye_in_hand_image", np.array([b"png"] * 4)),
    }
    breakers: dict[str, Breaker] = {
        name: (lambda root, e=edit: rm.edit_hdf5(root / "demo.hdf5", e)) for name, edit in edits.items()
    }
    breakers["not hdf5"] = lambda root: (root / "demo.hdf5").write_bytes(b"not hdf5")
    breakers["missing"] = lambda root: (root / "demo.hdf5").unlink()
    breakers["camera K string"] = lambda root: _camera(root, [["fx", 0, 7.5], [0, 10.0, 5.5], [0, 0, 1]])
    breakers["camera fx 0"] = lambda root: _camera(root, [[0.0, 0, 7.5], [0, 10.0, 5.5], [0, 0, 1]])
    breakers["camera binary"] = lambda root: (root / "camera.json").write_bytes(b"\x00\xff\xfe")
    return breakers


def _camera(root: Path, K) -> None:
    (root / "camera.json").write_text(json.dumps({"K": K, "width": rm.W, "height": rm.H}))


def _make(kind: str, root: Path) -> None:
    """A good source of the kind in ``root``: a folder recording, a FlowControl recording, a robomimic file."""
    if kind == "folder":
        fo.make_folder(root)
    elif kind == "flowcontrol":
        fc.make_recording(root)
    else:
        root.mkdir()
        rm.make_hdf5(root / "demo.hdf5")
        _camera(root, rm.CAMERA.K.tolist())


SOURCE = {"folder": "{w}/src", "flowcontrol": "{w}/src", "robomimic": "{w}/src/demo.hdf5"}
EXTRA = {"robomimic": ["--camera", "{w}/src/camera.json", "--depth-near", "0.05", "--depth-far", "5.0"]}


def argv(kind: str, out: str = "{w}/demo", *more: str) -> list[str]:
    return ["convert", kind, SOURCE[kind], "--out", out, "--task", "t", *EXTRA.get(kind, []), *more]


def _setup(kind: str, breaker=None, existing: bool = False, with_marker: bool = False):
    def setup(work: Path, marker: Path) -> None:
        _make(kind, work / "src")
        if existing:
            _convert_in_process(kind, work)
        if breaker is not None:
            breaker(work / "src", marker) if with_marker else breaker(work / "src")

    return setup


def _convert_in_process(kind: str, work: Path) -> None:
    """The existing dataset an ``--overwrite`` of a failing input must leave intact."""
    import datasets

    datasets.disable_progress_bars()
    src, out = work / "src", work / "demo"
    if kind == "folder":
        fo.convert_frame_folder(src, out, task="t")
    elif kind == "flowcontrol":
        fc.convert_flowcontrol(src, out, task="t")
    else:
        rm.convert_robomimic(src / "demo.hdf5", out, rm.source(), task="t")


def converter_cases() -> list[Case]:
    cases = []
    sets = {"folder": folder_breakers(), "flowcontrol": flowcontrol_breakers(), "robomimic": robomimic_breakers()}
    for kind, breakers in sets.items():
        for name, breaker in breakers.items():
            cases.append(Case("converters", f"{kind}: {name}", argv(kind), _setup(kind, breaker)))
        first = next(iter(breakers.values())) if kind != "flowcontrol" else fci.nan_position
        cases.append(
            Case(
                "converters",
                f"{kind}: --overwrite a dataset with a failing input",
                argv(kind, "{w}/demo", "--overwrite"),
                _setup(kind, first, existing=True),
            )
        )
        cases += overlapping_outputs(kind)
    for call in ("open", "system", "eval"):
        cases.append(
            Case(
                "converters",
                f"flowcontrol: pickle calls {call}",
                argv("flowcontrol"),
                _setup("flowcontrol", evil(call), with_marker=True),
            )
        )
    return cases


def _file_at(name: str):
    def setup(work: Path, marker: Path) -> None:
        (work / name).write_text("keep me")

    return setup


def overlapping_outputs(kind: str) -> list[Case]:
    """Outputs that are the source, inside it, contain it, or are a file; an output that already exists."""
    src = "{w}/src"
    outs = {"is the source": src, "inside the source": src + "/demo", "contains the source": "{w}"}
    if kind == "robomimic":  # the source is a file: its folder contains it, a folder beside it is fine
        outs = {"is the source file": SOURCE[kind], "is the source file's folder": src, "contains the source": "{w}"}
    cases = [
        Case("converters", f"{kind}: --out {what} --overwrite", argv(kind, out, "--overwrite"), _setup(kind))
        for what, out in outs.items()
    ]

    def with_file(work: Path, marker: Path) -> None:
        _make(kind, work / "src")
        (work / "taken").write_text("keep me")

    cases.append(
        Case("converters", f"{kind}: --out a file --overwrite", argv(kind, "{w}/taken", "--overwrite"), with_file)
    )
    cases.append(Case("converters", f"{kind}: --out under a file", argv(kind, "{w}/taken/demo"), with_file))
    cases.append(Case("converters", f"{kind}: --out exists, no --overwrite", argv(kind), _setup(kind, existing=True)))
    return cases
