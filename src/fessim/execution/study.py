"""Studies: grids of runs (controllers x environments x subjects x seeds) over a base scenario.

A study file (TOML) holds a `[base]` scenario and one or more `[[grid]]` tables:

    [base]
    duration_s = 30.0

    [[grid]]
    controllers = ["qh-manual", { name = "qh-pi1@thesis", label = "qh-pi1" }]
    seeds = [0]
    [grid.environments]
    none = {}
    noise = { noise = { enabled = true } }
    [grid.subjects]
    "1.80 m" = {}
    "1.70 m" = { height_m = 1.70 }

Runs execute in parallel on Dask distributed (a local cluster, one worker per core, an
existing scheduler, or batch jobs: fessim.execution.cluster). Each run's folder is study_dir/runs/<scenario
hash>; a run whose folder already holds a final status (completed or failed) is never computed
again, so a study stopped at any moment resumes where it was. summary.parquet / summary.csv hold
one row per run. A worker must run this computer's fessim (fessim.execution.worker_check); one that cannot
see the study folder returns each run's files to be written here (fessim.execution.results_home).
"""

from __future__ import annotations

import itertools
import os
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from fessim.config.scenario import Scenario, ScenarioError, build_scenario, with_user_code_near
from fessim.config.study_file import StudyGrid, parse_study
from fessim.core.atomic import atomic_path
from fessim.core.documents import read_toml
from fessim.execution.cluster import (
    ClusterSpec,
    Scheduler,
    batch_client,
    check_local_workers,
    connect,
    parse_scheduler,
)
from fessim.execution.results_home import (
    CHUNK_BYTES,
    INLINE_LIMIT_BYTES,
    TransferFailed,
    bring_home,
    remove_token,
    sees_folder,
    simulate_away,
    write_token,
)
from fessim.execution.worker_check import WorkerMismatch, check_here, check_workers, this_worker
from fessim.execution.worker_check import environment as software_environment
from fessim.store.results_folder import ResultsFolder
from fessim.store.study_folder import StudyFolder, run_key

LABELS = ("controller", "environment", "subject", "seed")
MAX_STUDY_RUNS = 10_000  # grid cells of one study, counted before any is expanded


@dataclass(frozen=True)
class StudyRun:
    """One cell of a study grid: its labels and its validated scenario."""

    controller: str
    environment: str
    subject: str
    seed: int
    scenario: Scenario

    @property
    def key(self) -> str:
        """The scenario hash that names the run's folder."""
        return run_key(self.scenario)


def _merge(base: dict, extra: dict) -> dict:
    merged = dict(base)
    for key, value in extra.items():
        merged[key] = _merge(merged[key], value) if isinstance(value, dict) and isinstance(merged.get(key), dict) else value
    return merged


def expand_grid(base: dict[str, Any], grid: StudyGrid, base_dir: Path | None = None) -> list[StudyRun]:
    """Every run of one grid table; ScenarioError names the grid cell and the bad field.

    A grid without controllers runs the base's controller, or the exercise's default one; base_dir:
    the folder relative subject model paths are taken from (the study file's)."""
    controllers = grid.controllers or [None]
    environments = grid.environments or {"none": {}}
    subjects = grid.subjects or {"base": {}}
    seeds = grid.seeds or [base.get("seed", 0)]
    runs = []
    for controller, (environment, env_data), (subject, subject_data), seed in itertools.product(
            controllers, environments.items(), subjects.items(), seeds):
        controller_data = controller.model_dump(exclude={"label"}, exclude_none=True) if controller else {}
        data = _merge(base, {"controller": controller_data, "environment": env_data,
                             "subject": subject_data, "seed": seed})
        try:
            scenario = build_scenario(data, base_dir=base_dir, unused="collect")
        except ScenarioError as error:
            name = controller_data.get("name") or "the base controller"
            raise ScenarioError(f"study run {name} / {environment} / {subject} / seed {seed}: {error}") from None
        label = controller.label if controller and controller.label else scenario.controller.name
        runs.append(StudyRun(label, environment, subject, int(seed), scenario))
    return runs


