"""QHG-Fuzzy: equal to an independent Mamdani evaluation (scikit-fuzzy's control API), the lab's
saturation outside [-1, 1], antisymmetric rules."""

import math

import numpy as np
import pytest
import skfuzzy
from skfuzzy import control

from fessim.controllers.contract import Observation
from fessim.controllers.fuzzy import (
    ANTISYMMETRIC_RULES,
    CENTRES,
    LAB_SIGMA,
    LABELS,
    OUTPUT_UNIVERSE,
    PRINTED_RULES,
    SIGMA_CROSSING_HALF,
    FuzzyController,
    infer,
    memberships,
)
from fessim.controllers.mamdani import centroid

RESOLUTION = OUTPUT_UNIVERSE[1] - OUTPUT_UNIVERSE[0]  # 0.01, the output universe's step


def skfuzzy_system(rules, sigma):
    """The same Mamdani system built with skfuzzy.control: its own antecedent sampling (2001 points),
    rule objects, min/max and centroid."""
    inputs = np.linspace(-1.0, 1.0, 2001)
    e = control.Antecedent(inputs, "e")
    de = control.Antecedent(inputs, "de")
    u = control.Consequent(OUTPUT_UNIVERSE, "u", defuzzify_method="centroid")
    for variable in (e, de, u):
        for label, centre in zip(LABELS, CENTRES):
            variable[label] = skfuzzy.gaussmf(variable.universe, centre, sigma)
    rule_list = [control.Rule(e[LABELS[i]] & de[LABELS[j]], u[LABELS[rules[i][j]]])
                 for i in range(5) for j in range(5)]
    return control.ControlSystemSimulation(control.ControlSystem(rule_list), clip_to_bounds=True)


def skfuzzy_u(simulation, e, de):
    simulation.input["e"], simulation.input["de"] = e, de
    simulation.compute()
    return simulation.output["u"]


def lab_reference(simulation, e, de):
    """cycling_fuzzy.m lines 16-20: 1 if either input > 1, else -1 if either < -1, else Mamdani."""
    if e > 1 or de > 1:
        return 1.0
    if e < -1 or de < -1:
        return -1.0
    return skfuzzy_u(simulation, e, de)


pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")

# scikit-fuzzy's control API takes about 10 ms a pair: 400 pairs keep the suite short and still put
# 174 inside the universe (the Mamdani branch) and 226 outside (the saturation)
PAIRS = np.random.default_rng(2024).uniform(-1.5, 1.5, size=(400, 2))


@pytest.mark.parametrize("rules", [ANTISYMMETRIC_RULES, PRINTED_RULES])
def test_lab_semantics_equal_skfuzzy_control_on_400_pairs(rules):
    simulation = skfuzzy_system(rules, LAB_SIGMA)
    outside = 0
    for e, de in PAIRS:
        outside += max(abs(e), abs(de)) > 1
        assert infer(e, de, rules) == pytest.approx(lab_reference(simulation, e, de), abs=RESOLUTION)
    assert 150 < outside < 290  # both branches exercised


def test_clip_semantics_equal_skfuzzy_control_with_clipped_inputs():
    simulation = skfuzzy_system(ANTISYMMETRIC_RULES, SIGMA_CROSSING_HALF)
    for e, de in PAIRS[:150]:
        expected = skfuzzy_u(simulation, e, de)
        assert infer(e, de, ANTISYMMETRIC_RULES, SIGMA_CROSSING_HALF, "clip") == pytest.approx(expected, abs=RESOLUTION)


