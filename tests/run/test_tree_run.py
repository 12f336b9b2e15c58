"""Trees built from YAML, run against a fake robot that moves perfectly (over the textured MuJoCo scene)."""

import dataclasses
import json
import os
import signal
import time

import numpy as np
import py_trees
import pytest

from fcbt import interrupt
from fcbt.cli import main
from fcbt.demos.dataset import write_demo
from fcbt.demos.schema import ACTION, DEPTH, MASK, RGB, STATE, action_vector, state_vector
from fcbt.perception import se3
from fcbt.perception.synthetic_scene import SceneConfig, TexturedScene, look_down_pose
from fcbt.run.observer import RunConfig, TickObserver
from fcbt.run.runner import run_tree
from fcbt.run.sim import HoldWhenIdle
from fcbt.run.tick_robot import TickRobot, TwoMotionsInOneTickError
from fcbt.tree.loader import load_tree
from tests.fake_perfect_robot import CLOSED_M, OPEN_M, T_TCP_CAM, FakePerfectRobot

pytestmark = pytest.mark.render

TREE = """
fcbt_tree: 1
name: fake servo
demo: {dataset: demo}
defaults:
  servo: {threshold_mm: 0.5, threshold_deg: 0.2, max_steps: 40}
root:
  sequence:
    - focus: {object: block0}
    - servo: {frame: 0}
    - replay: {start: 0, stop: 1}
    - gripper: {command: demo, frame: 2}
    - wait_for_close: {frame: 2, timeout_ticks: 20}
    - servo: {frame: 2, name: check the view after closing}
"""


@pytest.fixture(scope="module")
def scene():
    with TexturedScene(SceneConfig(width=320, height=240, seed=0)) as scene:
        yield scene


def camera_offset(T_base_tcp, rotation_deg, translation_m):
    """The TCP pose whose camera is moved by a roll about its optical axis and a shift (camera frame)."""
    offset = se3.from_rotvec([0, 0, np.deg2rad(rotation_deg)], translation_m)
    return T_base_tcp @ T_TCP_CAM @ offset @ se3.invert(T_TCP_CAM)


@pytest.fixture(scope="module")
def demo_poses(scene):
    T_world_cam = look_down_pose(np.random.default_rng(0), scene.block_pose(0)[:2, 3], (0.25, 0.25), tilt_deg=0.0)
    T_base_tcp_far = T_world_cam @ se3.invert(T_TCP_CAM)
    closer = se3.make_transform(np.eye(3), [0.0, 0.0, 0.1])
    T_base_tcp_near = T_base_tcp_far @ T_TCP_CAM @ closer @ se3.invert(T_TCP_CAM)
    return [T_base_tcp_far, T_base_tcp_near, T_base_tcp_near]


@pytest.fixture(scope="module")
def tree_file(tmp_path_factory, scene, demo_poses):
    root = tmp_path_factory.mktemp("tree")
    camera = dataclasses.replace(scene.camera, T_tcp_cam=T_TCP_CAM)
    widths, commands = [OPEN_M, OPEN_M, CLOSED_M], [-1.0, -1.0, 1.0]

    def frames():
        for index, T_base_tcp in enumerate(demo_poses):
            frame, blocks = scene.render(T_base_tcp @ T_TCP_CAM)
            following = demo_poses[min(index + 1, len(demo_poses) - 1)]
            yield {
                RGB: frame.rgb,
                DEPTH: frame.depth,
                MASK: (blocks == 0).astype(np.uint8),
                STATE: state_vector(T_base_tcp, widths[index]),
                ACTION: action_vector(se3.invert(T_base_tcp) @ following, commands[index]),
                "task": "servo, approach, close",
            }

    write_demo(root / "demo", camera, ("block0",), 10, [frames()])
    (root / "servo.yaml").write_text(TREE)
    return root / "servo.yaml"


