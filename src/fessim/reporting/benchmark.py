"""`fessim benchmark controllers`: controllers side by side on one engine (OpenSim, the referee, by
default), on the default scenario and held-out variations, from real runs; one table and one figure.

Rows: each controller (a preset, e.g. the learned rl-ppo-ding2007 and the thesis's), and each
thesis preset re-tuned by the GA on the reduced plant (`NAME+ga`) with a budget of simulated time
(the learner's: its steps x the control period), on a tuning scenario (the learner's training one).
Columns: t1 and t2 RMSE (deg/s), overshoot (deg/s), rise time (s), charge delivered per crank turn
(uC, FES models only: current x pulse width x frequency summed over channels, over the turns the
crank made), the fraction of firing steps at saturation (u >= 1) and the peak knee joint moment (N m:
the muscles' largest |moment| about either knee, the run's peak_knee_moment_n_m; NaN for a run folder
written before fessim recorded it).

Runs are results folders under OUT/runs/<controller>/<variation>; a rerun reuses those that
finished for the same scenario hash, so a stopped benchmark resumes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from fessim.config.scenario import Scenario, ScenarioError, build_scenario
from fessim.core.documents import read_toml
from fessim.sim.loop import simulate
from fessim.stimulation.ding import DingModel
from fessim.stimulation.registry import MODELS
from fessim.store.results_folder import ResultsFolder

# The held-out variations of the issue (each on the base scenario) and the drives. The thesis's fatigue (eq 4.2,
# fatigue-tr30) scales the excitation, so it applies without an FES model; under a Ding model its own fatigue is
# the variation instead, its three rates doubled (ding-fatigue-x2; a paralysed rider's are 1.66 times).
VARIATIONS: dict[str, dict] = {
    "default": {},
    "noise": {"environment.noise.enabled": True},
    "bushing-3": {"environment.load.kind": "bushing", "environment.load.damping_n_m_s_rad": 3.0},
    "fatigue-tr30": {"environment.fatigue.enabled": True, "environment.fatigue.rest_time_constant_s": 30.0},
    "ding-fatigue-x2": {"subject.ding_fatigue_rate_factor": 2.0},
    "height-1.70": {"subject.height_m": 1.70},
    "height-1.90": {"subject.height_m": 1.90},
    "trike": {"equipment.resistance": "trike"},
    "excitation": {"stimulation.model": "excitation"},
    "ding2007": {"stimulation.model": "ding2007"},
    "hmed2018": {"stimulation.model": "hmed2018"},
}
COLUMNS = {"t1_rmse_deg_s": "t1 RMSE (deg/s)", "t2_rmse_deg_s": "t2 RMSE (deg/s)",
           "overshoot_deg_s": "overshoot (deg/s)", "rise_time_s": "rise time (s)",
           "charge_per_turn_uc": "charge per turn (uC)", "saturated_fraction": "saturated fraction",
           "peak_knee_moment_n_m": "peak knee moment (N m)"}


def charge_per_turn_uc(trace: pd.DataFrame, control_period_s: float) -> float:
    """Charge delivered per crank turn (uC): sum over channels and steps of I (mA) x pw (us) x f (Hz) x dt,
    over the turns the crank made; NaN without an FES model's columns or without a turn."""
    groups = [c.removeprefix("current_ma_") for c in trace.columns if c.startswith("current_ma_")]
    if not groups:
        return math.nan
    charge_uc = sum(float((trace[f"current_ma_{g}"] * trace[f"pulse_width_us_{g}"] * trace[f"frequency_hz_{g}"]).sum())
                    for g in groups) * control_period_s * 1e-3
    turns = float(trace["crank_velocity_rad_s"].sum()) * control_period_s / (2 * math.pi)
    return charge_uc / turns if turns > 0 else math.nan


def saturated_fraction(trace: pd.DataFrame) -> float:
    """Fraction of the firing steps (a group stimulated) at saturation (its level >= 1), over the groups."""
    columns = [c for c in trace.columns if c.startswith("stim_")]
    levels = trace[columns].to_numpy().ravel()
    fired = levels[levels > 0]
    return float(np.mean(fired >= 1.0)) if fired.size else 0.0


