"""Choose one point of a Pareto front: the knee, or the best weighted sum.

Both work on the front's minimised objectives normalised to [0, 1] (0 the best value on the front,
1 the worst), so weights carry no units.

- knee: the point farthest on the ideal side of the hyperplane through the front's extreme points
  (each extreme the point best in one objective; Das 1999's normal-boundary knee). When the
  extremes do not span a plane (fewer distinct than objectives), the plane is sum(f) = 1, and the
  knee is the point of smallest normalised sum.
- weights: the point of smallest sum_i w_i f_i (w_i >= 0, not all zero); the first on ties.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np


def normalised(objectives: np.ndarray) -> np.ndarray:
    """Minimised objectives scaled per column to [0, 1] over the rows (a constant column: 0)."""
    objectives = np.asarray(objectives, dtype=float)
    low, high = objectives.min(axis=0), objectives.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    return (objectives - low) / span


def knee_index(objectives: np.ndarray) -> int:
    """Row of the knee of a front of minimised objectives (one row per point)."""
    f = normalised(objectives)
    extremes = f[np.argmin(f, axis=0)]
    try:
        normal = np.linalg.solve(extremes, np.ones(f.shape[1]))  # the plane normal . f = 1
    except np.linalg.LinAlgError:
        normal = np.ones(f.shape[1])
    if not np.all(np.isfinite(normal)):
        normal = np.ones(f.shape[1])
    distance = (1.0 - f @ normal) / np.linalg.norm(normal)  # positive on the ideal side
    return int(np.argmax(distance))


def weighted_index(objectives: np.ndarray, weights: Sequence[float]) -> int:
    """Row of the smallest weighted sum of normalised objectives; ValueError for bad weights."""
    w = np.asarray([float(x) for x in weights])
    f = normalised(objectives)
    if w.size != f.shape[1]:
        raise ValueError(f"--weights: give {f.shape[1]} weights, one per objective (got {w.size})")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise ValueError("--weights: every weight must be >= 0 and one > 0")
    return int(np.argmin(f @ w))
