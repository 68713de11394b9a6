"""Centroid defuzzification, compiled: scikit-fuzzy's `centroid` (skfuzzy.defuzzify.defuzz), the same
arithmetic in the same order, so the same float to the last bit (tests/test_fuzzy.py checks it).

scikit-fuzzy's is a Python loop over the universe: 0.47 ms a call on the 201-point output universe, more
than the reduced plant's whole control step; this one costs about a microsecond.
"""

from __future__ import annotations

import numba
import numpy as np

EPS = float(np.finfo(float).eps)


@numba.njit(cache=True)
def centroid(x: np.ndarray, mfx: np.ndarray) -> float:
    """The centroid of the piecewise-linear membership mfx over x (x's unit): each segment's exact
    area (a rectangle, a triangle or a trapezoid) and its centroid, summed in order."""
    if x.size == 1:
        return x[0] * mfx[0] / max(mfx[0], EPS)
    sum_moment_area = 0.0
    sum_area = 0.0
    for i in range(1, x.size):
        x1, x2, y1, y2 = x[i - 1], x[i], mfx[i - 1], mfx[i]
        if (y1 == 0.0 and y2 == 0.0) or x1 == x2:
            continue  # zero height or width
        if y1 == y2:  # rectangle
            moment = 0.5 * (x1 + x2)
            area = (x2 - x1) * y1
        elif y1 == 0.0:  # triangle, height y2
            moment = 2.0 / 3.0 * (x2 - x1) + x1
            area = 0.5 * (x2 - x1) * y2
        elif y2 == 0.0:  # triangle, height y1
            moment = 1.0 / 3.0 * (x2 - x1) + x1
            area = 0.5 * (x2 - x1) * y1
        else:
            moment = (2.0 / 3.0 * (x2 - x1) * (y2 + 0.5 * y1)) / (y1 + y2) + x1
            area = 0.5 * (x2 - x1) * (y1 + y2)
        sum_moment_area += moment * area
        sum_area += area
    return sum_moment_area / max(sum_area, EPS)
