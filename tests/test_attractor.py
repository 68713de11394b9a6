"""Attractor dynamics of sections 2.4 and 6.2.2-6.2.4: control layer, timing layer and feedbacks."""

import math

import pytest

from fessim.controllers.attractor import (
    AttractorController,
    AttractorDynamics,
    ControlLayer,
    CoupledAttractorController,
    coupled_frequency_rad_s,
    feedback_frequency_rad_s,
    hopf_m,
    normalized_inputs,
    seat_inputs,
    unit_amplitude,
)
from fessim.controllers.contract import RowingObservation
from fessim.controllers.rowing_fsc import RowingFSC

DT_S = 0.02  # one iteration = one control period
OMEGA_REF = 2.33  # rad/s, Table 6.3


def constant_frequency(x, y):
    return OMEGA_REF


def run(dynamics, inputs_at, duration_s, frequency=constant_frequency, amplitude=unit_amplitude):
    """Advance the layers with inputs_at(t) -> (S_i, S_t); return samples (t, x, y, u_i, u_h, u_t)."""
    samples = []
    for k in range(round(duration_s / DT_S)):
        dynamics.advance(DT_S, *inputs_at(k * DT_S), frequency, amplitude, substeps=4)
        samples.append(((k + 1) * DT_S, dynamics.x, dynamics.y, *dynamics.activities))
    return samples


def test_control_layer_starts_at_rest_with_the_initial_neuron_active():
    # the equilibrium of Table 6.2 with S_i = 1, S_t = 0 and beta = 0.009: u = [1/(1+beta), ~beta, 0]
    dynamics = AttractorDynamics()
    u_i, u_h, u_t = dynamics.activities
    assert u_i == pytest.approx(1 / 1.009)
    assert u_h == pytest.approx(0.009 / 1.009**2)
    assert u_t == 0.0
    rates = ControlLayer().rates(dynamics.z[:6], 1.0, 0.0)
    assert max(abs(r) for r in rates) < 1e-12
    assert (dynamics.x, dynamics.y) == (-0.1, 0.0)


def test_figure_6_7_the_active_neuron_follows_the_inputs():
    # Figure 6.7: [S_i, S_t] = [1, 0], then [0, 0], [0, 1], [0, 0] at iterations 25, 50, 75.
    # Within 25 iterations (0.5 s = 5 t_r) the new neuron exceeds 0.95 and the others fall below 0.05.
    schedule = [(1, 0)] * 25 + [(0, 0)] * 25 + [(0, 1)] * 25 + [(0, 0)] * 25
    samples = run(AttractorDynamics(), lambda t_s: schedule[round(t_s / DT_S)], len(schedule) * DT_S)
    winners = {25: 0, 50: 1, 75: 2, 100: 1}  # index in (u_i, u_h, u_t)
    for iteration, winner in winners.items():
        activities = samples[iteration - 1][3:]
        assert activities[winner] > 0.95, (iteration, activities)
        assert all(u < 0.05 for k, u in enumerate(activities) if k != winner), (iteration, activities)
    # the initial neuron, inhibited by its own adaptation (-beta v_i), switches fully off
    assert samples[49][3] == 0.0
    # never two neurons fully active at once
    assert all(sorted(s[3:])[1] < 0.75 for s in samples)


def figure_6_8_inputs(t_s):
    """[S_i, S_t] = [1, 0], then [0, 0], [0, 1], [0, 0], [1, 0] at 1.0, 5.0, 7.5, 8.5 s."""
    for start_s, inputs in ((8.5, (1, 0)), (7.5, (0, 0)), (5.0, (0, 1)), (1.0, (0, 0))):
        if t_s >= start_s - 1e-9:
            return inputs
    return 1, 0


