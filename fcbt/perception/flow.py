"""Dense optical flow backends behind one interface.

Every backend computes flow from the demo image to the live image (the paper's direction): for a demo
pixel (u, v), ``flow[v, u] = (du, dv)`` puts its match in the live image at ``(u + du, v + dv)``.
Backends are stateless between calls; Farneback starts each call from the previous call's flow only
when built with ``warm_start=True``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

DIS_PRESETS = {
    "ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST,
    "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
    "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM,
}


class FlowBackend(Protocol):
    """Anything that computes demo -> live flow for two same-sized RGB images."""

    def flow(self, demo_rgb: np.ndarray, live_rgb: np.ndarray) -> np.ndarray:
        """HxWx2 float32 flow from ``demo_rgb`` to ``live_rgb``."""
        ...


def _check_pair(demo_rgb: np.ndarray, live_rgb: np.ndarray) -> None:
    if demo_rgb.shape != live_rgb.shape:
        raise ValueError(f"flow needs images of one size, got {demo_rgb.shape} and {live_rgb.shape}")
    if demo_rgb.ndim != 3 or demo_rgb.shape[2] != 3 or demo_rgb.dtype != np.uint8:
        raise ValueError(f"flow needs HxWx3 uint8 RGB images, got {demo_rgb.shape} {demo_rgb.dtype}")


def _gray(rgb: np.ndarray, scale: float) -> np.ndarray:
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    if scale != 1.0:
        gray = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    return gray


def _resize_flow(flow: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resample a flow field to another size, rescaling its vectors to the new pixel units."""
    if flow.shape[:2] == (height, width):
        return flow
    sx, sy = width / flow.shape[1], height / flow.shape[0]
    resized = cv2.resize(flow, (width, height), interpolation=cv2.INTER_LINEAR)
    resized[..., 0] *= sx
    resized[..., 1] *= sy
    return resized


