"""FrameAlign's defaults on two real Kinect v1 frames, when the research-licensed data folder is there.

The frames are read from ``../shared/data/real_rgbd_redkitchen`` beside the repository (see its
README.md) and never copied into it; without the folder the test is skipped.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.rgbd import read_rgbd

DATA_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real_rgbd_redkitchen"
EASY_PAIR = (324, 328)  # 1.1 deg and 43 mm apart, overlap 0.96


@pytest.fixture(scope="module")
def real_pair():
    if not (DATA_DIR / "pairs.json").is_file():
        pytest.skip(f"the real RGB-D data folder {DATA_DIR.resolve()} is not there (research licence: not shipped)")
    meta = json.loads((DATA_DIR / "camera.json").read_text())
    camera = CameraModel(K=np.array(meta["K"], float), width=meta["width"], height=meta["height"])
    entry = next(p for p in json.loads((DATA_DIR / "pairs.json").read_text())["pairs"] if (p["a"], p["b"]) == EASY_PAIR)

    def frame(index: int):
        name = f"{index:06d}"
        return read_rgbd(
            DATA_DIR / "rgb" / f"{name}.jpg", DATA_DIR / "depth" / f"{name}.png", camera, meta["depth_scale"]
        )

    return frame(entry["a"]), frame(entry["b"]), np.array(entry["T_icp"], float)


def test_defaults_align_an_easy_real_pair_close_to_the_icp_reference(real_pair):
    demo, live, T_live_demo = real_pair
    result = FrameAlign().align(demo, demo.valid_depth, live)
    assert result.ok, result.reason
    rotation, translation = se3.relative_error(result.T_live_demo, T_live_demo)
    assert np.rad2deg(rotation) < 0.5 and translation < 0.01, (np.rad2deg(rotation), translation)
    assert result.stage.startswith("flow")
