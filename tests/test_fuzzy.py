"""QHG-Fuzzy: equal to a plain Mamdani evaluation, antisymmetric, saturating."""

import math

import numpy as np
import pytest

from fessim.controllers.contract import Observation
from fessim.controllers.fuzzy import (ANTISYMMETRIC_RULES, CENTRES, OUTPUT_UNIVERSE, PRINTED_RULES,
                                      SIGMA, FuzzyController, infer)


def reference_mamdani(e, de, rules):
    """Textbook Mamdani, one rule at a time: min for AND and implication, max aggregation, and
    the exact centroid of the piecewise-linear aggregated set."""
    e, de = min(max(e, -1.0), 1.0), min(max(de, -1.0), 1.0)
    mu = lambda x, centre: math.exp(-((x - centre) ** 2) / (2 * SIGMA**2))  # noqa: E731
    universe = [float(y) for y in OUTPUT_UNIVERSE]
    aggregated = [0.0] * len(universe)
    for i in range(5):
        for j in range(5):
            strength = min(mu(e, CENTRES[i]), mu(de, CENTRES[j]))
            for n, y in enumerate(universe):
                aggregated[n] = max(aggregated[n], min(strength, mu(y, CENTRES[rules[i][j]])))
    area = moment = 0.0
    for n in range(1, len(universe)):
        x1, x2, y1, y2 = universe[n - 1], universe[n], aggregated[n - 1], aggregated[n]
        area += (x2 - x1) * (y1 + y2) / 2
        moment += (x2 - x1) * (x1 * (2 * y1 + y2) + x2 * (y1 + 2 * y2)) / 6
    return moment / area


@pytest.mark.parametrize("rules", [ANTISYMMETRIC_RULES, PRINTED_RULES])
def test_equals_a_reference_mamdani_on_1000_random_pairs(rules):
    rng = np.random.default_rng(2024)
    for e, de in rng.uniform(-1.3, 1.3, size=(1000, 2)):
        assert infer(e, de, rules) == pytest.approx(reference_mamdani(e, de, rules), abs=1e-9)


def test_antisymmetric_table_gives_an_odd_controller():
    table = np.array(ANTISYMMETRIC_RULES)
    assert (table == 4 - table[::-1, ::-1]).all()
    rng = np.random.default_rng(7)
    for e, de in rng.uniform(-1, 1, size=(200, 2)):
        assert infer(-e, -de) == pytest.approx(-infer(e, de), abs=1e-12)
    assert infer(0.0, 0.0) == pytest.approx(0.0, abs=1e-12)


def test_printed_table_differs_from_the_pattern_in_two_cells():
    differing = {(i, j) for i in range(5) for j in range(5)
                 if ANTISYMMETRIC_RULES[i][j] != PRINTED_RULES[i][j]}
    assert differing == {(3, 2), (4, 1)}  # (e=PS, de=Z) and (e=PB, de=NS) printed as PB


def test_inputs_saturate_outside_the_universe():
    assert infer(5.0, 0.3) == infer(1.0, 0.3)
    assert infer(-0.2, -40.0) == infer(-0.2, -1.0)
    top = infer(1.0, 1.0)
    assert 0.8 < top < 1.0  # centroid of PB clipped to the universe
    assert infer(1.0, 1.0) >= max(infer(e, de) for e in np.linspace(-1, 1, 9) for de in np.linspace(-1, 1, 9))


def test_controller_scales_error_and_its_rate():
    flc = FuzzyController(g_e=1.3, g_de=0.022, control_period_s=0.02)
    first = Observation(time_s=0.0, crank_angle_rad=0.0, crank_velocity_rad_s=3.3)
    flc.reset(first)
    # e = 0.19 rad/s, no rate on the first step
    assert flc.step(0.0, first, 3.49) == pytest.approx(infer(1.3 * 0.19, 0.0))
    second = Observation(time_s=0.02, crank_angle_rad=0.0, crank_velocity_rad_s=3.2)
    # e = 0.29 rad/s, de/dt = 0.1 / 0.02 = 5 rad/s^2
    assert flc.step(0.02, second, 3.49) == pytest.approx(infer(1.3 * 0.29, 0.022 * 5.0))


def test_unknown_rule_table_is_rejected():
    with pytest.raises(ValueError, match="rule_table"):
        FuzzyController(rule_table="other")
