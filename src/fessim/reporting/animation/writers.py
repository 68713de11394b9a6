"""Animation files: GIF through Pillow (always there, with matplotlib), MP4 through the ffmpeg that
the imageio-ffmpeg package ships (`pip install "fessim[video]"`: a 68 MB wheel, 165 MB installed).

A GIF's frames share one palette, taken from the first frame (its colour bar holds every muscle
colour), so each later frame is only mapped, not quantised again. GIF stores frame durations in
hundredths of a second: at 25 fps 4/100 s exactly, at 30 fps 3/100 s (players show 33 fps).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from PIL import Image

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


class GifWriter:
    """Frames into an animated GIF, written when closed."""

    def __init__(self, path: Path, fps: float):
        self.path, self.duration_ms = Path(path), 1000.0 / fps
        self.frames: list[Image.Image] = []
        self.palette: Image.Image | None = None

    def write(self, image: Image.Image) -> None:
        if self.palette is None:
            self.palette = image.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        self.frames.append(image.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def close(self) -> None:
        first, *rest = self.frames
        first.save(self.path, save_all=True, append_images=rest, duration=self.duration_ms, loop=0)


class Mp4Writer:
    """Frames into an H.264 MP4 (yuv420p, what browsers play), streamed to ffmpeg."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]):
        import imageio_ffmpeg

        self.stream = imageio_ffmpeg.write_frames(str(path), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                                  macro_block_size=1, ffmpeg_log_level="error")
        self.stream.send(None)

    def write(self, image: Image.Image) -> None:
        self.stream.send(image.tobytes())

    def close(self) -> None:
        self.stream.close()


def frame_writer(path: Path, fps: float, size: tuple[int, int]) -> GifWriter | Mp4Writer:
    """The writer for path's format (checked with check_format first); size: (width, height) px."""
    check_format(path)
    return GifWriter(path, fps) if Path(path).suffix.lower() == ".gif" else Mp4Writer(path, fps, size)
