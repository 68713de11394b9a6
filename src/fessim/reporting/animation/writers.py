"""Animation files: GIF through Pillow (always there, with matplotlib), MP4 through the ffmpeg that
the imageio-ffmpeg package ships (`pip install "fessim[video]"`: a 68 MB wheel, 165 MB installed).

A GIF's frames share one palette, taken from the first frame (its colour bar holds every muscle
colour), so each later frame is only mapped, not quantised again, and is written as it comes (Pillow's
own multi-frame save holds every frame in memory: 0.3 MB each, 4.6 GB for 10 minutes at 25 fps). GIF
stores frame durations in hundredths of a second: at 25 fps 4/100 s exactly, at 30 fps 3/100 s
(players show 33 fps). Both write to a hidden partial file renamed when closed, so a stopped
animation leaves no half file under the name asked for.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
from PIL import GifImagePlugin, Image

FORMATS = (".gif", ".mp4")


class FormatError(ValueError):
    """The chosen file cannot be written; the message is one line."""


def check_format(path: Path) -> None:
    """FormatError when `path`'s format is not one fessim writes here."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise FormatError(f"--out: cannot write {suffix or 'a file without a suffix'} ({Path(path).name}); "
                          "use .gif or .mp4")
    if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise FormatError("--out: MP4 needs the imageio-ffmpeg package (its ffmpeg, 68 MB): "
                          "pip install \"fessim[video]\", or write a .gif")


def partial_path(path: Path) -> Path:
    """The hidden file an animation is written to before it is renamed to `path` (same suffix)."""
    return path.with_name(f".{path.stem}.partial{path.suffix}")


def changed_box(before: np.ndarray, after: np.ndarray) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) px of the pixels that differ; one pixel when none does."""
    rows, columns = np.nonzero(np.any(before != after, axis=1))[0], np.nonzero(np.any(before != after, axis=0))[0]
    if not len(rows):
        return (0, 0, 1, 1)
    return (int(columns[0]), int(rows[0]), int(columns[-1]) + 1, int(rows[-1]) + 1)


class GifWriter:
    """Frames into an animated GIF (looping), each written as it comes: the first whole, each later one
    as the box of pixels that changed (drawn over the last)."""

    def __init__(self, path: Path, fps: float):
        self.path, self.duration_ms = Path(path), 1000.0 / fps
        self.stream = open(partial_path(self.path), "wb")
        self.palette: Image.Image | None = None
        self.previous: np.ndarray | None = None  # the last frame's palette indices

    def write(self, image: Image.Image) -> None:
        if self.palette is None:
            self.palette = image.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
            header, _ = GifImagePlugin.getheader(self.palette, info={"loop": 0})
            self.stream.write(b"".join(header))
        frame = image.quantize(palette=self.palette, dither=Image.Dither.NONE)
        indices = np.asarray(frame)
        box = (0, 0, *frame.size) if self.previous is None else changed_box(self.previous, indices)
        self.previous = indices
        self.stream.write(b"".join(GifImagePlugin.getdata(frame.crop(box), offset=box[:2], duration=self.duration_ms)))

    def close(self) -> None:
        self.stream.write(b";")  # the GIF trailer
        self.stream.close()
        os.replace(partial_path(self.path), self.path)

    def abort(self) -> None:
        """Stop without a file: the partial one is removed."""
        self.stream.close()
        partial_path(self.path).unlink(missing_ok=True)


class Mp4Writer:
    """Frames into an H.264 MP4 (yuv420p, what browsers play), streamed to ffmpeg."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]):
        import imageio_ffmpeg

        self.path = Path(path)
        self.stream = imageio_ffmpeg.write_frames(str(partial_path(self.path)), size, fps=fps, codec="libx264",
                                                  pix_fmt_out="yuv420p", macro_block_size=1,
                                                  ffmpeg_log_level="error")
        self.stream.send(None)

    def write(self, image: Image.Image) -> None:
        self.stream.send(image.tobytes())

    def close(self) -> None:
        self.stream.close()
        os.replace(partial_path(self.path), self.path)

    def abort(self) -> None:
        """Stop without a file: the partial one is removed."""
        self.stream.close()
        partial_path(self.path).unlink(missing_ok=True)


def frame_writer(path: Path, fps: float, size: tuple[int, int]) -> GifWriter | Mp4Writer:
    """The writer for path's format (checked with check_format first); size: (width, height) px."""
    check_format(path)
    return GifWriter(path, fps) if Path(path).suffix.lower() == ".gif" else Mp4Writer(path, fps, size)
