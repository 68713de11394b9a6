"""The `fessim` command: run a scenario or a study, list the controllers, write an exercise model.

Exit codes: 0 done, 1 the simulation failed, 2 bad input, 130 stopped with Ctrl-C.
"""

from __future__ import annotations

import sys
import time
import tomllib
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from fessim.cli.inputs import bad_input, dask_options, readable_path, short_line, writable_file
from fessim.cli.records import print_records
from fessim.cli.stimulation import stimulation_app
from fessim.config.integrators import FIDELITY
from fessim.core.documents import ScenarioError, read_toml
from fessim.core.stopping import stop_signals_deferred, stop_signals_interrupt
from fessim.stimulation.registry import MODELS

if TYPE_CHECKING:
    from fessim.config.scenario import Scenario
    from fessim.execution.cluster import ClusterSpec
    from fessim.exercises import Exercise

# The commands import what they use when they run, so `fessim --help` and a command's --help load neither
# OpenSim, pandas, matplotlib, scipy nor Dask (tests/test_cli_startup.py).

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Design, tune and test FES cycling and rowing controllers on OpenSim models. "
                       "--debug anywhere shows the traceback of an unexpected error.")
app.add_typer(stimulation_app, name="stimulation", help="Stimulator channels and muscle response models.")
console = Console()

EXIT_FAILED, EXIT_BAD_INPUT = 1, 2  # a stop's exit code comes from fessim.core.stopping
# Options of the commands that run on Dask.
SchedulerAddress = Annotated[Optional[str], typer.Option(help="Address of a running Dask scheduler.")]
LocalWorkers = Annotated[Optional[int], typer.Option(
    help="Local Dask workers, 1 to 4 per core \\[default: one per core].")]
SchedulerTimeout = Annotated[Optional[float], typer.Option(
    help="Seconds to wait for --scheduler to answer (more than 0, at most 3600) \\[default: 10].")]
ClusterKind = Annotated[Optional[str], typer.Option(
    "--cluster", help="local, or batch jobs from the file's \\[cluster] table: slurm, pbs, sge or lsf.")]
Animations = Annotated[bool, typer.Option(
    "--animations", help="A short animation (GIF) of each run beside its figure: its last 3 s.")]
Engine = Annotated[Optional[str], typer.Option(
    help="opensim (the referee) or reduced (the exact 1-DOF plant, cycling) \\[default: the file's, else opensim].")]


def _set_engine(study: dict, engine: str) -> None:
    """A study document's base scenario on `engine` (validated with each run's scenario)."""
    base = study.setdefault("base", {})
    if isinstance(base, dict):
        base["simulation"] = {**(base.get("simulation") or {}), "engine": engine}


def _bad_input(message: str) -> typer.Exit:
    return bad_input(message)  # one line, a quoted value cut to about 200 characters (fessim.cli.inputs)


def _writable(folder: Path, option: str = "--out") -> Path:
    """The folder, checked writable before anything is built; exit 2 naming the option otherwise."""
    from fessim.store.results_folder import folder_problem

    problem = folder_problem(folder)
    if problem:
        raise _bad_input(f"{option}: {problem}")
    return folder


def _scenario_data(path: Path) -> dict:
    """A scenario file's data, its 'file.py:Class' exercise found beside the file if not from here."""
    from fessim.config.scenario import with_user_code_near

    return with_user_code_near(read_toml(path), path.parent)


def _scenario_from(target: str, overrides: dict) -> Scenario:
    """An exercise name gives its default scenario; anything else is read as a TOML file."""
    from fessim.config.scenario import build_scenario
    from fessim.execution.cluster import split_cluster
    from fessim.exercises import exercise_names

    if target in exercise_names():
        return build_scenario({"exercise": target}, overrides)
    if not target.endswith(".toml") and not Path(target).exists():
        raise ScenarioError(f"unknown exercise {target!r}; use one of {', '.join(exercise_names())} "
                            "or a scenario .toml file")
    return build_scenario(split_cluster(_scenario_data(Path(target)))[0], overrides,  # [cluster]: for study, tune
                          base_dir=Path(target).parent)


