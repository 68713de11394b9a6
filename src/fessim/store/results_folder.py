"""The results folder of one run: everything needed to read, plot, replay and reproduce it.

    scenario.toml   the scenario as run, defaults included
    model.osim      the built OpenSim model
    trace.parquet   every signal at every control step (trace.csv on request)
    states.sto      the OpenSim states at every control instant, for replay in the OpenSim GUI (not in a
                    tuning's individuals, read for their cost only)
    metrics.json    status, failure reason, wall time, every metric, and the size and SHA-256 of
                    each file above with the trace's row count, so a reuse can check them
    figure.png      the run laid out like the thesis's Figure 5.7 (cycling) or 6.3 (rowing) (not in a
                    tuning's individuals either)
    opensim.log     OpenSim's own log of the run (not checked on reuse: it is no result)
    animation.gif   on request (`fessim animate`, `fessim run --animate`): drawn from the files
                    above, not recorded in metrics.json

metrics.json is written last and atomically: a folder without a final one holds no finished run.
ResultsFolder is the only code that knows this layout: every reader and writer goes through it.
`Run`, what a simulation returns, lives beside it: a run with a folder reads its trace from there.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable

import pandas as pd
import pyarrow.parquet as pq

from fessim.core.atomic import atomic_path, write_text_atomically
from fessim.store.trace import read_trace

if TYPE_CHECKING:
    import opensim as osim

    from fessim.config.scenario import Scenario


class TransferFailed(RuntimeError):
    """A run's files did not come home whole: the worker holding them was lost, or a file's size or
    checksum is not the one the run recorded. The run is computed again."""


FINAL_STATUSES = {"completed", "failed"}
RECORDED_FILES = ("scenario.toml", "model.osim", "trace.parquet", "trace.csv", "states.sto", "figure.png")


def file_record(path: Path) -> dict[str, int | str]:
    """A file's size (bytes) and SHA-256."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while chunk := stream.read(1 << 20):
            digest.update(chunk)
    return {"bytes": path.stat().st_size, "sha256": digest.hexdigest()}


def folder_problem(path: Path) -> str | None:
    """Why fessim cannot write a results folder at `path` (one line), or None; checked before a run
    starts, by creating the folder and a file in it."""
    path = Path(path)
    try:
        if path.exists() and not path.is_dir():
            return f"{path} is a file, not a folder"
    except OSError as error:  # e.g. a name too long for the file system
        return f"cannot write in {path}: {error.strerror or type(error).__name__}"
    probe = path / ".fessim-write-check"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        return f"cannot write in {path}: {error.strerror or type(error).__name__}"
    return None


@dataclass
class Run:
    """The outcome of one simulation: its trace, metrics and how it ended.

    status: 'completed', 'failed' (OpenSim could not go on) or 'interrupted' (Ctrl-C).
    trace: every signal at every control step; for a run with a results folder it is read from
    the folder's trace.parquet when first asked for (summary: the columns the measures read).
    """

    scenario: "Scenario"
    summary: pd.DataFrame
    metrics: dict[str, float]
    status: str
    reason: str | None = None
    wall_time_s: float = 0.0
    folder: Path | None = None
    masses: dict = field(default_factory=dict)
    _trace: pd.DataFrame | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    @property
    def trace(self) -> pd.DataFrame:
        if self._trace is None:
            self._trace = ResultsFolder(self.folder).trace() if self.folder else self.summary
        return self._trace


