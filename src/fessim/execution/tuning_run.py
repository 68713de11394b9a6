"""`fessim tune`: tune a scenario's controller with the thesis's GA or CMA-ES, in parallel on Dask.

The tunable parameters are those the controller declares: its law's TUNABLE bounds and its FSC's:
under the crank-angle FSC the start and end of every window (0-360 deg; an arc may wrap) and the
opposing gain when the preset brakes with it; a law-and-FSC preset's FSC class's own TUNABLE
(e.g. an exercise plugin's). A generation is simulated in parallel; each individual is a normal run folder
(tuning_dir/runs/<hash>), so an individual seen before (the GA's elite) is never simulated twice.

The tuning folder holds evaluations.parquet/csv (every individual: parameters, cost, status,
reason, metrics, run folder), best.toml (the best scenario, accepted unchanged by `fessim run`
and `fessim study`), convergence.png (best and mean cost per generation) and checkpoint.json
(written after every generation: a stopped tuning resumes from it).
"""

from __future__ import annotations

import inspect
import json
from pathlib import Path
from typing import Callable

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from fessim.analysis.fitness import fitness_function, reads_energetics
from fessim.config.scenario import Scenario, ScenarioError, TuningSpec
from fessim.config.tunable import declared_bounds, tuned_space
from fessim.controllers.factory import preset_for
from fessim.controllers.law_and_fsc import LawAndFSC
from fessim.core.atomic import write_text_atomically
from fessim.core.user_code import checked_number, first_call
from fessim.execution.cluster import ClusterSpec
from fessim.execution.study import compute_runs, dask_client, final_status
from fessim.store.results_folder import ResultsFolder
from fessim.store.study_folder import StudyFolder
from fessim.tuning.cmaes import CMAES
from fessim.tuning.driver import Evaluation, run_tuning
from fessim.tuning.ga import GeneticAlgorithm
from fessim.tuning.space import ParameterSpace, parse_window_bound


OPTIMIZERS = {"ga": GeneticAlgorithm, "cmaes": CMAES}  # [tuning] optimizer: its single-objective class


def declared_space(scenario: Scenario) -> ParameterSpace:
    """Every tunable parameter of the scenario's controller, with the declared bounds
    (fessim.config.tunable.declared_bounds)."""
    return ParameterSpace(declared_bounds(scenario.controller.resolved()))


def tuning_space(scenario: Scenario, tuning: TuningSpec) -> ParameterSpace:
    """The declared space, cut to tuning.parameters and with tuning.bounds applied; ScenarioError (one line)
    when a name is not tunable (the scenario's own validation checks its [tuning] table the same way)."""
    try:
        return tuned_space(scenario.controller.resolved(), tuning.parameters, tuning.bounds)
    except ValueError as error:
        raise ScenarioError(f"scenario field {str(error).partition(':')[0]!r}:"
                            f"{str(error).partition(':')[2]}") from None


def initial_parameters(scenario: Scenario, space: ParameterSpace) -> dict[str, float]:
    """The scenario's own values of the tuned parameters (window ends taken modulo 360)."""
    spec = scenario.controller.resolved()
    values = {}
    for name in space.names:
        window = parse_window_bound(name)
        if window:
            values[name] = spec.windows_deg[window[0]][window[1]] % 360.0
        elif name == "opposing_gain":
            values[name] = spec.opposing_gain
        elif name in spec.parameters:
            values[name] = float(spec.parameters[name])
        else:
            values[name] = _default(preset_for(spec.name), name)
    return values


def _default(preset, name: str) -> float:
    """A tuned parameter's value where the scenario leaves it: the preset's FSC value, else the
    constructor's default of the law or FSC that takes it."""
    if isinstance(preset, LawAndFSC) and name in getattr(preset.fsc, "TUNABLE", {}):
        if name in preset.fsc_parameters:
            return float(preset.fsc_parameters[name])
        return float(inspect.signature(preset.fsc).parameters[name].default)
    return float(inspect.signature(preset.law).parameters[name].default)


