"""`fessim tune pick TUNING_DIR --knee | --weights W1,W2,...`: one individual of a tuning's front as a
scenario, and, when the tuning ran on a fast engine, the same scenario run on OpenSim (the referee)
with its objectives beside the tuning engine's."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from fessim.config.scenario import ScenarioError, load_scenario
from fessim.execution.pareto_run import measured_run
from fessim.execution.study import final_status
from fessim.execution.tuning_run import with_parameters
from fessim.sim.loop import simulate
from fessim.store.study_folder import StudyFolder
from fessim.tuning.objectives import parse_objective
from fessim.tuning.pick import knee_index, weighted_index


@dataclass(frozen=True)
class Picked:
    """The chosen individual: its generation and index, parameters, objective values (their units)
    on the tuning's engine and, when verified, on OpenSim; where its scenario and OpenSim run are."""

    generation: int
    individual: int
    params: dict[str, float]
    values: dict[str, float]
    engine: str
    scenario_path: Path
    opensim: dict[str, float] | None = None
    opensim_folder: Path | None = None


def pick(tuning_dir: Path, weights: list[float] | None, out: Path | None = None, verify: bool = True) -> Picked:
    """Write the knee (weights None) or the best weighted point of the front as a scenario (default
    TUNING_DIR/picked.toml); ScenarioError when the folder holds no finished multi-objective tuning,
    ValueError for bad weights; RuntimeError when the OpenSim run fails."""
    tuning_dir = Path(tuning_dir)
    try:
        summary = json.loads((tuning_dir / "pareto.json").read_text(encoding="utf-8"))
        front = pd.read_parquet(tuning_dir / "pareto.parquet")
    except (OSError, ValueError) as error:
        raise ScenarioError(f"{tuning_dir}: no finished multi-objective tuning ({type(error).__name__}: "
                            f"{str(error).splitlines()[0] if str(error) else 'unreadable'})") from None
    if front.empty:
        raise ScenarioError(f"{tuning_dir}: the front is empty (no feasible individual)")
    objectives = [parse_objective(label) for label in summary["objectives"]]
    minimised = np.array([[o.minimised(float(row[o.name])) for o in objectives] for _, row in front.iterrows()])
    index = knee_index(minimised) if weights is None else weighted_index(minimised, weights)
    row = front.iloc[index]
    params = {name: float(row[name]) for name in summary["parameters"]}
    scenario = load_scenario(tuning_dir / "scenario.toml")
    chosen = with_parameters(scenario, params)
    path = Path(out) if out else tuning_dir / "picked.toml"
    chosen.write_toml(path)
    names = list(dict.fromkeys([o.name for o in objectives]))
    values = {name: float(row[name]) for name in names}
    picked = Picked(int(row.generation), int(row.individual), params, values, scenario.simulation.engine, path)
    if not verify or scenario.simulation.engine == "opensim":
        return picked
    on_opensim = chosen.model_copy(update={"simulation": chosen.simulation.model_copy(update={"engine": "opensim"})})
    folder = StudyFolder(tuning_dir).run_of(on_opensim).path
    if final_status(folder) is None:
        simulate(on_opensim, out_dir=folder)
    measured = measured_run(folder, names)
    if measured.values is None:
        raise RuntimeError(f"the pick's OpenSim run in {folder} failed: {measured.reason}")
    return Picked(picked.generation, picked.individual, params, values, picked.engine, path,
                  dict(measured.values), folder)
