"""Millard2012EquilibriumMuscle with fibre damping, as OpenSim 4.6 computes it (elastic tendons;
rigid ones, ignore_tendon_compliance, in `rigid_fibre`).

Per muscle, compiled with numba:
- the fibre length used is the state clamped below at the minimum fibre length;
- pennation: fixed width, sin(phi) = lopt sin(phi_opt) / lce;
- tendon force = F_iso * f_se((L - lce cos(phi)) / l_ts): the force on the skeleton;
- fibre velocity: the damped equilibrium (a f_al f_v(v) + f_pe + beta v) cos(phi) = f_se solved
  for the normalised velocity v by Newton's method (OpenSim's calcDampedNormFiberVelocity; solved
  here to 1e-12 of F_iso, tighter than OpenSim's 1e-10, from the last solution, bisecting when a
  Newton step leaves the bracket of the root, as it can from a far start);
- at or below the minimum fibre length a shortening fibre is clamped: velocity 0;
- activation: MuscleFirstOrderActivationDynamicModel, da/dt = (u - a) / tau with
  tau = tau_act (0.5 + 1.5 a) when u > a, tau_deact / (0.5 + 1.5 a) otherwise, a clamped to
  [a_min, 1]; with ignore_activation_dynamics the activation is the input clamped to [a_min, 1].
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fessim.sim.reduced.hermite import curve, hermite, periodic_node

# columns of the muscle parameter table
FISO_N, OPTIMAL_M, SLACK_M, HEIGHT_M, VMAX_OPTIMAL_S, DAMPING, MIN_FIBER_M, TAU_ACT_S, TAU_DEACT_S, \
    MIN_ACTIVATION, BYPASS, MAX_SIN_PENNATION, RIGID, PENNATION_MIN_M, PENNATION_MIN_ALONG_M = range(15)
PARAMETERS = 15
SIGNIFICANT_REAL = float(np.finfo(float).eps ** 0.875)  # SimTK::SignificantReal
# columns of the muscle-to-curve-table index (sim.reduced.curves.CURVES order)
ACTIVE, VELOCITY, PASSIVE, TENDON = range(4)
NEWTON_TOLERANCE = 1e-12  # of F_iso
LAST_STEP_BELOW = 1e-7  # an error below this is removed by one more step, without checking it
NEWTON_ITERATIONS = 80


@numba.njit(cache=True, inline="always")
def path_length_at(length: np.ndarray, split: np.ndarray, splits: np.ndarray, m: int, step_rad: float,
                   k: int, s: float) -> tuple[float, float]:
    """Muscle m's path length (m) and dL/dq (m/rad) at fraction s of crank grid interval k."""
    n = length.shape[1]
    k1 = k + 1 if k + 1 < n else 0
    row = split[m, k]
    if row < 0:
        return hermite(length[m, k, 0], length[m, k, 1], length[m, k1, 0], length[m, k1, 1], step_rad, s)
    q_node = k * step_rad
    q_switch = splits[row, 0]
    x = (k + s) * step_rad
    if x < q_switch:
        width = q_switch - q_node
        return hermite(length[m, k, 0], length[m, k, 1], splits[row, 1], splits[row, 2], width, (x - q_node) / width)
    width = q_node + step_rad - q_switch
    return hermite(splits[row, 3], splits[row, 4], length[m, k1, 0], length[m, k1, 1], width, (x - q_switch) / width)


@numba.njit(cache=True, inline="always")
def path_length(length: np.ndarray, split: np.ndarray, splits: np.ndarray, m: int, step_rad: float,
                q_rad: float) -> tuple[float, float]:
    """Muscle m's path length (m) and dL/dq (m/rad) at crank coordinate q_rad."""
    k, s = periodic_node(q_rad, step_rad, length.shape[1])
    return path_length_at(length, split, splits, m, step_rad, k, s)


