"""One muscle's stage equations in a diagonally implicit Runge-Kutta step, compiled with numba.

A stage solves x = known + hg * f(x) for the muscle's own state x (its fibre length, or its
activation) at given crank state and inputs: hg is the step times the method's diagonal
coefficient (s), `known` the stage's explicit part. Each muscle's fibre velocity depends on its
own fibre length only (sim.reduced.millard), so each solve is scalar and independent of the others.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.hermite import curve
from fessim.sim.reduced.millard import (ACTIVE, DAMPING, FISO_N, HEIGHT_M, MAX_SIN_PENNATION,
                                        MIN_FIBER_M, NEWTON_ITERATIONS, NEWTON_TOLERANCE, OPTIMAL_M, PASSIVE, SLACK_M,
                                        TENDON, VELOCITY, VMAX_OPTIMAL_S)

# A stage's error (of F_iso) below this is removed by one more Newton step, without checking it. That step leaves
# at most about 200 times its square (median 3 times, over a 20 s session's solves), so under 2e-6 of F_iso. Against
# millard.LAST_STEP_BELOW's 1e-7, and with the extrapolated starts of sim.reduced.dynamics.stage, QHG-PI's first 5 s
# under ding2007 take 1.22 evaluations a stage solve instead of 2.12 and move its crank velocity by 1.8e-5 deg/s RMS
# (bench/bench_newton.py), against the 0.016 deg/s it is off OpenSim at 1e-6 (bench/bench_engines.py ding2007);
# the kernel takes 16 % less time.
STAGE_LAST_STEP_BELOW = 1e-4
ACTIVATION_TOLERANCE = 1e-13  # of activation, per Newton step
ACTIVATION_ITERATIONS = 30


@numba.njit(cache=True, inline="always")
def implicit_fibre(parameters: np.ndarray, curves: np.ndarray, curve_index: np.ndarray, x0: np.ndarray,
                   dx: np.ndarray, m: int, known_m: float, hg_s: float, path_m: float, activation: float,
                   velocity_guess: float) -> tuple[float, float, float, float]:
    """Muscle m's fibre length x (m) solving x = known_m + hg_s * (fibre velocity at x), that
    velocity (m/s), the tendon force (N) and the normalised velocity (NaN when no solution).

    Unknown: the normalised velocity v, with x = known_m + hg_s * lopt * vmax * v; the equation is
    millard.fibre's damped equilibrium at x, solved by Newton's method with x's dependence in the
    slope, bisecting inside the bracket of the root as millard.fibre does. A fibre at or below its
    minimum length that shortens keeps its length (velocity 0), as millard.fibre clamps it."""
    fiso = parameters[m, FISO_N]
    optimal = parameters[m, OPTIMAL_M]
    slack = parameters[m, SLACK_M]
    height = parameters[m, HEIGHT_M]
    beta = parameters[m, DAMPING]
    minimum = parameters[m, MIN_FIBER_M]
    speed_m_s = optimal * parameters[m, VMAX_OPTIMAL_S]  # per unit normalised velocity
    v = velocity_guess
    tendon = 0.0
    converged = False
    low, high = -math.inf, math.inf  # the error grows with v: a bracket of the root
    for _ in range(NEWTON_ITERATIONS):
        x = known_m + hg_s * speed_m_s * v
        clamped = x < minimum
        lce = minimum if clamped else x
        cos_phi, cos_slope = 1.0, 0.0  # cos(phi) and d cos(phi) / d lce (1/m)
        if height > 0.0:
            sin_phi = height / lce
            if sin_phi < parameters[m, MAX_SIN_PENNATION]:
                cos_phi = math.sqrt(1.0 - sin_phi * sin_phi)
                cos_slope = sin_phi * sin_phi / (lce * cos_phi)
            else:
                cos_phi = math.sqrt(1.0 - parameters[m, MAX_SIN_PENNATION] ** 2)
        tendon, tendon_slope = curve(curves, curve_index[m, TENDON], x0, dx, (path_m - lce * cos_phi) / slack)
        active, active_slope = curve(curves, curve_index[m, ACTIVE], x0, dx, lce / optimal)
        passive, passive_slope = curve(curves, curve_index[m, PASSIVE], x0, dx, lce / optimal)
        fv, fv_slope = curve(curves, curve_index[m, VELOCITY], x0, dx, v)
        along = activation * active * fv + passive + beta * v
        error = along * cos_phi - tendon
        if abs(error) <= NEWTON_TOLERANCE:
            converged = True
            break
        error_lce = 0.0  # d error / d lce (1/m)
        tendon_lce = 0.0  # d (normalised tendon force) / d lce (1/m)
        if not clamped:
            tendon_lce = -tendon_slope * (cos_phi + lce * cos_slope) / slack
            error_lce = (activation * active_slope * fv + passive_slope) / optimal * cos_phi + along * cos_slope \
                - tendon_lce
        error_v = (activation * active * fv_slope + beta) * cos_phi + error_lce * hg_s * speed_m_s
        if error > 0.0:
            high = v
        else:
            low = v
        v_step = -error / error_v
        v += v_step
        if abs(error) <= STAGE_LAST_STEP_BELOW:  # quadratic convergence: the next error is < 2e-6
            tendon += tendon_lce * hg_s * speed_m_s * v_step  # the tendon force at the new length, to O(step^2)
            converged = True
            break
        if not low < v < high and math.isfinite(low) and math.isfinite(high):
            v = 0.5 * (low + high)
    if not converged:
        return math.nan, math.nan, fiso * tendon, math.nan
    x = known_m + hg_s * speed_m_s * v
    if x <= minimum and v <= 0.0:
        return known_m, 0.0, fiso * tendon, v
    return x, v * speed_m_s, fiso * tendon, v


@numba.njit(cache=True, inline="always")
def activation_slope(parameters: np.ndarray, m: int, activation_state: float, excitation: float) -> float:
    """d(activation rate)/d(activation state) (1/s) of millard.activation_rate."""
    a = activation_state
    if a < parameters[m, millard.MIN_ACTIVATION] or a > 1.0:
        return 0.0  # the rate sees the clamped activation
    if excitation > a:
        tau = parameters[m, millard.TAU_ACT_S] * (0.5 + 1.5 * a)
        tau_slope = parameters[m, millard.TAU_ACT_S] * 1.5
    else:
        tau = parameters[m, millard.TAU_DEACT_S] / (0.5 + 1.5 * a)
        tau_slope = -1.5 * tau / (0.5 + 1.5 * a)
    return -1.0 / tau - (excitation - a) * tau_slope / (tau * tau)


@numba.njit(cache=True, inline="always")
def implicit_activation(parameters: np.ndarray, m: int, known: float, hg_s: float, excitation: float) -> float:
    """Muscle m's activation state a solving a = known + hg_s * millard.activation_rate(a), by Newton's method."""
    a = known
    for _ in range(ACTIVATION_ITERATIONS):
        error = a - known - hg_s * millard.activation_rate(parameters, m, a, excitation)
        step = error / (1.0 - hg_s * activation_slope(parameters, m, a, excitation))
        a -= step
        if abs(step) <= ACTIVATION_TOLERANCE:
            break
    return a
