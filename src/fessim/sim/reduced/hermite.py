"""Cubic Hermite interpolation on uniform grids, compiled with numba (values and slopes at nodes).

A table is an array (..., n, 2) of [value, slope] at x_k = x0 + k * dx. `clamped_linear` tables
continue as straight lines beyond their ends (as OpenSim's smooth segmented curves do beyond their
domain); `periodic` tables wrap with period n * dx.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def hermite(y0: float, d0: float, y1: float, d1: float, width: float, s: float) -> tuple[float, float]:
    """Value and derivative at fraction s in [0, 1] of an interval of `width` between two nodes."""
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    value = h00 * y0 + h10 * width * d0 + h01 * y1 + h11 * width * d1
    g00 = 6 * s2 - 6 * s
    g10 = 3 * s2 - 4 * s + 1
    g01 = -6 * s2 + 6 * s
    g11 = 3 * s2 - 2 * s
    slope = (g00 * y0 + g01 * y1) / width + g10 * d0 + g11 * d1
    return value, slope


@numba.njit(cache=True)
def clamped_linear(table: np.ndarray, x0: float, dx: float, x: float) -> tuple[float, float]:
    """Value and slope of a table (n, 2) at x, straight lines beyond its ends."""
    n = table.shape[0]
    position = (x - x0) / dx
    if position <= 0.0:
        return table[0, 0] + table[0, 1] * (x - x0), table[0, 1]
    if position >= n - 1:
        return table[n - 1, 0] + table[n - 1, 1] * (x - x0 - (n - 1) * dx), table[n - 1, 1]
    k = int(position)
    return hermite(table[k, 0], table[k, 1], table[k + 1, 0], table[k + 1, 1], dx, position - k)


@numba.njit(cache=True)
def periodic_node(q: float, dx: float, n: int) -> tuple[int, float]:
    """Interval index and fraction of angle q on a periodic grid of n nodes dx apart."""
    position = (q / dx) % n
    k = int(position)
    if k >= n:  # rounding of a tiny negative q
        k = n - 1
    return k, position - k


@numba.njit(cache=True)
def periodic(table: np.ndarray, dx: float, q: float) -> tuple[float, float]:
    """Value and slope of a periodic table (n, 2) at angle q."""
    n = table.shape[0]
    k, s = periodic_node(q, dx, n)
    k1 = k + 1 if k + 1 < n else 0
    return hermite(table[k, 0], table[k, 1], table[k1, 0], table[k1, 1], dx, s)
