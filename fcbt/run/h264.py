"""H.264 MP4 video written frame by frame through PyAV (FFmpeg), so that a long run's video takes no memory.

The encoder is libx264 where the FFmpeg that PyAV bundles has it, else OpenH264; ``VideoEncoderError``
when it has neither. Frames are RGB; odd sizes are padded by one black row or column (4:2:0 needs even).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fcbt.errors import FcbtError

H264_ENCODERS = ("libx264", "libopenh264")


class VideoEncoderError(FcbtError, RuntimeError):
    """No H.264 encoder is available, or the video file cannot be written; the message says which."""


def h264_encoder() -> str:
    """The name of the first of ``H264_ENCODERS`` that PyAV's FFmpeg can encode with."""
    import av

    for name in H264_ENCODERS:
        try:
            av.codec.Codec(name, "w")
        except (av.codec.codec.UnknownCodecError, ValueError):
            continue
        return name
    raise VideoEncoderError(f"PyAV's FFmpeg has no H.264 encoder (none of {', '.join(H264_ENCODERS)})")


def _even(n: int) -> int:
    return n + n % 2


class H264Writer:
    """An MP4 at ``path`` encoded as H.264 (yuv420p) at ``fps``; its size is the first frame's. Frames are
    encoded as they come (``write``); ``close`` flushes the encoder and finishes the file."""

    def __init__(self, path: Path, fps: int, crf: int = 23) -> None:
        self.path = Path(path)
        self.fps = fps
        self.crf = crf
        self.encoder = h264_encoder()
        self.frames = 0
        self._container = None
        self._stream = None

    def _open(self, height: int, width: int) -> None:
        import av

        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._container = av.open(str(self.path), mode="w")
        except OSError as error:
            raise VideoEncoderError(f"{self.path}: cannot write the video ({error.strerror or error})") from error
        options = {"crf": str(self.crf), "preset": "veryfast"} if self.encoder == "libx264" else {}
        self._stream = self._container.add_stream(self.encoder, rate=self.fps, options=options)
        self._stream.width, self._stream.height = _even(width), _even(height)
        self._stream.pix_fmt = "yuv420p"

    def write(self, rgb: np.ndarray) -> None:
        """Encode one HxWx3 uint8 RGB frame (the same size as the first)."""
        import av

        height, width = rgb.shape[:2]
        if self._container is None:
            self._open(height, width)
        if (_even(width), _even(height)) != (self._stream.width, self._stream.height):
            raise ValueError(f"frame {width}x{height} in a {self._stream.width}x{self._stream.height} video")
        if height % 2 or width % 2:
            rgb = np.pad(rgb, ((0, height % 2), (0, width % 2), (0, 0)))
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        """Flush the encoder and close the file (nothing is written without a frame); idempotent."""
        if self._container is None:
            return
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        self._container = None
