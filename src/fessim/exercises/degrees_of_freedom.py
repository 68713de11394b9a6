"""How many degrees of freedom an OpenSim model has: its mobilities minus the rank of its constraints
(locked coordinates and closing constraints alike). The tricycle has 1 (fessim.sim.reduced reduces it
to its crank); the ergometer 4."""

from __future__ import annotations

import numpy as np
import opensim as osim


def degrees_of_freedom(model: osim.Model, state: osim.State) -> int:
    """Mobilities (the state's generalised speeds) minus the rank of the constraint matrix G, at the
    (assembled, initialised) state."""
    speeds = state.getNU()
    constraints = osim.Matrix()
    model.getMatterSubsystem().calcG(state, constraints)
    if constraints.nrow() == 0:
        return speeds
    return speeds - int(np.linalg.matrix_rank(constraints.to_numpy(), tol=1e-9))
