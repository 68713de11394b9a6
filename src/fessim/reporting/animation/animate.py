"""`fessim animate RUN_DIR`: a finished (or stopped) run replayed through its model.osim from its
states.sto with OpenSim, drawn frame by frame (scene.py) into a GIF or an MP4 (writers.py).

Frame k shows the run at start + k speed / fps (s); a window of D seconds gives round(D fps / speed)
frames, played at fps. The exercise says what is drawn (Exercise.animation_bodies, drawn_muscles,
animated_velocity); the muscles are coloured by their activation, or under an FES model by their
group's stimulation level.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fessim.config.scenario import ScenarioError, build_scenario
from fessim.exercises import Exercise, exercise_for
from fessim.reporting.animation.scene import HEIGHT_PX, WIDTH_PX, Scene, Signals
from fessim.reporting.animation.writers import FormatError, check_format, frame_writer
from fessim.sim.replay import replay
from fessim.sim.states_file import StatesFileError, read_states
from fessim.store.results_folder import ResultsFolder

TIME_TOLERANCE_S = 1e-9


class AnimationError(ValueError):
    """A run that cannot be animated as asked; the message is one line."""


@dataclass(frozen=True)
class Animation:
    """An animation file written: where, its frames, their rate (1/s) and the run's window (s)."""

    path: Path
    frames: int
    fps: float
    start_s: float
    end_s: float


def frame_times(start_s: float, end_s: float, fps: float, speed: float) -> np.ndarray:
    """The run's instants (s) the frames show: round((end - start) fps / speed) of them, speed / fps apart."""
    count = round((end_s - start_s) * fps / speed)
    return start_s + np.arange(count) * speed / fps


def frame_signals(exercise: Exercise, trace: pd.DataFrame, muscles: tuple[str, ...], groups: list[str],
                  stimulation_model: str, time_s: np.ndarray) -> Signals:
    """The trace's levels, FSC state and velocities at the frames' instants (levels linear between rows)."""
    trace_time_s = trace["time_s"].to_numpy(dtype=float)
    if stimulation_model == "excitation":
        columns = {m: f"activation_{m}" for m in muscles}
        label = "activation (0-1)"
    else:
        columns = {m: f"stim_{g}" for g in reversed(groups) for m in exercise.group_muscles(g) if m in muscles}
        label = f"stimulation level (0-1), {stimulation_model}"
    levels = np.full((len(time_s), len(muscles)), np.nan)
    for k, muscle in enumerate(muscles):
        if columns.get(muscle) in trace:
            levels[:, k] = np.interp(time_s, trace_time_s, trace[columns[muscle]].to_numpy(dtype=float))
    rows = np.clip(np.searchsorted(trace_time_s, time_s + TIME_TOLERANCE_S, side="right") - 1, 0, len(trace) - 1)
    states = trace["fsc_state"].astype(str).to_numpy() if "fsc_state" in trace else np.full(len(trace), "")
    window = (trace_time_s >= time_s[0] - TIME_TOLERANCE_S) & (trace_time_s <= time_s[-1] + TIME_TOLERANCE_S)
    measured = exercise.animated_velocity(trace)
    reference = trace["reference_velocity_rad_s"].to_numpy(dtype=float)
    return Signals(levels, label, tuple(states[rows]), trace_time_s[window], reference[window],
                   None if measured is None else measured[window], np.interp(time_s, trace_time_s, reference),
                   None if measured is None else np.interp(time_s, trace_time_s, measured))


def run_scene(run_dir: Path, fps: float = 25.0, speed: float = 1.0, start_s: float | None = None,
              end_s: float | None = None) -> Scene:
    """The run's frames over [start_s, end_s] (default the whole run), ready to draw; AnimationError
    (one line) for a folder or window it cannot serve."""
    folder = ResultsFolder(Path(run_dir))
    model_path = folder.model_path
    if not folder.path.is_dir():
        raise AnimationError(f"{run_dir}: no such folder")
    if not model_path.is_file():
        raise AnimationError(f"{run_dir}: no model.osim: not the results folder of a run")
    if not folder.has_trace():
        raise AnimationError(f"{run_dir}: no trace.parquet: not the results folder of a run")
    if fps <= 0 or speed <= 0:
        raise AnimationError(f"--fps and --speed must be positive (got {fps:g} and {speed:g})")
    try:
        states = read_states(folder.states_path)
        scenario = build_scenario(folder.scenario_document())
        exercise = exercise_for(scenario.exercise)
    except (StatesFileError, ScenarioError) as error:
        raise AnimationError(f"{run_dir}: {error}") from None
    except (FileNotFoundError, ValueError) as error:
        raise AnimationError(f"{run_dir}: cannot read its scenario ({error})") from None
    if folder.differs_from_record("states.sto"):
        raise AnimationError(f"{run_dir}: states.sto is not the file the run wrote (its size or checksum differs "
                             "from metrics.json's record): truncated or replaced")
    first_s, last_s = float(states.time_s[0]), float(states.time_s[-1])
    start_s = first_s if start_s is None else float(start_s)
    end_s = last_s if end_s is None else float(end_s)
    if start_s < first_s - TIME_TOLERANCE_S or end_s > last_s + TIME_TOLERANCE_S or start_s >= end_s:
        raise AnimationError(f"--from {start_s:g} s --to {end_s:g} s: not a window within the run's "
                             f"{first_s:g}-{last_s:g} s")
    time_s = frame_times(start_s, end_s, fps, speed)
    if not len(time_s):
        raise AnimationError(f"--from {start_s:g} s --to {end_s:g} s: shorter than one frame at {fps:g} fps, "
                             f"speed {speed:g}")
    trace = folder.trace()
    groups = [column.removeprefix("stim_") for column in trace.columns if column.startswith("stim_")]
    muscles = exercise.drawn_muscles(groups)
    try:
        geometry = replay(model_path, states, time_s, exercise.animation_bodies, muscles)
    except ValueError as error:
        raise AnimationError(f"{run_dir}: {error}") from None
    signals = frame_signals(exercise, trace, muscles, groups, scenario.stimulation_model, time_s)
    return Scene(geometry, signals, exercise.equipment_bodies,
                 title=f"{exercise.name}, {scenario.controller.name} ({scenario.simulation.engine}), x{speed:g}")


def animate(run_dir: Path, out: Path | None = None, fps: float = 25.0, speed: float = 1.0,
            start_s: float | None = None, end_s: float | None = None) -> Animation:
    """Write the run's animation to `out` (default RUN_DIR/animation.gif) over [start_s, end_s]
    (default the whole run); AnimationError (one line) for a folder, window or format it cannot serve."""
    out = Path(out) if out is not None else ResultsFolder(Path(run_dir)).animation_path
    try:
        check_format(out)
    except FormatError as error:
        raise AnimationError(str(error)) from None
    scene = run_scene(run_dir, fps, speed, start_s, end_s)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = frame_writer(out, fps, (WIDTH_PX, HEIGHT_PX))
    try:
        for frame in range(len(scene.replay.time_s)):
            writer.write(scene.draw(frame))
    except BaseException:  # Ctrl-C too: no half file is left
        writer.abort()
        raise
    writer.close()
    time_s = scene.replay.time_s
    return Animation(out, len(time_s), fps, float(time_s[0]), float(time_s[-1]) + speed / fps)
