"""The lab file: the real cell a tree runs on (arm, gripper, wrist camera, hand-eye calibration, limits), or
its emulation in a simulated world.

A lab file::

    fcbt_lab: 1
    name: iiwa cell
    arm: {driver: sunrise, port: 30001, cartesian_velocity_m_s: 0.02, motion: blocking}
    gripper: {host: 192.168.1.20, port: 1000}
    camera: {serial_number: "123456789012", width: 320, height: 240, fps: 30}
    T_tcp_cam: {translation_m: [0.0, 0.05, 0.02], rotation_xyzw: [0, 0, 0, 1]}   # camera frame into TCP frame
    limits: {max_step_translation_m: 0.01, max_step_rotation_rad: 0.05,
             workspace_min_base_m: [0.3, -0.4, 0.05], workspace_max_base_m: [0.8, 0.4, 0.6]}
    emulate: {world: grasp, seed: 0, sensor: sr300, faults: {disconnect_at_motion: 5}}   # optional

Sections take the fields of the driver's configuration (``SunriseConfig``, ``WsgConfig``,
``RealSenseWristConfig``, ``SafetyLimits``; ``emulate``: ``EmulationConfig``, its ``faults``
``FaultConfig``) by name, in metres, seconds and radians. ``gripper`` may be left out (a cell without
one). Validation reports every problem at once, each with file, line and key, before anything connects.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from fcbt.hw.emulated.faults import FaultConfig
from fcbt.hw.real.kuka_sunrise import SunriseConfig
from fcbt.hw.real.realsense_wrist import RealSenseWristConfig
from fcbt.hw.real.wsg50 import WsgConfig
from fcbt.hw.safety import SafetyLimits
from fcbt.hw.sensor.presets import preset_names
from fcbt.hw.sim.worlds.world import world_names
from fcbt.perception import se3
from fcbt.tree.located import Located, TreeError, TreeValidationError, read_located
from fcbt.tree.params import read_value, shown

LAB_SCHEMA_VERSION = 1
ARM_DRIVERS = ("sunrise",)
QUATERNION_NORM_TOLERANCE = 1e-3
TOP_LEVEL_KEYS = ("fcbt_lab", "name", "arm", "gripper", "camera", "T_tcp_cam", "limits", "emulate")
REQUIRED_KEYS = ("fcbt_lab", "arm", "camera", "T_tcp_cam")
SET_BY_THE_LAB = {
    SunriseConfig: ("limits", "dry_run", "log_path"),
    WsgConfig: ("dry_run", "log_path"),
    RealSenseWristConfig: ("T_tcp_cam",),
}


class LabFileError(TreeValidationError):
    """A lab file did not validate; ``errors`` lists every problem, each with file, line and key."""


@dataclass(frozen=True)
class EmulationConfig:
    """The simulated world the emulated devices run in: world, seed, variation, sensor model (a preset
    name), the camera's frame rate, and the faults to inject. The wrist camera's field of view is the
    demo's, as in ``fcbt run --sim``."""

    world: str
    seed: int = 0
    variation: str = "default"
    sensor: str = "ideal"
    camera_fps: float = 30.0
    faults: FaultConfig = field(default_factory=FaultConfig)


@dataclass(frozen=True)
class LabConfig:
    """A validated lab file: the drivers' configurations, the hand-eye calibration and the emulation."""

    path: Path
    name: str
    arm: SunriseConfig
    camera: RealSenseWristConfig
    gripper: WsgConfig | None = None
    emulate: EmulationConfig | None = None

    @property
    def T_tcp_cam(self) -> np.ndarray:
        return self.camera.T_tcp_cam

    @property
    def limits(self) -> SafetyLimits:
        return self.arm.limits


class _Reader:
    """Reads one lab file, collecting its problems."""

    def __init__(self, shown_as: str) -> None:
        self.file = shown_as
        self.errors: list[TreeError] = []

    def error(self, line: int, path: str, message: str) -> None:
        self.errors.append(TreeError(self.file, line, path, message))

    def mapping(self, loc: Located | None, path: str) -> dict[str, Located] | None:
        if loc is None:
            return None
        if not loc.is_mapping:
            self.error(loc.line, path, f"must be a mapping, got {shown(loc.plain())}")
            return None
        return loc.value

    def section(
        self, loc: Located | None, path: str, config_type: type, leave_out: tuple[str, ...] = (), **given
    ) -> object | None:
        """``config_type`` made from a section's values (its other fields at their defaults), or None."""
        body = self.mapping(loc, path)
        if body is None:
            return None
        hints = typing.get_type_hints(config_type)
        names = [f.name for f in dataclasses.fields(config_type) if f.name not in leave_out and f.name not in given]
        values = dict(given)
        problems = len(self.errors)
        for key, item in body.items():
            if key not in names:
                self.error(item.line, f"{path}.{key}", f"unknown key; {path} takes {', '.join(names)}")
                continue
            ok, value, message = read_value(key, hints[key], item.plain())
            if not ok:
                self.error(item.line, f"{path}.{key}", message)
                continue
            values[key] = value
        required = [
            f.name
            for f in dataclasses.fields(config_type)
            if f.name in names
            and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
            and f.name not in values
        ]
        for name in required:
            self.error(loc.line, path, f"{name} is required")
        if len(self.errors) > problems:
            return None
        try:
            return config_type(**values)
        except (ValueError, TypeError) as error:
            self.error(loc.line, path, str(error))
            return None

    def transform(self, loc: Located | None, path: str) -> np.ndarray | None:
        body = self.mapping(loc, path)
        if body is None:
            return None
        translation, rotation = body.get("translation_m"), body.get("rotation_xyzw")
        for key, item in body.items():
            if key not in ("translation_m", "rotation_xyzw"):
                self.error(item.line, f"{path}.{key}", "unknown key; T_tcp_cam takes translation_m and rotation_xyzw")
        t = self._vector(translation, loc.line, path, "translation_m", 3)
        q = self._vector(rotation, loc.line, path, "rotation_xyzw", 4)
        if q is not None:
            norm = float(np.linalg.norm(q))
            if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
                self.error(rotation.line, f"{path}.rotation_xyzw", f"is not a unit quaternion (norm {norm:.4g})")
                return None
        if t is None or q is None:
            return None
        return se3.make_transform(Rotation.from_quat(q / norm).as_matrix(), t)

    def _vector(self, item: Located | None, line: int, path: str, key: str, size: int) -> np.ndarray | None:
        if item is None:
            self.error(line, path, f"{key} is required")
            return None
        ok, value, message = read_value(key, tuple[float, ...], item.plain())
        if not ok or len(value) != size:
            self.error(item.line, f"{path}.{key}", message or f"{key} must be {size} numbers, got {len(value)}")
            return None
        return np.array(value)


