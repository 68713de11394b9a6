"""`fessim verify RUN_DIR`: a finished run computed again on the other engine (OpenSim referees the
reduced plant, and the reduced plant checks OpenSim), every metric side by side."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fessim.config.scenario import ScenarioError, build_scenario
from fessim.sim.loop import simulate
from fessim.store.results_folder import ResultsFolder, Run

OTHER_ENGINE = {"opensim": "reduced", "reduced": "opensim"}


@dataclass(frozen=True)
class MetricDifference:
    """One metric (its unit in its name) on the run's engine and on the other one."""

    name: str
    this: float
    other: float

    @property
    def difference(self) -> float:
        """other - this, in the metric's unit."""
        return self.other - self.this

    @property
    def relative(self) -> float:
        """|other - this| / |this| (NaN when this is 0 or either is NaN)."""
        return abs(self.difference) / abs(self.this) if self.this else math.nan


def verify(run_dir: Path, out_dir: Path | None = None, on_step=lambda t_s: None) -> tuple[str, Run, list[MetricDifference]]:
    """Run the scenario of the finished run in run_dir on the other engine, into out_dir (default:
    beside it, <name>-<engine>); return that engine, its run and every metric's difference.

    ScenarioError (one line) when run_dir holds no finished run."""
    folder = ResultsFolder(Path(run_dir))
    content, why_not = folder.finished()
    if content is None:
        raise ScenarioError(f"{run_dir}: no finished run to verify ({why_not})")
    document = folder.scenario_document()
    engine = document.get("simulation", {}).get("engine", "opensim")
    other = OTHER_ENGINE[engine]
    document.setdefault("simulation", {})["engine"] = other
    scenario = build_scenario(document, unused="collect")  # accepted when the run was made (a study's may warn)
    out = Path(out_dir) if out_dir else folder.path.with_name(f"{folder.path.name}-{other}")
    run = simulate(scenario, out_dir=out, on_step=on_step)
    recorded = content.get("metrics") or {}
    differences = [MetricDifference(name, _number(recorded[name]), _number(value))
                   for name, value in run.metrics.items() if name in recorded]
    return other, run, differences


def _number(value) -> float:
    return math.nan if value is None else float(value)
