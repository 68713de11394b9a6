"""CMA-ES (the `cma` package) as an ask/tell optimiser that minimises the cost.

The search runs in unit coordinates, each parameter mapped to [0, 1], so one step size fits
parameters of different units (a gain in [0, 10], a window bound in [0, 360] deg); `cma`'s
BoundTransform keeps every sample within [0, 1]. Its normal draws come from a numpy Generator
seeded by `seed` (cma's `randn` option), so cma never touches numpy's global random state.
"""

from __future__ import annotations

from typing import Any, Mapping

import cma
import numpy as np

from fessim.tuning.optimizer import AskTellOptimizer
from fessim.tuning.space import ParameterSpace


class CMAES(AskTellOptimizer):
    """CMA-ES within the space's bounds.

    space: the parameters and bounds; seed: of the numpy Generator;
    population_size: samples per generation (None: cma's default 4 + floor(3 ln n));
    sigma0: initial step size as a fraction of each parameter's range;
    initial_params: the initial mean (None: the middle of the bounds).
    """

    kind = "cmaes"

    def __init__(self, space: ParameterSpace, seed: int = 0, population_size: int | None = None,
                 sigma0: float = 0.3, initial_params: Mapping[str, float] | None = None):
        super().__init__(space)
        if not sigma0 > 0:
            raise ValueError(f"sigma0 must be > 0, got {sigma0}")
        self.seed = int(seed)
        self.sigma0 = float(sigma0)
        self.initial_params = (None if initial_params is None
                               else space.to_dict(space.clip(space.to_vector(initial_params))))
        self.rng = np.random.default_rng(self.seed)
        mean0 = (np.full(space.dimension, 0.5) if self.initial_params is None
                 else space.to_unit(space.to_vector(self.initial_params)))
        options = {"bounds": [0.0, 1.0], "randn": lambda *shape: self.rng.standard_normal(shape),
                   "seed": np.nan, "verbose": -9, "verb_log": 0, "verb_disp": 0}
        if population_size is not None:
            options["popsize"] = int(population_size)
        self.strategy = cma.CMAEvolutionStrategy(mean0.tolist(), self.sigma0, options)
        self.population_size = int(self.strategy.popsize)
        self._samples: list[np.ndarray] = []

    def config(self) -> dict[str, Any]:
        return {"space": self.space.to_json(), "seed": self.seed, "population_size": self.population_size,
                "sigma0": self.sigma0, "initial_params": self.initial_params}

    def _propose(self) -> np.ndarray:
        self._samples = self.strategy.ask()
        return self.space.from_unit(np.clip(np.array(self._samples), 0.0, 1.0))

    def _advance(self, vectors: np.ndarray, costs: np.ndarray) -> None:
        self.strategy.tell(self._samples, costs.tolist())