def test_tree_from_yaml_reaches_success_and_the_demo_pose(tree_file, scene, demo_poses, tmp_path):
    tree = load_tree(tree_file)
    start = camera_offset(demo_poses[0], 12.0, [0.03, -0.02, 0.01])
    robot = FakePerfectRobot(scene, start)
    log = tmp_path / "run.jsonl"
    summary = run_tree(tree, robot, RunConfig(live_view=False, log_path=log), observers=[HoldWhenIdle(robot)])
    assert summary.outcome == "success", summary.reason
    rotation, translation = se3.relative_error(robot.T_base_tcp, demo_poses[2])
    assert translation < 0.002 and np.rad2deg(rotation) < 0.5
    assert robot.width_m == pytest.approx(CLOSED_M)
    ticks = {summary.leaf_names[node_id]: n for node_id, n in summary.leaf_ticks.items()}
    status = {summary.leaf_names[node_id]: value for node_id, value in summary.leaf_status.items()}
    assert ticks["wait_for_close"] >= 3  # the fingers take several ticks to close
    assert status["check the view after closing"] == "SUCCESS"
    entries = [json.loads(line) for line in log.read_text().splitlines()]
    assert entries[0]["event"] == "start" and entries[-1]["event"] == "end"
    config = entries[0]["config"]  # numbers as numbers, nothing as null, paths as strings
    assert (config["max_ticks"], config["rate_hz"], config["log_path"]) == (1500, None, str(log))
    assert len(entries) == summary.ticks + 2
    for entry in entries[1:-1]:
        assert len(entry["commands"]) <= 1


def test_a_failing_leaf_stops_the_robot_and_is_named(tree_file, scene, demo_poses, capsys):
    tree = load_tree(tree_file)
    servo = tree.root.children[1]
    servo.params = dataclasses.replace(servo.params, max_steps=2)
    robot = FakePerfectRobot(scene, camera_offset(demo_poses[0], 10.0, [0.03, 0.0, 0.0]))
    summary = run_tree(tree, robot, RunConfig(live_view=False), observers=[HoldWhenIdle(robot)])
    assert summary.outcome == "failure"
    assert summary.reason == "servo 0: not aligned after 2 steps"
    assert robot.stops >= 1 and len(robot.sent) == 2


def test_run_log_prints_back_from_the_command_line(tree_file, scene, demo_poses, tmp_path, capsys):
    tree = load_tree(tree_file)
    log = tmp_path / "run.jsonl"
    robot = FakePerfectRobot(scene, demo_poses[0])
    run_tree(tree, robot, RunConfig(live_view=False, log_path=log), observers=[HoldWhenIdle(robot)])
    assert main(["log", str(log)]) == 0
    out = capsys.readouterr().out
    assert "servo 0: RUNNING -> SUCCESS" in out or "servo 0: INVALID -> SUCCESS" in out
    assert out.strip().endswith("ticks") and "outcome: success" in out


def test_a_second_motion_in_one_tick_is_refused(scene, demo_poses):
    robot = TickRobot(FakePerfectRobot(scene, demo_poses[0]))
    robot.new_tick()
    robot.move_tcp(np.eye(4))
    with pytest.raises(TwoMotionsInOneTickError):
        robot.close_gripper()
    robot.new_tick()
    robot.close_gripper()


def test_a_demo_at_another_resolution_is_refused_before_moving(tree_file, demo_poses):
    tree = load_tree(tree_file)
    with TexturedScene(SceneConfig(width=160, height=120, seed=0)) as small:
        robot = FakePerfectRobot(small, demo_poses[0])
        with pytest.raises(ValueError, match="recorded at 320x240, the robot's camera gives 160x120"):
            run_tree(tree, robot, RunConfig(live_view=False))
        assert robot.sent == []


