"""Cubic Hermite interpolation on uniform grids, compiled with numba (values and slopes at nodes).

A table holds [value, slope] at x_k = x0 + k * dx in its last axis. Curve tables (K, n, 2)
continue as straight lines beyond their ends (as OpenSim's smooth segmented curves do beyond their
domain); periodic tables (n, 2) wrap with period n * dx. The functions index the full arrays
rather than take slices: a slice costs numba more than the interpolation (54 ns against 11 ns).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def hermite(y0: float, d0: float, y1: float, d1: float, width: float, s: float) -> tuple[float, float]:
    """Value and derivative at fraction s in [0, 1] of an interval of `width` between two nodes."""
    s2 = s * s
    s3 = s2 * s
    value = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * width * d0 + (3 * s2 - 2 * s3) * y1 \
        + (s3 - s2) * width * d1
    slope = (6 * s2 - 6 * s) * (y0 - y1) / width + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1
    return value, slope


@numba.njit(cache=True, inline="always")
def curve(tables: np.ndarray, c: int, x0: np.ndarray, dx: np.ndarray, x: float) -> tuple[float, float]:
    """Value and slope of curve table c (tables (K, n, 2)) at x, straight beyond its ends."""
    n = tables.shape[1]
    start = x0[c]
    width = dx[c]
    position = (x - start) / width
    if position <= 0.0:
        return tables[c, 0, 0] + tables[c, 0, 1] * (x - start), tables[c, 0, 1]
    if not position < n - 1:  # beyond the end, or NaN (which then stays NaN, inside the table)
        return tables[c, n - 1, 0] + tables[c, n - 1, 1] * (x - start - (n - 1) * width), tables[c, n - 1, 1]
    k = int(position)
    return hermite(tables[c, k, 0], tables[c, k, 1], tables[c, k + 1, 0], tables[c, k + 1, 1], width, position - k)


@numba.njit(cache=True, inline="always")
def periodic_node(q: float, dx: float, n: int) -> tuple[int, float]:
    """Interval index and fraction of angle q on a periodic grid of n nodes dx apart."""
    position = (q / dx) % n
    if not position < n:  # rounding of a tiny negative q, or NaN (which then stays NaN, inside the table)
        return n - 1, position - (n - 1)
    k = int(position)
    return k, position - k


@numba.njit(cache=True, inline="always")
def periodic_at(table: np.ndarray, dx: float, k: int, s: float) -> tuple[float, float]:
    """Value and slope of a periodic table (n, 2) at fraction s of interval k."""
    k1 = k + 1 if k + 1 < table.shape[0] else 0
    return hermite(table[k, 0], table[k, 1], table[k1, 0], table[k1, 1], dx, s)


@numba.njit(cache=True, inline="always")
def periodic(table: np.ndarray, dx: float, q: float) -> tuple[float, float]:
    """Value and slope of a periodic table (n, 2) at angle q."""
    k, s = periodic_node(q, dx, table.shape[0])
    return periodic_at(table, dx, k, s)
