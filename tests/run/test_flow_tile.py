"""The video's flow tile says why it has no flow (no alignment this tick, or a warm start refined on the depth
alone) instead of staying black."""

from types import SimpleNamespace

import numpy as np

from fcbt.perception.align_result import AlignStatus
from fcbt.run.panels import flow_tile
from fcbt.run.video import no_flow_reason


def fake_view(stage, flow=None):
    """Stands in for a tick's alignment view (only its result's stage, status and flow are read)."""
    return SimpleNamespace(result=SimpleNamespace(stage=stage, flow=flow, status=AlignStatus.OK))


def test_a_tile_without_flow_says_why_and_one_with_flow_says_nothing():
    assert no_flow_reason(None) == "no leaf aligned this tick"
    assert no_flow_reason(fake_view("prior:depth")) == "warm start refined on depth alone"
    assert no_flow_reason(fake_view("flow", np.zeros((4, 4, 2), np.float32))) == ""
    said = flow_tile(None, None, (120, 160), no_flow_reason(fake_view("prior:depth")))
    assert said.max() > 200 and said.shape == (120, 160, 3)  # white (anti-aliased) text on black
    assert flow_tile(None, None, (120, 160)).max() == 0