def test_wait_counts_seconds_on_the_robot_clock_or_ticks(scene, demo_poses, tree_file):
    from fcbt.behaviours import TaskContext
    from fcbt.behaviours.gripper import Wait, WaitParams

    class ClockRobot(FakePerfectRobot):
        """The fake robot with a clock advancing 0.05 s per observation (test only)."""

        clock_s = 0.0

        def observe(self):
            self.clock_s += 0.05
            return dataclasses.replace(super().observe(), timestamp_s=self.clock_s)

    tree = load_tree(tree_file)
    context = TaskContext(ClockRobot(scene, demo_poses[0]), tree.demo, None)
    by_time, by_ticks = Wait("t", context, WaitParams(seconds=0.2)), Wait("n", context, WaitParams(ticks=3))
    assert [by_time.tick_once() or by_time.status.value for _ in range(4)] == ["RUNNING"] * 3 + ["SUCCESS"]
    assert [by_ticks.tick_once() or by_ticks.status.value for _ in range(3)] == ["RUNNING", "RUNNING", "SUCCESS"]


RECORDED_ENTITIES = {
    "/world/demo_tcp_path",
    "/world/tcp_path",
    "/world/tcp",
    "/world/wrist_camera",
    "/world/wrist_camera/image",
    "/world/wrist_camera/image/rgb",
    "/world/wrist_camera/image/depth",
    "/world/wrist_camera/image/mask",
    "/world/wrist_camera/points/live",
    "/world/wrist_camera/points/demo_before",
    "/world/wrist_camera/points/demo_after",
    "/demo/rgb",
    "/demo/mask",
    "/demo/flow",
    "/scene/rgb",
    "/tree/status",
    "/tree/graph",
    "/tree/nodes/root/sequence\\[1\\]/servo",  # one status series per node, by its node id
    "/tree/changes",
    "/alignment/translation_mm/servo\\ 0",  # one series per servo leaf, by its name
    "/alignment/rotation_deg/servo\\ 0",
    "/alignment/translation_mm/check\\ the\\ view\\ after\\ closing",
    "/run/summary",
}


def test_run_video_and_recording_show_every_tick(tree_file, scene, demo_poses, tmp_path):
    import av
    from rerun.experimental import RrdReader

    from fcbt.run.panels import TITLE_HEIGHT

    tree = load_tree(tree_file)
    video, rrd = tmp_path / "run.mp4", tmp_path / "run.rrd"
    robot = FakePerfectRobot(scene, camera_offset(demo_poses[0], 5.0, [0.01, 0.0, 0.0]))
    third_person = np.full((120, 160, 3), (200, 40, 40), np.uint8)  # stands in for the sim's scene camera
    config = RunConfig(live_view=False, video_path=video, rrd_path=rrd)
    summary = run_tree(tree, robot, config, observers=[HoldWhenIdle(robot)], scene_view=lambda: third_person)
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(stream)]
    assert len(frames) == summary.ticks
    tile = TITLE_HEIGHT + 240
    first = frames[0]
    assert first.shape == (2 * tile, 3 * 320, 3)
    assert first[tile + TITLE_HEIGHT :, :320].max() > 0  # the flow tile of the first servo tick is drawn
    third = first[tile + TITLE_HEIGHT + 4 : -4, 324:636].reshape(-1, 3).mean(axis=0)
    assert np.allclose(third, (200, 40, 40), atol=12)  # the third-person tile
    entities = set(RrdReader(rrd).store().schema().entity_paths())
    missing = RECORDED_ENTITIES - entities
    assert not missing, f"not in the recording: {sorted(missing)}"
    live, before, after = (_recorded_points(rrd, f"/world/wrist_camera/points/{cloud}") for cloud in CLOUDS)
    first = min(after)  # the first alignment, 1 cm and 5 degrees from the demo view
    assert first in live and (live[first][:, 2] > 0).all()  # in the camera frame, in front of it
    assert before[first].shape == after[first].shape and before[first].shape[0] > 100
    moved = np.linalg.norm(after[first] - before[first], axis=1)
    assert 0.005 < np.median(moved) < 0.03  # the demo's points as the alignment maps them into the live camera