def test_figure_6_8_timing_layer_settles_on_the_attractors_and_oscillates_between():
    samples = {round(s[0], 2): s for s in run(AttractorDynamics(), figure_6_8_inputs, 10.0)}
    # u_i active: x, y stay on the initial attractor -0.1
    assert samples[1.0][1:3] == pytest.approx((-0.1, 0.0), abs=1e-3)
    # u_h active: x, y leave the attractor and the oscillation grows to amplitude ~1
    assert max(abs(samples[round(t, 2)][1]) for t in (3.6, 3.8, 4.0)) > 0.9
    assert math.hypot(*samples[5.0][1:3]) == pytest.approx(1.0, abs=0.01)
    # u_t active: x, y settle on the target attractor +0.1 within 1 s
    for t_s in (6.0, 7.0, 7.5):
        assert samples[t_s][1:3] == pytest.approx((0.1, 0.0), abs=1e-3)
    # u_h again (7.5-8.5 s): the oscillation restarts from +0.1, y leaves 0
    assert abs(samples[8.4][2]) > 0.2
    # u_i again: back on -0.1 within 1 s
    for t_s in (9.5, 10.0):
        assert samples[t_s][1:3] == pytest.approx((-0.1, 0.0), abs=1e-3)


def test_hopf_oscillation_has_amplitude_one_at_the_hopf_frequency():
    samples = run(AttractorDynamics(), lambda t_s: (0, 0), 30.0)
    late = [s for s in samples if s[0] > 15.0]
    assert all(math.hypot(s[1], s[2]) == pytest.approx(1.0, abs=1e-3) for s in late)
    upward_crossings = [s1[0] for s0, s1 in zip(late, late[1:]) if s0[2] < 0 <= s1[2]]
    cycles = len(upward_crossings) - 1
    assert cycles >= 4
    # (x, y) turns at u_h omega; u_h = 0.993 here, lowered by its own adaptation beta v_h
    u_h = late[-1][4]
    assert u_h == pytest.approx(1.0, abs=0.01)
    mean_period_s = (upward_crossings[-1] - upward_crossings[0]) / cycles
    assert mean_period_s == pytest.approx(2 * math.pi / (u_h * OMEGA_REF), abs=DT_S / cycles)
    # omega > 0 turns (x, y) counter-clockwise
    turn_rad = math.atan2(late[-1][2], late[-1][1]) - math.atan2(late[-2][2], late[-2][1])
    assert math.remainder(turn_rad, 2 * math.pi) / DT_S == pytest.approx(u_h * OMEGA_REF, rel=1e-3)


def test_integration_is_converged_with_four_rk4_substeps():
    def trajectory(substeps):
        dynamics, points = AttractorDynamics(), []
        for k in range(500):
            dynamics.advance(DT_S, *figure_6_8_inputs(k * DT_S), constant_frequency, unit_amplitude, substeps)
            points.extend(dynamics.z)
        return points

    assert trajectory(4) == pytest.approx(trajectory(32), abs=1e-4)


def test_eq_6_9_frequency_falls_while_the_right_muscles_row_and_rises_otherwise():
    # Drive: seat 0.2 m ahead of Handle Pull (e > 0) with quadriceps (x > 0): slower
    assert feedback_frequency_rad_s(OMEGA_REF, 2.32, 0.2, 0.8) == pytest.approx((1 - 2.32 * 0.2 * 0.8) * OMEGA_REF)
    assert feedback_frequency_rad_s(OMEGA_REF, 2.32, 0.2, 0.8) < OMEGA_REF
    # Recovery: seat behind Catch (e < 0) with hamstrings (x < 0): slower too
    assert feedback_frequency_rad_s(OMEGA_REF, 2.32, -0.2, -0.8) < OMEGA_REF
    # wrong muscle for the direction (start of a half stroke): faster
    assert feedback_frequency_rad_s(OMEGA_REF, 2.32, 0.3, -0.1) > OMEGA_REF
    assert feedback_frequency_rad_s(OMEGA_REF, 2.32, 0.0, 0.9) == OMEGA_REF


def test_eq_6_10_amplitude_grows_when_the_motion_lags_and_shrinks_when_it_leads():
    assert hopf_m(OMEGA_REF, OMEGA_REF, 0.3) == 1.0
    # stuck at Handle Pull (dtheta_m/dt = 0) with x = +0.1: m = 1 + omega_ref * 0.9
    assert hopf_m(0.0, OMEGA_REF, 0.1) == pytest.approx(1 + OMEGA_REF * 0.9)
    assert hopf_m(OMEGA_REF + 0.5, OMEGA_REF, -0.5) == pytest.approx(1 - 0.5 * 1.5)
    assert hopf_m(OMEGA_REF + 10.0, OMEGA_REF, -0.5) == 0.0
    # |1 - x|: no correction at x = 1
    assert hopf_m(0.0, OMEGA_REF, 1.0) == 1.0


