"""The Ding variants against an independent solve_ivp of the equations in their sum form, with the published values.

The reference below writes Ding et al. 2003's equations directly: CN' = (1/tau_c) sum_i lambda_i R_i
exp(-(t - t_i)/tau_c) - CN/tau_c summed over every past pulse, integrated by DOP853 at rtol 1e-10 between
pulses. Nothing of fessim.stimulation is used to compute an expectation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq, minimize_scalar

from fessim.stimulation import make_model
from fessim.stimulation.response import isometric_train

# Published values: Ding et al. 2003 (force and fatigue), Ding et al. 2007 (pulse width), Hmed et al. 2018
# (current); R0 = Km + 1.04.
DING2003 = dict(tau_c=0.020, a_rest=3009.0, tau1=0.050957, tau2=0.060, km=0.103)
DING2007 = dict(tau_c=0.011, a_rest=4920.0, tau1=0.060601, tau2=0.001, km=0.137)
FATIGUE = dict(alpha_a=-0.4, alpha_tau1=2.1e-5, alpha_km=1.9e-5, tau_fat=127.0)
PW_US, CURRENT_MA = 300.0, 80.0


def ding2007_gain(pw_us, current_ma):
    return 1.0, max(0.0, 1.0 - math.exp(-(pw_us - 131.405) / 194.138))


def hmed2018_gain(pw_us, current_ma):
    return max(0.0, 0.586 * (math.tanh(0.026 * (current_ma - 63.1)) + 0.833)), 1.0


VARIANTS = {"ding2003": (DING2003, lambda pw_us, current_ma: (1.0, 1.0)),
            "ding2007": (DING2007, ding2007_gain),
            "hmed2018": (DING2003, hmed2018_gain)}


def reference(model, pulses, t_end_s, fatigue=True, memory_s=math.inf, rtol=1e-10):
    """Dense solution segments [(t0, t1, OdeSolution)] of [CN, F, A, tau1, Km] through pulses (t, pw, I).

    memory_s: at each pulse, pulses older than this leave the sum (their terms are below e^-25 for 0.5 s)."""
    p, gain = VARIANTS[model]
    f = FATIGUE if fatigue else dict(alpha_a=0.0, alpha_tau1=0.0, alpha_km=0.0, tau_fat=math.inf)
    tc = p["tau_c"]
    past = []  # (t_i, lambda_i R_i)
    force_gain, last_s = 0.0, None

    def rhs(t, y):
        cn, F, A, tau1, km = y
        s = sum(w * math.exp(-(t - ti) / tc) for ti, w in past)
        x = cn / (km + cn)
        return [s / tc - cn / tc,
                A * force_gain * x - F / (tau1 + p["tau2"] * x),
                -(A - p["a_rest"]) / f["tau_fat"] + f["alpha_a"] * F,
                -(tau1 - p["tau1"]) / f["tau_fat"] + f["alpha_tau1"] * F,
                -(km - p["km"]) / f["tau_fat"] + f["alpha_km"] * F]

    y = [0.0, 0.0, p["a_rest"], p["tau1"], p["km"]]
    segments = []
    bounds = [pulse[0] for pulse in pulses] + [t_end_s]
    if bounds[0] > 0.0:
        bounds.insert(0, 0.0)
        pulses = [None] + list(pulses)
    for pulse, t0, t1 in zip(pulses, bounds[:-1], bounds[1:]):
        if pulse is not None:
            lam, force_gain = gain(pulse[1], pulse[2])
            km = y[4]
            r = 1.0 if last_s is None else 1.0 + (km + 1.04 - 1.0) * math.exp(-(t0 - last_s) / tc)
            past[:] = [(ti, w) for ti, w in past if t0 - ti < memory_s] + [(t0, lam * r)]
            last_s = t0
        if t1 > t0:
            sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=rtol, atol=1e-12 * max(1.0, abs(y[2])),
                            dense_output=True)
            y = list(sol.y[:, -1])
            segments.append((t0, t1, sol.sol))
    return segments


def force_at(segments, t):
    for t0, t1, sol in segments:
        if t0 <= t <= t1:
            return float(sol(t)[1])
    raise ValueError(t)


def reference_metrics(model, frequency_hz, duration_s=1.0, window_s=1.0):
    """plateau, time to 90 %, decay time (definitions of fessim.stimulation.response) from the reference."""
    train = [(k / frequency_hz, PW_US, CURRENT_MA) for k in range(200) if k / frequency_hz < duration_s]
    segments = reference(model, train, duration_s + window_s)
    last_s = train[-1][0]
    sol = segments[-1][2]
    end_s = last_s + 1.0 / frequency_hz
    plateau = quad(lambda t: sol(t)[1], last_s, end_s, epsabs=0, epsrel=1e-12, limit=200)[0] / (end_s - last_s)
    rise_s = None
    for t0, t1, seg in segments:
        grid = np.linspace(t0, t1, 200)
        values = seg(grid)[1]
        hit = np.nonzero(values >= 0.9 * plateau)[0]
        if len(hit):
            i = hit[0]
            rise_s = t0 if i == 0 else brentq(lambda t: seg(t)[1] - 0.9 * plateau, grid[i - 1], grid[i], xtol=1e-14)
            break
    grid = np.linspace(last_s, duration_s + window_s, 20001)
    values = sol(grid)[1]
    i = int(np.argmax(values))
    peak_s = minimize_scalar(lambda t: -sol(t)[1], bounds=(grid[max(i - 1, 0)], grid[i + 1]), method="bounded",
                             options={"xatol": 1e-12}).x
    j = i + int(np.nonzero(values[i:] < 0.1 * plateau)[0][0])
    fall_s = brentq(lambda t: sol(t)[1] - 0.1 * plateau, max(grid[j - 1], peak_s), grid[j], xtol=1e-14)
    return plateau, rise_s, fall_s - last_s


@pytest.mark.parametrize("model", list(VARIANTS))
@pytest.mark.parametrize("frequency_hz", [20.0, 33.0, 50.0])
def test_train_matches_the_sum_form_solution(model, frequency_hz):
    plateau, rise_s, decay_s = reference_metrics(model, frequency_hz)
    response = isometric_train(model, frequency_hz, PW_US, CURRENT_MA, 1.0, decay_window_s=1.0)
    assert response.plateau == pytest.approx(plateau, rel=1e-4)
    assert response.time_to_90_s == pytest.approx(rise_s, rel=1e-4)
    assert response.decay_time_s == pytest.approx(decay_s, rel=1e-4)


@pytest.mark.parametrize("model", list(VARIANTS))
def test_force_advanced_in_loop_sized_spans_stays_within_1e_4(model):
    """Advanced every 5 ms through a 20 Hz train, as the loop does, with the default RK4 step."""
    train = [(k / 20.0, PW_US, CURRENT_MA) for k in range(20)]
    segments = reference(model, train, 1.5)
    fes = make_model(model)
    errors, expected = [], []
    for n in range(300):
        t_a, t_b = n * 0.005, (n + 1) * 0.005
        fes.advance(t_b, [p for p in train if t_a <= p[0] < t_b], 1.0)
        expected.append(force_at(segments, t_b))
        errors.append(fes.force_n - expected[-1])
    assert max(map(abs, errors)) < 1e-4 * max(expected)


def test_repeated_trains_fatigue_as_tau_fat_predicts_and_rest_recovers():
    """33 Hz, 1 s on / 1 s off for 3 min (ding2003): each train's end force and A match the reference; then
    60 s of rest bring A back as A_rest + (A - A_rest) exp(-t/tau_fat)."""
    frequency_hz, cycles = 33.0, 90
    train = [(c * 2.0 + k / frequency_hz, PW_US, CURRENT_MA) for c in range(cycles) for k in range(33)]
    session_s = 2.0 * cycles
    segments = reference("ding2003", train, session_s, memory_s=0.5, rtol=1e-9)
    model = make_model("ding2003")
    force_ends, a_ends, expected_force, expected_a = [], [], [], []
    for c in range(cycles):
        on_end_s = c * 2.0 + 1.0
        model.advance(on_end_s, [p for p in train if c * 2.0 <= p[0] < on_end_s], 1.0)
        force_ends.append(model.force_n)
        a_ends.append(model.states["a_n_per_s"])
        ref = next(sol for t0, t1, sol in segments if t0 <= on_end_s <= t1)(on_end_s)
        expected_force.append(ref[1])
        expected_a.append(ref[2])
        model.advance(on_end_s + 1.0, [], 0.0)
    np.testing.assert_allclose(force_ends, expected_force, rtol=1e-4)
    np.testing.assert_allclose(a_ends, expected_a, rtol=1e-4)
    assert force_ends[-1] < 0.6 * force_ends[0]  # fatigue shows within 3 min
    a_rest, tau_fat = DING2003["a_rest"], FATIGUE["tau_fat"]
    model.advance(session_s + 1.0, [], 0.0)  # the force has decayed to ~1e-8 of its peak
    a_start = model.states["a_n_per_s"]
    model.advance(session_s + 61.0, [], 0.0)
    recovered = a_rest + (a_start - a_rest) * math.exp(-60.0 / tau_fat)
    assert model.states["a_n_per_s"] == pytest.approx(recovered, rel=1e-6)
    assert model.force_capacity == pytest.approx(recovered / a_rest, rel=1e-6)


def test_normalised_force_is_one_at_the_saturation_steady_state():
    """ding2007's default channel: 500 µs, 33 Hz; without fatigue the plateau of a long train is the reference."""
    train = [(k / 33.0, 500.0, 100.0) for k in range(66)]
    segments = reference("ding2007", [(t, 500.0, 100.0) for t, _, _ in train], 2.0 + 1 / 33.0, fatigue=False)
    sol = segments[-1][2]
    last_s = train[-1][0]
    plateau = quad(lambda t: sol(t)[1], last_s, last_s + 1 / 33.0, epsrel=1e-12)[0] * 33.0
    model = make_model("ding2007")
    assert model.reference_force_n == pytest.approx(plateau, rel=1e-4)


