"""Each muscle's quantities at the current states, as OpenSim's muscle reports them (for the
energetics and the muscle records), compiled for N plants; and a plant's full OpenSim state vector."""

from __future__ import annotations

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.dynamics import CRANK_Q, CRANK_U, FIRST_FIBRE, drive
from fessim.sim.reduced.hermite import curve, periodic

# columns of muscle_outputs
ACTIVATION, EXCITATION, NORM_FIBER_LENGTH, FIBER_VELOCITY_M_S, ACTIVE_FL, ACTIVE_FORCE_N, TENDON_FORCE_N = range(7)
OUTPUTS = 7


@numba.njit(cache=True)
def activations_now(states, t_s, times_s, levels, parameters) -> np.ndarray:
    """(N, M): each muscle's activation as it acts: its input when bypassed, else its state, clamped to [a_min, 1]."""
    muscles = parameters.shape[0]
    out = np.empty((states.shape[0], muscles))
    for i in range(states.shape[0]):
        for m in range(muscles):
            raw = drive(times_s[i], levels[i], m, t_s) if parameters[m, millard.BYPASS] > 0.5 \
                else states[i, FIRST_FIBRE + muscles + m]
            out[i, m] = millard.clamp_activation(parameters, m, raw)
    return out


@numba.njit(cache=True)
def muscle_outputs(states, t_s, tables, times_s, levels, guesses) -> np.ndarray:
    """(N, M, OUTPUTS): activation (clamped), the input (excitation, or the bypassed activation's
    input), normalised fibre length, fibre velocity (m/s), active force-length multiplier, active
    fibre force (N) and tendon force (N); a clamped fibre has velocity and active force 0."""
    (step_rad, inertia, inertia_rate, gravity, length, split, splits, parameters, curves, curve_index,
     curve_x0, curve_dx, damping_n_m_s_rad) = tables
    muscles = parameters.shape[0]
    out = np.empty((states.shape[0], muscles, OUTPUTS))
    for i in range(states.shape[0]):
        y = states[i]
        for m in range(muscles):
            path_m, rate_m_rad = millard.path_length(length, split, splits, m, step_rad, y[CRANK_Q])
            excitation = drive(times_s[i], levels[i], m, t_s)
            raw = excitation if parameters[m, millard.BYPASS] > 0.5 else y[FIRST_FIBRE + muscles + m]
            activation = millard.clamp_activation(parameters, m, raw)
            if parameters[m, millard.RIGID] > 0.5:
                lce, velocity, tendon_n, normalised = millard.rigid_fibre(
                    parameters, curves, curve_index, curve_x0, curve_dx, m, path_m, rate_m_rad * y[CRANK_U], activation)
            else:
                velocity, tendon_n, normalised = millard.fibre(parameters, curves, curve_index, curve_x0, curve_dx, m,
                                                               y[FIRST_FIBRE + m], path_m, activation, guesses[i, m])
                lce = max(y[FIRST_FIBRE + m], parameters[m, millard.MIN_FIBER_M])
            length_n = lce / parameters[m, millard.OPTIMAL_M]
            active = curve(curves, curve_index[m, millard.ACTIVE], curve_x0, curve_dx, length_n)[0]
            clamped = lce <= parameters[m, millard.MIN_FIBER_M] and normalised <= 0.0
            fv = 1.0 if clamped else curve(curves, curve_index[m, millard.VELOCITY], curve_x0, curve_dx, normalised)[0]
            out[i, m, ACTIVATION] = activation
            out[i, m, EXCITATION] = excitation
            out[i, m, NORM_FIBER_LENGTH] = length_n
            out[i, m, FIBER_VELOCITY_M_S] = velocity
            out[i, m, ACTIVE_FL] = active
            out[i, m, ACTIVE_FORCE_N] = 0.0 if clamped else parameters[m, millard.FISO_N] * activation * active * fv
            out[i, m, TENDON_FORCE_N] = tendon_n
    return out


@numba.njit(cache=True)
def full_state(y: np.ndarray, template: np.ndarray, coordinates: np.ndarray, step_rad: float, crank_index: int,
               value_index: np.ndarray, speed_index: np.ndarray, fibre_index: np.ndarray,
               activation_index: np.ndarray) -> np.ndarray:
    """One plant's OpenSim state vector: template (the initial state) with each coordinate j's value and speed
    (at value_index[j], speed_index[j]) rebuilt from the crank by its periodic table coordinates[j], and each
    muscle's fibre length and activation state from y where the model has them (index >= 0)."""
    values = template.copy()
    q, u = y[CRANK_Q], y[CRANK_U]
    for j in range(value_index.size):
        if j == crank_index:
            value, rate = q, 1.0
        else:
            value, rate = periodic(coordinates[j], step_rad, q)
        values[value_index[j]] = value
        values[speed_index[j]] = rate * u
    muscles = fibre_index.size
    for m in range(muscles):
        if fibre_index[m] >= 0:
            values[fibre_index[m]] = y[FIRST_FIBRE + m]
        if activation_index[m] >= 0:
            values[activation_index[m]] = y[FIRST_FIBRE + muscles + m]
    return values
