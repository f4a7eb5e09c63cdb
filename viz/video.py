"""Stream frames to an MP4 or GIF file as they come, through imageio-ffmpeg's own ffmpeg.

No frame is kept in memory after it is written: each goes down a pipe to an ffmpeg process.
The file is written under a temporary name in the same folder and renamed onto ``path``
when the writer is closed, so a reader never sees a half-written video; if the ``with``
block fails, the temporary file is removed and ``path`` is left untouched.

Frame sizes are padded (by repeating the last row and column) up to a multiple of
``block`` (16), so that ffmpeg never rescales; every frame must have the size of the first.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["VideoWriter"]


class VideoWriter:
    """Context manager writing ``(H, W, 3)`` frames to ``path`` (``.mp4`` or ``.gif``).

    >>> with VideoWriter("run.mp4", fps=24) as video:     # doctest: +SKIP
    ...     for state in states:
    ...         video.append(renderer.frame(**scene(state)))

    Parameters
    ----------
    path: output file; the suffix picks the format: ``.mp4`` (H.264, yuv420p, plays
        everywhere), ``.gif`` (ffmpeg's GIF encoder, 256 fixed colours, loops), or any
        other container ffmpeg knows (``.webm``, ``.mkv``...) with ffmpeg's default codec.
    fps: frames per second.
    quality: 0-10 for MP4 (imageio-ffmpeg's scale; 10 is best, default 8).
    block: frame width and height are padded to a multiple of this (16).

    Frames may be uint8, or floats in [0, 1]; grey (H, W) and RGBA frames are accepted
    (alpha dropped).  ``n_frames`` and ``frame_size`` (``(width, height)`` after padding)
    tell what was written.  Closing a writer that got no frame writes no file.
    """

    def __init__(self, path, fps=20, *, quality=8, block=16):
        self.path = Path(path)
        self.fps = float(fps)
        if self.fps <= 0:
            raise ValueError(f"fps must be positive, got {fps}")
        self.quality = quality
        self.block = int(block)
        self.n_frames = 0
        self.frame_size = None
        self._in_size = None
        self._gen = None
        self._closed = False
        folder = self.path.parent if str(self.path.parent) else Path(".")
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{self.path.stem}.",
                                   suffix=f".tmp{self.path.suffix}")
        os.close(fd)
        self._tmp = Path(tmp)

    # -- context manager
    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def __del__(self):  # a writer dropped without close(): do not leave temp files
        with contextlib.suppress(Exception):
            if not self._closed:
                self.abort()

    # -- frames
    def _prepare(self, frame):
        f = np.asarray(frame)
        if f.ndim == 2:
            f = np.repeat(f[..., None], 3, axis=2)
        if f.ndim != 3 or f.shape[2] not in (3, 4):
            raise ValueError(f"frame must be (H, W, 3), got shape {f.shape}")
        f = f[..., :3]
        if f.dtype != np.uint8:
            if f.dtype.kind == "f":
                f = (np.clip(f, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
            else:
                f = np.clip(f, 0, 255).astype(np.uint8)
        h, w = f.shape[:2]
        if self._in_size is None:
            self._in_size = (w, h)
        elif (w, h) != self._in_size:
            raise ValueError(f"frame {self.n_frames} is {w}x{h}, the first was "
                             f"{self._in_size[0]}x{self._in_size[1]}")
        b = self.block
        ph, pw = (-h) % b, (-w) % b
        if ph or pw:
            f = np.pad(f, ((0, ph), (0, pw), (0, 0)), mode="edge")
        return np.ascontiguousarray(f)

    def _start(self, w, h):
        import imageio_ffmpeg

        suffix = self.path.suffix.lower()
        kw = dict(fps=self.fps, macro_block_size=1, ffmpeg_log_level="error")
        if suffix == ".gif":
            kw.update(codec="gif", pix_fmt_out="rgb8", quality=None, output_params=["-loop", "0"])
        elif suffix in (".mp4", ".m4v", ".mov"):
            kw.update(codec="libx264", pix_fmt_out="yuv420p", quality=self.quality)
        else:
            kw.update(codec=None, quality=None, pix_fmt_out="yuv420p")
        self._gen = imageio_ffmpeg.write_frames(str(self._tmp), (w, h), **kw)
        self._gen.send(None)

    def append(self, frame) -> "VideoWriter":
        """Write one frame now (it is not kept)."""
        if self._closed:
            raise RuntimeError("video writer is closed")
        f = self._prepare(frame)
        if self._gen is None:
            self.frame_size = (f.shape[1], f.shape[0])
            self._start(*self.frame_size)
        self._gen.send(f)
        self.n_frames += 1
        return self

    write = append

    # -- finishing
    def close(self) -> Path | None:
        """Finish the file and rename it onto ``path``; return ``path`` (None if no frame)."""
        if self._closed:
            return self.path if self.n_frames else None
        self._closed = True
        if self._gen is None:
            with contextlib.suppress(OSError):
                os.unlink(self._tmp)
            return None
        try:
            self._gen.close()
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(self._tmp)
            raise
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self):
        """Stop without writing ``path``; remove the temporary file."""
        self._closed = True
        if self._gen is not None:
            with contextlib.suppress(Exception):
                self._gen.close()
        with contextlib.suppress(OSError):
            os.unlink(self._tmp)
