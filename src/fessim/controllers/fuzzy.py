"""The fuzzy logic controller QHG-Fuzzy of section 5.3.4 (adapted from Abdulla et al. 2014).

Mamdani inference: inputs e (velocity error, rad/s) and de (its rate of change, rad/s^2) are
scaled by G_e and G_de and clipped to [-1, 1]; five equally spaced Gaussian membership functions
NB NS Z PS PB on each input and on the output; AND = min, implication = min, aggregation = max;
centroid defuzzification (scikit-fuzzy) over a 201-point output universe. The defuzzified value
is the stimulation level; a negative value stimulates nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import skfuzzy

from fessim.controllers.contract import Observation

LABELS = ("NB", "NS", "Z", "PS", "PB")
CENTRES = np.linspace(-1.0, 1.0, len(LABELS))
# Neighbouring membership functions cross at 0.5: exp(-(0.25)^2 / (2 sigma^2)) = 0.5.
SIGMA = 0.25 / math.sqrt(2.0 * math.log(2.0))
OUTPUT_UNIVERSE = np.linspace(-1.0, 1.0, 201)

# Rows: e from NB to PB; columns: de from NB to PB; entries: index of the output label.
# The antisymmetric table, output = clip(i + j - 2): the default (see README).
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


def memberships(value: float) -> np.ndarray:
    """Degree of each of the five labels for a normalised input in [-1, 1]."""
    return np.array([skfuzzy.gaussmf(np.array([value]), c, SIGMA)[0] for c in CENTRES])


OUTPUT_MEMBERSHIPS = np.array([skfuzzy.gaussmf(OUTPUT_UNIVERSE, c, SIGMA) for c in CENTRES])


def infer(e_normalised: float, de_normalised: float, rules=ANTISYMMETRIC_RULES) -> float:
    """Mamdani inference and centroid defuzzification on normalised inputs (clipped to [-1, 1])."""
    mu_e = memberships(min(max(e_normalised, -1.0), 1.0))
    mu_de = memberships(min(max(de_normalised, -1.0), 1.0))
    firing = np.minimum.outer(mu_e, mu_de)
    rule_output = np.asarray(rules)
    strength = np.array([firing[rule_output == k].max(initial=0.0) for k in range(len(LABELS))])
    aggregated = np.max(np.minimum(strength[:, None], OUTPUT_MEMBERSHIPS), axis=0)
    return float(skfuzzy.defuzz(OUTPUT_UNIVERSE, aggregated, "centroid"))


@dataclass
class FuzzyController:
    """QHG-Fuzzy: u = FLC(G_e * e, G_de * de/dt), e = reference - measured velocity (rad/s).

    g_e: 1 per rad/s; g_de: s^2 per rad; rule_table: 'antisymmetric' (default) or 'printed'.
    """

    TUNABLE = {"g_e": (0.0, 5.0), "g_de": (0.0, 0.2)}

    g_e: float = 1.3
    g_de: float = 0.022
    rule_table: str = "antisymmetric"
    control_period_s: float = 0.02
    previous_error_rad_s: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        if self.rule_table not in RULE_TABLES:
            raise ValueError(f"rule_table must be one of {', '.join(RULE_TABLES)}, got {self.rule_table!r}")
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
                     RULE_TABLES[self.rule_table])