@numba.njit(cache=True, inline="always")
def fibre(parameters: np.ndarray, curves: np.ndarray, curve_index: np.ndarray, x0: np.ndarray, dx: np.ndarray, m: int,
          fibre_state_m: float, path_m: float, activation: float, velocity_guess: float) -> tuple[float, float, float]:
    """Fibre velocity (m/s), tendon force (N) and the normalised fibre velocity of muscle m
    (NaN velocity when the equilibrium has no solution)."""
    fiso = parameters[m, FISO_N]
    optimal = parameters[m, OPTIMAL_M]
    lce = max(fibre_state_m, parameters[m, MIN_FIBER_M])
    height = parameters[m, HEIGHT_M]
    cos_phi = 1.0
    if height > 0.0:
        sin_phi = min(height / lce, parameters[m, MAX_SIN_PENNATION])
        cos_phi = math.sqrt(1.0 - sin_phi * sin_phi)
    tendon = curve(curves, curve_index[m, TENDON], x0, dx, (path_m - lce * cos_phi) / parameters[m, SLACK_M])[0]
    length_n = lce / optimal
    active = curve(curves, curve_index[m, ACTIVE], x0, dx, length_n)[0]
    passive = curve(curves, curve_index[m, PASSIVE], x0, dx, length_n)[0]
    beta = parameters[m, DAMPING]
    v = velocity_guess
    converged = False
    low, high = -math.inf, math.inf  # the error grows with v (beta > 0): a bracket of the root
    for _ in range(NEWTON_ITERATIONS):
        fv, dfv = curve(curves, curve_index[m, VELOCITY], x0, dx, v)
        error = (activation * active * fv + passive + beta * v) * cos_phi - tendon
        error_v = (activation * active * dfv + beta) * cos_phi
        if abs(error) <= NEWTON_TOLERANCE:
            converged = True
            break
        if error > 0.0:
            high = v
        else:
            low = v
        v -= error / error_v
        if abs(error) <= LAST_STEP_BELOW:  # Newton's quadratic convergence: the next error is < 1e-13
            converged = True
            break
        if not low < v < high and math.isfinite(low) and math.isfinite(high):
            v = 0.5 * (low + high)  # Newton left the bracket (the S-shaped f_v can make it cycle)
    if not converged:
        return math.nan, fiso * tendon, math.nan
    velocity = v * optimal * parameters[m, VMAX_OPTIMAL_S]
    if lce <= parameters[m, MIN_FIBER_M] and velocity <= 0.0:
        velocity = 0.0
    return velocity, fiso * tendon, v


@numba.njit(cache=True, inline="always")
def rigid_fibre(parameters: np.ndarray, curves: np.ndarray, curve_index: np.ndarray, x0: np.ndarray, dx: np.ndarray,
                m: int, path_m: float, path_speed_m_s: float, activation: float) -> tuple[float, float, float, float]:
    """A rigid-tendon muscle m (ignore_tendon_compliance): fibre length (m), fibre velocity (m/s),
    tendon force (N) and normalised fibre velocity, from the path alone (OpenSim 4.6's rules: the
    fibre length from the pennation model at the slack tendon, clamped; a buckling tendon or a
    clamped fibre has velocity 0; the fibre force is never compressive)."""
    height = parameters[m, HEIGHT_M]
    along = path_m - parameters[m, SLACK_M]
    if along >= parameters[m, PENNATION_MIN_ALONG_M]:
        lce = math.sqrt(height * height + along * along)
    else:
        lce = parameters[m, PENNATION_MIN_M]
    lce = max(lce, parameters[m, MIN_FIBER_M])
    cos_phi = 1.0
    if height > 0.0:
        sin_phi = min(height / lce, parameters[m, MAX_SIN_PENNATION])
        cos_phi = math.sqrt(1.0 - sin_phi * sin_phi)
    optimal = parameters[m, OPTIMAL_M]
    velocity = 0.0
    if path_m - lce * cos_phi >= parameters[m, SLACK_M] - SIGNIFICANT_REAL:  # not buckling
        velocity = path_speed_m_s * cos_phi
    if lce <= parameters[m, MIN_FIBER_M] and velocity <= 0.0:
        return lce, 0.0, 0.0, 0.0
    normalised = velocity / (optimal * parameters[m, VMAX_OPTIMAL_S])
    fv = curve(curves, curve_index[m, VELOCITY], x0, dx, normalised)[0]
    length_n = lce / optimal
    active = curve(curves, curve_index[m, ACTIVE], x0, dx, length_n)[0]
    passive = curve(curves, curve_index[m, PASSIVE], x0, dx, length_n)[0]
    force = max(parameters[m, FISO_N] * (activation * active * fv + passive + parameters[m, DAMPING] * normalised), 0.0)
    return lce, velocity, force * cos_phi, normalised


@numba.njit(cache=True, inline="always")
def clamp_activation(parameters: np.ndarray, m: int, value: float) -> float:
    """Activation as muscle m uses it: clamped to [a_min, 1]."""
    return min(max(value, parameters[m, MIN_ACTIVATION]), 1.0)


@numba.njit(cache=True, inline="always")
def activation_rate(parameters: np.ndarray, m: int, activation_state: float, excitation: float) -> float:
    """d(activation)/dt (1/s) of muscle m's MuscleFirstOrderActivationDynamicModel."""
    a = clamp_activation(parameters, m, activation_state)
    if excitation > a:
        tau = parameters[m, TAU_ACT_S] * (0.5 + 1.5 * a)
    else:
        tau = parameters[m, TAU_DEACT_S] / (0.5 + 1.5 * a)
    return (excitation - a) / tau