def load_study(path: Path) -> list[StudyRun]:
    """The runs of a study file, deduplicated by scenario hash, in file order."""
    return study_runs(read_toml(path, "study"), Path(path).parent)


def study_runs(data: dict[str, Any], base_dir: Path | None = None,
               on_warning: Callable[[str], None] | None = None) -> list[StudyRun]:
    """The runs of study data (a `base` table and `grid` tables), deduplicated by hash; a
    `cluster` table is read by fessim.execution.cluster. base_dir: the study file's folder, where relative
    subject models lie and a 'file.py:Class' exercise or controller may be found
    (fessim.config.scenario.with_user_code_near).

    An entry with no effect in any run that gives it is a ScenarioError naming it; one with no effect in
    some of them is one warning line (on_warning; default: Python's warnings) naming those runs."""
    study = parse_study(data)
    cells = sum(max(len(g.controllers), 1) * max(len(g.environments), 1) * max(len(g.subjects), 1)
                * max(len(g.seeds), 1) for g in study.grids)
    if cells > MAX_STUDY_RUNS:
        raise ScenarioError(f"study field 'grid': {cells} runs is above {MAX_STUDY_RUNS}, a limit on a study's size "
                            "(fessim.execution.study.MAX_STUDY_RUNS); split it into studies")
    base = with_user_code_near(study.base, base_dir) if base_dir is not None else study.base
    runs: dict[str, StudyRun] = {}
    for grid in study.grids:
        for run in expand_grid(base, grid, base_dir):
            runs.setdefault(run.key, run)
    for message in unreached_entries(list(runs.values())):
        (on_warning or _python_warning)(message)
    return list(runs.values())


def _python_warning(message: str) -> None:
    import warnings

    warnings.warn(message, UserWarning, stacklevel=3)


def _run_name(run: StudyRun) -> str:
    return f"{run.controller} / {run.environment} / {run.subject} / seed {run.seed}"


def unreached_entries(runs: list[StudyRun], shown: int = 4) -> list[str]:
    """One warning per entry that has no effect in some of the runs giving it (naming up to `shown` of those
    runs and how many more); ScenarioError for an entry that has no effect in every run giving it."""
    idle: dict[str, list[tuple[StudyRun, str]]] = {}
    used: dict[str, int] = {}
    for run in runs:
        for path, why in run.scenario.given_entries:
            if why:
                idle.setdefault(path, []).append((run, why))
            else:
                used[path] = used.get(path, 0) + 1
    warnings = []
    for path, where in idle.items():
        names = ", ".join(_run_name(run) for run, _ in where[:shown])
        more = f" and {len(where) - shown} more" if len(where) > shown else ""
        if not used.get(path):
            raise ScenarioError(f"study field '{path}': has no effect in any run: {where[0][1]}; remove it")
        warnings.append(f"study field '{path}' has no effect in {len(where)} of its {len(where) + used[path]} "
                        f"runs ({where[0][1]}): {names}{more}")
    return warnings


def run_folder(study_dir: Path, run: StudyRun) -> Path:
    return StudyFolder(study_dir).run_path(run.key)


def final_status(folder: Path) -> str | None:
    """'completed' or 'failed' when the folder holds a finished run whose files are as it wrote
    them (ResultsFolder.finished), else None: the run is computed again."""
    return ResultsFolder(folder).final_status()