@app.command()
def run(
    target: str = typer.Argument(..., help="An exercise ('cycling', 'rowing', an installed one) or a scenario TOML file."),
    controller: Optional[str] = typer.Option(
        None, help="Preset name (see `fessim controllers`) or module:Class / file.py:Class."),
    duration: Optional[float] = typer.Option(None, help="Simulated duration (s)."),
    reference: Optional[str] = typer.Option(None, help="Reference input: step or ramp."),
    accuracy: Optional[float] = typer.Option(None, help="Integrator accuracy."),
    rigid_tendons: Optional[bool] = typer.Option(None, "--rigid-tendons/--elastic-tendons",
                                                 help="Tendon model of the muscles."),
    seed: Optional[int] = typer.Option(None, help="Seed of every random draw."),
    noise: Optional[bool] = typer.Option(None, "--noise/--no-noise", help="Sensor noise on the feedback."),
    noise_velocity: Optional[float] = typer.Option(None, help="Noise amplitude on velocities (deg/s)."),
    load: Optional[str] = typer.Option(None, help="Crank load: none, viscous, bushing or constant."),
    load_damping: Optional[float] = typer.Option(None, help="Viscous/bushing damping (N m/(rad/s))."),
    load_torque: Optional[float] = typer.Option(None, help="Constant load torque (N m)."),
    fatigue: Optional[bool] = typer.Option(None, "--fatigue/--no-fatigue", help="Muscle fatigue (eq 4.2)."),
    fatigue_tf: Optional[float] = typer.Option(None, help="Fatigue time constant T_f (s)."),
    fatigue_tr: Optional[float] = typer.Option(None, help="Rest time constant T_r (s)."),
    height: Optional[float] = typer.Option(None, help="Subject height (m), scaled from 1.80 m."),
    mass: Optional[float] = typer.Option(None, help="Subject mass (kg) \\[default: the base BMI]."),
    stimulation: Optional[str] = typer.Option(
        None, help=f"Muscle response to stimulation: {', '.join(MODELS)} \\[default: excitation]."),
    fidelity: Optional[str] = typer.Option(
        None, help="The integrator: default (Runge-Kutta 3) or thesis (Runge-Kutta-Merson, as the thesis ran OpenSim)."),
    engine: Engine = None,
    out: Optional[Path] = typer.Option(None, help="Results folder \\[default: runs/<exercise>-<hash>]."),
    csv: bool = typer.Option(False, "--csv", help="Also write the trace as CSV."),
    force: bool = typer.Option(False, "--force", help="Recompute even if the folder holds this run."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
    animation: bool = typer.Option(False, "--animate", help="Also write animation.gif beside figure.png."),
) -> None:
    """Simulate one scenario and write its results folder. Flags override the file's values."""
    from fessim.exercises import exercise_for
    from fessim.exercises.subjects import SubjectError
    from fessim.sim.loop import simulate

    overrides = {"controller.name": controller, "duration_s": duration, "reference.kind": reference,
                 "simulation.accuracy": accuracy, "simulation.rigid_tendons": rigid_tendons,
                 "seed": seed, "environment.noise.enabled": noise,
                 "environment.noise.velocity_amplitude_deg_s": noise_velocity,
                 "environment.load.kind": load, "environment.load.damping_n_m_s_rad": load_damping,
                 "environment.load.torque_n_m": load_torque, "environment.fatigue.enabled": fatigue,
                 "environment.fatigue.fatigue_time_constant_s": fatigue_tf,
                 "environment.fatigue.rest_time_constant_s": fatigue_tr,
                 "subject.height_m": height, "subject.mass_kg": mass, "stimulation.model": stimulation,
                 "simulation.engine": engine}
    try:
        if fidelity is not None:
            if fidelity not in FIDELITY:
                raise ScenarioError(f"--fidelity: {fidelity!r} is not one of {', '.join(FIDELITY)}")
            overrides["simulation.integrator"] = FIDELITY[fidelity]
        scenario = _scenario_from(target, overrides)
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    folder = _writable(out or Path("runs") / f"{scenario.exercise_name}-{scenario.digest()[:12]}")
    previous = _completed_metrics(folder, scenario)
    if previous is not None and not force:
        console.print(f"already computed in {folder} (use --force to recompute)")
        _print_metrics(previous, exercise_for(scenario.exercise))
        if animation:
            _animate_run(folder)
        return
    with Progress(TextColumn("[bold]simulating"), BarColumn(),
                  TextColumn("{task.completed:.2f} / {task.total:.2f} s simulated"),
                  TimeElapsedColumn(), console=console, disable=not progress) as bar:
        task = bar.add_task("run", total=scenario.duration_s)
        with stop_signals_interrupt() as signals:  # SIGTERM, SIGHUP: as Ctrl-C
            try:
                result = simulate(scenario, out_dir=folder, csv=csv,
                                  on_step=lambda t_s: bar.update(task, completed=t_s))
            except SubjectError as error:
                raise _bad_input(f"scenario field '{error.field}': {error}") from None
            except KeyboardInterrupt:  # a stop while the model was built, or a second one as the results were written
                typer.echo("interrupted before the first step or while writing the results", err=True)
                raise typer.Exit(signals.exit_code) from None
    _print_metrics(result.metrics, exercise_for(scenario.exercise))
    console.print(f"stimulation model: {scenario.stimulation_model}, engine: {scenario.simulation.engine}")
    console.print(f"results in {folder} ({result.wall_time_s:.1f} s wall time)")
    if animation and len(result.summary):
        _animate_run(folder)
    if result.status == "failed":
        typer.echo(f"simulation failed: {result.reason} (OpenSim's log: {folder / 'opensim.log'})", err=True)
        raise typer.Exit(EXIT_FAILED)
    if result.status == "interrupted":
        typer.echo(f"interrupted: {result.reason}; the trace so far is kept", err=True)
        raise typer.Exit(signals.exit_code)


def _animate_run(run_dir: Path, out: Path | None = None, **window) -> None:
    """Write a run's animation and say where, or exit 2 with AnimationError's line."""
    from fessim.reporting.animation import AnimationError, animate

    started = time.perf_counter()
    try:
        written = animate(run_dir, out, **window)
    except AnimationError as error:
        raise _bad_input(str(error)) from None
    console.print(f"animation in {written.path}: {written.frames} frames at {written.fps:g} fps of "
                  f"{written.start_s:g}-{written.end_s:g} s ({time.perf_counter() - started:.1f} s)")


@app.command("animate")
def animate_command(
    run_dir: Path = typer.Argument(..., help="A results folder (with states.sto and model.osim)."),
    out: Optional[Path] = typer.Option(
        None, help="ride.gif or ride.mp4 (MP4: fessim\\[video]) \\[default: RUN_DIR/animation.gif]."),
    fps: float = typer.Option(25.0, help="Frames per second of the file."),
    speed: float = typer.Option(1.0, help="Simulated seconds per second of playback."),
    start: Optional[float] = typer.Option(None, "--from", help="First instant shown (s) \\[default: the run's start]."),
    end: Optional[float] = typer.Option(None, "--to", help="Last instant shown (s) \\[default: the run's end]."),
) -> None:
    """Replay a run through its OpenSim model and draw it: bodies, machine, muscles, velocity, FSC state."""
    try:
        for path, what in ((run_dir, "RUN_DIR"), (out, "--out")):
            if path is not None:
                readable_path(path, what)
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    if out is not None and out.is_dir():
        raise _bad_input(f"--out: {out} is a folder; give the .gif or .mp4 file to write")
    if out is not None:
        _writable(out.parent)
    _animate_run(run_dir, out, fps=fps, speed=speed, start_s=start, end_s=end)


@app.command()
def model(
    exercise: str = typer.Argument(..., help="'cycling', 'rowing', an installed exercise or file.py:Class."),
    out: Path = typer.Option(..., help="The .osim file to write."),
    rigid_tendons: bool = typer.Option(False, "--rigid-tendons/--elastic-tendons", help="Tendon model of the muscles."),
) -> None:
    """Write the exercise model, as the simulation builds it, to an .osim file."""
    from fessim.config.scenario import build_scenario
    from fessim.exercises import exercise_for
    from fessim.sim.opensim_log import quiet_opensim

    quiet_opensim()  # OpenSim's errors only, and no ./opensim.log, as in a run
    try:
        scenario = build_scenario({"exercise": exercise, "simulation": {"rigid_tendons": rigid_tendons}})
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    try:
        out = writable_file(out, "--out", (".osim",), f"{scenario.exercise_name}.osim")
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    with stop_signals_deferred():  # a Ctrl-C acts once the model is whole (one cut half-way crashes as it is freed)
        built = exercise_for(exercise).build_model(scenario)
    out.parent.mkdir(parents=True, exist_ok=True)
    built.printToXML(str(out))
    console.print(f"wrote {out}")


@app.command()
def study(
    study_file: Path = typer.Argument(..., help="A study TOML file (base scenario + grids)."),
    out: Optional[Path] = typer.Option(None, help="Study folder \\[default: studies/<the study's name, or its "
                                       "path with '-' for '/'>]."),
    scheduler: SchedulerAddress = None,
    workers: LocalWorkers = None,
    cluster: ClusterKind = None,
    engine: Engine = None,
    force: bool = typer.Option(False, "--force", help="Use a folder that holds another study file's runs."),
    scheduler_timeout: SchedulerTimeout = None,
) -> None:
    """Run every scenario of a study grid in parallel on Dask; resume where it stopped."""
    from fessim.execution.cluster import split_cluster
    from fessim.execution.study import study_runs
    from fessim.store.study_folder import StudyFolder, default_study_folder

    try:
        _check_cluster_kind(cluster)
        scheduler = dask_options(scheduler, workers, scheduler_timeout, cluster)
        data = read_toml(study_file, "study")
        if engine is not None:
            _set_engine(data, engine)
        runs = study_runs(data, base_dir=study_file.parent, on_warning=_warn)
        spec = split_cluster(data)[1]
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    name = data.get("name") if isinstance(data.get("name"), str) else None
    folder = _writable(out or default_study_folder(study_file, name))
    problem = None if force else StudyFolder(folder).source_problem(study_file)
    if problem:
        raise _bad_input(problem)
    StudyFolder(folder).claim(study_file)
    _run_study_with_progress(runs, folder, scheduler, workers, cluster, spec)


def _check_cluster_kind(cluster: str | None) -> None:
    from fessim.execution.cluster import CLUSTER_KINDS

    if cluster is not None and cluster not in CLUSTER_KINDS:
        raise ScenarioError(f"--cluster: unknown kind {cluster!r}; use one of {', '.join(CLUSTER_KINDS)}")


def _warn(message: str) -> None:
    """A warning line on stderr: the work goes on."""
    typer.echo(f"warning: {short_line(message)}", err=True)


def _run_study_with_progress(runs, folder: Path, scheduler: str | None, workers: int | None,
                             cluster: str | None = None, spec: ClusterSpec | None = None):
    """Run a study with a progress bar counting runs; exit 130 on Ctrl-C, 143 on SIGTERM, 129 on SIGHUP,
    2 when a worker differs from this computer or the cluster is badly configured."""
    from fessim.execution.study import run_study
    from fessim.execution.worker_check import WorkerMismatch

    with Progress(TextColumn("[bold]study"), BarColumn(), TextColumn("{task.completed}/{task.total} runs"),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("runs", total=len(runs))
        with stop_signals_interrupt() as signals:  # SIGTERM, SIGHUP: as Ctrl-C
            try:
                table, computed = run_study(runs, folder, scheduler=scheduler, workers=workers,
                                            on_progress=lambda done, total: bar.update(task, completed=done),
                                            cluster=cluster, spec=spec)
            except (WorkerMismatch, ScenarioError) as error:
                raise _bad_input(str(error)) from None
            except KeyboardInterrupt:
                typer.echo(f"interrupted: finished runs and the summary are kept in {folder}; run again to "
                           "resume", err=True)
                raise typer.Exit(signals.exit_code) from None
    failed = table[table.status == "failed"]
    unfinished = int((~table.status.isin(["completed", "failed"])).sum())
    lost = f", {unfinished} not finished (their workers kept dying; run again to retry)" if unfinished else ""
    console.print(f"{len(runs)} runs in {folder}: {computed} computed now, {len(runs) - computed} already "
                  f"there, {len(failed)} failed{lost}; summary in {folder / 'summary.csv'}")
    for _, row in failed.iterrows():
        console.print(f"  failed: {row.controller} / {row.environment} / {row.subject} / seed {row.seed}: "
                      f"{row.reason}", markup=False)
    return table


@app.command("tune")
def tune_command(
    scenario_file: Path = typer.Argument(..., help="Scenario TOML; its \\[tuning] table is optional."),
    optimizer: Optional[str] = typer.Option(None, help="ga (the thesis's, default) or cmaes."),
    population: Optional[int] = typer.Option(None, help="Individuals per generation \\[default: 10]."),
    generations: Optional[int] = typer.Option(None, help="Generations \\[default: 10]."),
    seed: Optional[int] = typer.Option(None, help="Seed of the optimiser's draws \\[default: 0]."),
    fitness: Optional[str] = typer.Option(
        None, help="velocity-error, balanced, rowing-speed, rowing-strokes or module:function."),
    objectives: Optional[str] = typer.Option(
        None, help="Several objectives, comma-separated (NSGA-II unless --optimizer nsga3): metrics, rmse, charge, "
                   "fatigue, knee_moment or module:function, each NAME (minimised) or max(NAME)."),
    constraint: Optional[list[str]] = typer.Option(
        None, help="With --objectives: NAME <= BOUND or NAME >= BOUND, e.g. 'saturated_fraction <= 0.05'; repeatable."),
    out: Optional[Path] = typer.Option(None, help="Tuning folder \\[default: tunings/<file name>]."),
    scheduler: SchedulerAddress = None,
    workers: LocalWorkers = None,
    cluster: ClusterKind = None,
    engine: Engine = None,
    scheduler_timeout: SchedulerTimeout = None,
) -> None:
    """Tune the scenario's controller parameters; resumes from the folder's checkpoint.

    On the reduced engine, the best individuals are run again on OpenSim (referee.csv). With --objectives,
    the Pareto front of several objectives (`fessim tune pick` chooses a point of it)."""
    from fessim.config.scenario import TuningSpec, build_scenario
    from fessim.execution.cluster import split_cluster
    from fessim.execution.tuning_run import tune, tuning_space
    from fessim.execution.worker_check import WorkerMismatch

    overrides = {"tuning.optimizer": optimizer, "tuning.population": population,
                 "tuning.generations": generations, "tuning.seed": seed, "tuning.fitness": fitness,
                 "simulation.engine": engine,
                 "tuning.objectives": None if objectives is None else [o.strip() for o in objectives.split(",")],
                 "tuning.constraints": constraint or None}
    if objectives is not None and optimizer is None:
        overrides["tuning.optimizer"] = "nsga2"
    try:
        _check_cluster_kind(cluster)
        scheduler = dask_options(scheduler, workers, scheduler_timeout, cluster)
        data, spec = split_cluster(_scenario_data(scenario_file))
        scenario = build_scenario(data, overrides, base_dir=scenario_file.parent)
        space = tuning_space(scenario, scenario.tuning or TuningSpec())
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    tuning = scenario.tuning or TuningSpec()
    folder = _writable(out or Path("tunings") / scenario_file.stem)
    if tuning.multi_objective:
        _tune_pareto(scenario, folder, space.names, scheduler, workers, cluster, spec)
        return
    console.print(f"tuning {', '.join(space.names)} of {scenario.controller.name} with {tuning.optimizer}: "
                  f"{tuning.population} x {tuning.generations}, cost {tuning.fitness}")
    started = time.perf_counter()
    with Progress(TextColumn("[bold]tuning"), BarColumn(), TextColumn("{task.completed}/{task.total} evaluations"),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("evaluations", total=tuning.population * tuning.generations)
        with stop_signals_interrupt() as signals:  # SIGTERM, SIGHUP: as Ctrl-C
            try:
                result = tune(scenario, folder, scheduler, workers,
                              on_evaluation=lambda done, total: bar.update(task, completed=done),
                              cluster=cluster, spec=spec)
            except (WorkerMismatch, ScenarioError) as error:
                raise _bad_input(str(error)) from None
            except KeyboardInterrupt:
                typer.echo(f"interrupted: run again to resume from {folder / 'checkpoint.json'}", err=True)
                raise typer.Exit(signals.exit_code) from None
            except ValueError as error:
                raise _bad_input(str(error)) from None
    failed = int((result.evaluations.status == "failed").sum())
    best = ", ".join(f"{k}={v:.4g}" for k, v in result.best_params.items())
    console.print(f"best cost {result.best_cost:.6g} with {best}; {failed} failed evaluations; "
                  f"{time.perf_counter() - started:.0f} s; best scenario in {folder / 'best.toml'}")


def _tune_pareto(scenario: Scenario, folder: Path, names, scheduler, workers, cluster, spec) -> None:
    """The multi-objective tuning with a progress bar of evaluations and the hypervolume so far."""
    from fessim.execution.pareto_run import tune_pareto
    from fessim.execution.worker_check import WorkerMismatch

    tuning = scenario.tuning
    console.print(f"tuning {', '.join(names)} of {scenario.controller.name} with {tuning.optimizer}: "
                  f"{tuning.population} x {tuning.generations}, objectives {', '.join(tuning.objectives)}"
                  + (f", constraints {'; '.join(tuning.constraints)}" if tuning.constraints else ""), markup=False)
    started = time.perf_counter()
    with Progress(TextColumn("[bold]tuning"), BarColumn(), TextColumn("{task.completed}/{task.total} evaluations"),
                  TextColumn("generation {task.fields[generation]}, hypervolume {task.fields[hypervolume]}"),
                  TimeElapsedColumn(), console=console) as bar:
        task = bar.add_task("evaluations", total=tuning.population * tuning.generations, generation="-",
                            hypervolume="-")

        def generation_done(generation: int, hypervolume: float) -> None:
            bar.update(task, generation=generation + 1, hypervolume=f"{hypervolume:.4f}")
            bar.console.print(f"generation {generation + 1}: hypervolume {hypervolume:.4f}")

        with stop_signals_interrupt() as signals:  # SIGTERM, SIGHUP: as Ctrl-C
            try:
                result = tune_pareto(scenario, folder, scheduler, workers,
                                     on_evaluation=lambda done, total: bar.update(task, completed=done),
                                     on_generation=generation_done, cluster=cluster, spec=spec)
            except (WorkerMismatch, ScenarioError, ValueError) as error:
                raise _bad_input(str(error)) from None
            except KeyboardInterrupt:
                typer.echo(f"interrupted: run again to resume from {folder / 'checkpoint.json'}", err=True)
                raise typer.Exit(signals.exit_code) from None
    failed = int((result.evaluations.status == "failed").sum())
    console.print(f"{len(result.front)} individuals on the front of {len(result.evaluations)} evaluations "
                  f"({failed} failed); hypervolume {result.history.hypervolume.iloc[-1]:.4f}; "
                  f"{time.perf_counter() - started:.0f} s; front in {folder / 'pareto.csv'}, figure "
                  f"{folder / 'pareto.png'}; choose one with `fessim tune pick {folder} --knee`")


@app.command("tune-pick", hidden=True)  # called as `fessim tune pick` (main() rewrites it); tune's help names it
def tune_pick(
    tuning_dir: Path = typer.Argument(..., help="A folder written by `fessim tune --objectives`."),
    knee: bool = typer.Option(False, "--knee", help="The front's knee (farthest from the extremes' plane)."),
    weights: Optional[str] = typer.Option(
        None, help="Comma-separated weights, one per objective, of the normalised objectives (0 best, 1 worst on the front)."),
    out: Optional[Path] = typer.Option(None, help="The scenario to write \\[default: TUNING_DIR/picked.toml]."),
    referee: bool = typer.Option(True, "--verify/--no-verify",
                                 help="On a fast engine, run the pick again on OpenSim and compare its objectives."),
) -> None:
    """Write one individual of the front as a scenario (`fessim tune pick TUNING_DIR --knee`)."""
    from fessim.execution.pareto_pick import pick

    if knee == (weights is not None):
        raise _bad_input("give --knee or --weights W1,W2,...")
    try:
        values = None if weights is None else [float(w) for w in weights.split(",")]
    except ValueError:
        raise _bad_input(f"--weights: {weights!r} is not comma-separated numbers") from None
    try:
        picked = pick(tuning_dir, values, out, referee)
    except (ScenarioError, ValueError) as error:
        raise _bad_input(str(error)) from None
    table = Table(title=f"picked individual {picked.generation}.{picked.individual} of {tuning_dir} "
                        f"({'knee' if knee else 'weights ' + weights})")
    for column in ("objective", picked.engine) + (("opensim",) if picked.opensim else ()):
        table.add_column(column, justify="left" if column == "objective" else "right")
    for name, value in picked.values.items():
        table.add_row(name, f"{value:.5g}", *((f"{picked.opensim[name]:.5g}",) if picked.opensim else ()))
    console.print(table)
    console.print(", ".join(f"{k}={v:.4g}" for k, v in picked.params.items()))
    console.print(f"scenario in {picked.scenario_path}" + (f"; OpenSim run in {picked.opensim_folder}" if picked.opensim else ""))


@app.command()
def reproduce(
    exercise: str = typer.Argument(..., help="'cycling' (section 5.3's matrix) or 'rowing' (6.2)."),
    out: Optional[Path] = typer.Option(
        None, help="Study folder \\[default: studies/reproduce-cycling or studies/reproduce-rowing]."),
    scheduler: SchedulerAddress = None,
    workers: LocalWorkers = None,
    duration: Optional[float] = typer.Option(None, help="Shorter runs for a quick look (s) \\[default: the thesis's]."),
    equipment: Optional[list[str]] = typer.Option(
        None, help="Cycling: tricycle preset (fessim, lab-2016); give it twice for one study each and their "
                   "claims side by side \\[default: lab-2016]."),
    fidelity: str = typer.Option(
        "default", help="The integrator: default (Runge-Kutta 3) or thesis (Runge-Kutta-Merson, as the thesis ran "
                        "OpenSim, about 1.5x slower)."),
    engine: str = typer.Option(
        "opensim", help="opensim, or reduced (cycling: the exact 1-DOF plant; its verdicts beside OpenSim's, the "
                        "referee, unless --no-referee)."),
    referee: bool = typer.Option(True, "--referee/--no-referee", help="With --engine reduced: also run OpenSim."),
    animations: Animations = False,
    scheduler_timeout: SchedulerTimeout = None,
) -> None:
    """Run the thesis's study matrix and report each claim beside the value measured here."""
    from fessim.config.scenario import ENGINES
    from fessim.execution.study import study_runs
    from fessim.exercises import exercise_for
    from fessim.exercises.registry import BUILT_IN
    from fessim.reporting.report import write_report
    from fessim.thesis.claims import (
        REPRODUCE_EQUIPMENT,
        THESIS_STUDIES,
        check_claims,
        claims_markdown,
        claims_side_by_side_markdown,
        claims_table_html,
        write_claims_page,
    )

    if exercise not in THESIS_STUDIES:
        raise _bad_input(f"nothing to reproduce for {exercise!r}; use one of {', '.join(THESIS_STUDIES)}")
    try:
        scheduler = dask_options(scheduler, workers, scheduler_timeout)
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    tricycles = exercise_for(exercise).equipment_presets
    if equipment and not tricycles:
        owners = ", ".join(name for name in BUILT_IN if exercise_for(name).equipment_presets)
        raise _bad_input(f"--equipment: tricycle presets are for {owners} only")
    if fidelity not in FIDELITY:
        raise _bad_input(f"--fidelity: {fidelity!r} is not one of {', '.join(FIDELITY)}")
    if engine not in ENGINES:
        raise _bad_input(f"--engine: {engine!r} is not one of {', '.join(ENGINES)}")
    unknown = sorted(set(equipment or ()) - set(tricycles))
    if unknown:
        raise _bad_input(f"--equipment: {unknown[0]!r} is not a tricycle preset; presets: {', '.join(tricycles)}")
    study_file, thesis_claims = THESIS_STUDIES[exercise]
    presets = list(dict.fromkeys(equipment or [REPRODUCE_EQUIPMENT]))
    engines = [engine, "opensim"] if engine != "opensim" and referee else [engine]
    variants = [(preset, name) for preset in presets for name in engines]
    folder = _writable(out or Path("studies") / f"reproduce-{exercise}")
    started = time.perf_counter()
    by_variant = {}

    def variant_runs(preset: str, engine_name: str):
        data = tomllib.loads(resources.files("fessim.thesis.studies").joinpath(study_file).read_text())
        if duration is not None:
            data["base"]["duration_s"] = duration
        data["base"]["simulation"] = {**data["base"].get("simulation", {}), "integrator": FIDELITY[fidelity]}
        if engine_name != "opensim":
            _set_engine(data, engine_name)
        if tricycles and preset != "fessim":  # fessim's own leaves the scenarios as they were
            data["base"]["equipment"] = {"preset": preset}
        try:
            return study_runs(data)
        except ScenarioError as error:
            raise _bad_input(str(error)) from None

    all_runs = {variant: variant_runs(*variant) for variant in variants}  # every variant checked before any runs
    for preset, engine_name in variants:
        runs = all_runs[preset, engine_name]
        varied = [("equipment", preset)] * (len(presets) > 1) + [("engine", engine_name)] * (len(engines) > 1)
        label = " ".join(f"{what} {value}" for what, value in varied)  # e.g. "equipment lab-2016 engine reduced"
        where = folder / "-".join(value for _, value in varied) if varied else folder
        variant_started = time.perf_counter()
        table = _run_study_with_progress(runs, where, scheduler, workers)
        claims = check_claims(table, thesis_claims, where)
        settings = runs[0].scenario.simulation
        used = (f"fidelity {fidelity}: integrator {settings.integrator}, accuracy {settings.accuracy:g}, "
                f"{'rigid' if settings.rigid_tendons else 'elastic'} tendons"
                + (f", equipment {preset}" if tricycles else "") + f", engine {engine_name}"
                + (f"; runs shortened to {duration:g} s (claims whose window lies beyond are not evaluated)"
                   if duration is not None else ""))
        console.print(f"simulated with {used} ({time.perf_counter() - variant_started:.0f} s)")
        page = write_report(where, table, title=f"fessim reproduces the thesis's {exercise} study",
                            claims_html=claims_table_html({"measured here": claims}), animations=animations)
        (where / "claims.md").write_text(f"Simulated with {used}.\n\n" + claims_markdown(claims) + "\n")
        held = sum(c.holds is True for c in claims)
        console.print(f"{held} of {len(claims)} claims hold here; report in {page}, claims in {where / 'claims.md'}")
        by_variant[label] = claims
    if len(variants) > 1:
        (folder / "claims.md").write_text(claims_side_by_side_markdown(by_variant) + "\n")
        page = write_claims_page(folder, by_variant, f"fessim reproduces the thesis's {exercise} study")
        console.print(f"claims side by side in {page} and {folder / 'claims.md'}")
    console.print(f"({time.perf_counter() - started:.0f} s)")


@app.command()
def learn(
    target: str = typer.Argument(..., help="'cycling' or a cycling scenario TOML file (its \\[gym] and \\[learn] tables too)."),
    algorithm: str = typer.Option("ppo", help="ppo or sac (stable-baselines3)."),
    steps: int = typer.Option(200_000, help="Environment steps to train for, in all."),
    envs: int = typer.Option(8, help="Environments stepped together on the batched reduced plant."),
    seed: int = typer.Option(0, help="Seed of the network, the exploration and every environment."),
    out: Optional[Path] = typer.Option(None, help="Folder \\[default: runs/learn-<algorithm>-<hash>]; a rerun resumes there."),
    evaluate: bool = typer.Option(True, "--evaluate/--no-evaluate", help="Run the policy on OpenSim at the end."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Train a stimulation policy by reinforcement learning on the reduced plant (the `rl` extra).

    Writes policy.npz and policy.toml, the learning curve, and the policy's run on OpenSim."""
    from fessim.config.scenario import build_scenario
    from fessim.execution.cluster import split_cluster

    try:
        from fessim.envs.learn import learn as train, learn_options
        from fessim.envs.vector import FESCyclingVectorEnv
    except ImportError as error:
        raise _bad_input(f"fessim learn needs the rl extra (pip install \"fessim[rl]\"): {error}") from None
    try:
        if target.endswith(".toml") or Path(target).exists():
            data = _scenario_data(Path(target))
            options = data.pop("learn", None)
            scenario = build_scenario(split_cluster(data)[0], {}, base_dir=Path(target).parent)
        else:
            scenario, options = _scenario_from(target, {}), None
        if scenario.exercise != FESCyclingVectorEnv.exercise:
            raise ScenarioError(f"scenario field 'exercise': fessim learn trains {FESCyclingVectorEnv.exercise} "
                                f"policies, got {scenario.exercise!r}")
        learn_options(algorithm, options)
    except (ScenarioError, ValueError) as error:
        raise _bad_input(str(error)) from None
    folder = _writable(out or Path("runs") / f"learn-{algorithm}-{scenario.digest()[:12]}")
    with Progress(TextColumn(f"[bold]learning ({algorithm})"), BarColumn(), TextColumn("{task.completed:.0f} / {task.total:.0f} steps"),
                  TextColumn("{task.fields[mean]}"), TimeElapsedColumn(), console=console,
                  disable=not progress) as bar:
        task = bar.add_task("learn", total=steps, mean="")

        def on_progress(done: int, mean_return: float | None) -> None:
            if done % 64 == 0 or done >= steps:
                bar.update(task, completed=done,
                           mean="" if mean_return is None else f"episode return {mean_return:.1f} (last 10)")
        try:
            result = train(scenario, algorithm, steps, envs, seed, folder, options, evaluate, on_progress)
        except KeyboardInterrupt as error:  # Ctrl-C, or SIGTERM/SIGHUP as Stopped
            typer.echo(f"interrupted: checkpoint in {folder / 'checkpoint'}; run the same command to resume", err=True)
            raise typer.Exit(128 + getattr(error, "signal_number", 2)) from None
    if result.resumed_from:
        console.print(f"resumed from the checkpoint at {result.resumed_from} steps")
    console.print(f"{result.timesteps} steps in {result.train_wall_s:.0f} s wall of training; "
                  f"policy in {folder / 'policy.npz'}, scenario {folder / 'policy.toml'}")
    for engine, metrics in result.evaluation.items():
        console.print(f"on {engine}: {metrics.get('status')}, t1 RMSE {metrics.get('t1_rmse_deg_s', float('nan')):.1f} deg/s, "
                      f"t2 RMSE {metrics.get('t2_rmse_deg_s', float('nan')):.1f} deg/s")


benchmark_app = typer.Typer(no_args_is_help=True, help="Benchmarks from real runs.")
app.add_typer(benchmark_app, name="benchmark")


@benchmark_app.command("controllers")
def benchmark_controllers(
    controller: Optional[list[str]] = typer.Option(
        None, help="A controller preset to judge (repeat) \\[default: the learned presets and every thesis cycling preset]."),
    variation: Optional[list[str]] = typer.Option(
        None, help="A variation (repeat) \\[default: all that apply to the base drive]."),
    retune: Optional[list[str]] = typer.Option(
        None, help="A thesis preset to re-tune by the GA on the reduced plant first, judged as NAME+ga (repeat)."),
    retune_budget: Optional[float] = typer.Option(
        None, help="Simulated seconds the GA may spend per preset \\[default: the first learned preset's steps x 0.02 s]."),
    retune_population: int = typer.Option(10, help="The GA's population."),
    tuning_scenario: Optional[Path] = typer.Option(
        None, help="Scenario the GA tunes on \\[default: the first learned preset's training scenario]."),
    stimulation: Optional[str] = typer.Option(None, help="Base scenario's stimulation model \\[default: excitation]."),
    engine: str = typer.Option("opensim", help="The judging engine: opensim or reduced."),
    workers: int = typer.Option(1, help="Dask workers of the GA re-tunes."),
    out: Path = typer.Option(Path("benchmark"), help="Folder of the runs, benchmark.csv/.md/.png."),
) -> None:
    """Controllers side by side on the default scenario and held-out variations.

    The learned presets against the thesis's, and the thesis's re-tuned by the GA with the learner's budget
    of simulated time."""
    from fessim.controllers.aliases import distinct_presets
    from fessim.controllers.presets import LEARNED_PRESETS, PRESETS
    from fessim.reporting.benchmark import (VARIATIONS, applicable_variations, benchmark, markdown,
                                            retune_on_reduced, variation_scenarios)

    _writable(out)
    chosen = list(controller or [*LEARNED_PRESETS, *[n for n in distinct_presets(PRESETS)
                                                     if n not in LEARNED_PRESETS and "@" not in n]])
    controllers: dict = {name: name for name in chosen}
    unknown = [v for v in (variation or []) if v not in VARIATIONS]
    if unknown:
        raise _bad_input(f"--variation: unknown {unknown[0]!r}; known: {', '.join(VARIATIONS)}")
    base = {"stimulation": {"model": stimulation}} if stimulation else {}
    variations = list(variation or applicable_variations(base))
    try:  # before any re-tune: a variation that does not apply to the drive is bad input at once
        variation_scenarios(controllers, variations, engine, base)
    except (ScenarioError, ValueError) as error:
        raise _bad_input(str(error)) from None
    learned = next(iter(LEARNED_PRESETS.values()), None)
    for name in retune or []:
        if name not in PRESETS:
            raise _bad_input(f"--retune: unknown preset {name!r}")
        scenario_file = tuning_scenario or (learned.training_file if learned else None)
        if scenario_file is None:
            raise _bad_input("--retune needs --tuning-scenario (no learned preset ships)")
        budget = retune_budget or (learned.training.steps * 0.02 if learned else 6000.0)
        table, summary = retune_on_reduced(name, read_toml(Path(scenario_file)), budget, retune_population,
                                           out / "retune" / name, workers=workers)
        console.print(f"{name}+ga: {summary['population']} x {summary['generations']} on the reduced plant "
                      f"({summary['simulated_s']:.0f} s simulated), best cost {summary['best_cost']:.1f}")
        controllers[f"{name}+ga"] = table
    with Progress(TextColumn("[bold]benchmark"), TextColumn("{task.description}"), TimeElapsedColumn(),
                  console=console) as bar:
        task = bar.add_task("", total=None)
        try:
            table = benchmark(controllers, variations, out, engine, base,
                              on_run=lambda c, v: bar.update(task, description=f"{c} on {v}"))
        except (ScenarioError, ValueError) as error:
            raise _bad_input(str(error)) from None
    console.print(markdown(table), markup=False)
    console.print(f"table in {out / 'benchmark.md'}, figure {out / 'benchmark.png'}")


@app.command()
def report(study_dir: Path = typer.Argument(
        ..., help="A study folder written by `fessim study`, or a tuning folder of `fessim tune --objectives`."),
           animations: Animations = False) -> None:
    """Draw a study's bar charts and collect every run's figure into report.html.

    For a multi-objective tuning folder, print its front and write its page."""
    from fessim.reporting.pareto_report import front_table, is_pareto_tuning, write_pareto_report
    from fessim.reporting.report import ReportError, read_summary, write_report

    if is_pareto_tuning(study_dir):
        try:
            summary, front, markers = front_table(study_dir)
            page = write_pareto_report(study_dir)
        except ReportError as error:
            raise _bad_input(str(error)) from None
        shown = [c for c in front.columns if c not in summary["parameters"]]
        table = Table(title=f"front of {study_dir}: {len(front)} individuals ({', '.join(summary['objectives'])})")
        for column in shown:
            table.add_column(column, justify="right")
        for row in markers.itertuples(index=False):
            table.add_row(*[str(row.label) if c == "generation" else ("" if c == "individual" else
                            f"{getattr(row, c, float('nan')):.4g}") for c in shown], style="bold")
        for _, row in front.iterrows():
            table.add_row(*[f"{row[c]:.4g}" if c not in ("generation", "individual") else str(int(row[c])) for c in shown])
        console.print(table)
        console.print(f"wrote {page}")
        return
    try:
        table = read_summary(readable_path(study_dir, "STUDY_DIR"))
    except (ReportError, ScenarioError) as error:
        raise _bad_input(str(error)) from None
    page = write_report(study_dir, table, title=f"fessim study {study_dir.name}", animations=animations)
    console.print(f"wrote {page}")


@app.command("verify")
def verify_command(
    run_dir: Path = typer.Argument(..., help="A results folder of a finished run."),
    out: Optional[Path] = typer.Option(None, help="Results folder of the re-run \\[default: <run_dir>-<engine>]."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Run a finished run again on the other engine (opensim <-> reduced); print every metric's difference."""
    from fessim.execution.verify import verify

    scenario_file = run_dir / "scenario.toml"
    try:
        readable_path(run_dir, "RUN_DIR")
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    if out is not None:
        _writable(out)
    with Progress(TextColumn("[bold]verifying"), BarColumn(), TextColumn("{task.completed:.2f} s simulated"),
                  TimeElapsedColumn(), console=console, disable=not progress) as bar:
        task = bar.add_task("run", total=None)
        try:
            other, run, differences = verify(run_dir, out, on_step=lambda t_s: bar.update(task, completed=t_s))
        except ScenarioError as error:
            raise _bad_input(f"{scenario_file}: {error}" if scenario_file.exists() else str(error)) from None
    table = Table(title=f"{run_dir} against the {other} engine ({run.folder})")
    for column in ("metric", "this run", other, "difference", "relative"):
        table.add_column(column, justify="left" if column == "metric" else "right")
    def number(value: float, spec: str) -> str:  # '-' where a metric has no value (a window beyond a short run)
        return "-" if value != value else format(value, spec)

    for d in differences:
        table.add_row(d.name, number(d.this, ".4g"), number(d.other, ".4g"), number(d.difference, "+.3g"),
                      "" if d.relative != d.relative else f"{100 * d.relative:.2f} %")
    console.print(table)
    if run.status != "completed":
        typer.echo(f"the {other} run {run.status}: {run.reason}", err=True)
        raise typer.Exit(EXIT_FAILED)


@app.command("calibrate")
def calibrate_command(
    ride: Path = typer.Argument(..., help="The recorded ride, a CSV file (README: \"Calibrating to a recorded ride\")."),
    scenario: Path = typer.Option(..., "--scenario", help="The scenario of the ride: machine, rider, FES model."),
    out: Path = typer.Option(Path("calibration"), help="Folder for scenario.toml, calibration.json and calibration.png."),
) -> None:
    """Fit the rider's strength per group and the FES model's fatigue rates to a recorded ride (reduced engine)."""
    from fessim.execution.calibrate import calibrate  # scipy's optimiser: only when asked for

    _writable(out)
    try:
        result = calibrate(ride, scenario, out)
    except ScenarioError as error:
        raise _bad_input(str(error)) from None
    table = Table(title=f"fitted to {ride} (cadence {result.cadence_rms_rpm:.2f} rpm RMS off, "
                        f"{result.evaluations} replays)")
    for column in ("parameter", "value", "standard error", "identifiable"):
        table.add_column(column, justify="left" if column == "parameter" else "right")
    for name, value, error, identifiable in zip(result.names, result.values, result.standard_errors, result.identifiable):
        table.add_row(name, f"{value:.4g}", f"{error:.2g}", "yes" if identifiable else "no: the ride does not determine it")
    console.print(table)
    typer.echo(f"fitted scenario in {out / 'scenario.toml'}")


@app.command()
def compare(
    folders: list[Path] = typer.Argument(..., help="Results folders of cycling and rowing runs."),
    out: Path = typer.Option(Path("comparison"), help="Folder for comparison.csv and comparison.png."),
) -> None:
    """Exercises side by side by muscle energetics (section 7.4): rates per muscle and body mass."""
    from fessim.reporting.compare import CompareError, compare_runs

    created = not out.exists()
    _writable(out)
    try:
        table = compare_runs([readable_path(folder, "FOLDERS") for folder in folders], out)
    except (CompareError, ScenarioError) as error:
        if created:  # a failed comparison leaves no empty folder behind
            out.rmdir()
        raise _bad_input(str(error)) from None
    columns = ("exercise", "controller", "window (s)", "avg / nonzero stim", "metabolic W/kg muscle (peak)",
               "work W/kg muscle (peak)", "metabolic W/kg body", "work W/kg body", "efficiency %",
               "muscle / body mass (kg)")
    rows = [(r.exercise, r.controller, r.window_s, f"{r.average_stimulation:.3f} / {r.nonzero_average_stimulation:.3f}",
             f"{r.metabolic_rate_w_kg_muscle:.1f} ({r.metabolic_peak_w_kg_muscle:.0f})",
             f"{r.work_rate_w_kg_muscle:.2f} ({r.work_peak_w_kg_muscle:.0f})",
             f"{r.metabolic_rate_w_kg_body:.3f}", f"{r.work_rate_w_kg_body:.3f}",
             f"{r.efficiency_percent:.2f}", f"{r.driven_muscle_mass_kg:.2f} / {r.body_mass_kg:.2f}")
            for r in table.itertuples()]
    print_records(console, "energetics in each exercise's steady window", columns, rows)
    console.print(f"table and chart in {out}")


@app.command()
def controllers() -> None:
    """List the controller presets with their parameters and FSC windows."""
    from fessim.controllers.aliases import distinct_presets
    from fessim.controllers.presets import PRESETS
    from fessim.controllers.rowing_presets import ROWING_PRESETS
    from fessim.exercises import exercise_for, exercise_names
    from fessim.exercises.registry import BUILT_IN

    rows = []
    for name, preset in distinct_presets(PRESETS).items():
        windows = ", ".join(f"{g} [{a:g}, {b:g}]" for g, (a, b) in preset.windows_deg.items())
        opposing = (f"{preset.opposing_gain:.4g} x {'+'.join(preset.opposing_groups)}"
                    if preset.opposing_gain else "-")
        rows.append((name, preset.law.__name__, _parameter_text(preset.parameters), windows, opposing,
                     preset.description))
    print_records(console, "controller presets (use with --controller NAME)",
                  ("name", "law", "parameters", "right-leg windows (deg)", "opposing", "description"), rows)
    law_and_fsc_columns = ("name", "law", "parameters", "FSC", "description")

    def law_and_fsc_rows(presets):
        return [(name, preset.law.__name__, _parameter_text(preset.parameters),
                 f"{preset.fsc.__name__} ({_parameter_text(preset.fsc_parameters)})", preset.description)
                for name, preset in presets.items()]

    print_records(console, "rowing controller presets (exercise = \"rowing\")", law_and_fsc_columns,
                  law_and_fsc_rows(distinct_presets(ROWING_PRESETS)))
    for exercise in [exercise_for(name) for name in exercise_names() if name not in BUILT_IN]:
        print_records(console, f"{exercise.name} controller presets (an installed exercise)", law_and_fsc_columns,
                      law_and_fsc_rows(exercise.presets))
    console.print("Every NAME also answers as NAME@thesis, which keeps the thesis's values; "
                  "a user's law runs as --controller module:Class or path/file.py:Class.")


def _parameter_text(parameters) -> str:
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in parameters.items())


def _completed_metrics(folder: Path, scenario: Scenario) -> dict | None:
    """Metrics of a completed run of this very scenario in the folder, its files as it wrote them;
    else None, saying in one line why a folder that holds something is computed again."""
    from fessim.store.results_folder import ResultsFolder

    results = ResultsFolder(folder)
    content, why_not = results.finished(scenario.digest())
    if content is not None and content["status"] == "completed":
        return content["metrics"]
    if results.metrics_path.exists():
        console.print(f"computing again: {why_not or 'the run there failed'}", markup=False)
    return None


def _print_metrics(metrics: dict, exercise: Exercise) -> None:
    """The exercise's summary tables (Exercise.summary), then what the stimulator sent."""
    for summary in exercise.summary(metrics):
        table = Table(title=summary.title)
        for column in summary.columns:
            table.add_column(column, justify="right" if column in summary.right_aligned else "left")
        for row in summary.rows:
            table.add_row(*row)
        console.print(table)
    _print_stimulator_metrics(metrics)


def _print_stimulator_metrics(metrics: dict) -> None:
    """What an FES model's stimulator sent, per channel (nothing under the excitation model)."""
    groups = [k.removeprefix("force_capacity_end_") for k in metrics if k.startswith("force_capacity_end_")]
    if not groups:
        return
    peaks = f"pulse_width_peak_{groups[0]}_us" in metrics  # the session measures (cycling's)
    columns = ("channel", "pulse width (us)", "current (mA)", "frequency (Hz)", "force capacity at end",
               *(("peak pulse width (us)", "peak current (mA)", "charge (mC)") if peaks else ()))
    rows = [(group, f"{metrics[f'pulse_width_mean_{group}_us']:.0f}", f"{metrics[f'current_mean_{group}_ma']:.1f}",
             f"{metrics[f'frequency_mean_{group}_hz']:.1f}", f"{metrics[f'force_capacity_end_{group}']:.3f}",
             *((f"{metrics[f'pulse_width_peak_{group}_us']:.0f}", f"{metrics[f'current_peak_{group}_ma']:.1f}",
                f"{metrics[f'charge_{group}_mc']:.1f}") if peaks else ()))
            for group in groups]
    print_records(console, f"stimulator (means while firing; {100 * metrics['saturated_fraction']:.1f} % of firing "
                           "steps at saturation)", columns, rows)


def _is_usage_error(error: Exception) -> bool:
    """Click's UsageError, whichever click Typer carries (its own copy since Typer 0.16)."""
    return callable(getattr(error, "format_message", None)) and getattr(error, "exit_code", None) == EXIT_BAD_INPUT


def main() -> None:
    """The `fessim` command. An unexpected error (a bug, not bad input) is one line and exit code 1;
    `--debug`, anywhere on the command line, shows its traceback instead."""
    debug = "--debug" in sys.argv[1:]
    if debug:
        sys.argv.remove("--debug")
    if sys.argv[1:3] == ["tune", "pick"]:  # `fessim tune pick DIR`: tune's own argument is a scenario file
        sys.argv[1:3] = ["tune-pick"]
    try:
        code = app(standalone_mode=False)
    except typer.Abort:  # Ctrl-C outside a command's own handling
        sys.exit(130)
    except Exception as error:  # noqa: BLE001 - whatever escaped the commands' own handling
        if _is_usage_error(error):  # a flag's value, an unknown option, a missing argument
            context = getattr(error, "ctx", None)
            help_hint = f" (see `{context.command_path} --help`)" if context else ""
            typer.echo(f"error: {short_line(error.format_message())}{help_hint}", err=True)
            sys.exit(EXIT_BAD_INPUT)
        if debug:
            raise
        text = str(error).strip().splitlines()
        typer.echo(f"error: fessim stopped on an unexpected {type(error).__name__}: {text[0][:200] if text else ''} "
                   "(run again with --debug for the traceback)", err=True)
        sys.exit(EXIT_FAILED)
    sys.exit(code or 0)
