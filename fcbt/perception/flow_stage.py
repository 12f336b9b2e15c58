"""FrameAlign's dense stage: flow from the demo to the live image, its correspondences and their fit.

The flow runs over the target's window (the demo mask's bounding box plus a margin), either on the live
image as it is (the first pass) or on the live image pre-warped into the demo view by a prior transform
(the coarse stage's, a refinement pass's or a warm start's), where it measures only the residual. Each
demo-mask pixel plus its flow gives a live pixel; both ends lifted with their depths are one correspondence;
the robust fit (rigid_fit.py) and the ray-weighted refinement (ray_fit.py) give the transform, and
decision.py judges it.
"""

from __future__ import annotations

import math
import time
from enum import StrEnum

import cv2
import numpy as np

from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignTarget, LiveFrame
from fcbt.perception.appearance import AppearanceCheck
from fcbt.perception.decision import judge_fit
from fcbt.perception.flow import DISFlow, FlowBackend
from fcbt.perception.pnp_fit import pnp_fit
from fcbt.perception.ray_fit import ray_weighted_fit
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.rigid_fit import RigidFit, ransac_rigid


class FlowPass(StrEnum):
    """A kind of flow and the budget it runs at: the first, un-warped pass (``first_pass_flow_scale``); one on
    a live image pre-warped by the coarse stage's fit or a refinement pass (``max_flow_pixels``); a warm
    start's, pre-warped by the caller's prior (``warm_start_max_flow_pixels`` too)."""

    FIRST = "first"
    PREWARPED = "prewarped"
    WARM = "warm"


