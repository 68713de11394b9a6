"""The crank equation, compiled with numba: a plant's state derivative, explicitly or as a stage
of a diagonally implicit step.

One plant's state y = [q, q', lce_1..lce_M, a_1..a_M] (crank coordinate in OpenSim's sign, rad
and rad/s; fibre lengths, m, used only by elastic-tendon muscles; activation states, used only by
muscles with activation dynamics):

    I(q) q'' + 1/2 I'(q) q'^2 = G(q) - sum_m F_m dL_m/dq + Q_actuators - c q'

(G: gravity's generalised force; F_m: tendon force; c: the crank bushing's damping). Each muscle's
input over a control period is piecewise linear in time (a constant is two equal points), the
excitation of its activation dynamics or, with ignore_activation_dynamics, its activation.
The integrators are in sim.reduced.integration.

numba because the kernel is scalar code over muscles and plants: it compiles to machine code
with no Python per step, caches to disk, and needs no build step or compiler on the user's side.
Its cache is invalidated by a change to a function's own file only: after editing hermite.py,
millard.py, implicit.py or dynamics.py in a working copy, delete the __pycache__/*.nbi and *.nbc
files of this package.
"""

from __future__ import annotations

import math

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.hermite import periodic_at, periodic_node
from fessim.sim.reduced.implicit import implicit_activation, implicit_fibre

CRANK_Q, CRANK_U, FIRST_FIBRE = 0, 1, 2
SAME_TIME_S = 1e-9  # solves this close in time give no rate


@numba.njit(cache=True, inline="always")
def drive_segment(times_s: np.ndarray, t_s: float) -> int:
    """The segment k of a piecewise-linear profile at times_s (K,) that holds t_s (times_s[k] to times_s[k + 1]),
    the first or the last beyond its ends; -1 for a constant (K = 1)."""
    n = times_s.size
    if n == 1:
        return -1
    k = 0
    while k < n - 2 and t_s > times_s[k + 1]:
        k += 1
    return k


@numba.njit(cache=True, inline="always")
def drive_on(times_s: np.ndarray, levels: np.ndarray, m: int, t_s: float, k: int) -> float:
    """Muscle m's input (levels (M, K)) at t_s on segment k of drive_segment, straight on beyond the
    profile's ends (OpenSim's PiecewiseLinearFunction)."""
    if k < 0:
        return levels[m, 0]
    span = times_s[k + 1] - times_s[k]
    if span <= 0.0:
        return levels[m, k + 1]
    return levels[m, k] + (levels[m, k + 1] - levels[m, k]) * (t_s - times_s[k]) / span


@numba.njit(cache=True, inline="always")
def drive(times_s: np.ndarray, levels: np.ndarray, m: int, t_s: float) -> float:
    """Muscle m's piecewise-linear input (levels (M, K) at times_s (K,)) at t_s, straight on
    beyond its ends (OpenSim's PiecewiseLinearFunction)."""
    return drive_on(times_s, levels, m, t_s, drive_segment(times_s, t_s))


@numba.njit(cache=True)
def inputs_at(times_s: np.ndarray, levels: np.ndarray, t_s: float) -> np.ndarray:
    """Every plant's muscle inputs (N, M) at t_s, from profiles times_s (N, K), levels (N, M, K)."""
    out = np.empty(levels.shape[:2])
    for i in range(levels.shape[0]):
        for m in range(levels.shape[1]):
            out[i, m] = drive(times_s[i], levels[i], m, t_s)
    return out


@numba.njit(cache=True, inline="always")
def remember(guesses: np.ndarray, guess_rates: np.ndarray, m: int, normalised: float, since_s: float) -> None:
    """Keep muscle m's solved normalised fibre velocity as its next Newton start, and its rate (1/s) since the
    last solution since_s ago (kept when that was at the same time); a failed solve (NaN) changes neither."""
    if math.isnan(normalised):
        return
    if abs(since_s) > SAME_TIME_S:
        guess_rates[m] = (normalised - guesses[m]) / since_s
    guesses[m] = normalised


