"""Starting the tricycle at another crank angle: the legs follow the crank, assembled by OpenSim.

The crank turns forward from its assembled angle in steps of at most TURN_STEP_DEG; at each, an
AssemblySolver holds the crank exactly (infinite weight) and moves the free hips and knees onto
the pedals, so the legs stay on the branch they pedal on. Cycling's initial_pose hook (the
environments' gym.initial_crank_angle_deg).
"""

from __future__ import annotations

import math

import opensim as osim

from fessim.exercises.cycling import CRANK_COORDINATE, crank_angle_rad

TURN_STEP_DEG = 10.0
ASSEMBLY_ACCURACY = 1e-10


def crank_turned_to(angle_deg: float):
    """initial_pose(model, state) for fessim.sim.stepping.build_plant: the crank at angle_deg (thesis
    convention: 0 = right pedal up, forward positive); RuntimeError when OpenSim cannot assemble it."""
    def initial_pose(model: osim.Model, state: osim.State) -> None:
        crank = model.getCoordinateSet().get(CRANK_COORDINATE)
        start_rad = crank.getValue(state)
        turn_rad = (math.radians(angle_deg) - crank_angle_rad(start_rad)) % (2 * math.pi)
        steps = max(1, math.ceil(math.degrees(turn_rad) / TURN_STEP_DEG))
        for i in range(1, steps + 1):
            goal = osim.SimTKArrayCoordinateReference()
            # forward pedalling turns the pin coordinate negative (fessim.exercises.cycling)
            reference = osim.CoordinateReference(CRANK_COORDINATE, osim.Constant(start_rad - turn_rad * i / steps))
            reference.setWeight(math.inf)
            goal.push_back(reference)
            solver = osim.AssemblySolver(model, goal)
            solver.setAccuracy(ASSEMBLY_ACCURACY)
            try:
                solver.assemble(state)
            except RuntimeError as error:
                raise RuntimeError(f"OpenSim could not turn the crank to {angle_deg:.1f} deg: "
                                   f"{str(error).strip().splitlines()[0]}") from error
    return initial_pose