CLOUDS = ("live", "demo_before", "demo_after")
TERMINAL_SYMBOLS = {  # what py_trees draws statuses with when stdout is a terminal
    py_trees.common.Status.SUCCESS: "\x1b[32m✓\x1b[0m",
    py_trees.common.Status.FAILURE: "\x1b[31m✕\x1b[0m",
    py_trees.common.Status.INVALID: "\x1b[33m-\x1b[0m",
    py_trees.common.Status.RUNNING: "\x1b[34m*\x1b[0m",
}


def test_the_recording_holds_the_tree_as_a_graph_with_status_series_and_no_terminal_escapes(
    tree_file, scene, demo_poses, tmp_path, monkeypatch
):
    from rerun.experimental import RrdReader

    from fcbt.run.tree_graph import STATUS_RGB

    for status, symbol in TERMINAL_SYMBOLS.items():
        monkeypatch.setitem(py_trees.display.unicode_symbols, status, symbol)
    tree, rrd = load_tree(tree_file), tmp_path / "run.rrd"
    robot = FakePerfectRobot(scene, camera_offset(demo_poses[0], 5.0, [0.01, 0.0, 0.0]))
    summary = run_tree(tree, robot, RunConfig(live_view=False, rrd_path=rrd), observers=[HoldWhenIdle(robot)])
    assert summary.outcome == "success"
    batches = [chunk.to_record_batch() for chunk in RrdReader(rrd).store().stream().to_chunks()]
    texts = [value for batch in batches for column in batch.columns for value in _strings(column.to_pylist())]
    assert any("✓" in text for text in texts)  # the text tree was drawn with the terminal's symbols ...
    assert not [text for text in texts if "\x1b" in text]  # ... and recorded without their escapes
    graph = _latest(batches, "GraphNodes:colors")
    ids, edges = _latest(batches, "GraphNodes:node_ids"), _latest(batches, "GraphEdges:edges")
    assert ids[0] == "root/sequence" and len(edges) == len(ids) - 1  # a tree: every node but the root has a parent
    success = int.from_bytes(bytes([*STATUS_RGB[py_trees.common.Status.SUCCESS], 255]), "big")
    assert graph == [success] * len(ids)  # at the end every node succeeded
    servo = _series(batches, "/tree/nodes/root/sequence\\[1\\]/servo")
    assert servo[0][1] == 1.0 and servo[-1][1] == 2.0  # running from its first tick, a success at its last
    assert [value for _, value in servo] == [1.0, 2.0]  # logged when it changed, not every tick


def _strings(values):
    """Every string in a column's values, however deeply listed."""
    for value in values:
        if isinstance(value, str):
            yield value
        elif isinstance(value, list | tuple | dict):
            yield from _strings(value.values() if isinstance(value, dict) else value)


def _latest(batches, suffix):
    """The last value logged in a column whose name ends with ``suffix``."""
    values = [
        value
        for batch in batches
        for name in batch.schema.names
        if name.endswith(suffix)
        for value in batch.column(name).to_pylist()
        if value is not None
    ]
    return values[-1]


def _series(batches, entity):
    """The (tick, value) points of an entity's scalar series."""
    points = []
    for batch in batches:
        if batch.schema.metadata.get(b"rerun:entity_path", b"").decode() != entity or "tick" not in batch.schema.names:
            continue
        column = next(name for name in batch.schema.names if name.endswith("Scalars:scalars"))
        for tick, value in zip(batch.column("tick").to_pylist(), batch.column(column).to_pylist(), strict=True):
            if value is not None:
                points.append((tick, value[0]))
    return sorted(points)


def _recorded_points(rrd, entity):
    """The points a recording holds for ``entity``, by tick."""
    from rerun.experimental import RrdReader

    by_tick = {}
    for chunk in RrdReader(rrd).store().stream().filter(content=entity).to_chunks():
        batch = chunk.to_record_batch()
        column = next(name for name in batch.schema.names if name.endswith("Points3D:positions"))
        for tick, positions in zip(batch.column("tick").to_pylist(), batch.column(column).to_pylist(), strict=True):
            if positions:
                by_tick[tick] = np.array(positions)
    return by_tick


