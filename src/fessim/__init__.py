"""fessim: design, tune and test controllers of FES cycling and rowing on OpenSim models.

`simulate`, `build_scenario`, `load_scenario`, `Scenario` and `Run` load OpenSim when first used,
so the controllers (fessim.controllers) import without it.
"""

from importlib import import_module

__version__ = "0.2.0"

_LAZY = {"simulate": "fessim.loop", "Run": "fessim.results", "Scenario": "fessim.scenario",
         "build_scenario": "fessim.scenario", "load_scenario": "fessim.scenario"}
__all__ = [*_LAZY, "__version__"]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fessim' has no attribute {name!r}")
