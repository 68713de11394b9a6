"""Pareto non-domination of minimised objectives under constraints, and the hypervolume.

A point is feasible when every constraint value is <= 0. The front is the feasible points no other
feasible point dominates (as good in every objective and better in one). The hypervolume is taken in
a fixed frame, so generations compare: each objective shifted by `ideal` and divided by `scale`
(from the first generation with feasible points: their minimum and range), the reference point at
1.1 in every normalised objective; points beyond it add nothing.
"""

from __future__ import annotations

import numpy as np
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

HYPERVOLUME_REFERENCE = 1.1  # in each normalised objective


def feasible(violations: np.ndarray) -> np.ndarray:
    """Rows whose every constraint value is <= 0 (all rows when there are no constraints)."""
    violations = np.asarray(violations, dtype=float)
    if violations.ndim < 2 or violations.shape[1] == 0:
        return np.ones(len(violations), dtype=bool)
    return np.all(violations <= 0.0, axis=1)


def dominates(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether minimised objectives a dominate b: a <= b everywhere and a < b somewhere."""
    return bool(np.all(a <= b) and np.any(a < b))


def front_mask(objectives: np.ndarray, violations: np.ndarray) -> np.ndarray:
    """Rows on the feasible Pareto front (objectives minimised; one row per point)."""
    objectives = np.asarray(objectives, dtype=float)
    mask = np.zeros(len(objectives), dtype=bool)
    candidates = np.flatnonzero(feasible(violations))
    if candidates.size:
        first = NonDominatedSorting().do(objectives[candidates], only_non_dominated_front=True)
        mask[candidates[first]] = True
    return mask


def hypervolume_frame(objectives: np.ndarray, violations: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(ideal, scale) of the feasible rows: their minimum and range per objective (a zero range: 1);
    None when no row is feasible."""
    rows = np.asarray(objectives, dtype=float)[feasible(violations)]
    if not len(rows):
        return None
    ideal = rows.min(axis=0)
    span = rows.max(axis=0) - ideal
    return ideal, np.where(span > 0, span, 1.0)


def hypervolume(objectives: np.ndarray, violations: np.ndarray, ideal: np.ndarray, scale: np.ndarray) -> float:
    """Hypervolume of the feasible front in the frame (ideal, scale), reference point 1.1 each
    (a unit cube of normalised objectives is 1)."""
    mask = front_mask(objectives, violations)
    if not mask.any():
        return 0.0
    normalised = (np.asarray(objectives, dtype=float)[mask] - ideal) / scale
    reference = np.full(normalised.shape[1], HYPERVOLUME_REFERENCE)
    return float(HV(ref_point=reference)(normalised))