def execute_run(scenario_data: dict[str, Any], folder: str, scenario_hash: str, token: str,
                shared_disk: str | bool, expected: dict[str, str],
                inline_limit_bytes: int = INLINE_LIMIT_BYTES, replay: bool = True) -> dict[str, Any]:
    """Worker task: simulate one scenario; return {"status", "files", "stop", ...}.

    Nothing runs when this worker's environment differs from the client's (`expected`) or it
    hashes the scenario differently: "stop" holds the one-line reason. The run is written in place
    when the worker sees the client's folder (the token; shared_disk "auto" or True, "files" None),
    else in a temporary folder whose files come back (fessim.execution.results_home.simulate_away). Anything
    that goes wrong in the run itself becomes a failed run with its reason, so the study goes on.
    """
    stop = check_here(expected)
    if stop:
        return {"status": None, "files": None, "stop": stop}
    scenario = Scenario.model_validate(scenario_data)
    if scenario.digest() != scenario_hash:
        return {"status": None, "files": None,
                "stop": f"worker {this_worker()} hashes the scenarios differently; install the same fessim there"}
    in_place = shared_disk is not False and sees_folder(Path(folder).parent, token)
    if shared_disk is True and not in_place:
        return {"status": None, "files": None, "stop": f"worker {this_worker()} cannot see {Path(folder).parent} "
                "(cluster.shared_disk = true); use \"auto\" to bring the results home"}
    if in_place:
        return {"status": _simulate_into(scenario, Path(folder), replay), "files": None, "stop": None}
    outcome = simulate_away(lambda local: _simulate_into(scenario, local, replay), Path(folder).name,
                            inline_limit_bytes)
    return {**outcome, "stop": None}


def _simulate_into(scenario: Scenario, folder: Path, replay: bool = True) -> str:
    """Simulate into folder (the worker builds its own OpenSim model); the final status. replay: False
    leaves figure.png and states.sto out."""
    from fessim.sim.loop import simulate  # imported in the worker process
    try:
        return simulate(scenario, out_dir=folder, figure=replay, states=replay).status
    except Exception as error:  # noqa: BLE001 - a run's failure must not stop the study
        ResultsFolder(folder).mark_failed(scenario, f"{type(error).__name__}: {error}")
        return "failed"


def summary_table(study_dir: Path, runs: list[StudyRun]) -> pd.DataFrame:
    """One row per run with its labels, status, reason, wall time and every metric.

    Reads metrics.json only: the files were checked (ResultsFolder.finished) when the study chose what to
    compute, and this table is rewritten after every finished run."""
    rows = []
    for run in runs:
        folder = run_folder(study_dir, run)
        content, why_not = ResultsFolder(folder).read_metrics()
        if not isinstance(content, dict):
            content = {"status": "pending", "reason": why_not or "metrics.json holds no table"}
        rows.append({"run": run.key, "controller": run.controller, "environment": run.environment,
                     "subject": run.subject, "seed": run.seed, "status": content.get("status"),
                     "reason": content.get("reason"), "wall_time_s": content.get("wall_time_s"),
                     **(content.get("metrics") or {})})
    return pd.DataFrame(rows)


def write_summary(study_dir: Path, runs: list[StudyRun]) -> pd.DataFrame:
    """Write summary.parquet and summary.csv (atomically) and return the table."""
    table = summary_table(study_dir, runs)
    folder = StudyFolder(study_dir)
    for suffix, write in (("parquet", table.to_parquet), ("csv", lambda p: table.to_csv(p, index=False))):
        with atomic_path(folder.summary_path(suffix)) as temporary:
            write(temporary)
    return table


@contextmanager
def dask_client(scheduler: str | Scheduler | None = None, workers: int | None = None, cluster: str | None = None,
                spec: ClusterSpec | None = None):
    """A Dask client: on an existing scheduler (e.g. tcp://10.0.0.5:8786; a Scheduler sets how long to wait for
    it, fessim.execution.cluster.parse_scheduler), on batch jobs (cluster
    "slurm", "pbs", "sge" or "lsf", configured by spec: fessim.execution.cluster), or on a local cluster of
    `workers` single-threaded worker processes (default: one per core); closed afterwards."""
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler and cluster not in (None, "local"):
        raise ScenarioError(f"--scheduler and --cluster {cluster}: give one of them")
    check_local_workers(workers)
    if scheduler:
        with connect(scheduler if isinstance(scheduler, Scheduler) else parse_scheduler(scheduler)) as client:
            yield client
        return
    if cluster not in (None, "local"):
        with batch_client(cluster, spec or ClusterSpec()) as client:
            yield client
        return
    # Dask's statistical profiler samples each worker's stack every 10 ms: 2-3 % of a reduced study's CPU, for a
    # dashboard page nobody opens here
    with dask.config.set({"distributed.worker.profile.enabled": False}), \
            LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                         dashboard_address=":0") as local, Client(local) as client:
        yield client