@numba.njit(cache=True)
def stage(y: np.ndarray, t_s: float, hg_s: float, tables, times_s: np.ndarray, levels: np.ndarray,
          actuator_n_m: float, guesses: np.ndarray, guess_rates: np.ndarray, guess_time_s: np.ndarray,
          explicit: np.ndarray, implicit: np.ndarray) -> None:
    """The derivative of one plant at y, split in the crank's part (explicit: q', q'') and the
    muscles' (implicit: fibre velocities, activation rates).

    hg_s > 0: first solve each muscle's fibre length and activation in y in place, y holding their
    stage's known part, so that y_m = known_m + hg_s * (its derivative at y) (sim.reduced.implicit);
    hg_s = 0: the derivative at y as it is.

    Each fibre-velocity solve starts from the muscle's last solution guesses[m], extrapolated at its rate
    guess_rates[m] (1/s) from when it was solved, guess_time_s[0] (NaN before the first solve); all three are
    updated (remember)."""
    (step_rad, inertia, inertia_rate, gravity, length, split, splits, parameters, curves, curve_index,
     curve_x0, curve_dx, damping_n_m_s_rad) = tables
    muscles = parameters.shape[0]
    q = y[CRANK_Q]
    u = y[CRANK_U]
    k, s = periodic_node(q, step_rad, inertia.shape[0])  # one grid lookup for every table
    generalised = periodic_at(gravity, step_rad, k, s)[0] - 0.5 * periodic_at(inertia_rate, step_rad, k, s)[0] * u * u
    generalised += actuator_n_m - damping_n_m_s_rad * u
    since_s = t_s - guess_time_s[0]
    if math.isnan(since_s):  # no solve since the plant was made or reset: start from the guesses as they are
        since_s = 0.0
    segment = drive_segment(times_s, t_s)  # the muscles' profiles share their times
    for m in range(muscles):
        path_m, rate_m_rad = millard.path_length_at(length, split, splits, m, step_rad, k, s)
        drive_level = drive_on(times_s, levels, m, t_s, segment)
        a_index = FIRST_FIBRE + muscles + m
        if parameters[m, millard.BYPASS] > 0.5:
            activation = millard.clamp_activation(parameters, m, drive_level)
            implicit[a_index] = 0.0
        else:
            if hg_s > 0.0:
                known = y[a_index]
                y[a_index] = implicit_activation(parameters, m, known, hg_s, drive_level)
                implicit[a_index] = (y[a_index] - known) / hg_s
            else:
                implicit[a_index] = millard.activation_rate(parameters, m, y[a_index], drive_level)
            activation = millard.clamp_activation(parameters, m, y[a_index])
        f_index = FIRST_FIBRE + m
        if parameters[m, millard.RIGID] > 0.5:
            tendon_n = millard.rigid_fibre(parameters, curves, curve_index, curve_x0, curve_dx, m, path_m,
                                           rate_m_rad * u, activation)[2]
            implicit[f_index] = 0.0  # no fibre state
        elif hg_s > 0.0:
            known = y[f_index]
            fibre_m, velocity, tendon_n, normalised = implicit_fibre(
                parameters, curves, curve_index, curve_x0, curve_dx, m, known, hg_s, path_m, activation,
                guesses[m] + guess_rates[m] * since_s)
            remember(guesses, guess_rates, m, normalised, since_s)
            y[f_index] = fibre_m
            implicit[f_index] = velocity
        else:
            velocity, tendon_n, normalised = millard.fibre(parameters, curves, curve_index, curve_x0, curve_dx, m,
                                                           y[f_index], path_m, activation,
                                                           guesses[m] + guess_rates[m] * since_s)
            remember(guesses, guess_rates, m, normalised, since_s)
            implicit[f_index] = velocity
        generalised -= tendon_n * rate_m_rad
    guess_time_s[0] = t_s
    explicit[CRANK_Q] = u
    explicit[CRANK_U] = generalised / periodic_at(inertia, step_rad, k, s)[0]
    for j in range(FIRST_FIBRE, y.size):
        explicit[j] = 0.0
    implicit[CRANK_Q] = 0.0
    implicit[CRANK_U] = 0.0