def test_the_hopf_amplitude_follows_m():
    for m in (0.25, 2.0):
        samples = run(AttractorDynamics(), lambda t_s: (0, 0), 20.0, amplitude=lambda x, m=m: m)
        assert math.hypot(samples[-1][1], samples[-1][2]) == pytest.approx(math.sqrt(m), abs=1e-3)


def test_eq_6_14_coupled_frequency_speeds_up_when_the_motion_leads_and_slows_when_it_lags():
    a_c1, omega_ref = 3.50, 2.30
    theta_c1 = 1.0
    x, y = math.cos(theta_c1), math.sin(theta_c1)
    assert coupled_frequency_rad_s(omega_ref, a_c1, theta_c1, x, y) == pytest.approx(omega_ref)
    assert coupled_frequency_rad_s(omega_ref, a_c1, theta_c1 + 0.3, x, y) > omega_ref
    assert coupled_frequency_rad_s(omega_ref, a_c1, theta_c1 - 0.3, x, y) < omega_ref
    assert coupled_frequency_rad_s(omega_ref, a_c1, theta_c1 + math.pi / 2, x, y) == pytest.approx(omega_ref + a_c1)
    # the wrapped motion angle in [0, 2 pi) works across the wrap
    assert coupled_frequency_rad_s(omega_ref, a_c1, 0.1, 1.0, -0.1) > omega_ref


@pytest.mark.parametrize("motion_rad_s", [1.5, 3.0])
def test_the_coupled_oscillator_locks_to_a_faster_or_slower_motion(motion_rad_s):
    # eq 6.14 with the motion theta_m = Omega t: theta_c1 speeds up (Omega > omega_ref) or slows
    # down (Omega < omega_ref) to Omega, lagging or leading by asin((Omega - omega_ref) / a_c1)
    a_c1, omega_ref = 3.50, 2.30
    dynamics = AttractorDynamics()
    angle_before = None
    for k in range(round(20.0 / DT_S)):
        theta_m = (motion_rad_s * k * DT_S) % (2 * math.pi)
        angle_before = math.atan2(dynamics.y, dynamics.x)
        dynamics.advance(DT_S, 0.0, 0.0, lambda x, y, th=theta_m: coupled_frequency_rad_s(omega_ref, a_c1, th, x, y),
                         unit_amplitude, substeps=4)
    rate = math.remainder(math.atan2(dynamics.y, dynamics.x) - angle_before, 2 * math.pi) / DT_S
    assert rate == pytest.approx(motion_rad_s, rel=0.02)
    lag = math.remainder(theta_m - math.atan2(dynamics.y, dynamics.x), 2 * math.pi)
    assert lag == pytest.approx(math.asin((motion_rad_s - omega_ref) / a_c1), abs=0.05)


def test_seat_inputs_switch_near_the_goal():
    s_c, s_hp = 0.29, -0.07
    # to Handle Pull: S_i = 0; S_t ~0 at Catch, 0.5 at 0.7 s_hp, 0.60 at s_hp
    assert seat_inputs(s_c, True, s_c, s_hp) == pytest.approx((0.0, 0.0), abs=2e-3)
    assert seat_inputs(0.7 * s_hp, True, s_c, s_hp)[1] == pytest.approx(0.5)
    assert seat_inputs(s_hp, True, s_c, s_hp)[1] == pytest.approx(0.604, abs=1e-3)
    # to Catch: S_t = 0; S_i ~0 at Handle Pull, 0.5 at 0.7 s_c, 0.85 at s_c
    assert seat_inputs(s_hp, False, s_c, s_hp) == pytest.approx((0.0, 0.0), abs=5e-3)
    assert seat_inputs(0.7 * s_c, False, s_c, s_hp)[0] == pytest.approx(0.5)
    assert seat_inputs(s_c, False, s_c, s_hp)[0] == pytest.approx(0.851, abs=1e-3)


