"""The paper's localisation experiment in robosuite: servo the iiwa's wrist camera back to a demonstrated view.

The scripted expert records the demonstration (the reference view of a textured plate, and the
plate's mask from segmentation); the lighting is then changed, the camera displaced up to 8 cm in
its plane and turned, and FrameAlign servos the arm back through the ``Robot`` interface: each step
moves the TCP by a gain-scaled fraction of the camera motion ``T_live_demo`` (in the TCP frame,
through the safety layer), warm-starting the next alignment from the estimate moved by that step.
It leaves a video, a contact sheet and a JSON report with the true error at every step.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from fcbt.perception import se3
from fcbt.perception.frame_align import FrameAlign, FrameAlignConfig
from fcbt.run.media import servo_panel, step_lines, step_record, write_servo_report


@dataclass(frozen=True)
class LocaliseDemoConfig:
    """World, start displacement, lighting change, servo gain and the stop tolerance."""

    width: int = 320
    height: int = 240
    seed: int = 0
    texture: str = "textured"
    max_offset_m: float = 0.08
    max_yaw_deg: float = 15.0
    live_light_scale: float = 0.7
    gain: float = 0.8
    tolerance_translation_m: float = 0.001
    tolerance_rotation_deg: float = 0.3
    max_steps: int = 40
    video_fps: int = 8


def run_localise_demo(
    out_dir: Path,
    config: LocaliseDemoConfig = LocaliseDemoConfig(),
    align_config: FrameAlignConfig = FrameAlignConfig(),
) -> dict:
    """Run the experiment; write ``video.mp4``, ``contact_sheet.png`` and ``report.json``; return the report."""
    import fcbt.hw.sim.task_worlds  # noqa: F401  (registers the worlds with robosuite)
    from fcbt.hw.sim.experts import displace_camera, localise_expert
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA
    from fcbt.hw.sim.task_worlds import TableWorld

    out_dir.mkdir(parents=True, exist_ok=True)
    world = TableWorld(texture=config.texture)
    robot_config = RobosuiteConfig(
        env_name="FcbtLocalise", width=config.width, height=config.height, env_options=(("world", world),)
    )
    align = FrameAlign(align_config)
    panels, steps = [], []
    with RobosuiteIIWA(robot_config) as robot:
        robot.reset(seed=config.seed)
        localise_expert(robot)
        demo_observation = robot.observe()
        T_world_cam_demo = robot.env.camera_pose_world()
        mask = demo_observation.segmentation == robot.object_ids["plate_main"]
        target = align.prepare(demo_observation.frame, mask)
        robot.env.sim.model.light_diffuse[:] *= config.live_light_scale
        displace_camera(robot, np.random.default_rng(config.seed), config.max_offset_m, np.deg2rad(config.max_yaw_deg))
        T_tcp_cam = robot.T_tcp_cam
        T_live_demo_prior = None
        converged = False
        for step in range(config.max_steps):
            live = robot.observe()
            started = time.perf_counter()
            result = align.align_prepared(target, live.frame, T_live_demo_prior)
            align_ms = (time.perf_counter() - started) * 1e3
            T_live_demo_true = se3.invert(robot.env.camera_pose_world()) @ T_world_cam_demo
            record = step_record(step, result, T_live_demo_true, align_ms)
            panels.append(servo_panel(demo_observation.rgb, mask, live.rgb, step_lines(record)))
            steps.append(record)
            if not result.ok:
                T_live_demo_prior = None
                robot.stop()
                continue
            if result.translation_m < config.tolerance_translation_m and result.rotation_rad < np.deg2rad(
                config.tolerance_rotation_deg
            ):
                converged = True
                break
            T_cam_step = se3.scale_transform(result.T_live_demo, config.gain)
            report = robot.move_tcp(T_tcp_cam @ T_cam_step @ se3.invert(T_tcp_cam))
            record["clipped"] = report.clipped
            T_cam_sent = se3.invert(T_tcp_cam) @ report.T_tcp_sent @ T_tcp_cam
            T_live_demo_prior = se3.invert(T_cam_sent) @ result.T_live_demo
        rotation, translation = robot.env.localisation_error()
    return write_servo_report(
        out_dir,
        panels,
        steps,
        converged,
        asdict(config),
        config.video_fps,
        final_error_to_reference_view_mm=translation * 1e3,
        final_error_to_reference_view_deg=float(np.rad2deg(rotation)),
    )
