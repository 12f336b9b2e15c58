import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fcbt.hw.robot import Observation, Robot
from fcbt.hw.safety import MotionReport
from fcbt.hw.sensor import SensorModel, SensorPreset, SensorRobot, make_sensor, preset, preset_names, with_sensor
from fcbt.hw.sensor.colour import motion_blur_kernel
from fcbt.hw.sensor.depth import occlusion_shadow, quantise
from fcbt.hw.sensor.presets import ColourEffects, DepthEffects
from fcbt.hw.sim.protocol import SimRobot
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

WIDTH, HEIGHT = 640, 480
CAMERA = CameraModel.from_fov(np.deg2rad(58.0), WIDTH, HEIGHT)
REAL_PRESETS = [name for name in preset_names() if name != "ideal"]


def textured_rgb(seed: int = 0) -> np.ndarray:
    """Mid-grey with texture (no very dark or saturated pixels)."""
    return np.random.default_rng(seed).integers(60, 200, (HEIGHT, WIDTH, 3), dtype=np.uint8)


def observation(depth, rgb=None, T_base_tcp=None, timestamp_s=0.0) -> Observation:
    return Observation(
        rgb=textured_rgb() if rgb is None else rgb,
        depth=np.asarray(depth, np.float32),
        camera=CAMERA,
        T_base_tcp=np.eye(4) if T_base_tcp is None else T_base_tcp,
        gripper_width_m=0.05,
        timestamp_s=timestamp_s,
        segmentation=np.zeros((HEIGHT, WIDTH), np.int32),
    )


def plane(z_m: float) -> np.ndarray:
    return np.full((HEIGHT, WIDTH), z_m, np.float32)


def scene_depth() -> np.ndarray:
    """A far plane with a near box in front of it (depth edges) and a hole."""
    depth = plane(0.9)
    depth[150:330, 250:420] = 0.5
    depth[20:40, 20:40] = 0.0
    return depth


def depth_only(effects: DepthEffects) -> SensorModel:
    return SensorModel(SensorPreset("test", "depth effects only", depth=effects), seed=3)


def test_ideal_is_a_bit_exact_passthrough():
    obs = observation(scene_depth())
    assert make_sensor("ideal").apply(obs) is obs
    robot = FakeRecordingRobot(obs)
    seen = with_sensor(robot, "ideal").observe()
    assert seen.rgb.tobytes() == obs.rgb.tobytes() and seen.depth.tobytes() == obs.depth.tobytes()


@pytest.mark.parametrize("name", REAL_PRESETS)
def test_same_seed_same_frames_different_seed_different(name):
    first, second = observation(scene_depth()), observation(scene_depth(), T_base_tcp=se3.from_rotvec([0, 0, 0.02]))
    runs = []
    for seed in (5, 5, 6):
        sensor = make_sensor(name, seed)
        runs.append([sensor.apply(first), sensor.apply(second)])
    for a, b in zip(runs[0], runs[1], strict=True):
        np.testing.assert_array_equal(a.rgb, b.rgb)
        np.testing.assert_array_equal(a.depth, b.depth)
    assert not np.array_equal(runs[0][1].rgb, runs[2][1].rgb)
    assert not np.array_equal(runs[0][1].depth, runs[2][1].depth)


def test_reset_restarts_the_stream_per_episode_seed():
    sensor = make_sensor("sr300", 1)
    obs = observation(scene_depth())
    sensor.reset(7)
    a = sensor.apply(obs)
    sensor.apply(obs)
    sensor.reset(7)
    np.testing.assert_array_equal(sensor.apply(obs).depth, a.depth)


@pytest.mark.parametrize("name", REAL_PRESETS)
def test_no_nan_and_dtypes_kept(name):
    depth = scene_depth()
    depth[0, :10] = np.nan
    depth[1, :10] = np.inf
    seen = make_sensor(name, 0).apply(observation(depth))
    assert seen.depth.dtype == np.float32 and seen.depth.shape == (HEIGHT, WIDTH)
    assert seen.rgb.dtype == np.uint8 and seen.rgb.shape == (HEIGHT, WIDTH, 3)
    assert np.all(np.isfinite(seen.depth)) and np.all(seen.depth >= 0)
    assert np.all(seen.depth[0, :10] == 0) and np.all(seen.depth[1, :10] == 0)
    assert seen.segmentation is not None and seen.camera is CAMERA


