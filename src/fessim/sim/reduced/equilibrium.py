"""Muscles in static equilibrium at a crank angle, as OpenSim's equilibrateMuscles leaves them at
rest: each elastic-tendon fibre at the length where (a f_al + f_pe) cos(phi) = f_se with no fibre
velocity, or at its minimum length when even that is too long (OpenSim's "fiber at lower bound")."""

from __future__ import annotations

import math

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.hermite import curve

BISECTIONS = 80
# OpenSim's equilibrium tolerance, 1e-8 F_iso: a fibre whose error at its minimum length is within
# it stays there, as OpenSim's Newton, clamped at the minimum, stops there (iliopsoas, slack).
STATIC_TOLERANCE = 1e-8


@numba.njit(cache=True)
def _static_error(parameters, curves, curve_index, x0, dx, m, lce, path_m, activation) -> float:
    """(a f_al + f_pe) cos(phi) - f_se of muscle m at rest (normalised to F_iso)."""
    height = parameters[m, millard.HEIGHT_M]
    cos_phi = 1.0
    if height > 0.0:
        sin_phi = min(height / lce, parameters[m, millard.MAX_SIN_PENNATION])
        cos_phi = math.sqrt(1.0 - sin_phi * sin_phi)
    length_n = lce / parameters[m, millard.OPTIMAL_M]
    active = curve(curves, curve_index[m, millard.ACTIVE], x0, dx, length_n)[0]
    passive = curve(curves, curve_index[m, millard.PASSIVE], x0, dx, length_n)[0]
    tendon = curve(curves, curve_index[m, millard.TENDON], x0, dx,
                   (path_m - lce * cos_phi) / parameters[m, millard.SLACK_M])[0]
    return (activation * active + passive) * cos_phi - tendon


@numba.njit(cache=True)
def static_fibre_lengths(q_rad, activations, length, split, splits, step_rad, parameters, curves, curve_index,
                         x0, dx) -> np.ndarray:
    """Each muscle's fibre length (m) at rest at crank coordinate q_rad with these activations
    (clamped); rigid-tendon muscles get 0 (they have no fibre state). Bisection: the error grows
    with the fibre length between the minimum length and the length at which the tendon is slack."""
    out = np.zeros(parameters.shape[0])
    for m in range(parameters.shape[0]):
        if parameters[m, millard.RIGID] > 0.5:
            continue
        path_m = millard.path_length(length, split, splits, m, step_rad, q_rad)[0]
        activation = millard.clamp_activation(parameters, m, activations[m])
        low = parameters[m, millard.MIN_FIBER_M]
        along = max(path_m - parameters[m, millard.SLACK_M], 0.0)
        high = max(math.sqrt(along * along + parameters[m, millard.HEIGHT_M] ** 2), low) * 1.5 + 1e-3
        if _static_error(parameters, curves, curve_index, x0, dx, m, low, path_m, activation) >= -STATIC_TOLERANCE:
            out[m] = low
            continue
        for _ in range(BISECTIONS):
            middle = 0.5 * (low + high)
            if _static_error(parameters, curves, curve_index, x0, dx, m, middle, path_m, activation) < 0.0:
                low = middle
            else:
                high = middle
        out[m] = 0.5 * (low + high)
    return out
