"""Run a task tree in its robosuite world, the wrist camera as the demo's (size, field of view), reset for a seed."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from fcbt import interrupt
from fcbt.behaviours.context import FOCUS_KEY
from fcbt.hw.sim.protocol import SimRobot
from fcbt.hw.sim.scene_camera import SceneCameraConfig
from fcbt.hw.sim.worlds.world import UnknownWorldError, world_named
from fcbt.run.observer import RunConfig, RunStart, RunSummary, Tick, TickObserver
from fcbt.run.runner import RunStartError, run_tree
from fcbt.run.tick_frames import SceneView
from fcbt.tree.spec import TaskTree

if TYPE_CHECKING:
    from fcbt.hw.sensor.presets import SensorPreset
    from fcbt.hw.sim.perturb.perturber import Perturber
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


@dataclass(frozen=True)
class SimWorld:
    """Which world to run in, in which of its variations (``fcbt.hw.sim.worlds``) and the camera preset the
    wrist frames are seen through (``fcbt.hw.sensor``: a preset or its name; ``ideal``: the renderer's perfect
    frames), the third-person camera rendered for the run's video and recording (only when one is
    written), and the perturbations of the world during the run (``fcbt.hw.sim.perturb``, by name)."""

    world: str
    seed: int = 0
    variation: str = "default"
    sensor: str | SensorPreset = "ideal"
    scene_camera: SceneCameraConfig = SceneCameraConfig()
    perturb: tuple[str, ...] = ()


@dataclass
class SimEpisode:
    """One run in simulation: the run's summary, the manipulated object's pose at the start, in the
    localisation world the true final error of the camera from the reference view, and what the
    perturbations changed (``PerturbationEvent.as_record`` each, in order)."""

    summary: RunSummary
    T_world_object: np.ndarray
    true_error_mm: float | None = None
    true_error_deg: float | None = None
    perturbations: list[dict] = field(default_factory=list)


class HoldWhenIdle(TickObserver):
    """Simulated time passes only when the simulation steps: on a tick where the tree sent no command,
    hold the arm for one control step (so that fingers close and waits see time pass)."""

    def __init__(self, robot: SimRobot) -> None:
        self._robot = robot

    def on_tick(self, tick: Tick) -> None:
        if not tick.commands:
            self._robot.hold(1)


class PerturbWhileRunning(TickObserver):
    """After every tick, let the episode's perturbations change the world (told the object in focus); what
    they change, and what they changed at the reset (with the first tick), goes into the tick's records
    (``{"leaf": "perturbation", ...}``), so that the run log has it."""

    def __init__(self, perturber: Perturber, simulated: RobosuiteIIWA) -> None:
        self._perturber = perturber
        self._simulated = simulated
        self._blackboard = None
        self._logged = 0

    @property
    def events(self) -> list[dict]:
        """What the perturbations changed so far, as records."""
        return [event.as_record() for event in self._perturber.events]

    def on_start(self, run: RunStart) -> None:
        self._blackboard = run.context.blackboard

    def on_tick(self, tick: Tick) -> None:
        self._perturber.on_tick(self._simulated, tick.number, self._blackboard.get(FOCUS_KEY))
        for event in self._perturber.events[self._logged :]:
            tick.events.records.append({"leaf": "perturbation", **event.as_record()})
        self._logged = len(self._perturber.events)


def run_on_sim_robot(
    tree: TaskTree,
    robot: SimRobot,
    config: RunConfig = RunConfig(),
    scene_view: SceneView | None = None,
    perturbing: PerturbWhileRunning | None = None,
) -> SimEpisode:
    """Run the tree on a simulated robot as it is now, holding it on ticks without a command; the
    world's verdict and its privileged state (object pose at the start, true localisation error) are
    recorded in the episode. ``scene_view``: the third-person view for the video and the recording;
    ``perturbing``: the episode's perturbations, whose events the episode records."""
    T_world_object = robot.T_world_object()
    observers: list[TickObserver] = [HoldWhenIdle(robot)]
    if perturbing is not None:
        observers.append(perturbing)
    summary = run_tree(tree, robot, config, task_success=robot.task_success, observers=observers, scene_view=scene_view)
    episode = SimEpisode(summary, T_world_object)
    if perturbing is not None:
        episode.perturbations = perturbing.events
    error = robot.localisation_error()
    if error is not None:
        rotation, translation = error
        episode.true_error_mm, episode.true_error_deg = translation * 1e3, float(np.rad2deg(rotation))
    return episode


def run_in_sim(tree: TaskTree, world: SimWorld, config: RunConfig = RunConfig()) -> SimEpisode:
    """Run the tree once in a fresh episode of the world (whose success the summary records). Worlds
    whose recording started displaced (localisation) start displaced alike, by the seed; the world's
    perturbations change it from there. Under the ``fcbt`` command's signal handling, no simulator is
    built once a stop was asked for (``fcbt.interrupt``)."""
    interrupt.proceed()
    logging.getLogger("robosuite_logs").setLevel(logging.WARNING)
    from fcbt.hw.sensor import with_sensor
    from fcbt.hw.sim.experts import displace_camera
    from fcbt.hw.sim.perturb.perturbation import UnknownPerturbationError
    from fcbt.hw.sim.perturb.perturber import Perturber
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA
    from fcbt.hw.sim.worlds.world_robot import robot_config_for

    try:
        declared = world_named(world.world)
        perturber = Perturber(world.perturb, world.seed)
        robot_config = robot_config_for(declared, world.variation, tree.demo.info.camera, perturber.extras)
    except (UnknownWorldError, UnknownPerturbationError, ValueError) as error:
        raise RunStartError(str(error)) from error
    with RobosuiteIIWA(robot_config) as simulated:
        robot = with_sensor(simulated, world.sensor, world.seed)
        robot.reset(seed=world.seed)
        if declared.displace_camera_first:
            displace_camera(robot, np.random.default_rng(world.seed))
        perturber.at_reset(simulated)
        perturbing = PerturbWhileRunning(perturber, simulated) if world.perturb else None
        scene_view = simulated.scene_camera(world.scene_camera).render if config.shows_frames else None
        return run_on_sim_robot(tree, robot, config, scene_view, perturbing)
