"""``fcbt demo mask`` on a dataset written without masks: masks and names written in and read back by
lerobot, a dataset with masks refused, and a bad name list leaving the dataset as it was."""

import json
from pathlib import Path

import numpy as np
import pytest

from fcbt.cli.main import main
from fcbt.demos.dataset import load_demo, write_demo
from fcbt.demos.parquet_reader import load_demo_parquet
from fcbt.demos.schema import state_vector

GRASP = Path(__file__).parents[3] / "datasets" / "grasp"


@pytest.fixture(scope="module")
def maskless(tmp_path_factory) -> Path:
    info, frames = load_demo_parquet(GRASP, 0)
    out = tmp_path_factory.mktemp("mask") / "grasp_no_masks"
    rows = [
        {
            "observation.images.wrist": f.rgb,
            "observation.depth.wrist": f.depth,
            "observation.mask.wrist": np.zeros_like(f.mask),
            "observation.state": state_vector(f.T_base_tcp, f.gripper_width_m),
            "action": f.action.astype(np.float32),
            "task": f.task,
        }
        for f in frames
    ]
    write_demo(out, info.camera, (), info.fps, [rows])
    return out


def test_demo_mask_writes_masks_names_and_a_confidence_report(maskless, capsys):
    before = (maskless / "meta" / "info.json").read_text()
    assert main(["demo", "mask", str(maskless), "--names", "a,b"]) == 2  # one object proposed, two names
    assert "1 proposed objects, 2 names given" in capsys.readouterr().err
    assert (maskless / "meta" / "info.json").read_text() == before
    assert main(["demo", "mask", str(maskless), "--names", "block"]) == 0
    assert "block: in" in capsys.readouterr().out
    info, frames = load_demo(maskless, 0)
    truth = load_demo_parquet(GRASP, 0)[1]
    assert info.object_names == ("block",)
    first = frames[0].mask == 1
    assert np.count_nonzero(first & (truth[0].mask == 1)) / np.count_nonzero(first | (truth[0].mask == 1)) > 0.9
    report = json.loads((maskless / "meta" / "fcbt_masks.json").read_text())
    assert len(report["episodes"][0]["objects"]["block"]) == len(frames)
    assert main(["demo", "mask", str(maskless)]) == 2
    assert "has masks already" in capsys.readouterr().err
