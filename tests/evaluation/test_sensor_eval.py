"""The camera sensor model in evaluation, runs and recording: named presets only, recorded in the report."""

from pathlib import Path

import pytest

from fcbt.evaluation.evaluate import EvalConfig, evaluate

ROOT = Path(__file__).resolve().parents[2]


def test_an_unknown_sensor_is_refused_before_anything_runs():
    with pytest.raises(ValueError, match="unknown sensor 'sr3000'; sensors: ideal, sr300"):
        EvalConfig(sensor="sr3000")


@pytest.mark.render
def test_eval_runs_episodes_through_the_named_sensor_and_says_so():
    report = evaluate(ROOT / "tasks" / "grasp.yaml", EvalConfig(episodes=1, seed=0, max_ticks=3, sensor="d405"), False)
    assert report["summary"]["sensor"] == "d405"
    assert report["config"]["sensor"] == "d405"
    (episode,) = report["episodes"]
    assert episode["outcome"] == "max_ticks" and episode["ticks"] == 3


@pytest.mark.render
def test_a_recording_through_a_sensor_keeps_its_name_and_noisy_depth(tmp_path):
    import numpy as np

    from fcbt.demos.dataset import load_demo
    from fcbt.demos.recorder import record_demo
    from fcbt.hw.sensor import preset

    out = tmp_path / "grasp_d435"
    info = record_demo("grasp", out, seed=0, width=64, height=48, progress=lambda _: None, sensor="d435")
    assert info.sensor == "d435"
    _, frames = load_demo(out, 0)
    unit_m = preset("d435").depth.depth_unit_m
    valid = frames[0].depth[frames[0].depth > 0].astype(np.float64)
    assert unit_m > 0 and valid.size
    assert np.allclose(valid / unit_m, np.round(valid / unit_m), atol=1e-3)  # on the sensor's depth grid
