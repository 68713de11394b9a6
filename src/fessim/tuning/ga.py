"""The thesis's genetic algorithm (section 4.4, Algorithm 4.1) as an ask/tell optimiser.

Optimisers minimise a cost; the GA's fitness, "the higher the better", is fitness = -cost.
Algorithm 4.1 min-max normalises the fitness, which is invariant to any increasing affine map, so
f_n = (cost_max - cost) / (cost_max - cost_min): the best individual gets 1, the worst 0 (it is
never selected), whatever the cost's unit or sign.

One generation, from the told costs (every draw from one numpy Generator seeded by `seed`):
1. selection: N roulette-wheel draws (Algorithm 4.1) fill the mating pool, in draw order;
2. crossover: pool pairs (0, 1), (2, 3), ... cross with probability `crossover_probability`
   (arithmetic crossover, one weight a ~ U(0, 1) per gene: a*x + (1-a)*y and (1-a)*x + a*y, so
   children stay between their parents); an odd last parent is copied;
3. mutation: each gene of each child is, with probability `mutation_probability`, redrawn
   uniformly within its bounds;
4. elitism: the `elite_count` best individuals replace the first children, unchanged (they are
   evaluated again: a result store or a noisy scenario makes that cheap or useful).
The first generation is uniform within the bounds; `initial_params`, when given, is its first
individual (e.g. a preset's values, so the tuning can only improve on it).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from fessim.tuning.optimizer import AskTellOptimizer
from fessim.tuning.space import ParameterSpace


def selection_probabilities(fitness: Sequence[float]) -> np.ndarray:
    """Algorithm 4.1 steps 2-4: p_k = f_n(x_k) / sum(f_n), f_n min-max normalised (higher is better).

    When every fitness is equal (no normalisation possible), every individual gets 1 / N.
    """
    values = np.asarray(fitness, dtype=float)
    span = values.max() - values.min()
    if span == 0.0:
        return np.full(values.size, 1.0 / values.size)
    normalised = (values - values.min()) / span
    return normalised / normalised.sum()


def roulette_wheel(probabilities: np.ndarray, random_numbers: Sequence[float]) -> np.ndarray:
    """Algorithm 4.1 steps 5-6: for each r in [0, 1), the index k with q_(k-1) <= r < q_k.

    q is the cumulative probability; an individual of probability 0 is never chosen.
    """
    cumulative = np.cumsum(probabilities)
    cumulative /= cumulative[-1]  # exactly 1 at the end, so every r < 1 lands on a section
    return np.searchsorted(cumulative, np.asarray(random_numbers, dtype=float), side="right")


def arithmetic_crossover(first: np.ndarray, second: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two children w*x + (1-w)*y and (1-w)*x + w*y, per-gene weights w in [0, 1]."""
    return weights * first + (1 - weights) * second, (1 - weights) * first + weights * second


class GeneticAlgorithm(AskTellOptimizer):
    """Algorithm 4.1 GA; defaults are the thesis's (population 10, Pc 0.8, Pm 0.15, one elite).

    space: the parameters and bounds; seed: of the numpy Generator; population_size: N >= 2;
    crossover_probability, mutation_probability: in [0, 1] (per pair, per gene);
    elite_count: best individuals kept unchanged, 0 <= elite_count < N;
    initial_params: optional first individual of the first generation (clipped to the bounds).
    """

    kind = "ga"

    def __init__(self, space: ParameterSpace, seed: int = 0, population_size: int = 10,
                 crossover_probability: float = 0.8, mutation_probability: float = 0.15,
                 elite_count: int = 1, initial_params: Mapping[str, float] | None = None):
        super().__init__(space)
        if population_size < 2:
            raise ValueError(f"population_size must be >= 2, got {population_size}")
        if not 0 <= elite_count < population_size:
            raise ValueError(f"elite_count must be in [0, {population_size}), got {elite_count}")
        for name, probability in (("crossover_probability", crossover_probability),
                                  ("mutation_probability", mutation_probability)):
            if not 0.0 <= probability <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {probability}")
        self.seed = int(seed)
        self.population_size = int(population_size)
        self.crossover_probability = float(crossover_probability)
        self.mutation_probability = float(mutation_probability)
        self.elite_count = int(elite_count)
        self.initial_params = (None if initial_params is None
                               else space.to_dict(space.clip(space.to_vector(initial_params))))
        self.rng = np.random.default_rng(self.seed)
        self._next_population = self._first_population()

    def config(self) -> dict[str, Any]:
        return {"space": self.space.to_json(), "seed": self.seed, "population_size": self.population_size,
                "crossover_probability": self.crossover_probability,
                "mutation_probability": self.mutation_probability, "elite_count": self.elite_count,
                "initial_params": self.initial_params}

    def _first_population(self) -> np.ndarray:
        population = self.rng.uniform(self.space.lows, self.space.highs,
                                      size=(self.population_size, self.space.dimension))
        if self.initial_params is not None:
            population[0] = self.space.to_vector(self.initial_params)
        return population

    def _propose(self) -> np.ndarray:
        return self._next_population

    def _advance(self, vectors: np.ndarray, costs: np.ndarray) -> None:
        size, dimension = vectors.shape
        probabilities = selection_probabilities(-costs)
        pool = vectors[roulette_wheel(probabilities, self.rng.random(size))]
        children = pool.copy()
        for i in range(0, size - 1, 2):
            if self.rng.random() < self.crossover_probability:
                weights = self.rng.random(dimension)
                children[i], children[i + 1] = arithmetic_crossover(pool[i], pool[i + 1], weights)
        mutated = self.rng.random((size, dimension)) < self.mutation_probability
        redrawn = self.rng.uniform(self.space.lows, self.space.highs, size=(size, dimension))
        children = np.where(mutated, redrawn, children)
        elites = np.argsort(costs, kind="stable")[:self.elite_count]
        children[:self.elite_count] = vectors[elites]
        self._next_population = children
