"""Coupled oscillators of section 5.2 with the thesis's example parameters (Figures 5.4-5.6)."""

import math

import pytest

from fessim.controllers.oscillators import CoupledOscillators, phase_fixed_points, phase_rate

OMEGA_M, A_M, A_C1, OMEGA_REF = 2.0, 2.0, 2.0, 3.0  # rad/s


def simulate_three_oscillators(duration_s=30.0, dt_s=1e-3):
    """Model oscillator m (eq 5.2) driven by c1, which follows c2 through eq 5.9."""
    controller = CoupledOscillators(a_c1=A_C1)
    controller.reset(0.0)
    theta_m = -1.0  # start out of phase
    omega_m = 0.0
    for _ in range(round(duration_s / dt_s)):
        omega_m = OMEGA_M + A_M * math.sin(controller.theta_c1_rad - theta_m)
        controller.step(theta_m, OMEGA_REF, dt_s)
        theta_m += omega_m * dt_s
    return controller, theta_m, omega_m


def wrapped(angle_rad):
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def test_the_three_oscillators_lock_to_the_reference_frequency():
    controller, theta_m, omega_m = simulate_three_oscillators()
    assert omega_m == pytest.approx(OMEGA_REF, abs=1e-4)
    assert controller.omega_c1_rad_s == pytest.approx(OMEGA_REF, abs=1e-4)


def test_model_catches_c2_and_c1_leads_by_30_degrees():
    # Figure 5.6: theta_c2 - theta_m -> 0. At lock, omega_m = 2 + 2 sin(theta_c1 - theta_m) = 3,
    # so theta_c1 - theta_m -> asin(1/2) = pi/6.
    controller, theta_m, _ = simulate_three_oscillators()
    assert wrapped(controller.theta_c2_rad - theta_m) == pytest.approx(0.0, abs=1e-4)
    assert wrapped(controller.theta_c1_rad - theta_m) == pytest.approx(math.pi / 6, abs=1e-4)


def test_figure_5_4_attractors_and_repulsors_of_the_three_pairs():
    # c1-m: 1 - 4 sin(phi); c2-m: 1 - 2 sin(phi); c1-c2: -2 sin(phi)
    pairs = {"c1-m": (OMEGA_REF, OMEGA_M, A_C1, A_M), "c2-m": (OMEGA_REF, OMEGA_M, 0.0, A_M),
             "c1-c2": (OMEGA_REF, OMEGA_REF, A_C1, 0.0)}
    expected = {"c1-m": math.asin(0.25), "c2-m": math.pi / 6, "c1-c2": 0.0}
    for pair, parameters in pairs.items():
        attractor, repulsor = phase_fixed_points(*parameters)
        assert attractor == pytest.approx(expected[pair])
        assert repulsor == pytest.approx(math.pi - expected[pair])
        assert phase_rate(attractor, *parameters) == pytest.approx(0.0, abs=1e-12)
        # stable: the rate pushes phi back towards the attractor from both sides
        assert phase_rate(attractor - 0.1, *parameters) > 0 > phase_rate(attractor + 0.1, *parameters)
        # unstable: the rate pushes phi away from the repulsor
        assert phase_rate(repulsor - 0.1, *parameters) < 0 < phase_rate(repulsor + 0.1, *parameters)


def test_pairs_too_far_apart_cannot_lock():
    # eq 5.3: |omega_1 - omega_2| <= a_1 + a_2
    assert phase_fixed_points(6.0, 2.0, 2.0, 1.0) is None
    # at the limit, 5 - 2 = 2 + 1: sin(phi) = 1, attractor and repulsor meet at pi/2
    assert phase_fixed_points(5.0, 2.0, 2.0, 1.0) == pytest.approx((math.pi / 2, math.pi / 2))
    # just inside, 4.5 - 2 = 2.5 of 3: phi = asin(5/6) = 0.9851 and pi - 0.9851 = 2.1565
    assert phase_fixed_points(4.5, 2.0, 2.0, 1.0) == pytest.approx((0.98511, 2.15648), abs=1e-5)


def test_oscillator_pi_targets_the_oscillator_frequency():
    from fessim.controllers.contract import Observation
    from fessim.controllers.oscillators import OscillatorPIController

    law = OscillatorPIController(kp=1.0, ki=0.0, a_c1=1.42, control_period_s=0.02)
    at_rest = Observation(time_s=0.0, crank_angle_rad=1.0, crank_velocity_rad_s=3.0)
    law.reset(at_rest)
    # c2 starts on the crank: sin(0) = 0, target = omega_ref, error = 3.49 - 3.0
    assert law.step(0.0, at_rest, 3.49) == pytest.approx(0.49)
    # the crank has not moved while c2 advanced 3.49 * 0.02 rad: the target rises
    target = 3.49 + 1.42 * math.sin(3.49 * 0.02)
    assert law.step(0.02, at_rest, 3.49) == pytest.approx(target - 3.0)
    assert law.signals()["oscillator_velocity_rad_s"] == pytest.approx(target)
