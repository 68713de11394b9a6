"""The fuzzy logic controller QHG-Fuzzy of section 5.3.4 (adapted from Abdulla et al. 2014).

Mamdani inference: inputs e (velocity error, rad/s) and de (its rate of change, rad/s^2) are
scaled by G_e and G_de; five equally spaced Gaussian membership functions NB NS Z PS PB on each
input and on the output; AND = min, implication = min, aggregation = max; centroid
defuzzification (scikit-fuzzy's, compiled with the inference: fessim.controllers.mamdani) over a
201-point output universe. The defuzzified value is the stimulation level; a negative value
stimulates nothing.

The thesis gives neither the Gaussians' width nor what happens to a scaled input outside
[-1, 1]; both follow the lab's release it takes G_e and G_de from (de Sousa et al. 2016,
CyclingLibrary/cycling_fuzzy.m): sigma 0.2 (lines 25-76, `params = [0.2 c]`) and "saturate":
u = 1 when either scaled input exceeds 1, else u = -1 when either is below -1, Mamdani only
inside the square (lines 16-20). "clip" (clip each input to [-1, 1], then infer) with
SIGMA_CROSSING_HALF is fessim's earlier reading, kept because it is continuous in e and de.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import skfuzzy

from fessim.controllers.contract import CONTROL_PERIOD_S, Observation
from fessim.controllers.mamdani import mamdani_centroid

LABELS = ("NB", "NS", "Z", "PS", "PB")
CENTRES = np.linspace(-1.0, 1.0, len(LABELS))
# cycling_fuzzy.m lines 25-76: every membership function is gaussmf with sigma 0.2.
LAB_SIGMA = 0.2
# Neighbouring membership functions cross at 0.5: exp(-(0.25)^2 / (2 sigma^2)) = 0.5.
SIGMA_CROSSING_HALF = 0.25 / math.sqrt(2.0 * math.log(2.0))
OUTPUT_UNIVERSE = np.linspace(-1.0, 1.0, 201)
OUT_OF_RANGE = ("saturate", "clip")

# Rows: e from NB to PB; columns: de from NB to PB; entries: index of the output label.
# The antisymmetric table, output = clip(i + j - 2): the default (see README); it is the lab's
# rule list exactly (cycling_fuzzy.m lines 80-104).
ANTISYMMETRIC_RULES = tuple(tuple(min(max(i + j - 2, 0), 4) for j in range(5)) for i in range(5))
# Table 5.4 exactly as printed: differs at (e=PS, de=Z) -> PB and (e=PB, de=NS) -> PB.
PRINTED_RULES = (
    (0, 0, 0, 1, 2),
    (0, 0, 1, 2, 3),
    (0, 1, 2, 3, 4),
    (1, 2, 4, 4, 4),
    (2, 4, 4, 4, 4),
)
RULE_TABLES = {"antisymmetric": ANTISYMMETRIC_RULES, "printed": PRINTED_RULES}


def memberships(value: float, sigma: float = LAB_SIGMA) -> np.ndarray:
    """Degree of each of the five labels for a normalised input: skfuzzy.gaussmf's formula, the five at once."""
    return np.exp(-((value - CENTRES) ** 2.) / (2 * sigma ** 2.))


@functools.lru_cache(maxsize=8)
def output_memberships(sigma: float) -> np.ndarray:
    """The five output sets sampled on OUTPUT_UNIVERSE (rows NB..PB)."""
    return np.array([skfuzzy.gaussmf(OUTPUT_UNIVERSE, c, sigma) for c in CENTRES])


def saturated(e_normalised: float, de_normalised: float) -> float | None:
    """The lab's out-of-range rule: 1, -1, or None when both inputs lie in [-1, 1].

    The positive test comes first (cycling_fuzzy.m line 16), so e = -2 with de = 2 gives 1.
    """
    if e_normalised > 1.0 or de_normalised > 1.0:
        return 1.0
    if e_normalised < -1.0 or de_normalised < -1.0:
        return -1.0
    return None


def infer(e_normalised: float, de_normalised: float, rules=ANTISYMMETRIC_RULES, sigma: float = LAB_SIGMA,
          out_of_range: str = "saturate") -> float:
    """Mamdani inference and centroid defuzzification on normalised inputs."""
    if out_of_range == "saturate":
        limit = saturated(e_normalised, de_normalised)
        if limit is not None:
            return limit
    if math.isnan(e_normalised) or math.isnan(de_normalised):
        return math.nan  # not a command: the loop's guard stops the run
    mu_e = memberships(min(max(e_normalised, -1.0), 1.0), sigma)
    mu_de = memberships(min(max(de_normalised, -1.0), 1.0), sigma)
    return mamdani_centroid(mu_e, mu_de, rule_array(rules), output_memberships(sigma), OUTPUT_UNIVERSE)


@functools.lru_cache(maxsize=8)
def rule_array(rules) -> np.ndarray:
    """A rule table (e rows, de columns, output label indices) as an integer array."""
    return np.asarray(rules, dtype=np.int64)


@dataclass
class FuzzyController:
    """QHG-Fuzzy: u = FLC(G_e * e, G_de * de/dt), e = reference - measured velocity (rad/s).

    g_e: 1 per rad/s; g_de: s^2 per rad; rule_table: 'antisymmetric' (default) or 'printed';
    sigma: the Gaussians' width (0.2, the lab's); out_of_range: 'saturate' (the lab's) or 'clip'.
    """

    TUNABLE = {"g_e": (0.0, 5.0), "g_de": (0.0, 0.2)}

    g_e: float = 1.3
    g_de: float = 0.022
    rule_table: str = "antisymmetric"
    sigma: float = LAB_SIGMA
    out_of_range: str = "saturate"
    control_period_s: float = CONTROL_PERIOD_S
    previous_error_rad_s: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        if self.rule_table not in RULE_TABLES:
            raise ValueError(f"rule_table must be one of {', '.join(RULE_TABLES)}, got {self.rule_table!r}")
        if self.out_of_range not in OUT_OF_RANGE:
            raise ValueError(f"out_of_range must be one of {', '.join(OUT_OF_RANGE)}, got {self.out_of_range!r}")
        if not 0.0 < self.sigma <= 1.0:
            raise ValueError(f"sigma must be in (0, 1], got {self.sigma}")
        for name in ("g_e", "g_de"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")

    def reset(self, observation: Observation) -> None:
        self.previous_error_rad_s = None

    def step(self, t_s: float, observation: Observation, reference_rad_s: float) -> float:
        error_rad_s = reference_rad_s - observation.crank_velocity_rad_s
        previous = error_rad_s if self.previous_error_rad_s is None else self.previous_error_rad_s
        self.previous_error_rad_s = error_rad_s
        error_rate_rad_s2 = (error_rad_s - previous) / self.control_period_s
        return infer(self.g_e * error_rad_s, self.g_de * error_rate_rad_s2,
                     RULE_TABLES[self.rule_table], self.sigma, self.out_of_range)
