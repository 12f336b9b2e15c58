"""Every demo dataset shipped in datasets/ reads back, and ``fcbt demo info`` / ``show`` work on it."""

from pathlib import Path

import cv2
import pytest

from fcbt.cli import main
from fcbt.demos.dataset import read_info
from fcbt.demos.schema import SCHEMA_VERSION

DATASETS = sorted(p for p in (Path(__file__).resolve().parents[2] / "datasets").iterdir() if p.is_dir())
BUDGET_BYTES = 45 * 1024 * 1024  # the five task demos, and pick-and-stow's three spread demos (18 MB)


def test_datasets_stay_within_the_size_budget():
    assert DATASETS
    total = sum(f.stat().st_size for d in DATASETS for f in d.rglob("*") if f.is_file())
    assert total < BUDGET_BYTES, f"datasets/ holds {total / 2**20:.1f} MiB"


@pytest.mark.parametrize("dataset", DATASETS, ids=lambda p: p.name)
def test_every_shipped_episode_is_in_the_current_schema(dataset):
    episodes = read_info(dataset).n_episodes
    assert [read_info(dataset, episode).schema_version for episode in range(episodes)] == [SCHEMA_VERSION] * episodes


@pytest.mark.parametrize("dataset", DATASETS, ids=lambda p: p.name)
def test_demo_info_and_show_work_on_every_shipped_dataset(dataset, tmp_path, capsys):
    info = read_info(dataset)
    assert info.object_names and info.n_frames > 1
    assert main(["demo", "info", str(dataset)]) == 0
    assert f"{info.n_frames} frames" in capsys.readouterr().out
    sheet = tmp_path / "sheet.png"
    assert main(["demo", "show", str(dataset), "--out", str(sheet)]) == 0
    image = cv2.imread(str(sheet))
    assert image is not None and image.shape[0] >= info.camera.height
