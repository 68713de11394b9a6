"""The stimulation groups' levels as each muscle's input to a reduced plant: held over a control period, or
piecewise linear through an FES layer's drive profile (sim.reduced.plant and fessim.envs.vector share it)."""

from __future__ import annotations

from collections.abc import Mapping

import numba
import numpy as np


class GroupDrive:
    """muscle_names: the reduction's muscles; group_muscles: muscle names per stimulated group.

    levels (M,): each muscle's latest input level; a muscle of a group not given keeps its level.
    driven: the indices of the groups' muscles, in group order.
    """

    def __init__(self, muscle_names: list[str], group_muscles: Mapping[str, tuple[str, ...]]):
        self.group_index = {group: np.array([muscle_names.index(m) for m in muscles], dtype=int)
                            for group, muscles in group_muscles.items()}
        self.driven = [int(m) for indices in self.group_index.values() for m in indices]
        self.levels = np.zeros(len(muscle_names))
        self._groups: tuple[str, ...] = ()  # the groups of the last drive, in its order, and each muscle's row there
        self._rows = np.full(len(muscle_names), -1, dtype=np.int64)

    def hold(self, stimulation: Mapping[str, float]) -> np.ndarray:
        """Each muscle's level (M,) with each given group's level on its muscles."""
        given = np.array(list(stimulation.values()), dtype=float).reshape(-1, 1)
        levels = np.empty((self.levels.size, 1))
        _spread(given, self._rows_for(tuple(stimulation)), self.levels, levels)
        return levels[:, 0]

    def profile(self, times_s, levels_by_group: Mapping[str, list[float]]) -> tuple[np.ndarray, np.ndarray]:
        """The times (K,) and each muscle's levels (M, K) of a drive profile: each given group's levels
        on its muscles, the others held."""
        groups = tuple(levels_by_group)
        given = np.array(list(levels_by_group.values()), dtype=float).reshape(len(groups), len(times_s))
        levels = np.empty((self.levels.size, given.shape[1]))
        _spread(given, self._rows_for(groups), self.levels, levels)
        return np.array(times_s, dtype=float), levels

    def _rows_for(self, groups: tuple[str, ...]) -> np.ndarray:
        """Each muscle's row among these groups' levels (-1: held), made again only when the groups change."""
        if groups != self._groups:
            self._groups = groups
            self._rows = np.full(self.levels.size, -1, dtype=np.int64)
            for row, group in enumerate(groups):
                self._rows[self.group_index[group]] = row
        return self._rows


@numba.njit(cache=True)
def _spread(given, row_of_muscle, held, levels):
    """Fill levels (M, K): muscle m's levels given[row_of_muscle[m]], or held[m] throughout where that is -1; held
    then takes each muscle's last level. It fills an array made by its caller and returns nothing: numba boxes a
    returned array by calling into Python, where a stop signal handled leaves its exception set under a valid
    result (a SystemError instead of the stop; sim.reduced.reads)."""
    muscles, points = row_of_muscle.size, given.shape[1]
    for m in range(muscles):
        row = row_of_muscle[m]
        for j in range(points):
            levels[m, j] = held[m] if row < 0 else given[row, j]
        held[m] = levels[m, points - 1]
