import dataclasses

import numpy as np
import pytest

from fcbt.perception import se3
from fcbt.perception.align_config import CoarseMode, FrameAlignConfig
from fcbt.perception.align_result import AlignStatus
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.synthetic_scene import PairMotion, look_down_pose, render_pair, sample_pair

pytestmark = pytest.mark.render


def errors(result, pair) -> tuple[float, float]:
    assert result.ok, result.reason
    rotation, translation = se3.relative_error(result.T_live_demo, pair.T_live_demo)
    return float(np.rad2deg(rotation)), translation * 1e3


def test_small_motions_are_recovered(rich_scene):
    rng = np.random.default_rng(11)
    align = FrameAlign()
    motion = PairMotion(rotation_max_deg=8, tilt_max_deg=5, translation_max_m=0.03, object_shift_max_m=0.01)
    for _ in range(4):
        pair = sample_pair(rich_scene, rng, motion)
        result = align.align(pair.demo, pair.demo_mask, pair.live)
        rotation_deg, translation_mm = errors(result, pair)
        assert rotation_deg < 1.5 and translation_mm < 3.0, (rotation_deg, translation_mm)
        assert result.n_inliers >= 0.6 * result.n_correspondences
        assert result.rms_m < 0.004 and result.appearance_ncc > 0.5
        assert np.isclose(result.rotation_rad, se3.rotation_angle(result.T_live_demo))


def large_motion_pair(scene, seed=3):
    rng = np.random.default_rng(seed)
    scene.place_blocks(rng)
    T_world_demo = look_down_pose(rng, scene.block_pose(0)[:2, 3], height_range=(0.38, 0.4), tilt_deg=0)
    T_demo_live = se3.from_rotvec([0.0, 0.0, np.deg2rad(45.0)], [0.12, 0.05, 0.0])
    return render_pair(scene, T_world_demo, T_demo_live)


def test_large_motion_is_recovered_by_the_coarse_stage(rich_scene):
    pair = large_motion_pair(rich_scene)
    assert pair.median_flow_px > 60
    result = FrameAlign().align(pair.demo, pair.demo_mask, pair.live)
    assert result.stage.startswith("coarse")
    rotation_deg, translation_mm = errors(result, pair)
    # One shot from 45 deg at 320x240 on a ~700-pixel target; the servo loop closes the rest (test_cli).
    assert rotation_deg < 3.0 and translation_mm < 5.0


def test_without_the_coarse_stage_large_motion_is_not_claimed_as_aligned(rich_scene):
    pair = large_motion_pair(rich_scene)
    result = FrameAlign(FrameAlignConfig(coarse_mode=CoarseMode.NEVER)).align(pair.demo, pair.demo_mask, pair.live)
    if result.ok:
        rotation_deg, _ = errors(result, pair)
        assert rotation_deg < 2.0, "an ok result must be a correct one"
    else:
        assert result.T_live_demo is None and result.reason


def test_the_mask_decides_what_is_aligned(rich_scene):
    """Camera still, target block moved: the fit follows the block, not the static background."""
    rng = np.random.default_rng(5)
    rich_scene.place_blocks(rng)
    T_world_demo = look_down_pose(rng, rich_scene.block_pose(0)[:2, 3], tilt_deg=0)
    pair = render_pair(rich_scene, T_world_demo, np.eye(4), se3.from_rotvec([0, 0, np.deg2rad(12)], [0.015, -0.01, 0]))
    result = FrameAlign().align(pair.demo, pair.demo_mask, pair.live)
    rotation_deg, translation_mm = errors(result, pair)
    assert np.rad2deg(se3.rotation_angle(pair.T_live_demo)) > 11
    assert rotation_deg < 1.5 and translation_mm < 3.0


def test_empty_mask_is_too_few_points(rich_scene, rng):
    pair = sample_pair(rich_scene, rng, PairMotion())
    result = FrameAlign().align(pair.demo, np.zeros_like(pair.demo_mask), pair.live)
    assert result.status is AlignStatus.TOO_FEW_POINTS and result.T_live_demo is None
    assert "0 pixels" in result.reason


def test_live_frame_without_depth_is_too_few_points(rich_scene, rng):
    pair = sample_pair(rich_scene, rng, PairMotion())
    no_depth = RGBDFrame(pair.live.rgb, np.zeros_like(pair.live.depth), pair.live.camera)
    result = FrameAlign().align(pair.demo, pair.demo_mask, no_depth)
    assert result.status is AlignStatus.TOO_FEW_POINTS and result.T_live_demo is None