def test_replay_relative_repeats_the_demo_motion_and_replay_base_goes_to_the_demo_pose(scene, demo_poses, tree_file):
    from fcbt.behaviours import TaskContext
    from fcbt.behaviours.motion import Replay, ReplayParams

    tree = load_tree(tree_file)
    start = camera_offset(demo_poses[0], 15.0, [0.04, -0.03, 0.0])
    for reference, expected in (
        ("relative", start @ se3.invert(demo_poses[0]) @ demo_poses[1]),
        ("base", demo_poses[1]),
    ):
        robot = FakePerfectRobot(scene, start)
        params = ReplayParams(start=0, stop=1, reference=reference)
        replay = Replay(reference, TaskContext(robot, tree.demo, None), params)
        for _ in range(60):
            replay.tick_once()
            if replay.status.value != "RUNNING":
                break
        assert replay.status.value == "SUCCESS"
        rotation, translation = se3.relative_error(robot.T_base_tcp, expected)
        assert translation < 0.0015 and np.rad2deg(rotation) < 0.6


class FakeWallRobot(FakePerfectRobot):
    """A fake robot for tests only: ``FakePerfectRobot`` with a wall its TCP cannot pass (a point on it and its
    normal, in the base frame), as a held object meets a floor."""

    def __init__(self, scene, T_base_tcp, wall_point_base, wall_normal_base) -> None:
        super().__init__(scene, T_base_tcp)
        self.wall_point_base = np.asarray(wall_point_base)
        self.wall_normal_base = np.asarray(wall_normal_base)

    def move_tcp(self, motion):
        report = super().move_tcp(motion)
        beyond = (self.T_base_tcp[:3, 3] - self.wall_point_base) @ self.wall_normal_base
        if beyond > 0:
            self.T_base_tcp[:3, 3] -= beyond * self.wall_normal_base
        return report


def _run_leaf(leaf, ticks=80):
    for steps in range(ticks):
        leaf.tick_once()
        if leaf.status.value != "RUNNING":
            return leaf.status.value, steps
    return leaf.status.value, ticks


@pytest.mark.parametrize(("blocked_within_mm", "expected"), [(None, "FAILURE"), (3.0, "SUCCESS"), (1.0, "FAILURE")])
def test_a_motion_blocked_near_its_goal_ends_only_when_told_to(
    scene, demo_poses, tree_file, blocked_within_mm, expected
):
    from fcbt.behaviours import TaskContext
    from fcbt.behaviours.motion import Move, MoveParams

    tree = load_tree(tree_file)
    start = demo_poses[0]
    down_base = start[:3, 2]  # the TCP's z axis: the motion below goes 10 mm along it
    robot = FakeWallRobot(scene, start, start[:3, 3] + 0.0085 * down_base, down_base)
    params = MoveParams(translation_mm=(0.0, 0.0, 10.0), max_step_mm=2.0, blocked_within_mm=blocked_within_mm)
    move = Move("lower", TaskContext(robot, tree.demo, None), params)
    status, steps = _run_leaf(move)
    assert status == expected, move.feedback_message
    travelled_mm = se3.translation_norm(se3.invert(start) @ robot.T_base_tcp) * 1e3
    assert travelled_mm == pytest.approx(8.5, abs=1e-6)
    if expected == "SUCCESS":
        assert "blocked 1.5 mm" in move.feedback_message
        assert steps <= 5 + params.blocked_steps + 1  # 8.5 mm in 2 mm steps, then blocked_steps without progress
    else:
        assert "short after 60 steps" in move.feedback_message


