"""Exercises side by side by their muscle energetics (section 7.4): `fessim compare`.

For each results folder: the exercise's energetics window (cycling t1 = 14-19 s, rowing 4-9 s), the
average and nonzero-average stimulation, the mean and peak metabolic and positive work rates in
W/kg of the driven muscles and converted to W/kg of body mass with the model's muscle masses,
and the energy cost efficiency (eq 4.5).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from fessim.analysis.metrics import efficiency_percent
from fessim.exercises import Exercise, exercise_for
from fessim.store.results_folder import ResultsFolder


class CompareError(ValueError):
    """A folder is not a finished run with energetics."""


def compare_row(folder: Path) -> dict:
    """The section 7.4 measures of one finished run folder."""
    return _compared(folder)[0]


def _compared(folder: Path) -> tuple[dict, Exercise]:
    """compare_row's row, and the run's exercise."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CompareError(f"{folder} is not a results folder")
    results = ResultsFolder(folder)
    content, why_not = results.finished()  # every file as the run wrote it
    if content is None:
        raise CompareError(f"{folder} holds no finished run: {why_not}")
    if "trace.parquet" not in content["files"] or "scenario.toml" not in content["files"]:
        raise CompareError(f"{folder} holds no trace: its run failed before the first step")
    scenario = results.scenario_document()
    trace = results.trace()
    if "metabolic_total_w" not in trace or "masses" not in content:
        raise CompareError(f"{folder} has no energetics: run it with simulation.energetics = true")
    try:
        exercise = exercise_for(scenario["exercise"])
    except ValueError as error:
        raise CompareError(f"{folder}: {error}") from None
    if exercise.energetics_window is None:
        raise CompareError(f"{folder}: the {exercise.name} exercise names no energetics window")
    start_s, end_s = exercise.metric_windows_s[exercise.energetics_window]
    inside = (trace.time_s >= start_s - 1e-9) & (trace.time_s <= end_s + 1e-9)
    if trace.time_s.iloc[-1] < end_s - 1e-9:
        raise CompareError(f"{folder} ends at {trace.time_s.iloc[-1]:.1f} s, before its window {start_s}-{end_s} s")
    window = trace[inside]
    muscle_mass_kg = sum(content["masses"]["muscle_masses_kg"].values())
    body_mass_kg = content["masses"]["body_mass_kg"]
    to_body = muscle_mass_kg / body_mass_kg
    stim = [c for c in trace.columns if c.startswith("stim_")]
    both_legs = window[stim].sum(axis=1)
    row = {
        "run": folder.name, "exercise": exercise.name, "controller": scenario["controller"]["name"],
        "window_s": f"{start_s:g}-{end_s:g}",
        "average_stimulation": float(both_legs.mean()),
        "nonzero_average_stimulation": float(both_legs[both_legs > 0].mean()) if (both_legs > 0).any() else 0.0,
        "metabolic_rate_w_kg_muscle": float(window.metabolic_total_w_kg.mean()),
        "metabolic_peak_w_kg_muscle": float(window.metabolic_total_w_kg.max()),
        "work_rate_w_kg_muscle": float(window.work_rate_total_w_kg.mean()),
        "work_peak_w_kg_muscle": float(window.work_rate_total_w_kg.max()),
        "efficiency_percent": efficiency_percent(trace, start_s, end_s),
        "driven_muscle_mass_kg": muscle_mass_kg,
        "body_mass_kg": body_mass_kg,
    }
    row["metabolic_rate_w_kg_body"] = row["metabolic_rate_w_kg_muscle"] * to_body
    row["work_rate_w_kg_body"] = row["work_rate_w_kg_muscle"] * to_body
    return row, exercise


def compare_runs(folders: list[Path], out_dir: Path) -> pd.DataFrame:
    """The comparison table (comparison.csv) and a bar chart (comparison.png) in out_dir."""
    rows, exercises = zip(*(_compared(f) for f in folders))
    table = pd.DataFrame(list(rows))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table.to_csv(out_dir / "comparison.csv", index=False)
    labels = [f"{r.exercise}\n{r.controller}" for r in table.itertuples()]
    panels = [("metabolic_rate_w_kg_muscle", "metabolic rate (W/kg muscle)"),
              ("work_rate_w_kg_muscle", "positive work rate (W/kg muscle)"),
              ("metabolic_rate_w_kg_body", "metabolic rate (W/kg body)"),
              ("efficiency_percent", "efficiency (%)")]
    figure = Figure(figsize=(4 * len(panels), 4))
    axes = figure.subplots(1, len(panels))
    colours = [exercise.compare_colour for exercise in exercises]
    for axis, (column, title) in zip(axes, panels):
        axis.bar(range(len(table)), table[column], color=colours)
        axis.set_xticks(range(len(table)), labels, fontsize="x-small", rotation=60, ha="right")
        axis.set_title(title, fontsize="medium")
    figure.tight_layout()
    figure.savefig(out_dir / "comparison.png", dpi=110)
    return table