def test_compiled_centroid_and_memberships_equal_scikit_fuzzys_to_the_last_bit():
    # the controller's own path is fessim.controllers.mamdani's centroid and a vectorised gaussmf: the
    # same floats as scikit-fuzzy's defuzz and gaussmf, so every run's trace is as it was with them
    rng = np.random.default_rng(7)
    for value in rng.uniform(-1.0, 1.0, 2000):
        expected = np.array([skfuzzy.gaussmf(np.array([value]), c, LAB_SIGMA)[0] for c in CENTRES])
        assert np.array_equal(memberships(value), expected)
    outputs = np.array([skfuzzy.gaussmf(OUTPUT_UNIVERSE, c, LAB_SIGMA) for c in CENTRES])
    strengths = [np.where(rng.uniform(size=5) < 0.6, rng.uniform(size=5), 0.0) for _ in range(300)]  # some rules off
    sets = [np.max(np.minimum(strength[:, None], outputs), axis=0) for strength in strengths if strength.any()]
    sets += [np.r_[np.zeros(100), np.ones(101)], np.r_[np.zeros(200), 0.5]]  # rectangles, a lone triangle
    for aggregated in sets:
        assert centroid(OUTPUT_UNIVERSE, aggregated) == skfuzzy.defuzz(OUTPUT_UNIVERSE, aggregated, "centroid")
    empty = np.zeros(OUTPUT_UNIVERSE.size)  # defuzz refuses it; its centroid, which this mirrors, gives 0
    assert centroid(OUTPUT_UNIVERSE, empty) == skfuzzy.defuzzify.centroid(OUTPUT_UNIVERSE, empty) == 0.0
    assert centroid(np.array([0.3]), np.array([0.7])) == skfuzzy.defuzz(np.array([0.3]), np.array([0.7]), "centroid")


def numpy_mamdani(e, de, rules, sigma):
    """The inference in numpy and scikit-fuzzy, as fessim ran it before it was compiled."""
    mu_e, mu_de = (np.array([skfuzzy.gaussmf(np.array([min(max(v, -1.0), 1.0)]), c, sigma)[0] for c in CENTRES])
                   for v in (e, de))
    firing = np.minimum.outer(mu_e, mu_de)
    strength = np.array([firing[np.asarray(rules) == k].max(initial=0.0) for k in range(len(LABELS))])
    outputs = np.array([skfuzzy.gaussmf(OUTPUT_UNIVERSE, c, sigma) for c in CENTRES])
    return skfuzzy.defuzz(OUTPUT_UNIVERSE, np.max(np.minimum(strength[:, None], outputs), axis=0), "centroid")


@pytest.mark.parametrize("rules, sigma", [(ANTISYMMETRIC_RULES, LAB_SIGMA), (PRINTED_RULES, SIGMA_CROSSING_HALF)])
def test_compiled_inference_equals_the_numpy_one_to_the_last_bit(rules, sigma):
    for e, de in np.random.default_rng(11).uniform(-1.2, 1.2, size=(1000, 2)):
        assert infer(e, de, rules, sigma, "clip") == numpy_mamdani(e, de, rules, sigma)
    assert math.isnan(infer(math.nan, 0.2)) and infer(math.nan, 1.5) == 1.0  # NaN: no command, unless saturated


def test_saturation_follows_the_lab_order():
    assert infer(1.01, -0.3) == 1.0
    assert infer(0.2, -1.01) == -1.0
    assert infer(-2.0, 2.0) == 1.0  # the positive test comes first
    assert infer(-1.0, 1.0) == pytest.approx(0.0, abs=1e-12)  # on the boundary: Mamdani, NB + PB -> Z
    # clipping instead gives the Mamdani value at the edge, not the saturation
    assert infer(5.0, 0.3, out_of_range="clip") == infer(1.0, 0.3, out_of_range="clip") < 1.0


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


def test_controller_scales_error_and_its_rate():
    flc = FuzzyController(g_e=1.3, g_de=0.022, control_period_s=0.02)
    first = Observation(time_s=0.0, crank_angle_rad=0.0, crank_velocity_rad_s=3.3)
    flc.reset(first)
    # e = 0.19 rad/s, no rate on the first step
    assert flc.step(0.0, first, 3.49) == pytest.approx(infer(1.3 * 0.19, 0.0))
    second = Observation(time_s=0.02, crank_angle_rad=0.0, crank_velocity_rad_s=3.2)
    # e = 0.29 rad/s, de/dt = 0.1 / 0.02 = 5 rad/s^2
    assert flc.step(0.02, second, 3.49) == pytest.approx(infer(1.3 * 0.29, 0.022 * 5.0))
    # e = 1.0 rad/s: 1.3 > 1, so the lab's controller saturates at 1
    third = Observation(time_s=0.04, crank_angle_rad=0.0, crank_velocity_rad_s=2.49)
    assert flc.step(0.04, third, 3.49) == 1.0


@pytest.mark.parametrize("field, value", [("rule_table", "other"), ("out_of_range", "wrap"), ("sigma", 0.0)])
def test_bad_settings_are_rejected(field, value):
    with pytest.raises(ValueError, match=field):
        FuzzyController(**{field: value})
