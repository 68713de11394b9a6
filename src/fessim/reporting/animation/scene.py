"""One animation frame drawn: the sagittal view of a replayed run (fessim.sim.replay), seen from the
subject's right (x forward, y up), with the muscles coloured by their level, the time, the FSC
state and the reference against the measured velocity.

Everything that does not move (axes, colour bar, the velocity traces) is drawn once; each frame
restores that background and draws only the moving artists, updated in place, on an Agg canvas;
the time, FSC state and velocity labels are written on the pixels by Pillow.
The far side (z < 0, the left) is drawn lighter and behind the near side; the machine's bodies
(Exercise.equipment_bodies), and every segment that reaches one, in blue, its stations as squares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.font_manager import findfont
from PIL import Image, ImageDraw, ImageFont

from fessim.sim.replay import Replay

WIDTH_PX, HEIGHT_PX, DPI = 640, 480, 80
LEVELS = LinearSegmentedColormap.from_list("muscle level", ["#9ecae1", "#fdae61", "#d7191c", "#67000d"])
SUBJECT_NEAR, SUBJECT_FAR = (0.15, 0.15, 0.15, 1.0), (0.62, 0.62, 0.62, 1.0)
MACHINE_NEAR, MACHINE_FAR = (0.12, 0.38, 0.62, 1.0), (0.55, 0.70, 0.85, 1.0)
MARGIN_M = 0.08
LABEL_ROOM = 0.22  # of the drawn height
LABEL_FONT = ImageFont.truetype(findfont("DejaVu Sans"), 14)
SMALL_FONT = ImageFont.truetype(findfont("DejaVu Sans"), 11)


@dataclass(frozen=True)
class Signals:
    """What the trace says at each frame, beside the geometry.

    levels: (frames, muscles) each drawn muscle's activation or stimulation (0-1; NaN: not recorded);
    level_label: what the levels are; fsc_state: (frames,) the FSC's state; trace_time_s,
    reference_rad_s, measured_rad_s: the velocity traces over the animated window (measured None
    when the exercise has no velocity the reference drives); frame_reference_rad_s and
    frame_measured_rad_s: both at each frame.
    """

    levels: np.ndarray
    level_label: str
    fsc_state: tuple[str, ...]
    trace_time_s: np.ndarray
    reference_rad_s: np.ndarray
    measured_rad_s: np.ndarray | None
    frame_reference_rad_s: np.ndarray
    frame_measured_rad_s: np.ndarray | None


class Scene:
    """The figure of an animation; draw(frame) returns that frame's image (RGB, WIDTH_PX x HEIGHT_PX)."""

    def __init__(self, replay: Replay, signals: Signals, equipment_bodies, title: str = ""):
        self.replay, self.signals = replay, signals
        machine = set(equipment_bodies)
        on_machine = np.array([station.body in machine for station in replay.stations], dtype=bool)
        self.machine_stations = on_machine
        self.machine = np.array([on_machine[a] or on_machine[b] for _, a, b in replay.segments], dtype=bool)
        self.figure = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        self.view = self.figure.add_axes((0.02, 0.27, 0.80, 0.66))
        self._frame_view()
        self.figure.suptitle(title, fontsize="medium", y=0.985)
        colour_axis = self.figure.add_axes((0.86, 0.33, 0.025, 0.56))
        bar = self.figure.colorbar(matplotlib.cm.ScalarMappable(Normalize(0, 1), LEVELS), cax=colour_axis)
        bar.set_label(signals.level_label, fontsize="small")
        self.bodies = LineCollection([], linewidths=2.2, capstyle="round", animated=True, zorder=2)
        self.muscles = LineCollection([], capstyle="round", animated=True, zorder=3)
        self.view.add_collection(self.bodies)
        self.view.add_collection(self.muscles)
        (self.joints,) = self.view.plot([], [], "o", ms=2.5, color="0.1", animated=True, zorder=4)
        (self.machine_points,) = self.view.plot([], [], "s", ms=4.5, color=MACHINE_NEAR, animated=True, zorder=4)
        self.cursor = self._velocity_axes()
        self.order = self._far_first(0)
        self.decimals = max(2, math.ceil(-math.log10(np.min(np.diff(replay.time_s))))) if len(replay.time_s) > 1 else 2
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.figure.bbox)
        x_px, y_px = self.view.transAxes.transform((0.01, 0.985))
        self.label_at_px = (round(x_px), round(HEIGHT_PX - y_px))  # Pillow's rows run down
        self.clock_text, self.state_text = "", ""

    def _frame_view(self) -> None:
        """Fixed limits that hold every drawn point of every frame and the labels, equal scales, no ticks."""
        points = [self.replay.stations_m[..., :2].reshape(-1, 2)]
        points += [path[:, :2] for frame in self.replay.paths_m for path in frame if len(path)]
        xy = np.concatenate(points)
        low, high = xy.min(axis=0) - MARGIN_M, xy.max(axis=0) + MARGIN_M
        high[1] += LABEL_ROOM * (high[1] - low[1])  # room above the model for the labels
        self.view.set_xlim(low[0], high[0])
        self.view.set_ylim(low[1], high[1])
        self.view.set_aspect("equal", adjustable="box")
        self.view.set_xticks([])
        self.view.set_yticks([])
        self.view.set_title("sagittal view from the right (far side lighter)", fontsize="small")

    def _velocity_axes(self):
        """The reference and the measured velocity (deg/s) over the window; returns the moving cursor."""
        axis = self.figure.add_axes((0.09, 0.07, 0.86, 0.15))
        s = self.signals
        axis.plot(s.trace_time_s, np.degrees(s.reference_rad_s), "--", color="0.3", lw=1.0, label="reference")
        if s.measured_rad_s is not None:
            axis.plot(s.trace_time_s, np.degrees(s.measured_rad_s), color="tab:blue", lw=1.0, label="measured")
        axis.set_xlim(self.replay.time_s[0], self.replay.time_s[-1] if len(self.replay.time_s) > 1 else
                      self.replay.time_s[0] + 1.0)
        axis.set_ylabel("velocity\n(deg/s)", fontsize="small")
        axis.set_xlabel("time (s)", fontsize="small", labelpad=1)
        axis.tick_params(labelsize="x-small")
        axis.legend(fontsize="x-small", loc="upper left", ncols=2, frameon=False)
        return axis.axvline(self.replay.time_s[0], color="tab:red", lw=1.2, animated=True)

    def _ends(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """(segments, 3) the segments' start and end points at that frame (m)."""
        stations = self.replay.stations_m[frame]
        return (stations[[a for _, a, _ in self.replay.segments]], stations[[b for _, _, b in self.replay.segments]])

    def _far_first(self, frame: int) -> np.ndarray:
        """The segments' drawing order, from the first frame: the far side (z < 0) first, behind."""
        starts, ends = self._ends(frame)
        return np.argsort((starts[:, 2] + ends[:, 2]) >= 0, kind="stable")

    def drawn_segments(self, body: str) -> list[np.ndarray]:
        """The body's segments as drawn now, (2, 2) each: start and end (x, y in m), in replay order."""
        drawn = self.bodies.get_segments()
        return [drawn[position] for position, k in enumerate(self.order) if self.replay.segments[k][0] == body]

    def update(self, frame: int) -> None:
        """Set every moving artist to that frame."""
        stations = self.replay.stations_m[frame]
        starts, ends = self._ends(frame)
        far = (starts[:, 2] + ends[:, 2]) < 0
        colours = np.where(self.machine[:, None], np.where(far[:, None], MACHINE_FAR, MACHINE_NEAR),
                           np.where(far[:, None], SUBJECT_FAR, SUBJECT_NEAR))
        self.bodies.set_segments(np.stack([starts[:, :2], ends[:, :2]], axis=1)[self.order])
        self.bodies.set_color(colours[self.order])
        paths = self.replay.paths_m[frame]
        levels = self.signals.levels[frame]
        muscle_far = np.array([path[:, 2].mean() < 0 for path in paths], dtype=bool)
        muscle_order = np.argsort(~muscle_far, kind="stable")
        muscle_colours = np.array([(0.75, 0.75, 0.75, 1.0) if np.isnan(level) else LEVELS(level) for level in levels])
        muscle_colours[muscle_far, 3] = 0.45
        self.muscles.set_segments([paths[i][:, :2] for i in muscle_order])
        self.muscles.set_color(muscle_colours[muscle_order])
        self.muscles.set_linewidths(np.where(muscle_far, 2.0, 3.2)[muscle_order])
        self.joints.set_data(stations[~self.machine_stations, 0], stations[~self.machine_stations, 1])
        self.machine_points.set_data(stations[self.machine_stations, 0], stations[self.machine_stations, 1])
        t_s = self.replay.time_s[frame]
        self.clock_text = f"t = {t_s:.{self.decimals}f} s"
        reference_deg_s = math.degrees(self.signals.frame_reference_rad_s[frame])
        measured = self.signals.frame_measured_rad_s
        velocity = (f"velocity {math.degrees(measured[frame]):.0f} deg/s, " if measured is not None else "")
        self.state_text = (f"FSC: {self.signals.fsc_state[frame] or '-'}\n"
                           f"{velocity}reference {reference_deg_s:.0f} deg/s")
        self.cursor.set_xdata([t_s, t_s])

    def draw(self, frame: int) -> Image.Image:
        """That frame's image, RGB; the labels are set by Pillow (matplotlib lays out and renders text
        glyph by glyph: it took most of a frame's time)."""
        self.update(frame)
        self.canvas.restore_region(self.background)
        for artist in (self.bodies, self.muscles, self.joints, self.machine_points, self.cursor):
            self.figure.draw_artist(artist)
        image = Image.frombuffer("RGBA", (WIDTH_PX, HEIGHT_PX), self.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        image = image.convert("RGB")
        pen = ImageDraw.Draw(image)
        x_px, y_px = self.label_at_px
        pen.text((x_px, y_px), self.clock_text, fill=(0, 0, 0), font=LABEL_FONT)
        pen.multiline_text((x_px, y_px + 20), self.state_text, fill=(0, 0, 0), font=SMALL_FONT, spacing=3)
        return image
