"""`fessim tune` with objectives: NSGA-II or NSGA-III over the controller's tunable parameters,
each generation simulated in parallel on Dask, as the GA's (fessim.execution.tuning_run).

Before the first generation the reference points are simulated: the thesis preset (NAME@thesis),
the preset as shipped when it is this model's GA retune, and the scenario itself when its controller
values are neither. Their measures check every objective and constraint name up front (an unknown
one is bad input), their values are the first generation's first individuals (so the front holds
them or points that dominate them), and they are marked on the figure.

The tuning folder holds evaluations.parquet/csv (every individual: parameters, each measure, on_front,
status, reason, metrics, run folder), pareto.parquet/csv (the front's rows), markers.csv,
hypervolume.csv (per generation), pareto.png, hypervolume.png, pareto.json (the objectives,
constraints, engine and sizes), scenario.toml (the scenario tuned, for `fessim tune pick`) and
checkpoint.json (a stopped tuning resumes from it).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Callable

import pandas as pd

from fessim.analysis.objectives import MeasureError, measure, reads_energetics
from fessim.analysis.pareto_figure import plot_front, plot_hypervolume
from fessim.config.scenario import Scenario, ScenarioError
from fessim.controllers.aliases import THESIS_SUFFIX
from fessim.controllers.factory import is_custom, preset_for
from fessim.core.atomic import write_text_atomically
from fessim.execution.cluster import ClusterSpec
from fessim.execution.study import compute_runs, dask_client, final_status
from fessim.execution.tuning_run import initial_parameters, tuning_space, with_parameters, without_energetics
from fessim.store.results_folder import ResultsFolder
from fessim.store.study_folder import StudyFolder
from fessim.tuning.nsga import NSGA
from fessim.tuning.objectives import Constraint, Objective, parse_constraint, parse_objectives
from fessim.tuning.pareto_driver import ParetoEvaluation, ParetoResult, run_pareto


def objectives_of(scenario: Scenario) -> tuple[list[Objective], list[Constraint]]:
    """The scenario's [tuning] objectives and constraints, parsed."""
    tuning = scenario.tuning
    return parse_objectives(list(tuning.objectives)), [parse_constraint(c) for c in tuning.constraints]


def measure_names(objectives: list[Objective], constraints: list[Constraint]) -> list[str]:
    """Every measure the tuning reads, in order, once."""
    return list(dict.fromkeys([o.name for o in objectives] + [c.name for c in constraints]))


def evaluated_scenario(scenario: Scenario, names: list[str]) -> Scenario:
    """The scenario the individuals run: without the metabolic probes unless a measure may read them."""
    return scenario if any(reads_energetics(n) for n in names) else without_energetics(scenario)


def _with_controller(scenario: Scenario, name: str) -> Scenario:
    data = scenario.model_dump(mode="json", exclude_none=True)
    data.pop("tuning", None)
    data["controller"] = {"name": name}
    return Scenario.model_validate(data)


def reference_points(scenario: Scenario) -> dict[str, Scenario]:
    """{label: scenario} of the points marked on the front: 'thesis preset (NAME@thesis)', 'GA retune
    (NAME)' when the preset was re-tuned on this model, and 'scenario' when its controller is neither."""
    name = scenario.controller.name
    if is_custom(name):
        return {"scenario": scenario}
    base = name.removesuffix(THESIS_SUFFIX)
    thesis_name = base + THESIS_SUFFIX
    try:
        thesis = preset_for(thesis_name)
    except ValueError:
        return {"scenario": scenario}
    points = {f"thesis preset ({thesis_name})": _with_controller(scenario, thesis_name)}
    if preset_for(base) != thesis:
        points[f"GA retune ({base})"] = _with_controller(scenario, base)
    own = scenario.controller.resolved()
    if all(own != s.controller.resolved() for s in points.values()):
        points["scenario"] = scenario
    return points


def measured_run(folder: Path, names: list[str]) -> ParetoEvaluation:
    """The measures of a finished run folder (values None, with the reason, when it failed)."""
    results = ResultsFolder(folder)
    content, why_not = results.read_metrics()
    if not isinstance(content, dict):
        return ParetoEvaluation(None, reason=f"no result: {why_not}", run_folder=str(folder))
    metrics = {k: v for k, v in (content.get("metrics") or {}).items() if v is not None}
    if content.get("status") != "completed":
        return ParetoEvaluation(None, reason=content.get("reason") or "failed", metrics=metrics, run_folder=str(folder))
    trace = results.trace()
    values = {}
    for name in names:
        try:
            values[name] = measure(name, trace, metrics)
        except MeasureError as error:
            return ParetoEvaluation(None, reason=str(error), metrics=metrics, run_folder=str(folder))
        if not math.isfinite(values[name]):
            return ParetoEvaluation(None, reason=f"{name} is not finite", metrics=metrics, run_folder=str(folder))
    return ParetoEvaluation(values, metrics=metrics, run_folder=str(folder))