def test_placement_recovers_how_the_object_was_moved():
    from fcbt.behaviours.measure import placement, planar

    rng = np.random.default_rng(3)
    for _ in range(20):
        T_base_tcp_demo = se3.from_rotvec(rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3))
        T_base_tcp_live = se3.from_rotvec(rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3))
        T_base_moved = se3.from_rotvec([0, 0, rng.uniform(-0.5, 0.5)], [*rng.uniform(-0.1, 0.1, 2), 0.0])
        # the demo camera carried along with the object, seen from the live camera
        T_live_demo = se3.invert(T_base_tcp_live @ T_TCP_CAM) @ T_base_moved @ T_base_tcp_demo @ T_TCP_CAM
        measured = placement(T_base_tcp_live, T_TCP_CAM, T_live_demo, T_base_tcp_demo)
        np.testing.assert_allclose(measured, T_base_moved, atol=1e-9)
        np.testing.assert_allclose(planar(measured), T_base_moved, atol=1e-9)


def test_measure_holds_still_and_a_replay_relative_to_it_reaches_the_demo_pose(scene, demo_poses, tree_file):
    from fcbt.behaviours import TaskContext
    from fcbt.behaviours.measure import Measure, MeasureParams
    from fcbt.behaviours.motion import Replay, ReplayParams
    from fcbt.perception import FrameAlign

    tree = load_tree(tree_file)
    start = camera_offset(demo_poses[0], 12.0, [0.03, -0.02, 0.0])
    robot = FakePerfectRobot(scene, start)
    context = TaskContext(robot, tree.demo, FrameAlign())
    missing = Replay("early", context, ReplayParams(start=0, stop=1, reference="base", relative_to="block"))
    missing.tick_once()
    assert missing.status.value == "FAILURE" and "no placement 'block'" in missing.feedback_message
    measure = Measure("measure", context, MeasureParams(frame=0, object="block0", key="block"))
    measure.tick_once()
    assert measure.status.value == "SUCCESS" and robot.sent == []
    rotation, translation = se3.relative_error(context.placements["block"], np.eye(4))  # the block did not move
    assert translation < 0.003 and np.rad2deg(rotation) < 1.5  # one alignment from 12 deg away, not a servo
    replay = Replay("carry", context, ReplayParams(start=0, stop=1, reference="base", relative_to="block"))
    for _ in range(60):
        replay.tick_once()
        if replay.status.value != "RUNNING":
            break
    rotation, translation = se3.relative_error(robot.T_base_tcp, demo_poses[1])
    assert replay.status.value == "SUCCESS" and translation < 0.004 and np.rad2deg(rotation) < 1.5


class SignalAt(TickObserver):
    """Sends this process a signal on a given tick (or at the start)."""

    def __init__(self, number: int, tick: int | None) -> None:
        self.number, self.tick = number, tick

    def on_start(self, run) -> None:
        if self.tick is None:
            os.kill(os.getpid(), self.number)

    def on_tick(self, tick) -> None:
        if tick.number == self.tick:
            os.kill(os.getpid(), self.number)
            time.sleep(0.05)  # the handler raises here, in the middle of the run


@pytest.mark.parametrize(("number", "tick"), [(signal.SIGTERM, 2), (signal.SIGINT, None)], ids=["tick", "start"])
def test_sigterm_or_ctrl_c_stops_the_robot_and_ends_the_log_like_ctrl_c(
    tree_file, scene, demo_poses, tmp_path, number, tick
):
    tree = load_tree(tree_file)
    log = tmp_path / "run.jsonl"
    robot = FakePerfectRobot(scene, camera_offset(demo_poses[0], 10.0, [0.03, 0.0, 0.0]))
    with interrupt.stop_on_signals():
        config = RunConfig(live_view=False, log_path=log)
        summary = run_tree(tree, robot, config, observers=[HoldWhenIdle(robot), SignalAt(number, tick)])
        assert interrupt.waiting() is None
        with pytest.raises(interrupt.Interrupted):  # a stop was asked for: no second run starts
            run_tree(tree, robot, config)
    assert summary.outcome == "interrupted" and summary.reason == interrupt.describe(signal.Signals(number).name)
    assert summary.ticks == (tick or 0) and robot.stops >= 1
    end = json.loads(log.read_text().splitlines()[-1])
    assert end["event"] == "end" and end["summary"]["outcome"] == "interrupted"
