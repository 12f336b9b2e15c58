"""The pinhole camera model of an eye-in-hand RGB-D camera, and lifting pixels with depth to 3D.

Image coordinates follow OpenCV: u to the right, v down, integer values at pixel centres; the camera
frame has x right, y down and z along the optical axis. Depth is the z coordinate in metres, 0 = invalid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics, image size and the camera's pose in the tool-centre-point (TCP) frame.

    ``T_tcp_cam`` maps points in the camera frame into the TCP frame.
    """

    K: np.ndarray
    width: int
    height: int
    T_tcp_cam: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float)
        T = np.asarray(self.T_tcp_cam, dtype=float)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ValueError(f"camera K must be a finite 3x3 matrix with positive focal lengths, got {K!r}")
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"camera T_tcp_cam must be a finite 4x4 matrix, got {T!r}")
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera image size must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_tcp_cam", T)

    @classmethod
    def from_fov(cls, fovy_rad: float, width: int, height: int, T_tcp_cam: np.ndarray | None = None) -> CameraModel:
        """A camera with square pixels and the principal point at the image centre, from its vertical field of view."""
        f = (height / 2.0) / np.tan(fovy_rad / 2.0)
        K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
        return cls(K=K, width=width, height=height, T_tcp_cam=np.eye(4) if T_tcp_cam is None else T_tcp_cam)

    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    def scaled(self, width: int, height: int) -> CameraModel:
        """The same camera at another image resolution (pixel-centre convention kept)."""
        sx, sy = width / self.width, height / self.height
        K = self.K.copy()
        K[0, 0] *= sx
        K[1, 1] *= sy
        K[0, 2] = (self.cx + 0.5) * sx - 0.5
        K[1, 2] = (self.cy + 0.5) * sy - 0.5
        return CameraModel(K=K, width=width, height=height, T_tcp_cam=self.T_tcp_cam)

    def unproject(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Nx3 camera-frame points from pixel coordinates and their depths (metres)."""
        z = np.asarray(depth, dtype=float)
        x = (np.asarray(u, dtype=float) - self.cx) * z / self.fx
        y = (np.asarray(v, dtype=float) - self.cy) * z / self.fy
        return np.stack([x, y, z], axis=-1)

    def project(self, points_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (u, v) of Nx3 camera-frame points; points at z <= 0 give NaN."""
        points = np.asarray(points_cam, dtype=float)
        z = points[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse_z = np.where(z > 0, 1.0 / z, np.nan)
        u = self.fx * points[..., 0] * inverse_z + self.cx
        v = self.fy * points[..., 1] * inverse_z + self.cy
        return u, v

    def depth_to_points(self, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera-frame points of every valid pixel of a depth map, and the HxW mask of those pixels."""
        self.check_image(depth, "depth")
        valid = np.isfinite(depth) & (depth > 0)
        v, u = np.nonzero(valid)
        return self.unproject(u, v, depth[v, u]), valid

    def check_image(self, image: np.ndarray, name: str) -> None:
        """Raise ValueError unless an image's height and width are this camera's."""
        if image.shape[:2] != (self.height, self.width):
            raise ValueError(f"{name} image is {image.shape[1]}x{image.shape[0]}, camera is {self.width}x{self.height}")
