"""fessim: design, tune and test controllers of FES cycling and rowing on OpenSim models.

`simulate`, `build_scenario`, `load_scenario`, `Scenario` and `Run` load OpenSim when first used,
so the controllers (fessim.controllers) import without it.
"""

from importlib import import_module

__version__ = "0.2.0"

_LAZY = {"simulate": "fessim.sim.loop", "Run": "fessim.store.results_folder", "Scenario": "fessim.config.scenario",
         "build_scenario": "fessim.config.scenario", "load_scenario": "fessim.config.scenario"}
__all__ = [*_LAZY, "__version__"]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fessim' has no attribute {name!r}")