def compute_runs(client, scenarios_and_folders: list[tuple[Scenario, Path]],
                 on_done: Callable[[Path], None] = lambda folder: None,
                 shared_disk: str | bool = "auto", inline_limit_bytes: int = INLINE_LIMIT_BYTES,
                 chunk_bytes: int = CHUNK_BYTES, replay: bool = True) -> int:
    """Simulate every scenario whose folder holds no final status; return how many were computed.

    replay: False leaves each run's figure.png and states.sto out (a tuning's individuals, read for their cost
    only: the figure is a third of a short reduced run's CPU, the states file another 8 %).
    Every connected worker's environment is checked first (WorkerMismatch, nothing submitted);
    a worker that joins later checks itself before its first run. Files that come home are written
    by fessim.execution.results_home (inline_limit_bytes, chunk_bytes: as there). on_done is called with each
    folder once its run is finished and its files are in place. A run whose worker is lost, even
    while its files come home, is given to another worker; one that lost three workers stays
    pending for the next resume. Ctrl-C cancels what is running.
    """
    from dask.distributed import as_completed
    from distributed.scheduler import KilledWorker

    pending = [(s, Path(f).absolute()) for s, f in scenarios_and_folders if final_status(f) is None]
    if not pending:
        return 0
    expected = software_environment()
    check_workers(client, expected)
    runs_dirs = {folder.parent for _, folder in pending}
    tokens = {runs_dir: write_token(runs_dir) for runs_dir in runs_dirs}
    futures: dict[Any, tuple[Scenario, Path, int]] = {}

    def submit(scenario: Scenario, folder: Path, attempt: int):
        future = client.submit(execute_run, scenario.model_dump(mode="json"), str(folder), scenario.digest(),
                               tokens[folder.parent], shared_disk, expected, inline_limit_bytes, replay,
                               key=f"fessim-run-{folder.name}-{scenario.digest()[:8]}-{attempt}", pure=False,
                               retries=2)
        futures[future] = (scenario, folder, attempt)
        return future

    try:
        running = as_completed([submit(scenario, folder, 0) for scenario, folder in pending])
        for future in running:
            scenario, folder, attempt = futures[future]
            try:
                outcome = future.result()
            except KilledWorker:
                continue  # three workers died running it: pending, computed again on resume
            if outcome["stop"]:
                raise WorkerMismatch(outcome["stop"])
            if outcome["files"] is not None:
                try:
                    bring_home(client, folder, outcome, chunk_bytes)
                except TransferFailed:
                    if attempt < 2:
                        running.add(submit(scenario, folder, attempt + 1))
                    continue
            future.release()
            on_done(folder)
    finally:
        client.cancel(list(futures))
        for runs_dir in runs_dirs:
            remove_token(runs_dir)
    return len(pending)


def run_study(runs: list[StudyRun], study_dir: Path, scheduler: str | None = None,
              workers: int | None = None, on_progress: Callable[[int, int], None] = lambda done, total: None,
              cluster: str | None = None, spec: ClusterSpec | None = None) -> tuple[pd.DataFrame, int]:
    """Compute every unfinished run on Dask; return the summary and how many runs were computed.

    scheduler / workers / cluster / spec: as dask_client (spec.shared_disk: as execute_run).
    Ctrl-C cancels what is running; finished runs are kept.
    """
    study_dir = Path(study_dir)
    StudyFolder(study_dir).create()
    items = [(run.scenario, run_folder(study_dir, run)) for run in runs]
    done = sum(final_status(folder) is not None for _, folder in items)
    on_progress(done, len(runs))
    computed = 0
    if done < len(runs):
        def finished(folder: Path) -> None:
            nonlocal done
            done += 1
            write_summary(study_dir, runs)
            on_progress(done, len(runs))

        with dask_client(scheduler, workers, cluster, spec) as client:
            computed = compute_runs(client, items, finished, (spec or ClusterSpec()).shared_disk)
    return write_summary(study_dir, runs), computed