@pytest.mark.parametrize("model", list(VARIANTS))
def test_a_layer_advances_its_groups_in_one_call_as_each_model_alone(model):
    """Three groups, each command changing the width (hmed2018: the current), a pulse-width and a frequency
    channel: the layer's one-call drive equals each group's model advanced update by update through the
    stimulator's pulses, bit for bit."""
    from fessim.stimulation.device import Channel
    from fessim.stimulation.layer import StimulationLayer
    from fessim.stimulation.stimulator import Stimulator

    channels = {"RQ": Channel(), "LQ": Channel(frequency_hz=40.0),
                "RH": Channel(modulated="frequency", frequency_hz=50.0, threshold=20.0, saturation=50.0)}
    if model == "hmed2018":
        channels["RQ"] = Channel(modulated="current", current_range_ma=(10.0, 120.0), pulse_width_range_us=(300, 300),
                                 threshold=20.0, saturation=100.0)
    layer = StimulationLayer(model, channels, control_period_s=0.02, update_period_s=0.004)
    alone = {group: make_model(model, channel) for group, channel in channels.items()}
    stimulator = Stimulator(channels)
    commands = [{"RQ": 0.3 + 0.1 * (k % 5), "LQ": 1.0 if k < 30 else 0.0, "RH": 0.1 * (k % 11)} for k in range(60)]
    for k, command in enumerate(commands):
        layer.command(k * 0.02, command)
        stimulator.command(k * 0.02, command)
        times_s, drive = layer.drive_profile((k + 1) * 0.02)
        for j, t_s in enumerate(times_s):
            if j:
                for group, pulses in stimulator.pulses(times_s[j - 1], t_s).items():
                    alone[group].advance(t_s, pulses, command[group])
            for group, fes in alone.items():
                assert drive[group][j] == min(max(fes.normalised_force, 0.0), 1.0)
    for group, fes in alone.items():
        assert layer.models[group].states == fes.states
        assert layer.models[group].force_capacity == fes.force_capacity
    assert max(drive["LQ"]) < 0.5 < max(max(d) for d in drive.values())  # LQ off for the last 0.6 s