def with_parameters(scenario: Scenario, params: dict[str, float]) -> Scenario:
    """The scenario with tuned values written into its controller, tuning section dropped."""
    spec = scenario.controller.resolved()
    parameters = dict(spec.parameters)
    windows = {g: list(w) for g, w in (spec.windows_deg or {}).items()}
    opposing_gain = spec.opposing_gain
    for name, value in params.items():
        window = parse_window_bound(name)
        if window:
            windows[window[0]][window[1]] = round(float(value), 6)
        elif name == "opposing_gain":
            opposing_gain = float(value)
        else:
            parameters[name] = float(value)
    data = scenario.model_dump(mode="json", exclude_none=True)
    data.pop("tuning", None)
    data["controller"] = {**spec.model_dump(mode="json", exclude_none=True), "parameters": parameters}
    if spec.windows_deg is not None:  # the crank-angle FSC's (a law-and-FSC preset has none)
        data["controller"].update(windows_deg=windows, opposing_gain=opposing_gain)
    return Scenario.model_validate(data)


def without_energetics(scenario: Scenario) -> Scenario:
    """The scenario simulated without the metabolic probes (about 10 % less CPU a run): for a
    fitness that reads no energetics. best.toml keeps the scenario's own setting."""
    return scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"energetics": False})})


def tune(scenario: Scenario, tuning_dir: Path, scheduler: str | None = None, workers: int | None = None,
         on_evaluation: Callable[[int, int], None] = lambda done, total: None,
         cluster: str | None = None, spec: ClusterSpec | None = None):
    """Run the tuning the scenario's [tuning] section describes; write the tuning folder.

    scheduler / workers / cluster / spec: where the individuals run (fessim.execution.study.dask_client)."""
    tuning = scenario.tuning or TuningSpec()
    space = tuning_space(scenario, tuning)
    cost = fitness_function(tuning.fitness, stimulation_weight=tuning.stimulation_weight, **tuning.fitness_options)

    def cost_of(trace: pd.DataFrame, folder: Path | None = None) -> float:
        """The cost, a finite number, or a ValueError naming the fitness function (the tuning stops)."""
        return checked_number(cost(trace), tuning.fitness, "fitness function",
                              f"the trace of {folder}" if folder else "a trace")
    optimizer = OPTIMIZERS[tuning.optimizer](space, seed=tuning.seed, population_size=tuning.population,
                                             initial_params=initial_parameters(scenario, space))
    tuning_dir = Path(tuning_dir)
    StudyFolder(tuning_dir).create()
    total = tuning.population * tuning.generations
    done = 0

    evaluated = scenario if reads_energetics(tuning.fitness) else without_energetics(scenario)

    def evaluate(population: list[dict[str, float]]) -> list[Evaluation]:
        nonlocal done
        scenarios = [with_parameters(evaluated, params) for params in population]
        folders = [StudyFolder(tuning_dir).run_of(s).path for s in scenarios]
        measured: dict[Path, Evaluation] = {}

        def finished(folder: Path) -> None:  # its cost read as it lands, while the workers run the others
            nonlocal done
            done += 1
            measured[folder] = _evaluation(folder, cost_of)
            on_evaluation(done, total)

        unique = dict(zip(folders, scenarios))  # identical individuals are simulated once
        done += len(population) - len(unique) + sum(final_status(f) is not None for f in unique)
        compute_runs(client, [(s, f) for f, s in unique.items()], finished, (spec or ClusterSpec()).shared_disk,
                     replay=False)  # an individual is read for its cost: no figure, no states.sto
        on_evaluation(done, total)
        return [measured[folder] if folder in measured else _evaluation(folder, cost_of) for folder in folders]

    if ":" in tuning.fitness:  # a user's cost: its first call on a sample trace, before any work
        _check_cost_on_sample(cost, evaluated, tuning.fitness)
    with dask_client(scheduler, workers, cluster, spec) as client:
        result = run_tuning(optimizer, evaluate, tuning.generations, tuning_dir / "checkpoint.json")
        refereed = (_referee(client, tuning_dir, evaluated, result, cost_of, (spec or ClusterSpec()).shared_disk)
                    if scenario.simulation.engine != "opensim" else None)
    _write_outputs(tuning_dir, scenario, result, refereed)
    return result


REFEREED_INDIVIDUALS = 3  # the best individuals of a tuning on a fast engine re-run on OpenSim