@pytest.mark.parametrize("name", ["sr300", "d435"])
def test_depth_noise_grows_with_distance_as_the_preset_says(name):
    """Measured on a flat plane at two depths (the image interior, away from the correlated noise's borders)."""
    effects = preset(name).depth
    window = effects.noise_correlation_px
    for z in (0.4, 1.0):
        seen = depth_only(effects).apply(observation(plane(z)))
        values = seen.depth[20:-20, 20:-20]
        values = values[values > 0]
        expected = np.hypot(effects.axial_sigma_m(z), effects.depth_unit_m / np.sqrt(12))
        independent = values.size / window**2  # the noise is correlated over window x window pixels
        tolerance = 5.0 * expected / np.sqrt(2 * independent)  # 5 standard errors of a sample std
        assert abs(values.std() - expected) < tolerance, (z, values.std(), expected, tolerance)
        assert abs(values.mean() - z) < 5 * expected / np.sqrt(independent) + effects.depth_unit_m


def test_quantisation_to_the_depth_unit_and_to_disparity_steps():
    z = np.linspace(0.6, 3.0, 5000, dtype=np.float32)[None, :]
    sr300 = quantise(z, preset("sr300").depth)
    np.testing.assert_allclose(sr300 / 0.000125, np.rint(sr300 / 0.000125), atol=1e-3)
    effects = dataclasses.replace(preset("kinect_v1").depth, depth_unit_m=0.0)
    kinect = quantise(z, effects)
    levels = np.unique(kinect[(kinect > 1.9) & (kinect < 2.1)])
    steps = np.diff(levels)
    expected = effects.inverse_depth_step_per_m * levels[:-1] * levels[1:]
    np.testing.assert_allclose(steps, expected, rtol=1e-3)
    assert 0.010 < steps.mean() < 0.013  # ~11.6 mm at 2 m


@pytest.mark.parametrize("name", REAL_PRESETS)
def test_closer_than_the_minimum_range_gives_zero(name):
    effects = preset(name).depth
    seen = make_sensor(name, 0).apply(observation(plane(effects.min_range_m * 0.7)))
    assert np.all(seen.depth == 0)


def test_random_dropout_fraction():
    n = HEIGHT * WIDTH
    seen = depth_only(DepthEffects(dropout_fraction=0.1)).apply(observation(plane(1.0)))
    fraction = float((seen.depth == 0).mean())
    assert abs(fraction - 0.1) < 5 * np.sqrt(0.1 * 0.9 / n)
    assert np.all(seen.depth[seen.depth > 0] == np.float32(1.0))


def test_dark_and_saturated_pixels_lose_depth():
    rgb = textured_rgb()
    rgb[:, :100] = 2
    rgb[:, -100:] = 255
    effects = DepthEffects(dark_luma=10.0, dark_dropout=1.0, saturated_level=250, saturated_dropout=1.0)
    seen = depth_only(effects).apply(observation(plane(1.0), rgb=rgb))
    assert np.all(seen.depth[:, :100] == 0) and np.all(seen.depth[:, -100:] == 0)
    assert np.all(seen.depth[:, 100:-100] > 0)


def test_occlusion_shadow_lies_on_the_far_side_from_the_emitter_with_the_triangulated_width():
    depth = scene_depth()
    baseline = 0.075
    shadow = occlusion_shadow(depth, CAMERA.fx, baseline, needs_fov=False)
    width_px = CAMERA.fx * baseline * (1 / 0.5 - 1 / 0.9)
    row = shadow[240]
    assert not row[420:].any() and not row[250:420].any()  # right of the box and the box itself: seen
    columns = np.flatnonzero(row)
    assert columns.max() == 249 and abs(columns.size - width_px) <= 1.5
    mirrored = occlusion_shadow(depth, CAMERA.fx, -baseline, needs_fov=False)[240]
    assert np.flatnonzero(mirrored).min() == 420


