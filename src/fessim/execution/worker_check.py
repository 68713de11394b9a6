"""The worker environment check: a Dask worker runs a study's runs only if it has this computer's
fessim, scenario hash scheme, OpenSim and Python; else the study stops with one line naming the
worker and the difference.

The hash scheme is checked by hashing a reference scenario: a worker whose fessim names the same
scenario's folder differently (another version, or other defaults) would write runs the client
cannot find. Python is compared by its minor version (3.11): patch releases change no result.
"""

from __future__ import annotations

import platform
from typing import Any

REFERENCE_SCENARIO = {"exercise": "cycling", "duration_s": 1.0}


class WorkerMismatch(RuntimeError):
    """A worker cannot take part in the study; the message is one line naming it and why."""


def environment() -> dict[str, str]:
    """What this process would run a scenario with: fessim, hash scheme, OpenSim, Python."""
    import opensim

    import fessim
    from fessim.config.scenario import build_scenario

    return {"fessim": fessim.__version__,
            "scenario hash scheme": "sha256 " + build_scenario(REFERENCE_SCENARIO).digest()[:12],
            "OpenSim": opensim.GetVersion(),
            "Python": ".".join(platform.python_version_tuple()[:2])}


def differences(expected: dict[str, str], found: dict[str, str]) -> str | None:
    """'fessim 9.9 there, 0.1.0 here; ...' for every entry that differs, or None."""
    differ = [f"{name} {found.get(name, 'missing')} there, {value} here"
              for name, value in expected.items() if found.get(name) != value]
    return "; ".join(differ) or None


def mismatch_line(worker: str, difference: str) -> str:
    return f"worker {worker} differs from this computer: {difference}; install the same fessim there"


def this_worker_address() -> str:
    """The address of the Dask worker running this code."""
    from distributed import get_worker

    return get_worker().address


def this_worker() -> str:
    """The address (and name, when it has one) of the Dask worker running this code."""
    from distributed import get_worker

    worker = get_worker()
    return worker.address if str(worker.name) == worker.address else f"{worker.address} ({worker.name})"


def check_here(expected: dict[str, str]) -> str | None:
    """Inside a task: the one-line mismatch of this worker, or None."""
    difference = differences(expected, environment())
    return mismatch_line(this_worker(), difference) if difference else None


def check_workers(client: Any, expected: dict[str, str]) -> None:
    """Ask every worker now connected for its environment; WorkerMismatch on the first that differs
    (or cannot even report one)."""
    reports = client.run(environment, on_error="return")
    names = {address: info.get("name") for address, info in client.scheduler_info()["workers"].items()}
    for address in sorted(reports):
        name = names.get(address)
        worker = address if name in (None, address) else f"{address} ({name})"
        report = reports[address]
        if isinstance(report, BaseException):
            raise WorkerMismatch(f"worker {worker} cannot report its environment: "
                                 f"{type(report).__name__}: {report}")
        difference = differences(expected, report)
        if difference:
            raise WorkerMismatch(mismatch_line(worker, difference))
