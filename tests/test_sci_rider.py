"""Issue 26: rider presets, the ergometer, and the session measures.

The presets scale exactly the forces they name; the ergometer's brake gives the torque it states; the
session measures match hand computation on a short made-up trace; the reduced engine follows OpenSim on
the SCI rider and the ergometer in a 2 s closed loop.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import fessim
from fessim.analysis.metrics import power_decline_time_s, session_metrics
from fessim.config.scenario import build_scenario
from fessim.core.documents import ScenarioError
from fessim.exercises.machines import RIDERS
from fessim.stimulation.ding import DING2003_FATIGUE
from fessim.stimulation.layer import StimulationLayer
from fessim.stimulation.device import DEFAULT_CHANNEL_BY_MODEL

SCI_ERGOMETER = {"subject": {"rider": "sci"},
                 "equipment": {"preset": "ergometer", "resistance": "ergometer", "resistance_n_m": 2.0}}


def test_a_scenario_without_rider_hashes_as_able_bodied_and_sci_differs():
    plain = build_scenario({})
    assert build_scenario({"subject": {"rider": "able-bodied"}}).digest() == plain.digest()
    assert build_scenario({"subject": {"rider": "sci"}}).digest() != plain.digest()
    assert "rider" not in plain.to_dict()["subject"]


@pytest.mark.parametrize("data, field", [
    ({"subject": {"rider": "paraplegic"}}, "subject.rider"),
    ({"equipment": {"resistance": "ergometer"}}, "equipment"),
    ({"equipment": {"resistance_w": 10.0}}, "equipment"),
    ({"equipment": {"resistance": "ergometer", "resistance_n_m": 1.0, "resistance_w": 10.0}}, "equipment"),
    ({"exercise": "rowing", "subject": {"rider": "sci"}}, "subject"),
])
def test_bad_rider_or_brake_is_one_line_naming_the_field(data, field):
    with pytest.raises(ScenarioError) as error:
        build_scenario(data)
    message = str(error.value)
    assert "\n" not in message and f"'{field}" in message


def test_ergometer_brake_torque_and_power_modes():
    from fessim.exercises.cycling import POWER_MODE_FLOOR_RAD_S, ErgometerResistance

    assert ErgometerResistance(torque_n_m=2.5).torque_at_n_m(3.0) == -2.5
    assert ErgometerResistance(torque_n_m=2.5).torque_at_n_m(0.01) == 0.0  # still: no torque
    assert ErgometerResistance(power_w=20.0).torque_at_n_m(4.0) == pytest.approx(-5.0)  # 20 W / 4 rad/s
    assert POWER_MODE_FLOOR_RAD_S == pytest.approx(math.pi / 3)  # 10 rpm
    assert ErgometerResistance(power_w=20.0).torque_at_n_m(0.5) == pytest.approx(-20.0 / (math.pi / 3))


@pytest.mark.opensim
def test_sci_preset_scales_exactly_the_stimulated_forces_and_paralyses_every_muscle():
    import opensim as osim

    from fessim.exercises.cycling import GROUP_MUSCLES, TricycleOptions, build_tricycle

    millard = osim.Millard2012EquilibriumMuscle.safeDownCast

    able = build_tricycle(TricycleOptions())
    sci = build_tricycle(TricycleOptions(rider=RIDERS["sci"], tricycle="ergometer", flywheel_inertia_kg_m2=0.5))
    kind_of = {name: kind for kind, names in GROUP_MUSCLES.items() for name in names}
    able_muscles, sci_muscles = able.getMuscles(), sci.getMuscles()
    assert sci_muscles.getSize() == able_muscles.getSize() == 18
    for i in range(able_muscles.getSize()):
        name = able_muscles.get(i).getName()
        base = able_muscles.get(i).getMaxIsometricForce()
        ratio = RIDERS["sci"].strength_by_kind[kind_of[name[:-2]]] if name[:-2] in kind_of else 1.0
        assert sci_muscles.get(name).getMaxIsometricForce() == pytest.approx(base * ratio, rel=1e-12)
        assert millard(able_muscles.get(i)).getMinimumActivation() == 0.01
        assert millard(sci_muscles.get(name)).getMinimumActivation() == 0.0
    assert sci_muscles.get("vasti_r").getMaxIsometricForce() == pytest.approx(0.34 * 5000.0)
    flywheel = sci.getBodySet().get("flywheel")
    assert flywheel.getInertia().getMoments().get(2) == 0.5


def test_ding_fatigue_rate_factor_multiplies_the_three_rates_only():
    channel = DEFAULT_CHANNEL_BY_MODEL["ding2007"]
    layer = StimulationLayer("ding2007", {"RQ": channel}, 0.02, 0.004, ding_fatigue_rate_factor=1.66)
    parameters = layer.models["RQ"].parameters
    assert parameters.alpha_a_per_s2 == pytest.approx(1.66 * DING2003_FATIGUE["alpha_a_per_s2"])
    assert parameters.alpha_tau1_per_n == pytest.approx(1.66 * DING2003_FATIGUE["alpha_tau1_per_n"])
    assert parameters.alpha_km_per_s_n == pytest.approx(1.66 * DING2003_FATIGUE["alpha_km_per_s_n"])
    assert parameters.tau_fat_s == DING2003_FATIGUE["tau_fat_s"]
    untouched = StimulationLayer("veltink-riener", {"RQ": DEFAULT_CHANNEL_BY_MODEL["veltink-riener"]}, 0.02, 0.004,
                                 ding_fatigue_rate_factor=1.66)
    assert untouched.models["RQ"].parameters == StimulationLayer(
        "veltink-riener", {"RQ": DEFAULT_CHANNEL_BY_MODEL["veltink-riener"]}, 0.02, 0.004).models["RQ"].parameters


def _short_trace() -> pd.DataFrame:
    """Four rows 0.5 s apart: torque and velocity, one channel firing in rows 1 and 2."""
    return pd.DataFrame({
        "time_s": [0.0, 0.5, 1.0, 1.5],
        "crank_velocity_rad_s": [2.0, 3.0, 4.0, 1.0],
        "load_torque_n_m": [-1.0, -2.0, -0.5, 0.0],
        "pulse_width_us_RQ": [0.0, 300.0, 400.0, 0.0],
        "current_ma_RQ": [0.0, 50.0, 100.0, 0.0],
        "frequency_hz_RQ": [0.0, 40.0, 20.0, 0.0],
    })


def test_session_measures_match_hand_computation():
    metrics = session_metrics(_short_trace(), {"t1": (0.5, 1.5)})
    power_w = [2.0, 6.0, 2.0, 0.0]  # -torque x velocity
    assert metrics["mean_power_w"] == pytest.approx(sum(power_w) / 4)
    assert metrics["work_kj"] == pytest.approx(sum(p * 0.5 for p in power_w) / 1000)  # each row held 0.5 s
    assert metrics["mean_cadence_rpm"] == pytest.approx(2.5 * 60 / (2 * math.pi))
    assert metrics["t1_power_w"] == pytest.approx(4.0)  # rows at 0.5 and 1.0 s
    assert metrics["t1_cadence_rpm"] == pytest.approx(3.5 * 60 / (2 * math.pi))
    # charge = current x pulse width x (f dt pulses): 50 mA 300 us 20 pulses + 100 mA 400 us 10 pulses
    assert metrics["charge_RQ_mc"] == pytest.approx((50 * 300e-6 * 20 + 100 * 400e-6 * 10))
    assert metrics["charge_mc"] == metrics["charge_RQ_mc"]
    assert metrics["current_peak_RQ_ma"] == 100.0 and metrics["pulse_width_peak_RQ_us"] == 400.0
    assert math.isnan(metrics["power_70_percent_time_s"])  # shorter than a minute
    assert not any(key.startswith("minute_") for key in metrics)


def test_power_decline_time_is_the_first_trailing_mean_below_70_percent_of_minute_one():
    time_s = np.arange(0.0, 200.0, 0.5)
    power_w = np.where(time_s < 100.0, 10.0, 5.0)  # drops to half at 100 s
    # trailing 10 s mean (20 rows) first below 7 W when fewer than 8 of its 20 rows are at 10 W:
    # the window ending at row k holds rows k-19..k; 10 W rows are those before 100 s (row 200)
    expected_row = next(k for k in range(120, 400) if power_w[max(0, k - 19):k + 1].mean() < 7.0)
    assert power_decline_time_s(time_s, power_w) == time_s[expected_row] == 106.0
    assert math.isnan(power_decline_time_s(time_s, np.full(time_s.size, 10.0)))
    trace = pd.DataFrame({"time_s": time_s, "crank_velocity_rad_s": np.full(time_s.size, 2.0),
                          "load_torque_n_m": -power_w / 2.0})
    metrics = session_metrics(trace, {})
    assert metrics["minute_1_power_w"] == 10.0 and metrics["minute_2_power_w"] == pytest.approx((80 * 10 + 40 * 5) / 120)
    assert metrics["minute_3_power_w"] == 5.0 and "minute_4_power_w" not in metrics  # 180-200 s is no minute


@pytest.mark.opensim
def test_reduced_engine_follows_opensim_on_the_sci_rider_and_the_ergometer(tmp_path):
    data = {**SCI_ERGOMETER, "duration_s": 2.0, "stimulation": {"model": "ding2007"}, "controller": {"name": "qhg-pi"},
            "reference": {"kind": "step", "initial_velocity_deg_s": 210.0, "final_velocity_deg_s": 210.0,
                          "change_time_s": 100.0, "ramp_end_time_s": 101.0},
            "simulation": {"energetics": False, "integrator": "runge-kutta-merson", "accuracy": 1e-6}}
    opensim = fessim.simulate(build_scenario(data))
    reduced = fessim.simulate(build_scenario(data, {"simulation.engine": "reduced"}))
    assert opensim.status == reduced.status == "completed"
    difference_deg_s = np.degrees(opensim.trace["crank_velocity_rad_s"] - reduced.trace["crank_velocity_rad_s"])
    assert float(np.sqrt(np.mean(difference_deg_s**2))) < 0.2  # measured 0.022 deg/s RMS
    assert float(np.degrees(opensim.trace["crank_velocity_rad_s"]).mean()) > 100.0  # it does turn
    assert opensim.metrics["mean_power_w"] == pytest.approx(reduced.metrics["mean_power_w"], rel=0.01)