def _referee(client, tuning_dir: Path, evaluated: Scenario, result, cost_of, shared_disk: bool) -> pd.DataFrame:
    """The best REFEREED_INDIVIDUALS distinct individuals run again on OpenSim, the referee: their
    parameters, the tuning engine's cost and OpenSim's (written as referee.csv)."""
    ok = result.evaluations[result.evaluations.status == "ok"].sort_values("cost")
    names = list(result.best_params)
    best = ok.drop_duplicates(subset=names).head(REFEREED_INDIVIDUALS)
    on_opensim = evaluated.model_copy(update={"simulation": evaluated.simulation.model_copy(update={"engine": "opensim"})})
    rows = [{name: float(row[name]) for name in names} for _, row in best.iterrows()]
    scenarios = [with_parameters(on_opensim, params) for params in rows]
    folders = [StudyFolder(tuning_dir).run_of(s).path for s in scenarios]
    compute_runs(client, list(zip(scenarios, folders)), lambda folder: None, shared_disk)
    table = pd.DataFrame([{**params, f"cost_{evaluated.simulation.engine}": float(cost),
                           "cost_opensim": _evaluation(folder, cost_of).cost, "opensim_run_folder": str(folder)}
                          for params, cost, folder in zip(rows, best.cost, folders)])
    table.to_csv(tuning_dir / "referee.csv", index=False)
    return table


SAMPLE_CONTROL_PERIODS = 3  # the sample trace a user's cost is first called on: this many control periods


def _check_cost_on_sample(cost_of, scenario: Scenario, name: str) -> None:
    """ScenarioError naming tuning.fitness unless the user's cost returns a finite number on a sample: the
    trace of the scenario's first SAMPLE_CONTROL_PERIODS control periods (simulated here, in memory)."""
    from fessim.sim.loop import simulate

    period_s = scenario.simulation.control_period_s
    sample = scenario.model_copy(update={"duration_s": SAMPLE_CONTROL_PERIODS * period_s})
    run = simulate(sample)
    try:
        first_call(cost_of, name, "fitness function", run.trace, f"a sample trace ({len(run.trace)} rows)")
    except ValueError as error:
        raise ScenarioError(f"scenario field 'tuning.fitness': {error}") from None


def _evaluation(folder: Path, cost_of) -> Evaluation:
    results = ResultsFolder(folder)
    content, why_not = results.read_metrics()
    if not isinstance(content, dict):  # e.g. three workers died running it
        return Evaluation(None, reason=f"no result: {why_not}", run_folder=str(folder))
    metrics = {k: v for k, v in (content.get("metrics") or {}).items() if v is not None}
    if content.get("status") != "completed":
        return Evaluation(None, reason=content.get("reason") or "failed", metrics=metrics, run_folder=str(folder))
    return Evaluation(cost_of(results.trace(), folder), metrics=metrics,
                      run_folder=str(folder))


def _write_outputs(tuning_dir: Path, scenario: Scenario, result, refereed: pd.DataFrame | None = None) -> None:
    evaluations = result.evaluations
    evaluations.to_parquet(tuning_dir / "evaluations.parquet")
    evaluations.to_csv(tuning_dir / "evaluations.csv", index=False)
    with_parameters(scenario, result.best_params).write_toml(tuning_dir / "best.toml")
    history = result.history
    figure = Figure(figsize=(7, 4))
    axis = figure.subplots()
    axis.plot(history.generation, history.best_cost, "o-", label="best")  # numbered as in evaluations.csv
    axis.plot(history.generation, history.mean_cost, "s--", label="mean")
    axis.xaxis.set_major_locator(MaxNLocator(integer=True))
    axis.set_xlabel("generation")
    fitness = (scenario.tuning or TuningSpec()).fitness
    axis.set_ylabel(f"cost ({Path(fitness).name if ':' in fitness else fitness}, lower is better)")  # no long path
    axis.legend()
    figure.tight_layout()
    figure.savefig(tuning_dir / "convergence.png", dpi=110)
    summary = {"best_cost": result.best_cost, "best_parameters": result.best_params,
               "evaluations": len(evaluations), "engine": scenario.simulation.engine}
    if refereed is not None and len(refereed):
        summary["best_cost_opensim"] = refereed.cost_opensim.iloc[0]
    write_text_atomically(tuning_dir / "best.json", json.dumps(summary, indent=2) + "\n")