def test_flying_pixels_only_at_depth_edges():
    effects = DepthEffects(flying_pixel_fraction=1.0, edge_jump_fraction=0.05)
    seen = depth_only(effects).apply(observation(scene_depth()))
    between = (seen.depth > 0.5) & (seen.depth < 0.9)
    v, u = np.nonzero(between)
    assert v.size > 0
    near_edge = ((np.abs(u - 249.5) <= 1) | (np.abs(u - 419.5) <= 1)) | (
        (np.abs(v - 149.5) <= 1) | (np.abs(v - 329.5) <= 1)
    )
    assert np.all(near_edge)


def test_registration_shift_moves_depth_against_colour():
    effects = DepthEffects(native_width=320, registration_shift_px=(1.0, 0.0))  # 2 px at 640
    seen = depth_only(effects).apply(observation(scene_depth()))
    np.testing.assert_array_equal(seen.depth[240, 252:422], 0.5)
    assert seen.depth[240, 251] == np.float32(0.9) and np.all(seen.depth[:, :2] == 0)


def colour_only(**kwargs) -> SensorModel:
    return SensorModel(SensorPreset("test", "colour effects only", colour=ColourEffects(**kwargs)), seed=3)


def test_motion_blur_only_when_the_tcp_moved():
    rgb = textured_rgb()
    sensor = colour_only(exposure_s=0.01)
    depth = plane(0.5)
    still = [sensor.apply(observation(depth, rgb, timestamp_s=t)) for t in (0.0, 0.033)]
    for seen in still:
        np.testing.assert_array_equal(seen.rgb, rgb)
    moved = se3.make_transform(np.eye(3), [0.02, 0.0, 0.0])
    assert not np.array_equal(sensor.apply(observation(depth, rgb, moved, timestamp_s=0.066)).rgb, rgb)
    # A sideways motion blurs along rows only: stripes across rows survive, stripes along them fade.
    stripes = np.repeat(np.random.default_rng(1).integers(60, 200, (HEIGHT, 1, 3), dtype=np.uint8), WIDTH, axis=1)
    for image, survives in (
        (stripes, True),
        (np.ascontiguousarray(stripes.transpose(1, 0, 2)[:HEIGHT, :WIDTH]), False),
    ):
        sensor = colour_only(exposure_s=0.01)
        sensor.apply(observation(depth, image, timestamp_s=0.0))
        blurred = sensor.apply(observation(depth, image, moved, timestamp_s=0.033)).rgb
        contrast = (
            np.abs(np.diff(blurred.astype(float), axis=1)).mean()
            + np.abs(np.diff(blurred.astype(float), axis=0)).mean()
        )
        original = (
            np.abs(np.diff(image.astype(float), axis=1)).mean() + np.abs(np.diff(image.astype(float), axis=0)).mean()
        )
        assert (contrast / original > 0.99) if survives else (contrast / original < 0.5)


def test_motion_blur_kernel_length_and_direction():
    assert motion_blur_kernel(np.array([0.3, 0.0])) is None
    kernel = motion_blur_kernel(np.array([6.0, 0.0]))
    assert kernel.sum() == pytest.approx(1.0)
    rows, columns = np.nonzero(kernel > 1e-6)
    centre = kernel.shape[0] // 2
    assert set(rows) == {centre} and columns.max() == centre and columns.min() == centre - 6


