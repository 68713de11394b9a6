"""Muscle states along a prescribed crank motion q(t) = q0 + speed t (the muscles' check against
OpenSim with the crank prescribed, tests/test_reduced_plant.py and bench/bench_reduced.py)."""

from __future__ import annotations

import numba
import numpy as np
import opensim as osim

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.reduction import Reduction


@numba.njit(cache=True)
def _muscle_rates(fibre_m, activation, t_s, q0_rad, speed_rad_s, inputs, length, split, splits, step_rad,
                  parameters, curves, index, x0, dx, guesses, fibre_rate, activation_rate, tendon_n):
    q = q0_rad + speed_rad_s * t_s
    for m in range(parameters.shape[0]):
        path_m, rate_m_rad = millard.path_length(length, split, splits, m, step_rad, q)
        if parameters[m, millard.BYPASS] > 0.5:
            a = millard.clamp_activation(parameters, m, inputs[m])
            activation_rate[m] = 0.0
        else:
            a = millard.clamp_activation(parameters, m, activation[m])
            activation_rate[m] = millard.activation_rate(parameters, m, activation[m], inputs[m])
        if parameters[m, millard.RIGID] > 0.5:
            fibre_m[m], _, force, _ = millard.rigid_fibre(parameters, curves, index, x0, dx, m, path_m,
                                                          rate_m_rad * speed_rad_s, a)
            fibre_rate[m] = 0.0
        else:
            velocity, force, normalised = millard.fibre(parameters, curves, index, x0, dx, m, fibre_m[m], path_m, a,
                                                        guesses[m])
            guesses[m] = normalised
            fibre_rate[m] = velocity
        tendon_n[m] = force


@numba.njit(cache=True)
def _trajectory(q0_rad, speed_rad_s, fibre0, activation0, inputs, times_s, steps_per_sample, length, split,
                splits, step_rad, parameters, curves, index, x0, dx):
    muscles = parameters.shape[0]
    fibre = np.empty((times_s.size, muscles))
    tendon = np.empty((times_s.size, muscles))
    y = np.concatenate((fibre0, activation0))
    guesses = np.zeros(muscles)
    k = np.empty((4, 2 * muscles))
    force = np.empty(muscles)
    stage = np.empty(2 * muscles)
    t = 0.0
    for sample in range(times_s.size):
        h = (times_s[sample] - t) / steps_per_sample
        for _ in range(steps_per_sample if h > 0 else 0):
            for s in range(4):
                weight = (0.0, 0.5, 0.5, 1.0)[s]
                for j in range(2 * muscles):
                    stage[j] = y[j] + (weight * h * k[s - 1, j] if s > 0 else 0.0)
                _muscle_rates(stage[:muscles], stage[muscles:], t + weight * h, q0_rad, speed_rad_s, inputs, length,
                              split, splits, step_rad, parameters, curves, index, x0, dx, guesses, k[s, :muscles],
                              k[s, muscles:], force)
            for j in range(2 * muscles):
                y[j] += h / 6.0 * (k[0, j] + 2 * k[1, j] + 2 * k[2, j] + k[3, j])
            t += h
        _muscle_rates(y[:muscles], y[muscles:], t, q0_rad, speed_rad_s, inputs, length, split, splits, step_rad,
                      parameters, curves, index, x0, dx, guesses, k[0, :muscles], k[0, muscles:], force)
        fibre[sample] = np.maximum(y[:muscles], parameters[:, millard.MIN_FIBER_M])
        tendon[sample] = force
    return fibre, tendon


def muscle_trajectory(reduction: Reduction, q0_rad: float, speed_rad_s: float, fibre0_m: np.ndarray,
                      activation0: np.ndarray, inputs: np.ndarray, times_s: np.ndarray,
                      steps_per_sample: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Fibre lengths (m, clamped as OpenSim reports them) and tendon forces (N), (T, M), at
    times_s (from 0) with the crank at q0 + speed t and each muscle's input held (RK4); a
    rigid-tendon muscle's fibre length comes from its path (fibre0_m is not used for it)."""
    return _trajectory(q0_rad, speed_rad_s, np.asarray(fibre0_m, float), np.asarray(activation0, float),
                       np.asarray(inputs, float), np.asarray(times_s, float), steps_per_sample,
                       reduction.length, reduction.split, reduction.splits, reduction.step_rad,
                       reduction.parameters, reduction.curves, reduction.curve_index, reduction.curve_x0,
                       reduction.curve_dx)


def opensim_trajectory(model: osim.Model, crank_coordinate: str, muscle_names, q0_rad: float, speed_rad_s: float,
                       level: float, times_s: np.ndarray):
    """OpenSim's side of the check: `model` (built, not initialised) with the crank prescribed as
    q0 + speed t and every muscle's input held at `level`, integrated at accuracy 1e-10. Returns the
    initial fibre lengths (m) and activations, then fibre lengths (m) and tendon forces (N) at times_s
    (len(times_s), muscles), in muscle_names order."""
    crank = model.updCoordinateSet().get(crank_coordinate)
    crank.setPrescribedFunction(osim.LinearFunction(speed_rad_s, q0_rad))
    crank.setDefaultIsPrescribed(True)
    controller = osim.PrescribedController()
    for name in muscle_names:
        controller.addActuator(model.getMuscles().get(name))
        controller.prescribeControlForActuator(name, osim.Constant(level))
    model.addController(controller)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    muscles = [model.getMuscles().get(name) for name in muscle_names]
    fibre0 = [m.getFiberLength(state) for m in muscles]
    activation0 = [m.getActivation(state) for m in muscles]
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(1e-10)
    manager.initialize(state)
    fibre, tendon = [], []
    for t_s in times_s:
        state = manager.integrate(t_s)
        model.realizeDynamics(state)
        fibre.append([m.getFiberLength(state) for m in muscles])
        tendon.append([m.getTendonForce(state) for m in muscles])
    return fibre0, activation0, np.array(fibre), np.array(tendon)