def _names(loc: Located | None, reader: _Reader, path: str, allowed: list[str]) -> None:
    if loc is not None and loc.value not in allowed:
        reader.error(loc.line, path, f"unknown {path.split('.')[-1]} {shown(loc.value)}; one of {', '.join(allowed)}")


def load_lab(path: str | Path) -> LabConfig:
    """The validated lab file; ``LabFileError`` listing every problem otherwise."""
    path = Path(path)
    try:
        document = read_located(path, str(path))
    except TreeValidationError as error:
        raise LabFileError(error.errors) from None
    reader = _Reader(str(path))
    top = reader.mapping(document, "")
    if top is None:
        raise LabFileError(reader.errors)
    for key, item in top.items():
        if key not in TOP_LEVEL_KEYS:
            reader.error(item.line, key, f"unknown key; a lab file has {', '.join(TOP_LEVEL_KEYS)}")
    for key in REQUIRED_KEYS:
        if key not in top:
            reader.error(document.line, "", f"{key} is required")
    version = top.get("fcbt_lab")
    if version is not None and version.value != LAB_SCHEMA_VERSION:
        reader.error(version.line, "fcbt_lab", f"this fcbt reads lab files of version {LAB_SCHEMA_VERSION}")
    name = top.get("name")
    if name is not None and not isinstance(name.value, str):
        reader.error(name.line, "name", f"must be a string, got {shown(name.value)}")
    arm_body = reader.mapping(top.get("arm"), "arm") or {}
    driver = arm_body.get("driver")
    if driver is not None and driver.value not in ARM_DRIVERS:
        drivers = ", ".join(ARM_DRIVERS)
        reader.error(driver.line, "arm.driver", f"unknown driver {shown(driver.value)}; one of {drivers}")
    arm_values = {key: item for key, item in arm_body.items() if key != "driver"}
    limits = reader.section(top.get("limits"), "limits", SafetyLimits) if "limits" in top else SafetyLimits()
    arm_loc = Located(arm_values, top["arm"].line) if "arm" in top and top["arm"].is_mapping else top.get("arm")
    arm = reader.section(arm_loc, "arm", SunriseConfig, SET_BY_THE_LAB[SunriseConfig], limits=limits or SafetyLimits())
    gripper = reader.section(top.get("gripper"), "gripper", WsgConfig, SET_BY_THE_LAB[WsgConfig])
    T_tcp_cam = reader.transform(top.get("T_tcp_cam"), "T_tcp_cam")
    camera = reader.section(
        top.get("camera"),
        "camera",
        RealSenseWristConfig,
        SET_BY_THE_LAB[RealSenseWristConfig],
        T_tcp_cam=np.eye(4) if T_tcp_cam is None else T_tcp_cam,
    )
    emulate = _emulation(top.get("emulate"), reader)
    for section, config in (("arm", arm), ("gripper", gripper)):
        if config is not None and not 0 <= config.port <= 65535:
            reader.error(top[section].line, f"{section}.port", f"must be a TCP port (1 to 65535), got {config.port}")
        elif config is not None and config.port == 0 and "emulate" not in top:
            reader.error(top[section].line, f"{section}.port", "0 (a free port) is for emulated cells only")
    if reader.errors:
        raise LabFileError(sorted(reader.errors, key=lambda error: error.line))
    return LabConfig(path, name.value if name is not None else path.stem, arm, camera, gripper, emulate)


def _emulation(loc: Located | None, reader: _Reader) -> EmulationConfig | None:
    body = reader.mapping(loc, "emulate")
    if body is None:
        return None
    faults = reader.section(body["faults"], "emulate.faults", FaultConfig) if "faults" in body else FaultConfig()
    _names(body.get("world"), reader, "emulate.world", world_names())
    _names(body.get("sensor"), reader, "emulate.sensor", preset_names())
    values = {key: item for key, item in body.items() if key != "faults"}
    return reader.section(Located(values, loc.line), "emulate", EmulationConfig, faults=faults or FaultConfig())
