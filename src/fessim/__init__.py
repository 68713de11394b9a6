"""fessim: design, tune and test controllers of FES cycling on OpenSim musculoskeletal models."""

__version__ = "0.1.0"

from fessim.loop import Run, simulate  # noqa: E402
from fessim.scenario import Scenario, build_scenario, load_scenario  # noqa: E402

__all__ = ["Run", "Scenario", "build_scenario", "load_scenario", "simulate", "__version__"]
