"""Perception: camera model, SE(3) geometry, rigid fits, optical flow and FrameAlign."""

from fcbt.perception.camera import CameraModel
from fcbt.perception.frame_align import AlignResult, AlignStatus, AlignTarget, CoarseMode, FrameAlign, FrameAlignConfig
from fcbt.perception.rgbd import RGBDFrame

__all__ = [
    "AlignResult",
    "AlignStatus",
    "AlignTarget",
    "CameraModel",
    "CoarseMode",
    "FrameAlign",
    "FrameAlignConfig",
    "RGBDFrame",
]
