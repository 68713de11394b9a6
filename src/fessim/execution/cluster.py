"""Batch clusters: `--cluster slurm` (or pbs, sge, lsf) runs a study's or a tuning's workers as
batch jobs through dask-jobqueue, configured by the file's `[cluster]` table:

    [cluster]
    queue = "short"            # partition / queue (default: the system's)
    account = "fes-lab"        # account or project to charge (optional)
    cores = 4                  # cores per job: one single-threaded worker per core
    memory = "8GiB"            # memory per job (required)
    walltime = "02:00:00"      # per job
    jobs = 10                  # at most this many jobs at once
    prologue = ["source ~/fessim/.venv/bin/activate"]
    directives = []            # extra scheduler lines, e.g. "--constraint=intel"
    shared_disk = "auto"       # "auto": test it; false: results always come home; true: require it

The workers follow the pending runs (dask's adapt, up to jobs x cores workers) and every job is
released when the study ends. A job killed at its walltime loses the runs in flight only: the
scheduler gives them to another worker. `shared_disk` applies to --scheduler and local runs too.
"""

from __future__ import annotations

import math
import os
import re
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from fessim.core.documents import ScenarioError, cut, one_line

BATCH_SYSTEMS = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster", "lsf": "LSFCluster"}
CLUSTER_KINDS = ("local", *BATCH_SYSTEMS)
ACCOUNT_ARGUMENT = {"slurm": "account", "pbs": "account", "sge": "project", "lsf": "project"}


class ClusterSpec(BaseModel):
    """The `[cluster]` table of a study or tuning file."""

    model_config = ConfigDict(extra="forbid", strict=True)

    queue: str | None = None
    account: str | None = None
    cores: int = Field(1, ge=1, le=1024)
    memory: str | None = None
    walltime: str = "01:00:00"
    jobs: int = Field(1, ge=1, le=10_000)
    prologue: list[str] = []
    directives: list[str] = []
    interface: str | None = None
    local_directory: str | None = None
    python: str | None = None
    shared_disk: Literal["auto"] | bool = "auto"


def cluster_spec(table: Any) -> ClusterSpec:
    """The validated `[cluster]` table (empty when absent); ScenarioError naming the field."""
    if table is None:
        return ClusterSpec()
    if not isinstance(table, dict):
        raise ScenarioError(f"cluster: must be a table, got {type(table).__name__}")
    try:
        return ClusterSpec.model_validate(table)
    except ValidationError as error:
        raise ScenarioError(one_line(error, "cluster", ClusterSpec)) from None


def split_cluster(data: dict[str, Any]) -> tuple[dict[str, Any], ClusterSpec]:
    """(the file's data without its `[cluster]` table, the validated table)."""
    rest = {key: value for key, value in data.items() if key != "cluster"}
    return rest, cluster_spec(data.get("cluster"))


SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss")
DEFAULT_CONNECT_TIMEOUT_S = 10.0  # a scheduler that does not answer within it is bad input (--scheduler-timeout)
MAX_CONNECT_TIMEOUT_S = 3600.0
WORKERS_PER_CORE = 4  # --workers: at most this many local worker processes per core
_HOST = r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)"


@dataclass(frozen=True)
class Scheduler:
    """A Dask scheduler's address, parsed, and how long to wait for it to answer."""

    address: str
    timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S

    def __str__(self) -> str:
        return self.address


def parse_scheduler(text: str, timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S) -> Scheduler:
    """`[scheme://]host:port` (scheme tcp, tls, ws or wss; default tcp; port 1-65535) as a Scheduler;
    ScenarioError naming --scheduler (or --scheduler-timeout: more than 0, at most an hour) otherwise."""
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and 0 < timeout_s <= MAX_CONNECT_TIMEOUT_S):
        raise ScenarioError(f"--scheduler-timeout: {timeout_s!r} s is not a wait; give more than 0 and at most "
                            f"{MAX_CONNECT_TIMEOUT_S:g} s")
    scheme, separator, rest = text.strip().rpartition("://")
    scheme = scheme if separator else "tcp"
    match = re.fullmatch(_HOST + r":(?P<port>[0-9]{1,5})", rest)
    if scheme not in SCHEDULER_SCHEMES or match is None or not 1 <= int(match["port"]) <= 65535:
        raise ScenarioError(f"--scheduler: {cut(repr(text))} is not a scheduler address; give [scheme://]host:port "
                            f"(scheme {', '.join(SCHEDULER_SCHEMES)}; port 1-65535), e.g. tcp://10.0.0.5:8786")
    return Scheduler(f"{scheme}://{match['host']}:{int(match['port'])}", float(timeout_s))


