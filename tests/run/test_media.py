"""The run's media without a run: the H.264 writer, the flow colours and their key, and ``fcbt view``."""

import av
import numpy as np
import pytest

from fcbt.cli import main
from fcbt.run import h264, viewer
from fcbt.run.h264 import H264Writer, VideoEncoderError
from fcbt.run.panels import flow_colours, flow_key


def test_frames_are_encoded_as_h264_and_odd_sizes_padded(tmp_path):
    path = tmp_path / "v.mp4"
    writer = H264Writer(path, fps=10)
    shades = [20, 120, 220]
    for shade in shades:
        writer.write(np.full((25, 33, 3), shade, np.uint8))
    writer.close()
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(stream)]
    assert stream.codec_context.name == "h264" and (stream.width, stream.height) == (34, 26)
    assert [int(np.median(frame[:25, :33])) for frame in frames] == pytest.approx(shades, abs=3)


def test_a_frame_of_another_size_is_refused(tmp_path):
    writer = H264Writer(tmp_path / "v.mp4", fps=10)
    writer.write(np.zeros((24, 32, 3), np.uint8))
    with pytest.raises(ValueError, match="frame 40x24 in a 32x24 video"):
        writer.write(np.zeros((24, 40, 3), np.uint8))
    writer.close()


def test_without_an_h264_encoder_the_error_says_so(monkeypatch):
    assert h264.h264_encoder() in h264.H264_ENCODERS
    monkeypatch.setattr(h264, "H264_ENCODERS", ("no-such-encoder",))
    with pytest.raises(VideoEncoderError, match="no H.264 encoder"):
        H264Writer("unused.mp4", fps=10)


def test_the_flow_key_has_the_colour_of_the_flow_pointing_there():
    radius = 20
    key = flow_key(radius)
    for dx, dy in [(1, 0), (0, 1), (-1, 0), (0, -1), (0.7, -0.7)]:
        flow = np.zeros((4, 4, 2), np.float32)
        flow[0, 0] = (10 * dx, 10 * dy)  # the longest flow: full brightness
        colours, scale = flow_colours(flow)
        rim = key[radius + round(dy * (radius - 1)), radius + round(dx * (radius - 1))]
        assert np.abs(rim.astype(int) - colours[0, 0].astype(int)).max() <= 40
    assert key[0, 0].tolist() == [0, 0, 0]  # outside the disc
    assert key[radius, radius].max() < 30  # no flow: dark


def test_fcbt_view_runs_the_rerun_viewer_on_the_run_folder(tmp_path, capsys):
    (tmp_path / "run.rrd").write_bytes(b"")
    assert main(["view", str(tmp_path), "--dry-run"]) == 0
    command = capsys.readouterr().out.split()
    assert command == [str(viewer.viewer_binary()), str(tmp_path / "run.rrd")]
    assert viewer.viewer_binary().is_file()


def test_fcbt_view_without_a_recording_says_so(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == 2
    assert f"{tmp_path} holds no run.rrd" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "nothing.rrd")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_fcbt_view_without_the_viewer_says_so(tmp_path, monkeypatch, capsys):
    (tmp_path / "run.rrd").write_bytes(b"")
    monkeypatch.setattr(viewer.importlib.util, "find_spec", lambda name: None)
    assert main(["view", str(tmp_path)]) == 2
    assert "no Rerun viewer" in capsys.readouterr().err