def row_metrics(folder: Path, metrics: dict, control_period_s: float) -> dict[str, float]:
    trace = pd.read_parquet(ResultsFolder(folder).trace_path)
    def number(key: str) -> float:  # metrics.json holds an undefined metric (NaN) as null
        value = metrics.get(key)
        return math.nan if value is None else float(value)

    return {"t1_rmse_deg_s": number("t1_rmse_deg_s"), "t2_rmse_deg_s": number("t2_rmse_deg_s"),
            "overshoot_deg_s": number("overshoot_deg_s"), "rise_time_s": number("rise_time_s"),
            "charge_per_turn_uc": charge_per_turn_uc(trace, control_period_s),
            "saturated_fraction": saturated_fraction(trace),
            "peak_knee_moment_n_m": number("peak_knee_moment_n_m")}


def run_once(scenario: Scenario, folder: Path) -> tuple[str, dict]:
    """The run's status and metrics: the folder's if it finished this very scenario, else simulated."""
    content, _ = ResultsFolder(folder).finished(scenario.digest())
    if content is not None:
        return content["status"], content["metrics"]
    run = simulate(scenario, out_dir=folder)
    return run.status, run.metrics


def controller_table(controller: str | dict) -> dict:
    """A [controller] table from a preset name or a table."""
    return {"name": controller} if isinstance(controller, str) else dict(controller)