def check_names(folder: Path, names: list[str]) -> None:
    """ScenarioError naming the first objective or constraint a completed run cannot measure."""
    results = ResultsFolder(folder)
    metrics = {k: v for k, v in (results.read_metrics()[0].get("metrics") or {}).items() if v is not None}
    trace = results.trace()
    for name in names:
        try:
            measure(name, trace, metrics)
        except ValueError as error:  # MeasureError, or a user's function that does not load
            raise ScenarioError(f"tuning objectives and constraints: {error}") from None


def tune_pareto(scenario: Scenario, tuning_dir: Path, scheduler: str | None = None, workers: int | None = None,
                on_evaluation: Callable[[int, int], None] = lambda done, total: None,
                on_generation: Callable[[int, float], None] = lambda generation, hypervolume: None,
                cluster: str | None = None, spec: ClusterSpec | None = None) -> ParetoResult:
    """Run the multi-objective tuning the scenario's [tuning] table describes; write the tuning folder.

    on_evaluation(done, total) as individuals finish; on_generation(generation, hypervolume) after each."""
    tuning = scenario.tuning
    objectives, constraints = objectives_of(scenario)
    names = measure_names(objectives, constraints)
    space = tuning_space(scenario, tuning)
    tuning_dir = Path(tuning_dir)
    study = StudyFolder(tuning_dir)
    study.create()
    scenario.write_toml(tuning_dir / "scenario.toml")
    evaluated = evaluated_scenario(scenario, names)
    shared_disk = (spec or ClusterSpec()).shared_disk
    total = tuning.population * tuning.generations
    done = 0

    def evaluate(population: list[dict[str, float]]) -> list[ParetoEvaluation]:
        nonlocal done
        scenarios = [with_parameters(evaluated, params) for params in population]
        folders = [study.run_of(s).path for s in scenarios]
        unique = dict(zip(folders, scenarios))  # identical individuals are simulated once
        done += len(scenarios) - len(unique) + sum(final_status(f) is not None for f in unique)
        measured: dict[Path, ParetoEvaluation] = {}

        def finished(folder: Path) -> None:  # measured as it lands, while the workers run the others
            nonlocal done
            done += 1
            measured[folder] = measured_run(folder, names)
            on_evaluation(done, total)

        compute_runs(client, [(s, f) for f, s in unique.items()], finished, shared_disk, replay=False)
        on_evaluation(done, total)
        return [measured[folder] if folder in measured else measured_run(folder, names) for folder in folders]

    with dask_client(scheduler, workers, cluster, spec) as client:
        points = reference_points(evaluated)
        point_folders = [study.run_of(s).path for s in points.values()]
        compute_runs(client, list(zip(points.values(), point_folders)), lambda folder: None, shared_disk)
        marked = [measured_run(folder, names) for folder in point_folders]
        completed = [f for f in point_folders if final_status(f) == "completed"]
        if completed:
            check_names(completed[0], names)
        seeds = [initial_parameters(s, space) for s in points.values()][:tuning.population]
        optimizer = NSGA(space, tuning.optimizer, len(objectives), len(constraints), tuning.population, tuning.seed,
                         initial_params=seeds)
        result = run_pareto(optimizer, objectives, constraints, evaluate, tuning.generations,
                            tuning_dir / "checkpoint.json", on_generation)
    markers = pd.DataFrame([{"label": label, **(e.values or {name: math.nan for name in names}),
                             "status": "ok" if e.values is not None else "failed", "reason": e.reason,
                             "run_folder": e.run_folder} for label, e in zip(points, marked)])
    write_outputs(tuning_dir, scenario, objectives, constraints, result, markers)
    return result


def write_outputs(tuning_dir: Path, scenario: Scenario, objectives: list[Objective], constraints: list[Constraint],
                  result: ParetoResult, markers: pd.DataFrame) -> None:
    """The tables, figures and pareto.json of a finished multi-objective tuning."""
    for name, table in (("evaluations", result.evaluations), ("pareto", result.front)):
        table.to_parquet(tuning_dir / f"{name}.parquet")
        table.to_csv(tuning_dir / f"{name}.csv", index=False)
    markers.to_csv(tuning_dir / "markers.csv", index=False)
    result.history.to_csv(tuning_dir / "hypervolume.csv", index=False)
    names = [o.name for o in objectives]
    tuning = scenario.tuning
    plot_front(result.evaluations, result.front, names, tuning_dir / "pareto.png",
               markers[markers.status == "ok"],
               title=f"{scenario.controller.name}: {tuning.optimizer} {tuning.population} x {tuning.generations}, "
                     f"{len(result.front)} on the front ({scenario.simulation.engine} engine)")
    plot_hypervolume(result.history, tuning_dir / "hypervolume.png")
    summary = {"objectives": [o.label for o in objectives], "constraints": [c.label for c in constraints],
               "parameters": list(tuning_space(scenario, tuning).names), "engine": scenario.simulation.engine,
               "optimizer": tuning.optimizer, "population": tuning.population, "generations": tuning.generations,
               "evaluations": len(result.evaluations), "front_size": len(result.front),
               "hypervolume": result.history.hypervolume.tolist()}
    write_text_atomically(tuning_dir / "pareto.json", json.dumps(summary, indent=2) + "\n")