class ResultsFolder:
    """A run's folder: written (inputs when the run starts, outputs when it ends however it ends)
    and read (metrics.json, the check that every file is as the run wrote it, the trace)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.trace_path = self.path / "trace.parquet"  # streamed by the loop (fessim.store.trace)
        self.states_path = self.path / "states.sto"  # streamed by the loop (fessim.sim.states_file)
        self.log_path = self.path / "opensim.log"  # OpenSim's own messages (fessim.sim.opensim_log)
        self.metrics_path = self.path / "metrics.json"
        self.model_path = self.path / "model.osim"
        self.animation_path = self.path / "animation.gif"  # fessim animate's default

    def read_metrics(self) -> tuple[object, str | None]:
        """(metrics.json's parsed content, None), or (None, why it cannot be read, in one line).
        Checks no other file: `finished` does, before a run is reused."""
        try:
            content = json.loads(self.metrics_path.read_bytes().decode("utf-8"))
        except FileNotFoundError:
            return None, "no metrics.json"
        except (UnicodeDecodeError, json.JSONDecodeError, OSError) as error:
            return None, f"metrics.json is unreadable ({type(error).__name__})"
        return content, None

    def finished(self, scenario_hash: str | None = None) -> tuple[dict | None, str | None]:
        """(metrics.json's content, None) when the folder holds a finished run (of that scenario
        hash, when given) whose files are all as metrics.json recorded them; else (None, why not,
        in one line)."""
        content, why_not = self.read_metrics()
        if content is None:
            return None, why_not
        if not isinstance(content, dict) or content.get("status") not in FINAL_STATUSES:
            status = content.get("status") if isinstance(content, dict) else None
            return None, f"the run did not finish (status {status!r})"
        if scenario_hash is not None and content.get("scenario_hash") != scenario_hash:
            return None, "it holds another scenario"
        files = content.get("files")
        if not isinstance(files, dict):
            return None, "metrics.json records no files (an older fessim wrote it)"
        for name, recorded in files.items():
            path = self.path / name
            if not path.is_file():
                return None, f"{name} is missing"
            if path.stat().st_size != recorded.get("bytes") or file_record(path) != recorded:
                return None, f"{name} is not the file the run wrote (size or checksum differs)"
        if "trace.parquet" in files:
            try:
                rows = pq.read_metadata(self.trace_path).num_rows
            except Exception as error:  # noqa: BLE001 - any unreadable trace means: recompute
                return None, f"trace.parquet is unreadable ({type(error).__name__})"
            if rows != content.get("trace_rows"):
                return None, f"trace.parquet holds {rows} rows, not the {content.get('trace_rows')} recorded"
        return content, None

    def differs_from_record(self, name: str) -> bool:
        """True when metrics.json records the file `name` and the file's size or SHA-256 is not that
        record (cut short, or replaced); False when it matches or nothing recorded it."""
        content, _ = self.read_metrics()
        files = content.get("files") if isinstance(content, dict) else None
        recorded = files.get(name) if isinstance(files, dict) else None
        path = self.path / name
        if recorded is None or not path.is_file():
            return False
        return path.stat().st_size != recorded.get("bytes") or file_record(path) != recorded

    def final_status(self) -> str | None:
        """'completed' or 'failed' when the folder holds a finished run whose files are as it wrote
        them, else None (to compute it again)."""
        content, _ = self.finished()
        return content["status"] if content else None

    def has_trace(self) -> bool:
        return self.trace_path.is_file()

    def trace(self, summary: bool = False) -> pd.DataFrame:
        """The run's trace (summary: the columns the measures read); FileNotFoundError without one."""
        return read_trace(self.trace_path, summary=summary)

    def scenario_document(self) -> dict:
        """scenario.toml as the run wrote it, as a plain document."""
        return tomllib.loads((self.path / "scenario.toml").read_text())

    def start(self, scenario: "Scenario", model: "osim.Model") -> None:
        self.path.mkdir(parents=True, exist_ok=True)
        scenario.write_toml(self.path / "scenario.toml")
        model.printToXML(str(self.path / "model.osim"))
        self._write_json({"status": "running", "scenario_hash": scenario.digest()})

    def finish(self, run: "Run", plot: Callable | None, csv: bool = False) -> None:
        """Write the figure (drawn by `plot`; None: no figure), the CSV trace on request and, last, metrics.json.

        The trace and the states are already there: the loop streams them."""
        if csv:
            run.trace.to_csv(self.path / "trace.csv", index=False)
        if plot and len(run.summary):
            plot(run.summary, self.path / "figure.png", title=figure_title(run.scenario, run.status))
        self._write_json({
            "status": run.status,
            "reason": run.reason,
            "scenario_hash": run.scenario.digest(),
            "stimulation_model": run.scenario.stimulation_model,
            "engine": run.scenario.simulation.engine,
            "wall_time_s": run.wall_time_s,
            "simulated_time_s": float(run.summary["time_s"].iloc[-1] + run.scenario.simulation.control_period_s)
            if len(run.summary) else 0.0,
            "metrics": {k: (None if math.isnan(v) else v) for k, v in run.metrics.items()},
            **({"masses": run.masses} if run.masses else {}),
            "trace_rows": len(run.summary),
            "files": {name: file_record(self.path / name) for name in RECORDED_FILES
                      if (self.path / name).is_file()},
        })

    def mark_failed(self, scenario: "Scenario", reason: str) -> None:
        """Record a run that could not even start or crashed outside OpenSim."""
        self.path.mkdir(parents=True, exist_ok=True)
        self._write_json({"status": "failed", "reason": reason, "scenario_hash": scenario.digest(),
                          "wall_time_s": 0.0, "simulated_time_s": 0.0, "metrics": {}, "files": {}})

    def write_returned(self, files: dict[str, bytes], streams: dict[str, Iterable[bytes]] | None = None) -> None:
        """Write a run's returned files (whole, or streamed in chunks) into its folder, metrics.json last.

        Until metrics.json is renamed into place the folder holds no finished run; files of an earlier
        attempt that the run did not write again are removed, so the folder holds this run only; a file
        whose size or SHA-256 is not the one metrics.json records raises TransferFailed before it is."""
        streams = dict(streams or {})
        names = [*files, *streams]
        for name in names:
            if name != Path(name).name or name.startswith(".") or name in {"", ".."}:
                raise ValueError(f"a worker returned a file named {name!r}")
        if "metrics.json" not in files:
            raise ValueError("a worker returned a run without metrics.json")
        records = json.loads(files["metrics.json"].decode("utf-8")).get("files") or {}
        folder = self.path
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "metrics.json").unlink(missing_ok=True)
        for stale in folder.iterdir():
            if stale.is_file() and stale.name not in names:
                stale.unlink()
        for name in sorted(names, key=lambda n: n == "metrics.json"):
            digest, size = hashlib.sha256(), 0
            with atomic_path(folder / name) as temporary:
                with open(temporary, "wb") as stream:
                    for chunk in streams[name] if name in streams else [files[name]]:
                        stream.write(chunk)
                        digest.update(chunk)
                        size += len(chunk)
                recorded = records.get(name)
                if recorded is not None and recorded != {"bytes": size, "sha256": digest.hexdigest()}:
                    raise TransferFailed(f"{name} came home with {size} bytes and another checksum than the run recorded")

    def _write_json(self, content: dict) -> None:
        """Write metrics.json atomically: a killed process never leaves half a file."""
        write_text_atomically(self.path / "metrics.json", json.dumps(content, indent=2) + "\n")


def figure_title(scenario: "Scenario", status: str) -> str:
    """A run figure's title: the controller, the FES model and the engine when not the defaults, the status."""
    parts = [scenario.controller.name]
    if scenario.stimulation_model != "excitation":
        parts.append(scenario.stimulation_model)
    if scenario.simulation.engine != "opensim":
        parts.append(f"{scenario.simulation.engine} engine")
    return f"{', '.join(parts)} ({status})"