def local_worker_limit() -> int:
    """The most local worker processes --workers may start: WORKERS_PER_CORE per core of this computer."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_local_workers(workers: int | None) -> None:
    """ScenarioError naming --workers unless it is None (one per core) or 1 to local_worker_limit()."""
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= local_worker_limit()):
        raise ScenarioError(f"--workers: {cut(repr(workers))} is not a number of local workers; give 1 to "
                            f"{local_worker_limit()} ({WORKERS_PER_CORE} per core here)")


def connect(scheduler: Scheduler):
    """A Dask client on the scheduler; ScenarioError (one line) when none answers within its timeout."""
    from dask.distributed import Client

    try:
        return Client(scheduler.address, timeout=scheduler.timeout_s)
    except (OSError, TimeoutError) as error:
        reason = " ".join(str(error).split()) or type(error).__name__
        raise ScenarioError(f"--scheduler {cut(scheduler.address)}: no Dask scheduler answered within "
                            f"{scheduler.timeout_s:g} s ({cut(reason)}); start one there, or wait longer with "
                            "--scheduler-timeout") from None


def batch_arguments(kind: str, spec: ClusterSpec) -> dict[str, Any]:
    """dask-jobqueue's arguments for the table: one single-threaded worker process per core."""
    if kind not in BATCH_SYSTEMS:
        raise ScenarioError(f"--cluster: unknown kind {kind!r}; use one of {', '.join(CLUSTER_KINDS)}")
    if spec.memory is None:
        raise ScenarioError(f"cluster field 'memory': required with --cluster {kind}, e.g. memory = \"8GiB\"")
    arguments: dict[str, Any] = {
        "cores": spec.cores, "processes": spec.cores, "memory": spec.memory, "walltime": spec.walltime,
        "job_script_prologue": list(spec.prologue), "job_extra_directives": list(spec.directives),
        "job_name": "fessim", "scheduler_options": {"dashboard_address": ":0"}}
    optional = {"queue": spec.queue, ACCOUNT_ARGUMENT[kind]: spec.account, "interface": spec.interface,
                "local_directory": spec.local_directory, "python": spec.python}
    arguments.update({name: value for name, value in optional.items() if value is not None})
    return arguments


def new_batch_cluster(kind: str, spec: ClusterSpec):
    """The dask-jobqueue cluster of the table, no job submitted yet."""
    import dask_jobqueue

    arguments = batch_arguments(kind, spec)
    try:
        return getattr(dask_jobqueue, BATCH_SYSTEMS[kind])(**arguments)
    except ValueError as error:  # e.g. a memory or walltime dask-jobqueue cannot parse
        raise ScenarioError(f"cluster: {error}") from None


def adapt_to_runs(cluster, spec: ClusterSpec):
    """Let the workers follow the pending runs, from no job up to spec.jobs; return dask's Adaptive."""
    return cluster.adapt(minimum_jobs=0, maximum_jobs=spec.jobs)


@contextmanager
def batch_client(kind: str, spec: ClusterSpec):
    """A client on an adaptive batch cluster; every job is released on leaving. ScenarioError when
    this computer cannot submit jobs (no sbatch, qsub or bsub on the PATH)."""
    import shutil

    import dask_jobqueue
    from dask.distributed import Client

    submit = getattr(dask_jobqueue, BATCH_SYSTEMS[kind]).job_cls.submit_command
    if shutil.which(submit) is None:
        raise ScenarioError(f"--cluster {kind}: {submit} is not on this computer's PATH; run fessim on a "
                            "login node of the cluster")
    with new_batch_cluster(kind, spec) as cluster:
        adapt_to_runs(cluster, spec)
        with Client(cluster) as client:
            yield client
