import numpy as np
import pytest

from fcbt.perception.flow import DISFlow, FarnebackFlow, RaftFlow, RaftSettings, make_flow_backend
from fcbt.perception.textures import colour_texture


def shifted_pair(dx: int, dy: int, size=(120, 160)):
    """A textured image and the same image moved by (dx, dy) pixels: flow demo -> live is (dx, dy)."""
    texture = colour_texture(np.random.default_rng(0), 256, marks=40)
    height, width = size
    demo = np.ascontiguousarray(texture[40 : 40 + height, 40 : 40 + width])
    live = np.ascontiguousarray(texture[40 - dy : 40 - dy + height, 40 - dx : 40 - dx + width])
    return demo, live


@pytest.mark.parametrize(
    "backend", [DISFlow("medium"), DISFlow("fast", scale=0.5), FarnebackFlow()], ids=["dis", "dis-half", "farneback"]
)
def test_flow_direction_is_demo_to_live(backend):
    demo, live = shifted_pair(dx=6, dy=-4)
    flow = backend.flow(demo, live)
    assert flow.shape == (120, 160, 2) and flow.dtype == np.float32
    centre = flow[30:90, 40:120].reshape(-1, 2)
    np.testing.assert_allclose(np.median(centre, axis=0), [6, -4], atol=0.5)


def test_backends_are_stateless_unless_warm_started():
    demo, live = shifted_pair(dx=5, dy=3)
    other_demo, other_live = shifted_pair(dx=-7, dy=2)
    for backend_type in (DISFlow, FarnebackFlow):
        fresh = backend_type().flow(demo, live)
        backend = backend_type()
        backend.flow(other_demo, other_live)
        np.testing.assert_array_equal(backend.flow(demo, live), fresh)

    fresh = FarnebackFlow().flow(demo, live)
    warm = FarnebackFlow(warm_start=True)
    warm.flow(other_demo, other_live)
    assert not np.array_equal(warm.flow(demo, live), fresh)
    warm.reset()
    np.testing.assert_array_equal(warm.flow(demo, live), fresh)


def test_flow_rejects_mismatched_or_non_rgb_images():
    demo, live = shifted_pair(1, 1)
    with pytest.raises(ValueError, match="one size"):
        DISFlow().flow(demo, live[:-1])
    with pytest.raises(ValueError, match="uint8"):
        DISFlow().flow(demo.astype(np.float32), live.astype(np.float32))
    with pytest.raises(ValueError, match="preset"):
        DISFlow("slowest")
    with pytest.raises(ValueError, match="unknown flow backend"):
        make_flow_backend("flownet2")


def test_raft_missing_weights_file_names_the_file_and_how_to_get_it(tmp_path):
    missing = tmp_path / "raft_small.pth"
    with pytest.raises(FileNotFoundError) as error:
        RaftFlow(missing)
    assert str(missing) in str(error.value) and "torch.save" in str(error.value)


def test_raft_rejects_a_file_that_is_not_its_state_dict(tmp_path):
    import torch

    bad = tmp_path / "bad.pth"
    torch.save({"not": torch.zeros(1)}, bad)
    with pytest.raises(ValueError, match="not a raft_small state dict"):
        RaftFlow(bad)


def test_raft_runs_from_a_local_state_dict(tmp_path):
    """Real torchvision RAFT built from a saved state dict (random weights: checks the plumbing, not accuracy)."""
    import torch
    from torchvision.models.optical_flow import raft_small

    torch.manual_seed(0)
    path = tmp_path / "raft_small.pth"
    torch.save(raft_small(weights=None).state_dict(), path)
    demo, live = shifted_pair(2, 1, size=(60, 84))
    flow = RaftFlow(path, RaftSettings(iterations=2)).flow(demo, live)
    assert flow.shape == (60, 84, 2) and flow.dtype == np.float32 and np.all(np.isfinite(flow))