class _ScaledFlowBackend:
    """Shared handling of the resolution scale of the OpenCV backends."""

    def __init__(self, scale: float) -> None:
        if not 0.0 < scale <= 1.0:
            raise ValueError(f"flow scale must be in (0, 1], got {scale}")
        self.scale = scale

    def flow(self, demo_rgb: np.ndarray, live_rgb: np.ndarray) -> np.ndarray:
        _check_pair(demo_rgb, live_rgb)
        height, width = demo_rgb.shape[:2]
        small = self._compute(_gray(demo_rgb, self.scale), _gray(live_rgb, self.scale))
        return _resize_flow(small, width, height)

    def _compute(self, demo_gray: np.ndarray, live_gray: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class DISFlow(_ScaledFlowBackend):
    """OpenCV's Dense Inverse Search flow, the default backend; stateless.

    preset: "ultrafast", "fast" or "medium"; scale: image scale the flow is computed at (1 = full).
    (OpenCV's DIS ignores an initial flow, so it offers no warm start.)
    """

    def __init__(self, preset: str = "medium", scale: float = 1.0) -> None:
        super().__init__(scale)
        if preset not in DIS_PRESETS:
            raise ValueError(f"unknown DIS preset {preset!r}, choose one of {sorted(DIS_PRESETS)}")
        self.preset = preset
        self._dis = cv2.DISOpticalFlow_create(DIS_PRESETS[preset])

    def _compute(self, demo_gray: np.ndarray, live_gray: np.ndarray) -> np.ndarray:
        return self._dis.calc(demo_gray, live_gray, None)


class FarnebackFlow(_ScaledFlowBackend):
    """OpenCV's Farneback polynomial-expansion flow.

    warm_start: start each call from the previous call's flow (for a stream of related frames);
    ``reset()`` forgets it. Without it the backend is stateless.
    """

    def __init__(
        self,
        scale: float = 1.0,
        levels: int = 5,
        window: int = 21,
        iterations: int = 5,
        warm_start: bool = False,
    ) -> None:
        super().__init__(scale)
        self.levels, self.window, self.iterations = levels, window, iterations
        self.warm_start = warm_start
        self._previous_flow: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the warm-start flow."""
        self._previous_flow = None

    def _compute(self, demo_gray: np.ndarray, live_gray: np.ndarray) -> np.ndarray:
        initial = self._previous_flow if self.warm_start else None
        if initial is not None and initial.shape[:2] != demo_gray.shape:
            initial = None
        flags = cv2.OPTFLOW_USE_INITIAL_FLOW if initial is not None else 0
        flow = cv2.calcOpticalFlowFarneback(
            demo_gray,
            live_gray,
            None if initial is None else initial.copy(),
            0.5,
            self.levels,
            self.window,
            self.iterations,
            7,
            1.5,
            flags,
        )
        if self.warm_start:
            self._previous_flow = flow
        return flow


RAFT_MIN_SIZE = 128  # torchvision's RAFT needs inputs of at least 128 px (and multiples of 8) each way

RAFT_WEIGHTS_HELP = (
    "save torchvision's weights once on a machine with internet access, e.g. "
    '`python -c "import torch, torchvision.models.optical_flow as m; '
    "torch.save(m.raft_small(weights='C_T_V2').state_dict(), 'raft_small.pth')\"`, "
    "and pass that file's path"
)


@dataclass(frozen=True)
class RaftSettings:
    """RAFT options: model "small" or "large", refinement iterations, and the torch device."""

    model: str = "small"
    iterations: int = 12
    device: str = "cpu"


class RaftFlow:
    """RAFT from torchvision, with weights loaded from a local state-dict file (never downloaded); stateless."""

    def __init__(self, weights_path: str | Path, settings: RaftSettings = RaftSettings()) -> None:
        import torch
        from torchvision.models import optical_flow

        path = Path(weights_path)
        if not path.is_file():
            raise FileNotFoundError(f"RAFT weights file {path} does not exist: {RAFT_WEIGHTS_HELP}")
        builders = {"small": optical_flow.raft_small, "large": optical_flow.raft_large}
        if settings.model not in builders:
            raise ValueError(f"unknown RAFT model {settings.model!r}, choose 'small' or 'large'")
        model = builders[settings.model](weights=None, progress=False)
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
            model.load_state_dict(state)
        except Exception as error:
            raise ValueError(f"RAFT weights file {path} is not a raft_{settings.model} state dict: {error}") from error
        self._torch = torch
        self._model = model.eval().to(settings.device)
        self.settings = settings

    def _to_tensor(self, rgb: np.ndarray, pad_h: int, pad_w: int):
        tensor = self._torch.from_numpy(rgb).permute(2, 0, 1).float()[None] / 127.5 - 1.0
        tensor = self._torch.nn.functional.pad(tensor, (0, pad_w, 0, pad_h), mode="replicate")
        return tensor.to(self.settings.device)

    def flow(self, demo_rgb: np.ndarray, live_rgb: np.ndarray) -> np.ndarray:
        _check_pair(demo_rgb, live_rgb)
        height, width = demo_rgb.shape[:2]
        pad_h = max(RAFT_MIN_SIZE, height + (-height) % 8) - height
        pad_w = max(RAFT_MIN_SIZE, width + (-width) % 8) - width
        with self._torch.inference_mode():
            predictions = self._model(
                self._to_tensor(demo_rgb, pad_h, pad_w),
                self._to_tensor(live_rgb, pad_h, pad_w),
                num_flow_updates=self.settings.iterations,
            )
        return predictions[-1][0, :, :height, :width].permute(1, 2, 0).cpu().numpy().astype(np.float32)


def make_flow_backend(name: str, **options) -> FlowBackend:
    """A flow backend by name: "dis" (default), "farneback" or "raft" (needs ``weights_path``)."""
    if name == "dis":
        return DISFlow(**options)
    if name == "farneback":
        return FarnebackFlow(**options)
    if name == "raft":
        return RaftFlow(**options)
    raise ValueError(f"unknown flow backend {name!r}, choose 'dis', 'farneback' or 'raft'")
