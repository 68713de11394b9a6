"""Millard2012EquilibriumMuscle's four curves, sampled from the muscle's own curve objects.

Each curve's calcValue and calcDerivative are sampled on a uniform grid a little wider than the
curve's domain; beyond the domain OpenSim's curves are straight lines, and so are the tables
(sim.reduced.hermite.curve). Sample the curves of an initialised model: the damped
Millard model rewrites its force-velocity and active-force-length curves when finalised.
"""

from __future__ import annotations

import numpy as np
import opensim as osim

CURVES = ("active_force_length", "force_velocity", "fiber_force_length", "tendon_force_length")
# Grid points per curve: cubic Hermite through exact values and slopes, measured below 1e-9 of the
# curve's peak against calcValue at random points (bench/bench_reduced.py --curves).
CURVE_POINTS = 4001
DOMAIN_MARGIN = 0.05  # fraction of the domain's width added on each side


def muscle_curves(muscle: osim.Millard2012EquilibriumMuscle, points: int = CURVE_POINTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tables (4, points, 2) of [value, slope] in CURVES order, and each grid's x0 and dx (4,)."""
    objects = (muscle.getActiveForceLengthCurve(), muscle.getForceVelocityCurve(),
               muscle.getFiberForceLengthCurve(), muscle.getTendonForceLengthCurve())
    tables = np.empty((len(objects), points, 2))
    x0 = np.empty(len(objects))
    dx = np.empty(len(objects))
    for i, curve in enumerate(objects):
        domain = curve.getCurveDomain()
        low, high = domain.get(0), domain.get(1)
        margin = DOMAIN_MARGIN * (high - low)
        xs = np.linspace(low - margin, high + margin, points)
        tables[i, :, 0] = [curve.calcValue(float(x)) for x in xs]
        tables[i, :, 1] = [curve.calcDerivative(float(x), 1) for x in xs]
        x0[i], dx[i] = xs[0], xs[1] - xs[0]
    return tables, x0, dx