def test_normalized_inputs_eq_6_15_to_6_18():
    assert normalized_inputs(1.0, True) == pytest.approx((0.0, 0.0), abs=1e-7)
    assert normalized_inputs(-0.7, True) == pytest.approx((0.0, 0.5))
    assert normalized_inputs(-1.0, True)[1] == pytest.approx(0.9975, abs=1e-4)
    assert normalized_inputs(-1.0, False) == pytest.approx((0.0, 0.0), abs=1e-7)
    assert normalized_inputs(0.7, False) == pytest.approx((0.5, 0.0))
    assert normalized_inputs(1.0, False)[0] == pytest.approx(0.9975, abs=1e-4)


def observation(t_s, seat_m, seat_velocity_m_s=0.0, handle_m=0.2, motion_angle_rad=0.0):
    return RowingObservation(t_s, seat_m, seat_velocity_m_s, handle_m, 0.0, motion_angle_rad)


def test_the_law_needs_the_fsc_and_its_sign_routing():
    law = AttractorController()
    with pytest.raises(RuntimeError, match="follow"):
        law.reset(observation(0.0, 0.28))
    with pytest.raises(ValueError, match="sign"):
        law.follow(RowingFSC(routing="state"))


def test_the_goal_comes_from_the_fsc_state_without_lag():
    law, fsc = AttractorController(), RowingFSC(routing="sign", catch_hold_s=0.04)
    law.follow(fsc)
    first = observation(0.0, 0.28)
    law.reset(first)
    fsc.reset(first)
    for k in range(3):
        o = observation(k * DT_S, 0.28)
        law.step(o.time_s, o, OMEGA_REF)
        fsc.step(o, 0.0)
    # at t = 0.04 s the FSC enters Drive and the law already uses the Handle Pull inputs
    assert fsc.state == "drive"
    assert law.input_s_i == 0.0
    assert law.signals()["input_s_i"] == 0.0


def test_the_law_reads_the_motion_velocity_across_the_wrap():
    law, fsc = AttractorController(), RowingFSC(routing="sign")
    law.follow(fsc)
    law.reset(observation(0.0, 0.28, motion_angle_rad=2 * math.pi - 0.01))
    law.step(0.02, observation(0.02, 0.28, motion_angle_rad=0.03), OMEGA_REF)
    assert law.motion_rate_rad_s == pytest.approx(0.04 / 0.02)


@pytest.mark.parametrize("law_class", [AttractorController, CoupledAttractorController])
def test_signals_name_both_layers(law_class):
    law, fsc = law_class(amplitude_control=True), RowingFSC(routing="sign")
    law.follow(fsc)
    o = observation(0.0, 0.28)
    law.reset(o)
    fsc.reset(o)
    x = law.step(0.0, o, OMEGA_REF)
    signals = law.signals()
    assert signals["attractor_x"] == x
    assert {"attractor_y", "neuron_u_i", "neuron_u_h", "neuron_u_t", "input_s_i", "input_s_t",
            "oscillator_angle_rad", "hopf_frequency_rad_s", "hopf_m", "motion_velocity_rad_s"} <= set(signals)
    assert 0.0 <= signals["oscillator_angle_rad"] < 2 * math.pi


@pytest.mark.parametrize("bad", [{"a": 0.0}, {"omega_ref_rad_s": -1.0}, {"q": -0.1}, {"inputs": "raw"},
                                 {"substeps": 0}])
def test_bad_parameters_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        AttractorController(**bad)


def test_coupled_law_defaults_are_table_6_3_attractors_plus_oscillators():
    law = CoupledAttractorController()
    assert (law.a, law.b, law.a_c1, law.omega_ref_rad_s, law.inputs) == (8.32, 1.34, 3.50, 2.30, "normalized")
    assert set(CoupledAttractorController.TUNABLE) == {"a", "b", "a_c1", "omega_ref_rad_s"}
    assert set(AttractorController.TUNABLE) == {"a", "b", "q", "omega_ref_rad_s"}
