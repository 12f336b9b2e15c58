"""The perturbations of the simulated worlds: drawn from the seed, physically valid, recorded."""

import numpy as np
import pytest

import fcbt.hw.sim.perturb  # noqa: F401  (registers the built-in perturbations)
from fcbt.hw.sim.perturb import scene_state
from fcbt.hw.sim.perturb.perturbation import (
    PerturbationRegistryError,
    UnknownPerturbationError,
    parse_perturbations,
    perturbation_named,
    perturbation_names,
    register,
)
from fcbt.hw.sim.perturb.perturber import Perturber
from fcbt.hw.sim.worlds.world import world_named


def test_names_are_parsed_in_the_registry_order_once_each():
    assert perturbation_names() == ["moved", "slip", "clutter", "occluder"]
    assert parse_perturbations("clutter, moved,clutter") == ("moved", "clutter")
    assert parse_perturbations("none") == parse_perturbations("") == ()


def test_an_unknown_name_is_refused_naming_the_known_ones():
    with pytest.raises(UnknownPerturbationError, match="unknown perturbation 'pushed'; perturbations: moved, slip"):
        parse_perturbations("moved,pushed")


def test_a_second_perturbation_of_a_name_is_refused():
    moved = perturbation_named("moved")
    with pytest.raises(PerturbationRegistryError, match="registered twice"):
        register(type(moved)("moved", "another", moved.start))


def robot_in(world: str, perturber: Perturber, width: int = 64, height: int = 48):
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA
    from fcbt.hw.sim.worlds.table_world import TableWorld

    table = TableWorld(extras=perturber.extras)
    config = RobosuiteConfig(
        env_name=world_named(world).env_name, width=width, height=height, env_options=(("world", table),)
    )
    return RobosuiteIIWA(config)


def tick_until_events(robot, perturber: Perturber, focus: str, ticks: int = 40) -> list[dict]:
    """Tick the perturber as a run does (the arm held between ticks), focused on ``focus``."""
    for tick in range(1, ticks + 1):
        robot.hold(1)
        perturber.on_tick(robot, tick, focus)
    return [event.as_record() for event in perturber.events]


def assert_resting_clear(robot, body_name: str) -> None:
    """The body stands on the table (not in it) and reaches into no other body."""
    env = robot.env
    model, data = env.sim.model._model, env.sim.data._data
    body = scene_state.body_id(model, body_name)
    assert scene_state.penetrating(model, data, body) == []
    assert scene_state.extent(model, data, body).bottom_z == pytest.approx(env.table_offset[2], abs=0.002)


def assert_stable(robot) -> None:
    """MuJoCo found the simulation stable all along (no bad accelerations)."""
    import mujoco

    assert robot.env.sim.data._data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def body_pose(robot, name: str) -> np.ndarray:
    from fcbt.hw.sim.worlds.table_scene import pose_from_body

    return pose_from_body(robot.env.sim, robot.env.sim.model.body_name2id(name))


@pytest.mark.render
def test_moved_pushes_the_block_in_focus_by_at_most_3_cm_and_15_degrees_reproducibly():
    runs = []
    for seed in (11, 12, 11):
        perturber = Perturber(("moved",), seed)
        with robot_in("grasp", perturber) as robot:
            robot.reset(seed=seed)
            perturber.at_reset(robot)
            robot.hold(5)  # let the block come to rest from its placement
            start = body_pose(robot, "cube_main")
            events = tick_until_events(robot, perturber, "cube_main")
            end = body_pose(robot, "cube_main")
            assert 1 <= len(events) <= 2
            for event in events:
                assert event["kind"] == "moved" and event["object"] == "cube_main" and event["phase"] == "approach"
                assert 0.0 < event["shift_m"] <= 0.03 + 1e-3
                assert 0.0 < abs(event["turn_deg"]) <= 15.0 + 0.2
            assert_resting_clear(robot, "cube_main")
            assert_stable(robot)
            total = np.linalg.norm(end[:2, 3] - start[:2, 3])
            assert 0.003 < total <= 0.03 * len(events) + 1e-3
            runs.append(events)
    assert runs[0] == runs[2]
    assert runs[0] != runs[1]