def test_target_missing_from_the_live_view_is_not_ok(rich_scene):
    """The masked block left the view: no fit may come back as ok."""
    rng = np.random.default_rng(8)
    rich_scene.place_blocks(rng)
    T_world_demo = look_down_pose(rng, rich_scene.block_pose(0)[:2, 3])
    pair = render_pair(rich_scene, T_world_demo, np.eye(4), se3.from_rotvec([0, 0, 0], [3.0, 3.0, 0]))
    result = FrameAlign().align(pair.demo, pair.demo_mask, pair.live)
    assert not result.ok and result.T_live_demo is None
    assert result.status in (AlignStatus.INCONSISTENT, AlignStatus.NO_CONSENSUS, AlignStatus.TOO_FEW_POINTS)


def test_prepared_target_gives_the_same_answer(rich_scene, rng):
    pair = sample_pair(rich_scene, rng, PairMotion())
    align = FrameAlign()
    direct = align.align(pair.demo, pair.demo_mask, pair.live)
    target = align.prepare(pair.demo, pair.demo_mask)
    np.testing.assert_array_equal(align.align_prepared(target, pair.live).T_live_demo, direct.T_live_demo)
    np.testing.assert_array_equal(align.align_prepared(target, pair.live).T_live_demo, direct.T_live_demo)


def test_refinement_and_forward_backward_variants_stay_accurate(rich_scene):
    rng = np.random.default_rng(12)
    pair = sample_pair(rich_scene, rng, PairMotion(rotation_max_deg=8, translation_max_m=0.03))
    for config in (FrameAlignConfig(refine_passes=1), FrameAlignConfig(forward_backward_check=True)):
        rotation_deg, translation_mm = errors(FrameAlign(config).align(pair.demo, pair.demo_mask, pair.live), pair)
        assert rotation_deg < 1.5 and translation_mm < 3.0


def test_config_is_frozen_and_validated():
    config = FrameAlignConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.max_correspondences = 5
    with pytest.raises(ValueError, match="max_correspondences"):
        FrameAlignConfig(max_correspondences=3)
    with pytest.raises(ValueError):
        FrameAlignConfig(coarse_mode="sometimes")


def test_mismatched_frames_are_a_clear_error(rich_scene, rng):
    pair = sample_pair(rich_scene, rng, PairMotion())
    with pytest.raises(ValueError, match="mask"):
        FrameAlign().align(pair.demo, pair.demo_mask[:10], pair.live)


def test_warm_start_prior_is_used_and_a_wrong_prior_falls_back(rich_scene):
    align = FrameAlign()
    rng = np.random.default_rng(21)
    pair = sample_pair(
        rich_scene, rng, PairMotion(rotation_max_deg=15, translation_max_m=0.06, object_shift_max_m=0.01)
    )
    target = align.prepare(pair.demo, pair.demo_mask)
    near_truth = pair.T_live_demo @ se3.from_rotvec([0, 0, np.deg2rad(2)], [0.003, 0, 0])
    warm = align.align_prepared(target, pair.live, near_truth)
    assert warm.stage.startswith("prior")
    rotation_deg, translation_mm = errors(warm, pair)
    assert rotation_deg < 1.0 and translation_mm < 3.0

    far = large_motion_pair(rich_scene, seed=4)
    far_target = align.prepare(far.demo, far.demo_mask)
    fallback = align.align_prepared(far_target, far.live, np.eye(4))
    assert fallback.stage.startswith("coarse")
    rotation_deg, translation_mm = errors(fallback, far)
    assert rotation_deg < 3.0 and translation_mm < 5.0
    with pytest.raises(ValueError, match="rigid"):
        align.align_prepared(target, pair.live, np.full((4, 4), np.nan))


def test_a_warm_start_measures_its_residual_at_its_pixel_budget_as_well_as_at_full_size(rich_scene):
    pair = sample_pair(rich_scene, np.random.default_rng(21), PairMotion(rotation_max_deg=15, translation_max_m=0.06))
    prior = pair.T_live_demo @ se3.from_rotvec([0, 0, np.deg2rad(1.5)], [0.003, -0.002, 0])
    results = {}
    for budget in (None, 2_000):
        align = FrameAlign(FrameAlignConfig(warm_start_max_flow_pixels=budget, depth_refine=None))
        target = align.prepare(pair.demo, pair.demo_mask)
        rows, cols = target.window
        window_pixels = (rows.stop - rows.start) * (cols.stop - cols.start)
        assert target.prewarped_demo_rgb.shape[:2] == (rows.stop - rows.start, cols.stop - cols.start)
        small_height, small_width = target.warm_start_demo_rgb.shape[:2]
        assert (small_height * small_width <= 2_000 < window_pixels) == (budget is not None)
        results[budget] = align.align_prepared(target, pair.live, prior)
        assert results[budget].stage == "prior"
        assert results[budget].flow.shape == (rows.stop - rows.start, cols.stop - cols.start, 2)
        rotation_deg, translation_mm = errors(results[budget], pair)
        assert rotation_deg < 0.5 and translation_mm < 2.0, (budget, rotation_deg, translation_mm)
    flow_full, flow_small = results[None].flow, results[2_000].flow
    assert np.median(np.abs(flow_full - flow_small)) < 0.5  # pixels: the same composite flow, measured coarser