class FlowStage:
    """Dense flow and the fit on its correspondences, with the caller's flow backend or DIS at the scales the
    config allows."""

    def __init__(self, config: FrameAlignConfig, appearance: AppearanceCheck, flow_backend: FlowBackend | None) -> None:
        self.config, self.appearance = config, appearance
        self._custom_flow_backend = flow_backend
        self._dis_backends: dict[float, DISFlow] = {}

    def window(self, usable: np.ndarray) -> tuple[slice, slice]:
        """Rows and columns flow is computed on: the usable mask's bounding box plus the margin."""
        height, width = usable.shape
        margin = self.config.flow_crop_margin_px
        if margin is None or not usable.any():
            return slice(0, height), slice(0, width)
        rows, cols = np.flatnonzero(usable.any(axis=1)), np.flatnonzero(usable.any(axis=0))
        return (
            slice(max(int(rows[0]) - margin, 0), min(int(rows[-1]) + margin + 1, height)),
            slice(max(int(cols[0]) - margin, 0), min(int(cols[-1]) + margin + 1, width)),
        )

    def flow_scale(self, window: tuple[slice, slice], flow_pass: FlowPass) -> float:
        """The image scale the default backend's flow of a kind runs at over a window (1 with the caller's)."""
        config = self.config
        if self._custom_flow_backend is not None:
            return 1.0
        scale = config.first_pass_flow_scale if flow_pass is FlowPass.FIRST else 1.0
        rows, cols = window
        window_pixels = (rows.stop - rows.start) * (cols.stop - cols.start)
        budgets = (config.max_flow_pixels, config.warm_start_max_flow_pixels if flow_pass is FlowPass.WARM else None)
        for budget in (budget for budget in budgets if budget is not None):
            scale = min(scale, math.sqrt(budget / window_pixels))
        return math.floor(scale * 100) / 100

    def backend(self, target: AlignTarget, flow_pass: FlowPass) -> FlowBackend:
        """The flow backend for a target's window: the caller's, or DIS at the scale the config allows."""
        return self._backend_at(self.flow_scale(target.window, flow_pass))

    def _backend_at(self, scale: float) -> FlowBackend:
        """The caller's flow backend, or DIS at ``scale`` (made once per scale)."""
        if self._custom_flow_backend is not None:
            return self._custom_flow_backend
        if scale not in self._dis_backends:
            self._dis_backends[scale] = DISFlow(preset=self.config.dis_preset, scale=scale)
        return self._dis_backends[scale]

    def prewarped_flow_size(self, window: tuple[slice, slice], flow_pass: FlowPass) -> tuple[int, int]:
        """Width and height a flow of a kind on a pre-warped live image runs at over a window (its size
        scaled as the flow's pixel budget asks)."""
        rows, cols = window
        scale = self.flow_scale(window, flow_pass)
        return max(round((cols.stop - cols.start) * scale), 1), max(round((rows.stop - rows.start) * scale), 1)

    def demo_window_rgb(self, demo: RGBDFrame, window: tuple[slice, slice], flow_pass: FlowPass) -> np.ndarray:
        """The demo image over a window at the size a pre-warped flow of that kind runs at."""
        window_rgb = np.ascontiguousarray(demo.rgb[window])
        size = self.prewarped_flow_size(window, flow_pass)
        return (
            window_rgb
            if size == window_rgb.shape[1::-1]
            else cv2.resize(window_rgb, size, interpolation=cv2.INTER_AREA)
        )

    def first_pass(self, target: AlignTarget, live: LiveFrame) -> AlignResult:
        """The fit on the flow from the demo to the live image as it is."""
        start = time.perf_counter()
        backend = self.backend(target, FlowPass.FIRST)
        live_window = np.ascontiguousarray(live.frame.rgb[target.window])
        flow = backend.flow(np.ascontiguousarray(target.demo.rgb[target.window]), live_window)
        live.timings["flow"] = (time.perf_counter() - start) * 1e3
        return self.fit_flow(target, live, flow, backend, "flow")

    def fit_flow(
        self, target: AlignTarget, live: LiveFrame, flow: np.ndarray, backend: FlowBackend, stage: str
    ) -> AlignResult:
        """Fit on the correspondences that a demo -> live flow over the target's window gives, then judge it."""
        start = time.perf_counter()
        config = self.config
        rows, cols = target.window
        du, dv = flow[target.v - rows.start, target.u - cols.start].T
        u_live, v_live = target.u + du, target.v + dv
        camera = live.frame.camera
        if config.live_depth:
            depth_live = live.frame.depth_at(u_live, v_live)
            usable = (depth_live >= config.depth_min_m) & (depth_live <= config.depth_max_m)
        else:
            usable = (u_live >= 0) & (u_live <= camera.width - 1) & (v_live >= 0) & (v_live <= camera.height - 1)
        if config.forward_backward_check:
            window_rgb = np.ascontiguousarray(live.frame.rgb[target.window])
            backward = backend.flow(window_rgb, np.ascontiguousarray(target.demo.rgb[target.window]))
            map_u = (u_live - cols.start).astype(np.float32)[None]
            map_v = (v_live - rows.start).astype(np.float32)[None]
            back_u, back_v = cv2.remap(backward, map_u, map_v, cv2.INTER_LINEAR, borderValue=np.nan)[0].T
            usable &= np.hypot(du + back_u, dv + back_v) <= config.forward_backward_max_px
        points_demo = target.points_demo[usable]
        median_flow = float(np.median(np.hypot(du, dv)))
        if config.live_depth:
            points_live = camera.unproject(u_live[usable], v_live[usable], depth_live[usable])
            fit, T_live_demo = self._fit_points(points_demo, points_live)
        else:
            live_uv = np.stack([u_live[usable], v_live[usable]], axis=1)
            fit = pnp_fit(
                points_demo, live_uv, camera, config.ransac, config.pnp_inlier_px, config.pnp_max_rotation_sigma_deg
            )
            T_live_demo = fit.T_dst_src
        verdict = judge_fit(fit, T_live_demo, target, live.frame, live.gray, self.appearance, config)
        live.timings[f"fit_{stage}"] = (time.perf_counter() - start) * 1e3
        return AlignResult(
            verdict.status,
            verdict.reason,
            T_live_demo if verdict.ok else None,
            int(usable.sum()),
            fit.n_inliers,
            fit.rms_m,
            stage,
            flow,
            median_flow,
            verdict.appearance_ncc,
            live.timings,
            verdict.chroma_shift,
            fit.threshold_scale,
            fit.log10_nfa,
        )

    def _fit_points(self, points_demo: np.ndarray, points_live: np.ndarray) -> tuple[RigidFit, np.ndarray | None]:
        """The robust 3D fit of demo points to live points at the noise model's thresholds, and its transform
        refined across the live camera's rays (None when there is no fit)."""
        config = self.config
        depth_demo, depth_live = points_demo[:, 2], points_live[:, 2]
        thresholds = config.inlier_thresholds(depth_demo, depth_live, config.ransac.inlier_threshold_m)
        fit = ransac_rigid(points_demo, points_live, config.ransac, thresholds**-2, thresholds)
        if not fit.ok:
            return fit, None
        inliers = fit.inliers
        axial = config.axial_sigmas(depth_demo[inliers], depth_live[inliers])
        return fit, ray_weighted_fit(points_demo[inliers], points_live[inliers], fit.T_dst_src, axial)

    def fit_with_prior(
        self,
        target: AlignTarget,
        live: LiveFrame,
        T_live_demo_prior: np.ndarray,
        stage: str,
        flow_pass: FlowPass = FlowPass.PREWARPED,
    ) -> AlignResult:
        """Fit on the flow from the demo to the live image pre-warped into the demo view by a prior transform.

        The live image is warped straight into the demo window at the size the flow's pixel budget
        allows (from the live image reduced by a whole factor first, against aliasing), the residual flow
        runs there, and the composite flow is brought to the window's full size."""
        start = time.perf_counter()
        rows, cols = target.window
        height, width = rows.stop - rows.start, cols.stop - cols.start
        demo_small = target.warm_start_demo_rgb if flow_pass is FlowPass.WARM else target.prewarped_demo_rgb
        small_height, small_width = demo_small.shape[:2]
        window_u = (np.arange(small_width, dtype=np.float32) + 0.5) * np.float32(width / small_width) - 0.5
        window_v = (np.arange(small_height, dtype=np.float32) + 0.5) * np.float32(height / small_height) - 0.5
        live_u, live_v = predicted_positions(
            target.demo, T_live_demo_prior, window_u + cols.start, window_v + rows.start
        )
        reduction = max(math.floor(min(width / small_width, height / small_height)), 1)
        live_rgb, map_u, map_v = live.frame.rgb, live_u, live_v
        if reduction > 1:
            live_rgb = cv2.resize(live_rgb, None, fx=1 / reduction, fy=1 / reduction, interpolation=cv2.INTER_AREA)
            map_u, map_v = (live_u + 0.5) / reduction - 0.5, (live_v + 0.5) / reduction - 0.5
        live_warped = cv2.remap(live_rgb, map_u, map_v, cv2.INTER_LINEAR)
        residual = self._backend_at(1.0).flow(demo_small, live_warped)
        matched_u = np.arange(small_width, dtype=np.float32)[None] + residual[..., 0]
        matched_v = np.arange(small_height, dtype=np.float32)[:, None] + residual[..., 1]
        composite = np.empty_like(residual)
        for axis, (live_positions, demo_positions) in enumerate(
            ((live_u, window_u[None] + cols.start), (live_v, window_v[:, None] + rows.start))
        ):
            at_match = cv2.remap(
                live_positions, matched_u, matched_v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
            )
            composite[..., axis] = at_match - demo_positions
        if composite.shape[:2] != (height, width):
            composite = cv2.resize(composite, (width, height), interpolation=cv2.INTER_LINEAR)
        live.timings[f"flow_{stage}"] = (time.perf_counter() - start) * 1e3
        return self.fit_flow(target, live, composite, self.backend(target, FlowPass.PREWARPED), stage)


