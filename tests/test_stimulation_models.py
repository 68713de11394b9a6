"""veltink-riener, three-compartment and excitation against hand-computed solutions."""

from __future__ import annotations

import math

import pytest

from fessim.stimulation import make_model


def advance(model, t_end_s, u, step_s=0.005):
    while model.t_s < t_end_s - 1e-12:
        model.advance(min(model.t_s + step_s, t_end_s), (), u)


def test_veltink_activation_is_a_first_order_step_response():
    """Default channel: 20-60 mA. u = 0.5 sends 40 mA, u_r = (40 - 20)/40 = 0.5; a = 0.5 (1 - exp(-t/0.26 s))."""
    model = make_model("veltink-riener", fatigue=False)
    for t_s in (0.1, 0.26, 1.0):
        advance(model, t_s, 0.5)
        assert model.states["a"] == pytest.approx(0.5 * (1 - math.exp(-t_s / 0.26)), rel=1e-12)
    assert model.normalised_force == pytest.approx(model.states["a"], rel=1e-12)
    assert model.force_capacity == 1.0


def test_riener_fitness_at_full_activation_and_its_recovery():
    """At a = 1 and 33 Hz, fit' = (0.2 - fit) lam/30 s + (1 - fit)(1 - lam)/50 s, linear with constant
    coefficients; at a = 0, fit recovers as 1 - (1 - fit0) exp(-t/50 s)."""
    model = make_model("veltink-riener")
    model.activation = 1.0
    advance(model, 60.0, 1.0, step_s=0.02)  # 60 mA: u_r = 1, a stays 1
    lam = 1 - 0.6 + 0.6 * (33.0 / 100.0) ** 2
    rate = lam / 30.0 + (1 - lam) / 50.0
    fit_inf = (0.2 * lam / 30.0 + (1 - lam) / 50.0) / rate
    expected = fit_inf + (1 - fit_inf) * math.exp(-rate * 60.0)
    assert model.force_capacity == pytest.approx(expected, rel=1e-9)
    assert model.normalised_force == pytest.approx(expected, rel=1e-9)
    model.activation = 0.0
    start_s, fit0 = model.t_s, model.fitness
    advance(model, start_s + 40.0, 0.0, step_s=0.02)
    assert model.fitness == pytest.approx(1 - (1 - fit0) * math.exp(-40.0 / 50.0), rel=1e-9)


def test_riener_frequency_factor_scales_the_force():
    """a_f = (f/10)^2 / (1 + (f/10)^2): at 20 Hz the force is a_f(20)/a_f(33) of the 33 Hz force."""
    at_33 = make_model("veltink-riener", fatigue=False)
    at_33.advance_input(1.0, 60.0, 33.0)
    at_20 = make_model("veltink-riener", fatigue=False)
    at_20.advance_input(1.0, 60.0, 20.0)
    af = lambda f: (f / 10) ** 2 / (1 + (f / 10) ** 2)  # noqa: E731
    assert at_20.normalised_force / at_33.normalised_force == pytest.approx(af(20) / af(33), rel=1e-12)


def test_three_compartment_recruitment_from_rest_without_fatigue():
    """F = 0, TL = 1: MA' = (0.5 + 1.5 MA)(1 - MA)/0.01 s, so (1 + 3 MA)/(1 - MA) = exp(2t/0.01 s)."""
    model = make_model("three-compartment", fatigue=False)
    for t_s in (0.005, 0.01, 0.02):
        advance(model, t_s, 1.0)
        e = math.exp(2 * t_s / 0.01)
        assert model.normalised_force == pytest.approx((e - 1) / (e + 3), rel=1e-4)


def test_three_compartment_rest_recovery_and_steady_state():
    model = make_model("three-compartment")
    model.fatigued = 0.3  # MA = 0, TL = 0: no flow; MF recovers at r R = 150 x 9.4e-5 /s
    advance(model, 60.0, 0.0, step_s=0.02)
    assert model.states["mf"] == pytest.approx(0.3 * math.exp(-150 * 9.4e-5 * 60.0), rel=1e-9)
    assert model.force_capacity == pytest.approx(1 - model.states["mf"], rel=1e-12)
    # Fast F = 1 /s, R = 0.5 /s at TL = 1: MF = (F/R) MA = 2 MA, MR = 1 - 3 MA, and LD MR = F MA reads
    # (1 - 3 MA)(0.5 + 1.5 MA)/0.01 = MA, i.e. 450 MA^2 + MA - 50 = 0.
    fast = make_model("three-compartment", fatigue_per_s=1.0, recovery_per_s=0.5)
    advance(fast, 30.0, 1.0, step_s=0.02)
    ma = (-1 + math.sqrt(1 + 4 * 450 * 50)) / (2 * 450)
    assert fast.states["ma"] == pytest.approx(ma, rel=1e-6)
    assert fast.states["mf"] == pytest.approx(2 * ma, rel=1e-6)


def test_excitation_is_the_command():
    model = make_model("excitation")
    model.advance(0.02, (), 0.4)
    assert (model.normalised_force, model.force_capacity, model.force_n) == (0.4, 1.0, None)
    model.advance(0.04, (), 1.3)
    assert model.normalised_force == 1.0
    model.advance(0.06, (), -0.5)
    assert model.normalised_force == 0.0
