"""The muscles' moment about a joint on the reduced plant: the reduction's sampled moment arms,
interpolated linearly in the crank angle, times each muscle's tendon force.

The arms are OpenSim's own (fessim.sim.moment_arms, on the reduction's grid). Where a conditional path
point switches, a muscle's arm jumps: its grid interval is split there, as its length's is
(sim.reduced.millard.path_length_at), with the arms sampled either side of the switch.
"""

from __future__ import annotations

from typing import Mapping

import numba
import numpy as np

from fessim.sim.reduced.reduction import Reduction


@numba.njit(cache=True)
def moments_at(arms, split, switch_rad, split_arms, step_rad, q_rad, forces_n) -> np.ndarray:
    """(columns,): sum over the muscles of arms_at(...) x forces_n (N m)."""
    return arms_at(arms, split, switch_rad, split_arms, step_rad, q_rad) @ forces_n


@numba.njit(cache=True)
def arms_at(arms, split, switch_rad, split_arms, step_rad, q_rad) -> np.ndarray:
    """(columns, muscles): the arms (m) at crank coordinate q_rad, from the node table arms (columns,
    muscles, nodes), the split intervals split (muscles, nodes: row or -1), each row's switch angle
    switch_rad and its arms left and right split_arms (rows, columns, 2)."""
    columns, muscles, nodes = arms.shape
    position = (q_rad / step_rad) % nodes
    k = min(int(position), nodes - 1)
    s = position - k
    k1 = (k + 1) % nodes
    out = np.empty((columns, muscles))
    for m in range(muscles):
        row = split[m, k]
        for c in range(columns):
            if row < 0:
                out[c, m] = arms[c, m, k] + (arms[c, m, k1] - arms[c, m, k]) * s
                continue
            x, q_node, q_switch = (k + s) * step_rad, k * step_rad, switch_rad[row]
            if x < q_switch:
                start, end, fraction = arms[c, m, k], split_arms[row, c, 0], (x - q_node) / (q_switch - q_node)
            else:
                start, end = split_arms[row, c, 1], arms[c, m, k1]
                fraction = (x - q_switch) / (q_node + step_rad - q_switch)
            out[c, m] = start + (end - start) * fraction
    return out


class JointMomentColumns:
    """{trace column: coordinate} (a free coordinate of the reduction but the crank), read at a crank
    coordinate q (rad, OpenSim's sign) with the muscles' tendon forces (N, reduction order): N m,
    positive in the coordinate's positive direction."""

    def __init__(self, reduction: Reduction, columns: Mapping[str, str]):
        unknown = [name for name in columns.values() if name not in reduction.arm_coordinate_names]
        if unknown:
            raise ValueError(f"no moment arms about {unknown[0]!r} in the reduction: it keeps those about "
                             f"{', '.join(reduction.arm_coordinate_names)}")
        self.columns = list(columns)
        rows = [reduction.arm_coordinate_names.index(name) for name in columns.values()]
        self.tables = (np.ascontiguousarray(reduction.moment_arm[rows], dtype=float),
                       np.ascontiguousarray(reduction.split, dtype=np.int64),
                       np.ascontiguousarray(reduction.splits[:, 0], dtype=float),
                       np.ascontiguousarray(reduction.moment_arm_splits[:, rows], dtype=float)
                       .reshape(-1, len(rows), 2),
                       float(reduction.step_rad))

    def arms_m(self, q_rad: float) -> np.ndarray:
        """(columns, muscles): the moment arms at q (m)."""
        return arms_at(*self.tables, float(q_rad))

    def __call__(self, q_rad: float, tendon_forces_n: np.ndarray) -> dict[str, float]:
        return dict(zip(self.columns, moments_at(*self.tables, float(q_rad), tendon_forces_n).tolist()))