def predicted_positions(
    demo: RGBDFrame, T_live_demo: np.ndarray, demo_u: np.ndarray, demo_v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Where a transform puts the demo pixels of a grid (columns ``demo_u`` x rows ``demo_v``, at their
    nearest pixels' depths) in the live image: float32 u and v, one row per ``demo_v``. Invalid demo
    depth is filled by the grid's median."""
    camera = demo.camera
    columns = np.clip(np.rint(demo_u).astype(np.intp), 0, camera.width - 1)
    lines = np.clip(np.rint(demo_v).astype(np.intp), 0, camera.height - 1)
    depth = demo.depth[lines[:, None], columns[None]]
    valid = np.isfinite(depth) & (depth > 0)
    depth = np.where(valid, depth, np.float32(np.median(depth[valid]) if valid.any() else 1.0))
    x = ((demo_u - np.float32(camera.cx)) / np.float32(camera.fx))[None]
    y = ((demo_v - np.float32(camera.cy)) / np.float32(camera.fy))[:, None]
    R, t = T_live_demo[:3, :3].astype(np.float32), T_live_demo[:3, 3].astype(np.float32)
    live_x = (R[0, 0] * x + R[0, 1] * y + R[0, 2]) * depth + t[0]
    live_y = (R[1, 0] * x + R[1, 1] * y + R[1, 2]) * depth + t[1]
    live_z = np.maximum((R[2, 0] * x + R[2, 1] * y + R[2, 2]) * depth + t[2], np.float32(1e-6))
    live_u = (np.float32(camera.fx) * live_x / live_z + np.float32(camera.cx)).astype(np.float32)
    live_v = (np.float32(camera.fy) * live_y / live_z + np.float32(camera.cy)).astype(np.float32)
    return live_u, live_v
