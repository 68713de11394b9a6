"""The tricycle reduced to its one degree of freedom, sampled from the OpenSim model fessim builds.

- `reduce_model(model)`: the Reduction (crank-space tables, muscle parameters and curves, probes),
  sampled with OpenSim and cached on disk under a hash of the model's XML.
- `ReducedPlant(model, group_muscles, ignore_activation_dynamics=...)`: the OpenSim plant's
  interface (apply, apply_profile, advance, observe, record, activations, state_values,
  probe_inputs) over one plant.
- `ReducedBatch(reduction, plants)`: N plants stepped in one compiled call (hold, follow,
  advance, reset, crank_angle_rad, crank_velocity_rad_s, activations, probe_inputs).

OpenSim stays the referee: tests/test_reduced_plant.py and bench/bench_reduced.py compare them.
"""

from fessim.sim.reduced.batch import ReducedBatch
from fessim.sim.reduced.plant import ReducedPlant, ReducedPlantFailure
from fessim.sim.reduced.reduction import Reduction, reduce_model

__all__ = ["ReducedBatch", "ReducedPlant", "ReducedPlantFailure", "Reduction", "reduce_model"]
