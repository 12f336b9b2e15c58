"""robosuite's KUKA iiwa with a parallel gripper and the eye-in-hand RGB-D camera, behind ``Robot``.

The wrist camera is rendered by fcbt's own MuJoCo renderer (``MujocoRGBDCamera``: colour and metric
depth from one pass; MSAA, reflections, skybox and sites off; per-geom segmentation mapped to object
ids with a numpy lookup, optional as it costs a second pass), in the OpenCV image convention.
Intrinsics come from the camera's field of view, ``T_tcp_cam`` from the simulator (and is checked to
stay constant). A TCP-frame motion is turned into a goal pose in the base frame and
tracked with robosuite's OSC_POSE controller (whose deltas are base-frame only) until reached.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from fcbt.hw.motion_mode import MotionMode, levelling, project_to_top_down
from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport, SafetyLayer, SafetyLimits
from fcbt.hw.sim.scene_camera import SceneCamera, SceneCameraConfig
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from fcbt.perception.mujoco_rgbd import MujocoRGBDCamera

# MuJoCo cameras look along -z with y up; OpenCV cameras look along +z with y down.
T_MJCAM_CVCAM = np.diag([1.0, -1.0, -1.0, 1.0])
CAMERA_NAME = "robot0_eye_in_hand"
OSC_MAX_TRANSLATION_M = 0.05  # robosuite's default OSC_POSE output range for an input of 1
OSC_MAX_ROTATION_RAD = 0.5
OSC_MAX_STIFFNESS = 5000.0  # the stiffest checked to track steadily on the 2 ms physics step


@dataclass(frozen=True)
class RobosuiteConfig:
    """The simulated robot: robosuite environment, camera resolution, motion mode, limits and tracking.

    env_name: a robosuite manipulation environment ("Lift", "PickPlaceCan", "NutAssemblyRound", ...).
    segmentation: also render object ids with every observation (a second render pass).
    camera_fovy_deg: the wrist camera's vertical field of view (None: robosuite's 75 degrees; a real
        wrist camera such as a RealSense D435 sees about 42).
    gripper: a robosuite gripper model; the parallel-jaw "PandaGripper" stands in for the WSG-50.
    position_tolerance_m, rotation_tolerance_rad, max_control_steps: a motion is tracked until the TCP
        is this close to its goal, or for at most this many control steps.
    tracking_integral_gain, tracking_integral_max_m, tracking_integral_max_rad: the OSC controller alone
        stops short of a goal (about 0.4 mm of a 2 mm step, most of a 0.2 mm one), where a real arm's
        position control reaches it; the tracking adds this share of the remaining error, summed over the
        motion's control steps and bounded by these, to each command, as a position servo's integral term
        does (0: none).
    osc_stiffness: the OSC controller's stiffness (per metre and per radian of error, critically damped);
        None: robosuite's (150). A stiffer one stands in for a position-controlled industrial arm, which
        reaches its goal and holds it, against the joints' friction, to a fraction of a millimetre.
    """

    env_name: str = "Lift"
    gripper: str = "PandaGripper"
    width: int = 320
    height: int = 240
    segmentation: bool = True
    camera_fovy_deg: float | None = None
    control_freq: int = 20
    mode: MotionMode = MotionMode.TOP_DOWN_4DOF
    limits: SafetyLimits = field(
        default_factory=lambda: SafetyLimits(
            max_step_translation_m=0.03,
            max_step_rotation_rad=float(np.deg2rad(10.0)),
            workspace_min_base_m=(0.2, -0.5, -0.1),
            workspace_max_base_m=(1.0, 0.5, 0.6),
        )
    )
    position_tolerance_m: float = 0.0001
    rotation_tolerance_rad: float = float(np.deg2rad(0.1))
    max_control_steps: int = 30
    tracking_integral_gain: float = 0.3
    tracking_integral_max_m: float = 0.001
    tracking_integral_max_rad: float = float(np.deg2rad(0.5))
    osc_stiffness: float | None = None
    env_options: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", MotionMode(self.mode))
        if self.osc_stiffness is not None and not 0 < self.osc_stiffness <= OSC_MAX_STIFFNESS:
            raise ValueError(
                f"osc_stiffness must be above 0 and at most {OSC_MAX_STIFFNESS:g}, got {self.osc_stiffness}"
            )


def _bounded(vector: np.ndarray, limit: float) -> np.ndarray:
    """The vector, scaled down to the length ``limit`` where it is longer."""
    length = float(np.linalg.norm(vector))
    return vector * (limit / length) if length > limit else vector


def _pose(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    return se3.make_transform(np.asarray(rotation).reshape(3, 3), position)


class RobosuiteIIWA:
    """A ``SimRobot`` in robosuite: the KUKA iiwa, a parallel gripper and the eye-in-hand RGB-D camera.
    The world checks (``task_success``, ``T_world_object``, ``localisation_error``) need one of
    fcbt's worlds (``fcbt.hw.sim.worlds``) as the environment.

    ``object_ids`` maps each top-level body (an object, the table, the robot) to the id its pixels
    carry in ``Observation.segmentation`` (-1: the floor and anything attached to the world).
    """

    def __init__(self, config: RobosuiteConfig = RobosuiteConfig(), seed: int = 0) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco
        import robosuite

        self.config = config
        self.safety = SafetyLayer(config.limits)
        self.env = robosuite.make(
            config.env_name,
            robots="IIWA",
            gripper_types=config.gripper,
            has_renderer=False,
            has_offscreen_renderer=False,
            use_camera_obs=False,
            control_freq=config.control_freq,
            hard_reset=False,
            ignore_done=True,  # episodes are ended by fcbt (tree outcome, tick limits), not robosuite's horizon
            seed=seed,
            **dict(config.env_options),
        )
        self.env.reset()
        self._stiffen()
        model = self.env.sim.model._model
        # robosuite keeps collision geoms in group 0 and hides them; only visual geoms are seen.
        self._wrist_camera = MujocoRGBDCamera(model, config.width, config.height, geom_groups=(1, 2))
        self._camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        if config.camera_fovy_deg is not None:
            model.cam_fovy[self._camera_id] = config.camera_fovy_deg
        self._site_id = self.env.robots[0].eef_site_id["right"]
        self._base_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "robot0_base")
        self._finger_qpos = [
            model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"gripper0_right_finger_joint{i}")]
            for i in (1, 2)
        ]
        self._geom_root_body = np.append(model.body_rootid[model.geom_bodyid], -1).astype(np.int32)
        self._geom_root_body[self._geom_root_body == 0] = -1
        self.object_ids = {model.body(i).name: i for i in np.unique(model.body_rootid) if i != 0}
        self._gripper_action = -1.0
        self.T_tcp_cam = self._measure_T_tcp_cam()
        self.camera = CameraModel.from_fov(
            np.deg2rad(model.cam_fovy[self._camera_id]), config.width, config.height, self.T_tcp_cam
        )
        self._scene_cameras: list[SceneCamera] = []
        self._closed = False

    def _stiffen(self) -> None:
        """Give the arm's OSC controller the configured stiffness (robosuite rebuilds it at every reset)."""
        stiffness = self.config.osc_stiffness
        if stiffness is not None:
            self.set_osc_gains(np.full(6, float(stiffness)))

    def operational_space_inertia(self) -> tuple[np.ndarray, np.ndarray]:
        """The TCP's translational (kg) and rotational (kg m^2) operational-space inertia matrices, 3x3 each,
        in the base frame's axes, at the configuration of the latest control step."""
        from robosuite.utils.control_utils import opspace_matrices

        controller = self.env.robots[0].part_controllers["right"]
        _, lambda_pos, lambda_ori, _ = opspace_matrices(
            controller.mass_matrix, controller.J_full, controller.J_pos, controller.J_ori
        )
        return lambda_pos, lambda_ori

    def set_osc_gains(self, stiffness: np.ndarray, damping_ratio: float = 1.0) -> None:
        """Give the OSC controller six stiffness gains (per metre and per radian of error, scaled by the
        operational-space inertia; 0 to ``OSC_MAX_STIFFNESS``) and their damping ratio, until the next reset."""
        controller = self.env.robots[0].part_controllers["right"]
        controller.kp = np.clip(np.asarray(stiffness, dtype=float), 0.0, OSC_MAX_STIFFNESS)
        controller.kd = 2.0 * damping_ratio * np.sqrt(controller.kp)

    def _world_poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``T_world_base``, ``T_world_tcp`` and ``T_world_cam`` (OpenCV axes) now."""
        data = self.env.sim.data._data
        T_world_base = _pose(data.xpos[self._base_id], data.xmat[self._base_id])
        T_world_tcp = _pose(data.site_xpos[self._site_id], data.site_xmat[self._site_id])
        T_world_cam = _pose(data.cam_xpos[self._camera_id], data.cam_xmat[self._camera_id]) @ T_MJCAM_CVCAM
        return T_world_base, T_world_tcp, T_world_cam

    def _measure_T_tcp_cam(self) -> np.ndarray:
        _, T_world_tcp, T_world_cam = self._world_poses()
        return se3.invert(T_world_tcp) @ T_world_cam

    def T_world_base(self) -> np.ndarray:
        """The robot base pose in the simulator's world frame (privileged, for experts and checks)."""
        return self._world_poses()[0]

    def T_base_tcp(self) -> np.ndarray:
        """The TCP pose in the robot base frame now."""
        T_world_base, T_world_tcp, _ = self._world_poses()
        return se3.invert(T_world_base) @ T_world_tcp

    def gripper_width_m(self) -> float:
        """Opening between the two fingers (each finger joint is a prismatic slide)."""
        qpos = self.env.sim.data._data.qpos
        return float(abs(qpos[self._finger_qpos[0]]) + abs(qpos[self._finger_qpos[1]]))

    def observe(self) -> Observation:
        data = self.env.sim.data._data
        rgb, depth = self._wrist_camera.rgbd(data, self._camera_id)
        object_ids = None
        if self.config.segmentation:
            object_ids = self._geom_root_body[self._wrist_camera.segmentation(data, self._camera_id)]
        return Observation(
            rgb=rgb,
            depth=depth,
            camera=self.camera,
            T_base_tcp=self.T_base_tcp(),
            gripper_width_m=self.gripper_width_m(),
            timestamp_s=float(data.time),
            segmentation=object_ids,
        )

    def move_tcp(self, motion: np.ndarray) -> MotionReport:
        """Move the TCP by a relative motion in its own frame, through the safety layer, and track it."""
        top_down = self.config.mode is MotionMode.TOP_DOWN_4DOF
        T_base_tcp = self.T_base_tcp()
        report = self.safety.check(T_base_tcp, motion, project=project_to_top_down if top_down else None)
        if not report.rejected:
            T_base_goal = T_base_tcp @ report.T_tcp_sent
            if top_down:
                max_rotation_rad = self.safety.limits.max_step_rotation_rad
                T_base_goal = T_base_goal @ levelling(T_base_goal, report.T_tcp_sent, max_rotation_rad)
            self._track(T_base_goal)
        return report

    def _track(self, T_base_goal: np.ndarray) -> None:
        config = self.config
        gain = config.tracking_integral_gain
        integral_m, integral_rad = np.zeros(3), np.zeros(3)
        for _ in range(config.max_control_steps):
            position_error, rotvec_error = self._errors_to(T_base_goal)
            if (
                np.linalg.norm(position_error) < config.position_tolerance_m
                and np.linalg.norm(rotvec_error) < config.rotation_tolerance_rad
            ):
                return
            integral_m = _bounded(integral_m + gain * position_error, config.tracking_integral_max_m)
            integral_rad = _bounded(integral_rad + gain * rotvec_error, config.tracking_integral_max_rad)
            self._control_step(position_error + integral_m, rotvec_error + integral_rad)

    def step_towards(self, T_base_target: np.ndarray) -> None:
        """One control step of the OSC_POSE controller towards a TCP pose in the base frame (the gripper
        keeps its command); whoever calls it step by step keeps its own integral terms, if any."""
        self._control_step(*self._errors_to(T_base_target))

    def _errors_to(self, T_base_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The TCP's position error (m) and rotation error (rotation vector, rad) to a pose, in the base frame."""
        T_base_tcp = self.T_base_tcp()
        position_error = T_base_target[:3, 3] - T_base_tcp[:3, 3]
        rotvec_error = Rotation.from_matrix(T_base_target[:3, :3] @ T_base_tcp[:3, :3].T).as_rotvec()
        return position_error, rotvec_error

    def _control_step(self, position_m: np.ndarray, rotvec_rad: np.ndarray) -> None:
        """One OSC_POSE control step commanding a base-frame position and rotation delta (clipped to the
        controller's range); the gripper keeps its command."""
        action = np.concatenate(
            [
                np.clip(position_m / OSC_MAX_TRANSLATION_M, -1, 1),
                np.clip(rotvec_rad / OSC_MAX_ROTATION_RAD, -1, 1),
                [self._gripper_action],
            ]
        )
        self.env.step(action)

    def hold(self, steps: int) -> None:
        """Step the simulation with the arm held where it is (the gripper keeps its command)."""
        for _ in range(steps):
            self.env.step(np.concatenate([np.zeros(6), [self._gripper_action]]))

    def task_success(self) -> bool:
        """Whether the world says its task is done."""
        return bool(self.env.success())

    def T_world_object(self) -> np.ndarray:
        """The world's manipulated object in the world frame (privileged)."""
        return self.env.object_pose_world()

    def localisation_error(self) -> tuple[float, float] | None:
        """The camera's true (rotation rad, translation m) from the world's reference view, if it has one."""
        return self.env.localisation_error()

    @property
    def gripper_action(self) -> float:
        """The gripper command robosuite is given at every control step until the next one (-1: open,
        1: close, 0: hold the fingers where they are)."""
        return self._gripper_action

    @gripper_action.setter
    def gripper_action(self, action: float) -> None:
        self._gripper_action = float(np.clip(action, -1.0, 1.0))

    def set_gripper(self, width_m: float, tolerance_m: float = 0.002, max_steps: int = 40) -> None:
        """Move the fingers to an opening (closed loop on the measured width), then hold them there.

        robosuite's parallel grippers integrate the sign of the command each step, so the width is
        reached by opening or closing until it is within tolerance and then commanding zero.
        """
        for _ in range(max_steps):
            error = self.gripper_width_m() - width_m
            if abs(error) <= tolerance_m:
                break
            self._gripper_action = 1.0 if error > 0 else -1.0
            self.hold(1)
        self._gripper_action = 0.0
        self.hold(1)

    def open_gripper(self) -> None:
        self._gripper_action = -1.0
        self.hold(1)

    def close_gripper(self) -> None:
        self._gripper_action = 1.0
        self.hold(1)

    def stop(self) -> None:
        """In simulation nothing moves between commands; stopping only holds the arm for one step."""
        self.hold(1)

    def reset(self, seed: int | None = None) -> Observation:
        if seed is not None:
            self.env.rng = np.random.default_rng(seed)
            initializer = getattr(self.env, "placement_initializer", None)
            samplers = getattr(initializer, "samplers", {}).values() if initializer is not None else ()
            for sampler in (initializer, *samplers):
                if sampler is not None:
                    sampler.rng = self.env.rng
        self.env.reset()
        self._stiffen()
        self._gripper_action = -1.0
        if getattr(self.env, "starts_grasped", False):
            self._start_grasped()
        return self.observe()

    def _start_grasped(self, settle_steps: int = 10, close_steps: int = 15) -> None:
        """For worlds that start with the object in hand: hold it at the grip site while the fingers close."""
        self._gripper_action = 1.0
        for step in range(close_steps):
            if step < settle_steps:
                self.env.hold_block_at_grip_site()
            self.hold(1)

    def scene_camera(self, config: SceneCameraConfig = SceneCameraConfig()) -> SceneCamera:
        """A third-person camera of the world (rendered only when asked), closed with the robot."""
        camera = SceneCamera(self.env.sim.model._model, self.env.sim.data._data, config)
        self._scene_cameras.append(camera)
        return camera

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for camera in self._scene_cameras:
            camera.close()
        self._wrist_camera.close()
        self.env.close()

    def __enter__(self) -> RobosuiteIIWA:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
