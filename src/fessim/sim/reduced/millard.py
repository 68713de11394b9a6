"""Millard2012EquilibriumMuscle with an elastic tendon and fibre damping, as OpenSim 4.6 computes it.

Per muscle, compiled with numba:
- the fibre length used is the state clamped below at the minimum fibre length;
- pennation: fixed width, sin(phi) = lopt sin(phi_opt) / lce;
- tendon force = F_iso * f_se((L - lce cos(phi)) / l_ts): the force on the skeleton;
- fibre velocity: the damped equilibrium (a f_al f_v(v) + f_pe + beta v) cos(phi) = f_se solved
  for the normalised velocity v by Newton's method (OpenSim's calcDampedNormFiberVelocity; solved
  here to 1e-12 of F_iso, tighter than OpenSim's 1e-10);
- at or below the minimum fibre length a shortening fibre is clamped: velocity 0;
- activation: MuscleFirstOrderActivationDynamicModel, da/dt = (u - a) / tau with
  tau = tau_act (0.5 + 1.5 a) when u > a, tau_deact / (0.5 + 1.5 a) otherwise, a clamped to
  [a_min, 1]; with ignore_activation_dynamics the activation is the input clamped to [a_min, 1].
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fessim.sim.reduced.hermite import clamped_linear, hermite, periodic_node

# columns of the muscle parameter table
FISO_N, OPTIMAL_M, SLACK_M, HEIGHT_M, VMAX_OPTIMAL_S, DAMPING, MIN_FIBER_M, TAU_ACT_S, TAU_DEACT_S, \
    MIN_ACTIVATION, BYPASS, MAX_SIN_PENNATION = range(12)
PARAMETERS = 12
# rows of a muscle's curve tables (sim.reduced.curves.CURVES)
ACTIVE, VELOCITY, PASSIVE, TENDON = range(4)
NEWTON_TOLERANCE = 1e-12  # of F_iso
NEWTON_ITERATIONS = 40


@numba.njit(cache=True)
def path_length(length: np.ndarray, split: np.ndarray, splits: np.ndarray, m: int, step_rad: float,
                q_rad: float) -> tuple[float, float]:
    """Muscle m's path length (m) and dL/dq (m/rad) at crank coordinate q_rad."""
    n = length.shape[1]
    k, s = periodic_node(q_rad, step_rad, n)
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


@numba.njit(cache=True)
def fibre(parameters: np.ndarray, curves: np.ndarray, x0: np.ndarray, dx: np.ndarray, fibre_state_m: float,
          path_m: float, activation: float, velocity_guess: float) -> tuple[float, float, float]:
    """Fibre velocity (m/s), tendon force (N) and the normalised fibre velocity of one muscle
    (NaN velocity when the equilibrium has no solution)."""
    fiso = parameters[FISO_N]
    optimal = parameters[OPTIMAL_M]
    lce = max(fibre_state_m, parameters[MIN_FIBER_M])
    cos_phi = 1.0
    if parameters[HEIGHT_M] > 0.0:
        sin_phi = min(parameters[HEIGHT_M] / lce, parameters[MAX_SIN_PENNATION])
        cos_phi = math.sqrt(1.0 - sin_phi * sin_phi)
    tendon = clamped_linear(curves[TENDON], x0[TENDON], dx[TENDON], (path_m - lce * cos_phi) / parameters[SLACK_M])[0]
    length_n = lce / optimal
    active = clamped_linear(curves[ACTIVE], x0[ACTIVE], dx[ACTIVE], length_n)[0]
    passive = clamped_linear(curves[PASSIVE], x0[PASSIVE], dx[PASSIVE], length_n)[0]
    beta = parameters[DAMPING]
    v = velocity_guess
    converged = False
    for _ in range(NEWTON_ITERATIONS):
        fv, dfv = clamped_linear(curves[VELOCITY], x0[VELOCITY], dx[VELOCITY], v)
        error = (activation * active * fv + passive + beta * v) * cos_phi - tendon
        if abs(error) <= NEWTON_TOLERANCE:
            converged = True
            break
        v -= error / ((activation * active * dfv + beta) * cos_phi)
    if not converged:
        return math.nan, fiso * tendon, math.nan
    velocity = v * optimal * parameters[VMAX_OPTIMAL_S]
    if lce <= parameters[MIN_FIBER_M] and velocity <= 0.0:
        velocity = 0.0
    return velocity, fiso * tendon, v


@numba.njit(cache=True)
def clamp_activation(parameters: np.ndarray, value: float) -> float:
    """Activation as the muscle uses it: clamped to [a_min, 1]."""
    return min(max(value, parameters[MIN_ACTIVATION]), 1.0)


@numba.njit(cache=True)
def activation_rate(parameters: np.ndarray, activation_state: float, excitation: float) -> float:
    """d(activation)/dt (1/s) of MuscleFirstOrderActivationDynamicModel."""
    a = clamp_activation(parameters, activation_state)
    if excitation > a:
        tau = parameters[TAU_ACT_S] * (0.5 + 1.5 * a)
    else:
        tau = parameters[TAU_DEACT_S] / (0.5 + 1.5 * a)
    return (excitation - a) / tau
