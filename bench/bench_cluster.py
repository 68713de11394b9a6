"""Wall time of a 4-run study on a local cluster against the same study on a worker that cannot see
the study folder (a real `dask scheduler` and `dask worker` on loopback, the worker in a mount
namespace where the study folder is an empty tmpfs: every run's files come home). One worker each,
one measurement each, the workers started and OpenSim imported before the clock starts, and the
size of what came home.

    python bench/bench_cluster.py [--duration 0.3]

Needs `unshare` (a mount namespace) to hide the study folder from the worker.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dask.distributed import Client, LocalCluster

from fessim.execution.study import run_folder, run_study, study_runs

DASK = str(Path(sys.executable).parent / "dask")


def four_runs(duration_s: float):
    return study_runs({"base": {"duration_s": duration_s}, "grid": [{
        "controllers": ["qh-manual", "qh-pi2"], "seeds": [0, 1],
        "environments": {"noise": {"noise": {"enabled": True}}}}]})


def timed_study(runs, study: Path, **where) -> float:
    started = time.perf_counter()
    table, computed = run_study(runs, study, **where)
    assert computed == len(runs) and (table.status == "completed").all(), table
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=0.3, help="each run's simulated time (s)")
    duration_s = parser.parse_args().duration
    runs = four_runs(duration_s)
    with tempfile.TemporaryDirectory() as root:
        root = Path(root)
        with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
            with Client(cluster) as client:
                client.run(lambda: __import__("fessim.sim.loop"))  # both workers started, OpenSim imported
            local_s = timed_study(runs, root / "local", scheduler=cluster.scheduler_address)
        client_side, worker_side = root / "client", root / "worker"
        client_side.mkdir()
        worker_side.mkdir()
        scheduler_file = root / "scheduler.json"
        scheduler = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--scheduler-file", str(scheduler_file)], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, start_new_session=True)
        worker = None
        try:
            while not scheduler_file.exists():
                time.sleep(0.1)
            address = json.loads(scheduler_file.read_text())["address"]
            worker = subprocess.Popen(
                ["unshare", "-rm", "sh", "-c", 'mount -t tmpfs tmpfs "$0" && exec "$@"', str(client_side),
                 DASK, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"],
                cwd=worker_side, env={**os.environ, "TMPDIR": str(worker_side)}, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL, start_new_session=True)
            with Client(address) as client:
                client.wait_for_workers(1, timeout=90)
                client.run(lambda: __import__("fessim.sim.loop"))
            remote_s = timed_study(runs, client_side / "study", scheduler=address)
        finally:
            for process in (worker, scheduler):
                if process is not None:
                    os.killpg(process.pid, signal.SIGTERM)
                    process.wait(timeout=30)
        home_bytes = sum(p.stat().st_size for run in runs for p in run_folder(client_side / "study", run).iterdir())
        states_bytes = sum((run_folder(client_side / "study", run) / "states.sto").stat().st_size for run in runs)
    print(f"4 runs of {duration_s:g} s, one worker each:")
    print(f"  local cluster (shared disk, in place):   {local_s:6.1f} s wall")
    print(f"  loopback worker without the study folder: {remote_s:6.1f} s wall "
          f"({home_bytes / 1e6:.1f} MB came home, {states_bytes / 1e6:.1f} MB of it states.sto)")


if __name__ == "__main__":
    main()