@pytest.mark.render
def test_moved_while_carrying_pushes_the_fixture_the_object_goes_to():
    perturber = Perturber(("moved",), 3)
    with robot_in("shape_sorter", perturber) as robot:
        robot.reset(seed=3)  # the shape sorter starts with the block in the fingers
        perturber.at_reset(robot)
        start = body_pose(robot, "sorter_root")
        events = tick_until_events(robot, perturber, "cube_main")
        assert events and {event["object"] for event in events} == {"sorter_root"}
        assert {event["phase"] for event in events} == {"carry"}
        assert np.linalg.norm(body_pose(robot, "sorter_root")[:2, 3] - start[:2, 3]) > 0.003
        assert scene_state.held(robot.env, robot.env.cube_body_id)
        assert_resting_clear(robot, "sorter_root")


@pytest.mark.render
def test_slip_drops_the_held_block_and_the_fingers_close_on_nothing():
    perturber = Perturber(("slip",), 5)
    with robot_in("shape_sorter", perturber) as robot:
        robot.reset(seed=5)
        perturber.at_reset(robot)
        held_width = robot.gripper_width_m()
        height = body_pose(robot, "cube_main")[2, 3]
        (event,) = tick_until_events(robot, perturber, "sorter_root", ticks=10)
        assert event["kind"] == "slip" and event["object"] == "cube_main" and not event["still_held"]
        assert height - body_pose(robot, "cube_main")[2, 3] > 0.02 and event["drop_m"] > 0.02
        assert robot.gripper_width_m() < held_width - 0.01  # the fingers closed further than the block
        assert not scene_state.held(robot.env, robot.env.cube_body_id)


@pytest.mark.render
@pytest.mark.parametrize("world", ["grasp", "pick_and_stow"])
def test_clutter_stands_around_the_target_clear_of_it_reproducibly(world):
    seen = []
    for seed in (21, 21):
        perturber = Perturber(("clutter",), seed)
        with robot_in(world, perturber) as robot:
            robot.reset(seed=seed)
            events = [event.as_record() for event in perturber.at_reset(robot)]
            assert 1 <= len(events) <= 3 and events[0]["colour"] == "the target's"
            robot.hold(10)
            env = robot.env
            model, data = env.sim.model._model, env.sim.data._data
            target = scene_state.extent(model, data, scene_state.body_id(model, "cube_main"))
            for event in events:
                assert_resting_clear(robot, event["object"])
                distractor = scene_state.extent(model, data, scene_state.body_id(model, event["object"]))
                assert np.linalg.norm(distractor.position[:2] - target.position[:2]) < 0.15  # around it
                assert np.all(distractor.half_size <= target.half_size * 1.2 + 1e-4)
                assert np.all(distractor.half_size >= target.half_size * 0.8 - 1e-4)
                assert np.allclose(distractor.position, event["position_m"], atol=0.002)  # at rest where placed
            assert_stable(robot)
            seen.append(events)
    assert seen[0] == seen[1]


@pytest.mark.render
def test_the_occluder_hides_part_of_the_target_from_the_start_view():
    perturber = Perturber(("occluder",), 5000)
    with robot_in("pick_and_stow", perturber, 160, 120) as robot:
        robot.reset(seed=5000)
        block = robot.object_ids["cube_main"]
        visible = np.count_nonzero(robot.observe().segmentation == block)
        (event,) = [event.as_record() for event in perturber.at_reset(robot)]
        assert event["kind"] == "occluder" and event["object"] == "occluder_main"
        assert_resting_clear(robot, "occluder_main")
        segmentation = robot.observe().segmentation
        hidden = 1 - np.count_nonzero(segmentation == block) / visible
        assert 0.1 < hidden < 0.9 and hidden == pytest.approx(event["hidden_fraction"], abs=0.05)
        assert np.count_nonzero(segmentation == robot.object_ids["occluder_main"]) > 0
        distance = np.linalg.norm(body_pose(robot, "occluder_main")[:2, 3] - body_pose(robot, "cube_main")[:2, 3])
        assert distance < 0.08
        standing = body_pose(robot, "occluder_main")
        robot.hold(20)
        np.testing.assert_allclose(body_pose(robot, "occluder_main"), standing, atol=1e-3)  # it stays standing
        assert_stable(robot)
