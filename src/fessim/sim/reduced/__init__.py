"""The tricycle reduced to its one degree of freedom, sampled from the OpenSim model fessim builds.

ReducedPlant: the OpenSim plant's interface; ReducedBatch: N plants in one compiled call;
reduce_model: the tables (cached on disk by the model's XML hash).
"""

from fessim.sim.reduced.batch import ReducedBatch
from fessim.sim.reduced.plant import ReducedPlant, ReducedPlantFailure
from fessim.sim.reduced.reduction import Reduction, reduce_model

__all__ = ["ReducedBatch", "ReducedPlant", "ReducedPlantFailure", "Reduction", "reduce_model"]
