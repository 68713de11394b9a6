"""The results folder of one run: everything needed to read, plot, replay and reproduce it.

    scenario.toml   the scenario as run, defaults included
    model.osim      the built OpenSim model
    trace.parquet   every signal at every control step (trace.csv on request)
    states.sto      the OpenSim states at every control instant, for replay in the OpenSim GUI
    metrics.json    status, failure reason, wall time and every metric
    figure.png      the run laid out like the thesis's Figure 5.7 (cycling) or 6.3 (rowing)
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import opensim as osim

if TYPE_CHECKING:
    from fessim.loop import Run
    from fessim.scenario import Scenario


class ResultsFolder:
    """Writes a run's folder: inputs when the run starts, outputs when it ends however it ends."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.trace_path = self.path / "trace.parquet"  # streamed by the loop (fessim.trace)
        self.states_path = self.path / "states.sto"  # streamed by the loop (fessim.states_file)

    def start(self, scenario: "Scenario", model: osim.Model) -> None:
        self.path.mkdir(parents=True, exist_ok=True)
        scenario.write_toml(self.path / "scenario.toml")
        model.printToXML(str(self.path / "model.osim"))
        self._write_json({"status": "running", "scenario_hash": scenario.digest()})

    def finish(self, run: "Run", plot: Callable, csv: bool = False) -> None:
        """Write the figure (drawn by `plot`), the CSV trace on request and, last, metrics.json.

        The trace and the states are already there: the loop streams them."""
        if csv:
            run.trace.to_csv(self.path / "trace.csv", index=False)
        if len(run.summary):
            plot(run.summary, self.path / "figure.png", title=f"{run.scenario.controller.name} ({run.status})")
        self._write_json({
            "status": run.status,
            "reason": run.reason,
            "scenario_hash": run.scenario.digest(),
            "stimulation_model": run.scenario.stimulation_model,
            "wall_time_s": run.wall_time_s,
            "simulated_time_s": float(run.summary["time_s"].iloc[-1] + run.scenario.simulation.control_period_s)
            if len(run.summary) else 0.0,
            "metrics": {k: (None if math.isnan(v) else v) for k, v in run.metrics.items()},
            **({"masses": run.masses} if run.masses else {}),
        })

    def mark_failed(self, scenario: "Scenario", reason: str) -> None:
        """Record a run that could not even start or crashed outside OpenSim."""
        self.path.mkdir(parents=True, exist_ok=True)
        self._write_json({"status": "failed", "reason": reason, "scenario_hash": scenario.digest(),
                          "wall_time_s": 0.0, "simulated_time_s": 0.0, "metrics": {}})

    def _write_json(self, content: dict) -> None:
        """Write metrics.json atomically: a killed process never leaves half a file."""
        temporary = self.path / ".metrics.json.tmp"
        temporary.write_text(json.dumps(content, indent=2) + "\n")
        os.replace(temporary, self.path / "metrics.json")
