"""The parameter space a tuning searches: named real parameters, each with (low, high) bounds.

Names are flat. A controller-law parameter keeps its constructor name ("kp"); an FSC window
bound is "windows_deg.<group>.<index>" ("windows_deg.RQ.0" is the start of the right
quadriceps window, index 1 its end, in degrees). The caller maps names to scenario fields.
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping

import numpy as np

WINDOW_PREFIX = "windows_deg"


def window_bound_name(group: str, index: int) -> str:
    """Name of a window bound: window_bound_name('RQ', 0) == 'windows_deg.RQ.0' (0 start, 1 end)."""
    if index not in (0, 1):
        raise ValueError(f"window bound index must be 0 (start) or 1 (end), got {index}")
    return f"{WINDOW_PREFIX}.{group}.{index}"


def parse_window_bound(name: str) -> tuple[str, int] | None:
    """(group, index) of a window-bound name, or None for a controller-law parameter."""
    parts = name.split(".")
    if len(parts) == 3 and parts[0] == WINDOW_PREFIX and parts[2] in ("0", "1"):
        return parts[1], int(parts[2])
    return None


def window_bounds(groups: Iterable[str],
                  bounds_deg: tuple[float, float] = (0.0, 360.0)) -> dict[str, tuple[float, float]]:
    """Start and end bounds (deg) of each right-leg group's window, e.g. groups ('RQ', 'RH')."""
    return {window_bound_name(group, index): bounds_deg for group in groups for index in (0, 1)}


class ParameterSpace:
    """An ordered box of named real parameters; vectors follow the order of `names`.

    bounds: {name: (low, high)} with finite low < high, in each parameter's own unit.
    """

    def __init__(self, bounds: Mapping[str, tuple[float, float]]):
        if not bounds:
            raise ValueError("a parameter space needs at least one parameter")
        checked: dict[str, tuple[float, float]] = {}
        for name, pair in bounds.items():
            low, high = (float(v) for v in pair)
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ValueError(f"parameter {name!r} needs finite bounds low < high, got {list(pair)}")
            checked[name] = (low, high)
        self.bounds = checked
        self.names = tuple(checked)
        self.lows = np.array([low for low, _ in checked.values()])
        self.highs = np.array([high for _, high in checked.values()])

    @property
    def dimension(self) -> int:
        """Number of parameters."""
        return len(self.names)

    def subset(self, names: Iterable[str]) -> ParameterSpace:
        """The space of the chosen names only (their order); ValueError names an unknown one."""
        names = list(names)
        unknown = [n for n in names if n not in self.bounds]
        if unknown:
            raise ValueError(f"unknown parameter {unknown[0]!r}; known: {', '.join(self.names)}")
        return ParameterSpace({n: self.bounds[n] for n in names})

    def to_vector(self, params: Mapping[str, float]) -> np.ndarray:
        """The values of `params` in the order of `names`; ValueError if a name is missing or extra."""
        if set(params) != set(self.names):
            raise ValueError(f"parameters {sorted(params)} do not match the space {sorted(self.names)}")
        return np.array([float(params[n]) for n in self.names])

    def to_dict(self, vector: Iterable[float]) -> dict[str, float]:
        """{name: value} of a vector in the order of `names`."""
        values = [float(v) for v in vector]
        if len(values) != self.dimension:
            raise ValueError(f"vector has {len(values)} values, the space has {self.dimension}")
        return dict(zip(self.names, values))

    def clip(self, vectors: np.ndarray) -> np.ndarray:
        """Vectors (one per row, or a single one) clipped into the bounds."""
        return np.clip(vectors, self.lows, self.highs)

    def contains(self, vector: Iterable[float]) -> bool:
        """True when every value lies within its bounds (inclusive)."""
        values = np.asarray(list(vector), dtype=float)
        return bool(np.all(values >= self.lows) and np.all(values <= self.highs))

    def to_unit(self, vectors: np.ndarray) -> np.ndarray:
        """Vectors mapped to [0, 1] per parameter (low -> 0, high -> 1)."""
        return (np.asarray(vectors, dtype=float) - self.lows) / (self.highs - self.lows)

    def from_unit(self, unit_vectors: np.ndarray) -> np.ndarray:
        """Inverse of to_unit."""
        return self.lows + np.asarray(unit_vectors, dtype=float) * (self.highs - self.lows)

    def to_json(self) -> dict[str, list[float]]:
        """{name: [low, high]}, JSON-serialisable; ParameterSpace(space.to_json()) rebuilds it."""
        return {name: [low, high] for name, (low, high) in self.bounds.items()}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ParameterSpace) and list(self.bounds.items()) == list(other.bounds.items())

    def __repr__(self) -> str:
        return f"ParameterSpace({self.bounds})"