def retune_on_reduced(preset: str, tuning_scenario: dict, budget_s: float, population: int, folder: Path,
                      workers: int = 1, seed: int = 0) -> tuple[dict, dict]:
    """The GA (the thesis's, balanced cost) re-tuning `preset` on the reduced plant within budget_s of
    simulated time: generations = budget / (population x duration). Returns its best [controller] table
    and a summary."""
    from fessim.execution.tuning_run import tune

    data = {key: value for key, value in tuning_scenario.items() if key not in ("gym", "learn")}
    duration_s = float(build_scenario(data).duration_s)
    generations = max(1, int(budget_s // (population * duration_s)))
    data = {**data, "controller": {"name": preset},
            "simulation": {**data.get("simulation", {}), "engine": "reduced"},
            "tuning": {"optimizer": "ga", "population": population, "generations": generations,
                       "fitness": "balanced", "seed": seed}}
    scenario = build_scenario(data)
    best_path = folder / "best.toml"
    if not best_path.exists():
        tune(scenario, folder, workers=workers)
    best = read_toml(best_path)
    summary = json.loads((folder / "best.json").read_text())
    summary.update(population=population, generations=generations,
                   simulated_s=population * generations * duration_s)
    return best["controller"], summary


def benchmark(controllers: dict[str, str | dict], variations: list[str], out: Path, engine: str = "opensim",
              base: dict | None = None, on_run: Callable[[str, str], None] = lambda c, v: None) -> pd.DataFrame:
    """Every controller on every variation on `engine`; the table (also out/benchmark.csv and .md, and
    out/benchmark.png)."""
    scenarios = variation_scenarios(controllers, variations, engine, base)  # all first: bad input before any run
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for (label, variation), scenario in scenarios.items():
        on_run(label, variation)
        folder = out / "runs" / label / variation
        status, metrics = run_once(scenario, folder)
        row = {"controller": label, "variation": variation, "status": status}
        if status == "completed":
            row.update(row_metrics(folder, metrics, scenario.simulation.control_period_s))
        rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(out / "benchmark.csv", index=False)
    (out / "benchmark.md").write_text(markdown(table))
    figure(table, out / "benchmark.png")
    return table


def variation_scenarios(controllers: dict[str, str | dict], variations: list[str], engine: str,
                        base: dict | None = None) -> dict[tuple[str, str], Scenario]:
    """Every (controller label, variation)'s scenario; ValueError for an unknown variation, ScenarioError (one
    line naming both) for one that does not apply, e.g. the thesis's fatigue under an FES model."""
    unknown = [v for v in variations if v not in VARIATIONS]
    if unknown:
        raise ValueError(f"unknown variation {unknown[0]!r}; known: {', '.join(VARIATIONS)}")
    scenarios = {}
    for label, controller in controllers.items():
        for variation in variations:
            try:
                scenarios[label, variation] = variation_scenario(controller, variation, engine, base)
            except ScenarioError as error:
                raise ScenarioError(f"{label} on variation {variation!r}: {error}") from None
    return scenarios


def variation_scenario(controller: str | dict, variation: str, engine: str, base: dict | None = None) -> Scenario:
    """The base scenario with the controller, the variation's overrides and the judging engine."""
    overrides = {**VARIATIONS[variation], "simulation.engine": engine}
    return build_scenario({**(base or {}), "controller": controller_table(controller)}, overrides)


def applicable_variations(base: dict | None = None) -> list[str]:
    """The variations that apply to the base scenario's drive (fatigue-tr30 without an FES model,
    ding-fatigue-x2 under a Ding model: ding2003, ding2007, hmed2018)."""
    usable = []
    for variation in VARIATIONS:
        try:
            scenario = variation_scenario("qhg-pi", variation, "opensim", base)
        except ScenarioError:
            continue
        if variation != "ding-fatigue-x2" or issubclass(MODELS[scenario.stimulation_model], DingModel):
            usable.append(variation)
    return usable


def markdown(table: pd.DataFrame) -> str:
    header = ["controller", "variation", *COLUMNS.values()]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    for row in table.to_dict("records"):
        cells = [row["controller"], row["variation"]]
        for key in COLUMNS:
            value = row.get(key, math.nan)
            if row["status"] != "completed":
                cells.append(row["status"] if key == "t1_rmse_deg_s" else "")
            elif value is None or (isinstance(value, float) and math.isnan(value)):
                cells.append("-")
            elif key == "saturated_fraction":
                cells.append(f"{100 * value:.1f} %")
            else:
                cells.append(f"{value:.3g}" if abs(value) < 10 else f"{value:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# The figure's panels: tracking, charge and the two safety columns (overshoot and rise time are in the table).
FIGURE_COLUMNS = ("t1_rmse_deg_s", "t2_rmse_deg_s", "charge_per_turn_uc", "saturated_fraction", "peak_knee_moment_n_m")


def figure(table: pd.DataFrame, path: Path) -> None:
    """One heatmap per FIGURE_COLUMNS column (controllers down, variations across), each cell its value; the
    colour runs from the column's best (light) to its worst (dark) over the table, lower being better everywhere."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = table[table.status == "completed"]
    variations = list(dict.fromkeys(table.variation))
    controllers = list(dict.fromkeys(table.controller))
    columns = [key for key in FIGURE_COLUMNS if key in done and done[key].notna().any()] or ["t1_rmse_deg_s"]
    across = min(3 if len(variations) <= 8 else 2, len(columns))
    down = math.ceil(len(columns) / across)
    width = 2.0 + 0.62 * len(variations)
    height = 1.3 + 0.24 * len(controllers)
    fig, axes = plt.subplots(down, across, figsize=(width * across, height * down), squeeze=False)
    for axis in axes.flat[len(columns):]:
        axis.set_axis_off()
    for axis, key in zip(axes.flat, columns):
        grid = done.pivot_table(index="controller", columns="variation", values=key, aggfunc="mean")
        grid = grid.reindex(index=controllers, columns=variations)
        values = grid.to_numpy(dtype=float) * (100.0 if key == "saturated_fraction" else 1.0)
        low, high = np.nanmin(values), np.nanmax(values)
        axis.imshow(values, cmap="Blues", aspect="auto", vmin=low, vmax=high)
        for (row, column), value in np.ndenumerate(values):
            if np.isfinite(value):  # white on the darker 40 % of the colour scale
                dark = high > low and (value - low) / (high - low) > 0.6
                axis.text(column, row, f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}", ha="center",
                          va="center", fontsize=6.5, color="white" if dark else "black")
        axis.set_xticks(range(len(variations)), variations, rotation=60, ha="right", fontsize=7)
        axis.set_yticks(range(len(controllers)), controllers, fontsize=7)
        axis.set_title(COLUMNS[key].replace("saturated fraction", "saturated (%)"), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
