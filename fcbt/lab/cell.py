"""The cell a lab file describes, connected: the real drivers (Sunrise iiwa, WSG-50, RealSense wrist camera)
behind one ``Robot``, talking to the real devices or, for a lab file with ``emulate``, to emulators of
them backed by a simulated world.

The emulated cell runs the same drivers over the same wires: the Sunrise emulator connects to the
driver's port on loopback, the driver connects to the WSG-50 emulator on loopback, and LeRobot's RealSense
camera reads the emulated SDK. Only the addresses change (loopback; a port of 0 becomes a free one).
"""

from __future__ import annotations

import contextlib
import dataclasses
import socket
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from fcbt.hw.emulated.realsense import EmulatedRealSenseSdk
from fcbt.hw.emulated.sunrise import EmulatedSunriseApp
from fcbt.hw.emulated.world import EmulatedWorld, EmulatedWorldConfig
from fcbt.hw.emulated.wsg50 import EmulatedWsg50
from fcbt.hw.real.kuka_sunrise import KukaSunriseIIWA
from fcbt.hw.real.realsense_wrist import RealSenseWristCamera
from fcbt.hw.real.wsg50 import WSG50
from fcbt.lab.lab_file import LabConfig
from fcbt.perception.camera import CameraModel

LOOPBACK = "127.0.0.1"


@dataclass
class Emulators:
    """The emulated devices of a cell and the world behind them."""

    world: EmulatedWorld
    arm: EmulatedSunriseApp
    gripper: EmulatedWsg50 | None
    camera: EmulatedRealSenseSdk


def free_port(host: str = LOOPBACK) -> int:
    """A TCP port free on ``host`` now."""
    with socket.create_server((host, 0)) as probe:
        return probe.getsockname()[1]


def plan(lab: LabConfig) -> list[str]:
    """What connecting the cell does, in words, one line per device (connects nothing)."""
    arm, camera, gripper = lab.arm, lab.camera, lab.gripper
    limits = lab.limits
    widths = "" if gripper is None else f"{gripper.min_width_m * 1e3:g}..{gripper.max_width_m * 1e3:g} mm"
    lines = [
        f"arm: Sunrise iiwa, listening on {arm.listen_host}:{arm.port} for the application "
        f"(up to {arm.connect_timeout_s:g} s), {arm.motion} motions at {arm.cartesian_velocity_m_s * 1e3:g} mm/s",
        f"limits: steps of at most {limits.max_step_translation_m * 1e3:g} mm and "
        f"{np.rad2deg(limits.max_step_rotation_rad):.2f} deg, TCP inside {list(limits.workspace_min_base_m)} .. "
        f"{list(limits.workspace_max_base_m)} m (base frame)",
        "gripper: none" if gripper is None else f"gripper: WSG-50 at {gripper.host}:{gripper.port}, {widths}",
        f"camera: RealSense {camera.serial_number}, {camera.width}x{camera.height} at {camera.fps} fps, "
        f"T_tcp_cam translation {np.round(camera.T_tcp_cam[:3, 3], 4).tolist()} m",
    ]
    if lab.emulate is not None:
        emulate = lab.emulate
        faults = ", ".join(emulate.faults.active) or "none"
        lines.append(
            f"emulated: every device on loopback, in the simulated world {emulate.world!r} (seed {emulate.seed}, "
            f"variation {emulate.variation}, sensor {emulate.sensor}); faults: {faults}"
        )
    return lines


def _emulated_lab(lab: LabConfig) -> LabConfig:
    """The lab with loopback addresses (and free ports for port 0) for its emulators."""
    arm_port = lab.arm.port or free_port()
    arm = dataclasses.replace(lab.arm, listen_host=LOOPBACK, port=arm_port)
    gripper = None if lab.gripper is None else dataclasses.replace(lab.gripper, host=LOOPBACK)
    return dataclasses.replace(lab, arm=arm, gripper=gripper)


def _start_emulators(lab: LabConfig, demo_camera: CameraModel) -> Emulators:
    """Build the emulated world and its devices (the Sunrise emulator starts trying to connect)."""
    emulate = lab.emulate
    fovy = 2 * np.arctan(demo_camera.height / 2 / demo_camera.K[1, 1])
    camera = CameraModel.from_fov(fovy, lab.camera.width, lab.camera.height)
    world = EmulatedWorld(
        EmulatedWorldConfig(emulate.world, camera, emulate.seed, emulate.variation, emulate.sensor, emulate.camera_fps)
    )
    world.start()
    gripper = None
    if lab.gripper is not None:
        gripper = EmulatedWsg50(world, LOOPBACK, lab.gripper.port)
        gripper.start()
    arm = EmulatedSunriseApp(world, LOOPBACK, lab.arm.port, emulate.faults)
    arm.start()
    return Emulators(world, arm, gripper, EmulatedRealSenseSdk(world, lab.camera.serial_number, emulate.faults))


@contextlib.contextmanager
def connected(lab: LabConfig, demo_camera: CameraModel) -> Iterator[tuple[KukaSunriseIIWA, Emulators | None]]:
    """The cell's robot (and its emulators, for an emulated lab), connected; everything stopped and closed
    when the block ends. ``demo_camera``: the emulated world's wrist camera sees with its field of view."""
    with contextlib.ExitStack() as stack:
        emulators = None
        if lab.emulate is not None:
            lab = _emulated_lab(lab)
            emulators = _start_emulators(lab, demo_camera)
            stack.callback(emulators.world.close)
            stack.callback(emulators.arm.close)
            if emulators.gripper is not None:
                gripper_emulator = emulators.gripper
                stack.callback(gripper_emulator.close)
                lab = dataclasses.replace(lab, gripper=dataclasses.replace(lab.gripper, port=gripper_emulator.port))
            stack.enter_context(emulators.camera.installed())
        camera = stack.enter_context(RealSenseWristCamera(lab.camera))
        gripper = None
        if lab.gripper is not None:
            gripper = WSG50(lab.gripper)
            stack.callback(gripper.close)
        robot = stack.enter_context(KukaSunriseIIWA(lab.arm, camera, gripper))
        yield robot, emulators
