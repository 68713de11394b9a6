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


def distinct_curves(per_muscle: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> dict[str, np.ndarray]:
    """One table per distinct curve (the models' muscles mostly share their curves: 4 tables of
    64 kB stay in cache, 72 do not): curves (k, points, 2), curve_x0 and curve_dx (k,), and
    curve_index (M, 4), each muscle's table of each curve."""
    tables, x0, dx, index, seen = [], [], [], [], {}
    for muscle_tables, muscle_x0, muscle_dx in per_muscle:
        row = []
        for table, start, step in zip(muscle_tables, muscle_x0, muscle_dx):
            key = (table.tobytes(), float(start), float(step))
            if key not in seen:
                seen[key] = len(tables)
                tables.append(table)
                x0.append(start)
                dx.append(step)
            row.append(seen[key])
        index.append(row)
    return {"curves": np.array(tables), "curve_x0": np.array(x0), "curve_dx": np.array(dx),
            "curve_index": np.array(index, dtype=np.int64)}