def test_colour_check_passes_the_true_fit_and_rejects_a_fit_onto_other_colours(rich_scene):
    pair = sample_pair(rich_scene, np.random.default_rng(5), PairMotion(translation_max_m=0.02, object_shift_max_m=0.0))
    align = FrameAlign(FrameAlignConfig(max_chroma_shift=0.08))
    target = align.prepare(pair.demo, pair.demo_mask)
    assert align.appearance.chroma_shift(target, pair.live, pair.T_live_demo) < 0.05
    # the same fit moved 6 cm sideways maps the block onto the table and other blocks
    wrong = se3.make_transform(np.eye(3), [0.06, 0.0, 0.0]) @ pair.T_live_demo
    assert align.appearance.chroma_shift(target, pair.live, wrong) > 0.08
    result = align.align(pair.demo, pair.demo_mask, pair.live)
    assert result.ok and result.chroma_shift < 0.08


def colour_only(frame: RGBDFrame) -> RGBDFrame:
    """A frame as a depth camera gives it inside its minimum range: colour, no depth."""
    return RGBDFrame(frame.rgb, np.zeros_like(frame.depth), frame.camera)


def three_camera_motions(scene, object_shift_max_m: float) -> list:
    """Three seeded pairs of the scene, the camera moved up to 8 deg / 3 cm, the object up to the given shift."""
    rng = np.random.default_rng(11)
    motion = PairMotion(
        rotation_max_deg=8, tilt_max_deg=5, translation_max_m=0.03, object_shift_max_m=object_shift_max_m
    )
    return [sample_pair(scene, rng, motion) for _ in range(3)]


def test_without_live_depth_the_live_image_is_aligned_on_the_demo_depth(rich_scene):
    """Inside the camera's minimum range the live frame has colour alone: the fit uses the demo's depth."""
    align = FrameAlign(FrameAlignConfig(live_depth=False))
    for pair in three_camera_motions(rich_scene, object_shift_max_m=0.0):
        target = align.prepare(pair.demo, pair.demo.valid_depth)
        cold = align.align_prepared(target, colour_only(pair.live))
        rotation_deg, translation_mm = errors(cold, pair)
        assert rotation_deg < 0.5 and translation_mm < 3.0, (rotation_deg, translation_mm)
        assert cold.stage == "flow" and not any(step.startswith("features") for step in cold.timings_ms)
        warm = align.align_prepared(target, colour_only(pair.live), cold.T_live_demo)
        assert warm.stage == "prior"
        rotation_deg, translation_mm = errors(warm, pair)
        assert rotation_deg < 0.5 and translation_mm < 3.0, (rotation_deg, translation_mm)


def test_without_live_depth_a_small_flat_object_is_declined(rich_scene):
    """A block's top seen from 0.3 m fits its tilt either way within the flow's errors: no transform."""
    align = FrameAlign(FrameAlignConfig(live_depth=False))
    for pair in three_camera_motions(rich_scene, object_shift_max_m=0.01):
        result = align.align(pair.demo, pair.demo_mask, colour_only(pair.live))
        assert result.status is AlignStatus.DEGENERATE and result.T_live_demo is None
        assert "do not pin the pose" in result.reason


def test_without_live_depth_a_missing_target_is_not_ok(rich_scene):
    rng = np.random.default_rng(8)
    rich_scene.place_blocks(rng)
    T_world_demo = look_down_pose(rng, rich_scene.block_pose(0)[:2, 3])
    pair = render_pair(rich_scene, T_world_demo, np.eye(4), se3.from_rotvec([0, 0, 0], [3.0, 3.0, 0]))
    result = FrameAlign(FrameAlignConfig(live_depth=False)).align(pair.demo, pair.demo_mask, colour_only(pair.live))
    assert not result.ok and result.T_live_demo is None
