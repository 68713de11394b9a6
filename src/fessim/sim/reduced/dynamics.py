"""The crank equation and its integration, compiled with numba for N plants in one call.

One plant's state y = [q, q', lce_1..lce_M, a_1..a_M] (crank coordinate in OpenSim's sign, rad
and rad/s; fibre lengths, m, used only by elastic-tendon muscles; activation states, used only by
muscles with activation dynamics):

    I(q) q'' + 1/2 I'(q) q'^2 = G(q) - sum_m F_m dL_m/dq + Q_actuators - c q'

(G: gravity's generalised force; F_m: tendon force; c: the crank bushing's damping). Each muscle's
input over a control period is piecewise linear in time (a constant is two equal points), the
excitation of its activation dynamics or, with ignore_activation_dynamics, its activation.

Integration: classical Runge-Kutta 4 with a fixed step that divides the control period, so steps
land on the control instants. The elastic tendons' fibre dynamics relax at up to several
thousand per second, which makes RK4 unstable above about 1.2 ms: 1 ms is the default
(bench/bench_reduced.py --steps, 30 s against OpenSim at 1e-6: 1 ms 0.003 deg/s RMS, 1.25 ms
0.20, 2 ms 0.40, 2.5 ms 17). Measured and dropped: a Rosenbrock-W (ROS2) with the muscle states'
own stiffness, 0.21 deg/s RMS off at 1 ms and 4 deg/s at 5 ms (second order is too coarse here);
an exponential RK4 (Cox-Matthews) linearised on each muscle state, 0.03 deg/s at 2 ms but
unstable or far off at 4-10 ms.

numba because the kernel is scalar code over muscles and plants: it compiles to machine code
with no Python per step, caches to disk, and needs no build step or compiler on the user's side.
Its cache is invalidated by a change to a function's own file only: after editing hermite.py or
millard.py in a working copy, delete the __pycache__/*.nbi and *.nbc files of this package.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.hermite import periodic_at, periodic_node

CRANK_Q, CRANK_U, FIRST_FIBRE = 0, 1, 2


@numba.njit(cache=True, inline="always")
def drive(times_s: np.ndarray, levels: np.ndarray, m: int, t_s: float) -> float:
    """Muscle m's piecewise-linear input (levels (M, K) at times_s (K,)) at t_s, straight on
    beyond its ends (OpenSim's PiecewiseLinearFunction)."""
    n = times_s.size
    if n == 1:
        return levels[m, 0]
    k = 0
    while k < n - 2 and t_s > times_s[k + 1]:
        k += 1
    span = times_s[k + 1] - times_s[k]
    if span <= 0.0:
        return levels[m, k + 1]
    return levels[m, k] + (levels[m, k + 1] - levels[m, k]) * (t_s - times_s[k]) / span


@numba.njit(cache=True)
def inputs_at(times_s: np.ndarray, levels: np.ndarray, t_s: float) -> np.ndarray:
    """Every plant's muscle inputs (N, M) at t_s, from profiles times_s (N, K), levels (N, M, K)."""
    out = np.empty(levels.shape[:2])
    for i in range(levels.shape[0]):
        for m in range(levels.shape[1]):
            out[i, m] = drive(times_s[i], levels[i], m, t_s)
    return out


@numba.njit(cache=True)
def derivatives(y: np.ndarray, t_s: float, tables, times_s: np.ndarray, levels: np.ndarray,
                actuator_n_m: float, guesses: np.ndarray, dy: np.ndarray) -> None:
    """dy/dt of one plant into dy; updates the fibre-velocity Newton guesses."""
    (step_rad, inertia, inertia_rate, gravity, length, split, splits, parameters, curves, curve_index,
     curve_x0, curve_dx, damping_n_m_s_rad) = tables
    muscles = parameters.shape[0]
    q = y[CRANK_Q]
    u = y[CRANK_U]
    k, s = periodic_node(q, step_rad, inertia.shape[0])  # one grid lookup for every table
    generalised = periodic_at(gravity, step_rad, k, s)[0] - 0.5 * periodic_at(inertia_rate, step_rad, k, s)[0] * u * u
    generalised += actuator_n_m - damping_n_m_s_rad * u
    for m in range(muscles):
        path_m, rate_m_rad = millard.path_length_at(length, split, splits, m, step_rad, k, s)
        drive_level = drive(times_s, levels, m, t_s)
        a_index = FIRST_FIBRE + muscles + m
        if parameters[m, millard.BYPASS] > 0.5:
            activation = millard.clamp_activation(parameters, m, drive_level)
            dy[a_index] = 0.0
        else:
            activation = millard.clamp_activation(parameters, m, y[a_index])
            dy[a_index] = millard.activation_rate(parameters, m, y[a_index], drive_level)
        if parameters[m, millard.RIGID] > 0.5:
            tendon_n = millard.rigid_fibre(parameters, curves, curve_index, curve_x0, curve_dx, m, path_m,
                                           rate_m_rad * u, activation)[2]
            dy[FIRST_FIBRE + m] = 0.0  # no fibre state
        else:
            velocity, tendon_n, normalised = millard.fibre(parameters, curves, curve_index, curve_x0, curve_dx, m,
                                                           y[FIRST_FIBRE + m], path_m, activation, guesses[m])
            if not math.isnan(normalised):
                guesses[m] = normalised
            dy[FIRST_FIBRE + m] = velocity
        generalised -= tendon_n * rate_m_rad
    dy[CRANK_Q] = u
    dy[CRANK_U] = generalised / periodic_at(inertia, step_rad, k, s)[0]


@numba.njit(cache=True)
def rk4_period(y: np.ndarray, t0_s: float, t1_s: float, steps: int, tables, times_s: np.ndarray,
               levels: np.ndarray, actuator_n_m: float, guesses: np.ndarray) -> bool:
    """Integrate one plant from t0_s to t1_s in `steps` RK4 steps, in place; False on NaN."""
    n = y.size
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    stage = np.empty(n)
    h = (t1_s - t0_s) / steps
    for i in range(steps):
        t = t0_s + i * h
        derivatives(y, t, tables, times_s, levels, actuator_n_m, guesses, k1)
        for j in range(n):
            stage[j] = y[j] + 0.5 * h * k1[j]
        derivatives(stage, t + 0.5 * h, tables, times_s, levels, actuator_n_m, guesses, k2)
        for j in range(n):
            stage[j] = y[j] + 0.5 * h * k2[j]
        derivatives(stage, t + 0.5 * h, tables, times_s, levels, actuator_n_m, guesses, k3)
        for j in range(n):
            stage[j] = y[j] + h * k3[j]
        derivatives(stage, t + h, tables, times_s, levels, actuator_n_m, guesses, k4)
        finite = True
        for j in range(n):
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            if not math.isfinite(y[j]):
                finite = False
        if not finite:
            return False
    return True


@numba.njit(cache=True)
def advance_batch(states: np.ndarray, t0_s: float, t1_s: float, steps: int, tables, times_s: np.ndarray,
                  levels: np.ndarray, actuator_n_m: np.ndarray, guesses: np.ndarray, alive: np.ndarray) -> None:
    """Integrate every live plant i (states[i], shape (N, 2 + 2M)) from t0_s to t1_s.

    times_s (N, K), levels (N, M, K): each plant's drive profile; actuator_n_m (N,): generalised
    force of the actuators on the crank coordinate; guesses (N, M): Newton starts, updated;
    alive (N,) bool: a plant whose state turns NaN is marked dead and left as it was.
    """
    for i in range(states.shape[0]):
        if not alive[i]:
            continue
        y = states[i].copy()
        if rk4_period(y, t0_s, t1_s, steps, tables, times_s[i], levels[i], actuator_n_m[i], guesses[i]):
            states[i] = y
        else:
            alive[i] = False
