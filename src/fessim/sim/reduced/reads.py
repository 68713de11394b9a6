"""What the loop reads of one reduced plant's state, in one compiled call: each muscle's outputs, the energetics
row's values, the muscles' joint moments and the driven muscles' activations (sim.reduced.plant.ReducedPlant).

Read one by one they were five compiled calls and about a dozen numpy ones a control step; in one, the 30-minute
session's step took 15 % less (measured side by side, 2026-12-18). The quantities and their formulas are those of
sim.reduced.outputs, sim.reduced.energetics, fessim.sim.metabolics.row_values and sim.reduced.joint_moments.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from fessim.sim.metabolics import KINDS, row_values
from fessim.sim.reduced.dynamics import CRANK_Q
from fessim.sim.reduced.energetics import compute_probes, energetics_inputs, probe_arguments
from fessim.sim.reduced.joint_moments import moments_at
from fessim.sim.reduced.outputs import ACTIVATION, OUTPUTS, TENDON_FORCE_N, muscle_outputs


class StateReads(NamedTuple):
    """One plant's reads: its outputs (1, M, OUTPUTS; sim.reduced.outputs), the energetics row's values in
    EnergeticsRow's order (empty without energetics), the joint moments (N m; JointMomentColumns' order, empty
    without) and the driven muscles' activations."""
    outputs: np.ndarray
    energetics: np.ndarray
    joint_moments: np.ndarray
    activations: np.ndarray


class StateReader:
    """Reads plant 0 of a ReducedBatch. energetics: (probe columns (kinds, K), the K muscles' indices, their
    masses (kg)) of sim.reduced.plant's probe columns, or None; joint_tables: JointMomentColumns' tables, or None;
    driven: the driven muscles' indices."""

    def __init__(self, batch, energetics: tuple | None, joint_tables: tuple | None, driven):
        self._muscles = len(batch.reduction.muscle_names)
        columns, muscle, masses_kg = energetics or (np.zeros((len(KINDS), 0)), np.zeros(0), np.zeros(0))
        self._batch = batch
        self._probes = probe_arguments(batch.probe_tables)
        self._energetics = (np.ascontiguousarray(columns, dtype=np.int64), np.ascontiguousarray(muscle, dtype=np.int64),
                            np.ascontiguousarray(masses_kg, dtype=float), float(np.sum(masses_kg)))
        self._energetics_size = len(KINDS) * (len(muscle) + 1) + 3 if len(muscle) else 0  # row_values' length
        muscles = self._muscles
        self._joints = joint_tables or (np.zeros((0, muscles, 1)), np.full((muscles, 1), -1, dtype=np.int64),
                                        np.zeros(0), np.zeros((0, 0, 2)), 1.0)
        self._driven = np.asarray(driven, dtype=np.int64)

    def __call__(self) -> StateReads:
        # The compiled read fills arrays made here rather than return a tuple of new ones: numba boxes a returned
        # tuple's arrays by calling into Python, and a stop signal (SIGTERM) handled there left its exception set
        # under a valid result, so the run ended on a SystemError instead of stopping (tests/test_stopping.py).
        b = self._batch
        reads = StateReads(np.empty((1, self._muscles, OUTPUTS)), np.empty(self._energetics_size),
                           np.empty(self._joints[0].shape[0]), np.empty(self._driven.size))
        _read(b.states, b.time_s, b.tables, b.times_s, b.levels, b.guesses, self._probes, self._energetics,
              self._joints, self._driven, *reads)
        return reads


@numba.njit(cache=True)
def _read(states, t_s, tables, times_s, levels, guesses, probes, energetics, joints, driven, outputs, energy, moments,
          activations):
    outputs[:] = muscle_outputs(states[:1], t_s, tables, times_s[:1], levels[:1], guesses[:1])
    columns, muscle, masses_kg, total_mass_kg = energetics
    if muscle.size:
        values = compute_probes(outputs, *probes)[0]
        per_muscle_w, fibre_power_w = energetics_inputs(values, columns, outputs[0], muscle)
        row_values(per_muscle_w, fibre_power_w, masses_kg, total_mass_kg, energy)
    arms, split, switch_rad, split_arms, step_rad = joints
    if arms.shape[0]:
        moments[:] = moments_at(arms, split, switch_rad, split_arms, step_rad, states[0, CRANK_Q],
                                np.ascontiguousarray(outputs[0, :, TENDON_FORCE_N]))
    for j in range(driven.size):
        activations[j] = outputs[0, driven[j], ACTIVATION]
