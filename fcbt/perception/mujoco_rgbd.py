"""Offscreen RGB-D (and segmentation) rendering of a MuJoCo camera, fast on a CPU.

One render pass gives both the colour and the depth buffer; segmentation, when asked for, takes a
second pass. Multisampling, reflections, the skybox and sites are off (sites are markers, not
surfaces: robosuite's grip-axis cylinder would otherwise be drawn into the depth map). Images come
out in the OpenCV convention (first row at the top); depth is metric z in metres, 0 where nothing
was hit within the far plane.
"""

from __future__ import annotations

import os

import numpy as np


class MujocoRGBDCamera:
    """Renders one MuJoCo camera of a model to RGB, depth and optional per-geom segmentation."""

    def __init__(
        self, model, width: int, height: int, geom_groups: tuple[int, ...] = (0, 1, 2), max_geoms: int = 10000
    ) -> None:
        """geom_groups: the geom groups drawn (robosuite hides its collision geoms, group 0)."""
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco

        self._mujoco = mujoco
        self.model = model
        self.width, self.height = width, height
        model.vis.quality.offsamples = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._gl_context = mujoco.GLContext(width, height)
        self._gl_context.make_current()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=max_geoms)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0
        self._option.geomgroup[:] = 0
        for group in geom_groups:
            self._option.geomgroup[group] = 1
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._perturb = mujoco.MjvPerturb()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._depth = np.empty((height, width), np.float32)

    def close(self) -> None:
        """Free the GL resources; idempotent."""
        if self._context is not None:
            self._gl_context.make_current()
            self._context.free()
            self._gl_context.free()
            self._context = None

    def _render(self, data, camera_id: int) -> None:
        mujoco = self._mujoco
        self._gl_context.make_current()
        self._camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            self.model, data, self._option, self._perturb, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        mujoco.mjr_render(self._rect, self._scene, self._context)

    def rgbd(self, data, camera_id: int) -> tuple[np.ndarray, np.ndarray]:
        """HxWx3 uint8 RGB and HxW float32 metric depth (0 = nothing within the far plane)."""
        self._render(data, camera_id)
        self._mujoco.mjr_readPixels(self._rgb, self._depth, self._rect, self._context)
        return np.flipud(self._rgb).copy(), self._metric_depth(np.flipud(self._depth))

    def _metric_depth(self, buffer: np.ndarray) -> np.ndarray:
        """Linearise a reversed-Z depth buffer (as MuJoCo's mjDEPTH_ZEROFAR reads it) to metres."""
        extent = self.model.stat.extent
        near, far = self.model.vis.map.znear * extent, self.model.vis.map.zfar * extent
        c = -(far + near) / (far - near)
        d = -(2.0 * far * near) / (far - near)
        c, d = -0.5 * c - 0.5, -0.5 * d
        depth = (d / (buffer.astype(np.float64) + c)).astype(np.float32)
        depth[buffer <= 0.0] = 0.0
        depth[depth >= far * 0.999] = 0.0
        return depth

    def segmentation(self, data, camera_id: int) -> np.ndarray:
        """HxW int32 geom ids (-1 where no geom was hit)."""
        mujoco = self._mujoco
        flags = self._scene.flags
        self._gl_context.make_current()
        self._camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            self.model, data, self._option, self._perturb, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        try:
            mujoco.mjr_render(self._rect, self._scene, self._context)
            mujoco.mjr_readPixels(self._rgb, None, self._rect, self._context)
        finally:
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        colours = np.flipud(self._rgb).astype(np.int32)
        segment_ids = colours[..., 0] + (colours[..., 1] << 8) + (colours[..., 2] << 16)
        ngeom = self._scene.ngeom
        lookup = np.full(ngeom + 2, -1, np.int32)
        geoms = self._scene.geoms
        for index in range(ngeom):
            geom = geoms[index]
            if geom.segid != -1 and geom.objtype == int(mujoco.mjtObj.mjOBJ_GEOM):
                lookup[geom.segid + 1] = geom.objid
        return lookup[np.clip(segment_ids, 0, ngeom + 1)]
