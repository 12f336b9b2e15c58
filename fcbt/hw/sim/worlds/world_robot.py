"""The simulated robot of a named world: its robosuite configuration, the wrist camera as a demo's."""

from __future__ import annotations

import dataclasses

import numpy as np

from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig
from fcbt.hw.sim.worlds.table_world import TableWorld
from fcbt.hw.sim.worlds.world import World
from fcbt.perception.camera import CameraModel


def robot_config_for(
    world: World,
    variation: str,
    camera: CameraModel,
    extras: tuple = (),
    segmentation: bool = True,
    control_freq: int = RobosuiteConfig.control_freq,
) -> RobosuiteConfig:
    """The robosuite configuration of ``world`` in one of its variations (ValueError for an unknown one),
    with the extra free boxes a run asks for, its wrist camera of ``camera``'s size and vertical field of view."""
    table_world = dataclasses.replace(TableWorld(**world.variation(variation)), extras=extras)
    return RobosuiteConfig(
        env_name=world.env_name,
        width=camera.width,
        height=camera.height,
        segmentation=segmentation,
        camera_fovy_deg=float(np.rad2deg(2 * np.arctan(camera.height / 2 / camera.K[1, 1]))),
        control_freq=control_freq,
        env_options=(("world", table_world),),
    )