def test_shot_noise_grows_with_brightness_and_jpeg_keeps_uint8():
    sensor = colour_only(full_well_e=2000.0, read_noise_e=4.0)
    rgb = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    rgb[:, : WIDTH // 2] = 30
    rgb[:, WIDTH // 2 :] = 200
    seen = sensor.apply(observation(plane(1.0), rgb)).rgb.astype(float)
    dark, bright = seen[:, : WIDTH // 2].std(), seen[:, WIDTH // 2 :].std()
    assert dark == pytest.approx(np.sqrt(30 * 255 / 2000 + (4 * 255 / 2000) ** 2 + 1 / 12), rel=0.1)
    assert bright == pytest.approx(np.sqrt(200 * 255 / 2000 + (4 * 255 / 2000) ** 2 + 1 / 12), rel=0.1)
    jpeg = colour_only(jpeg_quality=80).apply(observation(plane(1.0))).rgb
    assert jpeg.dtype == np.uint8 and jpeg.shape == (HEIGHT, WIDTH, 3)


class FakeRecordingRobot:
    """A ``Robot`` for tests: returns a fixed observation and records every call."""

    def __init__(self, obs: Observation) -> None:
        self.obs = obs
        self.calls: list[tuple] = []

    def observe(self) -> Observation:
        return self.obs

    def move_tcp(self, motion) -> MotionReport:
        self.calls.append(("move_tcp", motion))
        return MotionReport(T_tcp_requested=np.eye(4), T_tcp_sent=np.eye(4))

    def set_gripper(self, width_m: float) -> None:
        self.calls.append(("set_gripper", width_m))

    def open_gripper(self) -> None:
        self.calls.append(("open_gripper",))

    def close_gripper(self) -> None:
        self.calls.append(("close_gripper",))

    def stop(self) -> None:
        self.calls.append(("stop",))

    def reset(self, seed=None) -> Observation:
        self.calls.append(("reset", seed))
        return self.obs

    def close(self) -> None:
        self.calls.append(("close",))

    def hold(self, steps: int) -> None:
        self.calls.append(("hold", steps))

    def task_success(self) -> bool:
        return True

    def T_world_object(self) -> np.ndarray:
        return np.eye(4)

    def localisation_error(self) -> tuple[float, float] | None:
        return (0.1, 0.002)

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def test_the_wrapper_delegates_motions_unchanged_and_sees_through_the_sensor():
    obs = observation(scene_depth())
    robot = FakeRecordingRobot(obs)
    wrapped = SensorRobot(robot, make_sensor("d435", 0))
    motion = np.array([0.01, 0.0, 0.0, 0.1])
    report = wrapped.move_tcp(motion)
    wrapped.set_gripper(0.03)
    wrapped.open_gripper()
    wrapped.close_gripper()
    wrapped.stop()
    wrapped.hold(4)  # beyond Robot: a SimRobot's extra methods pass through too
    assert robot.calls[0][0] == "move_tcp" and robot.calls[0][1] is motion and isinstance(report, MotionReport)
    assert robot.calls[1:] == [("set_gripper", 0.03), ("open_gripper",), ("close_gripper",), ("stop",), ("hold", 4)]
    seen = wrapped.reset(seed=9)
    assert robot.calls[-1] == ("reset", 9) and not np.array_equal(seen.depth, obs.depth)
    np.testing.assert_array_equal(seen.T_base_tcp, obs.T_base_tcp)
    assert seen.gripper_width_m == obs.gripper_width_m and seen.timestamp_s == obs.timestamp_s
    with wrapped:
        pass
    assert robot.calls[-1] == ("close",)


def test_a_wrapped_sim_robot_is_still_a_sim_robot():
    robot = FakeRecordingRobot(observation(scene_depth()))
    wrapped = with_sensor(robot, "sr300", 0)
    assert isinstance(wrapped, SimRobot) and isinstance(wrapped, Robot)
    assert wrapped.task_success() and wrapped.localisation_error() == (0.1, 0.002)
    np.testing.assert_array_equal(wrapped.T_world_object(), np.eye(4))


def test_presets_are_named_and_documented():
    assert preset_names()[0] == "ideal" and set(preset_names()) == {"ideal", "sr300", "d405", "d435", "kinect_v1"}
    with pytest.raises(ValueError, match="known"):
        make_sensor("kinect_v3")
    doc = (Path(__file__).resolve().parents[3] / "docs" / "sensors.md").read_text()
    for name in preset_names():
        assert f"`{name}`" in doc
