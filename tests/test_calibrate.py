"""`fessim calibrate`: bad rides are one line naming the column or row; a ride fessim simulated with hidden
strengths and fatigue rates, and sensor noise, gives them back within 5 %."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
import tomli_w
from typer.testing import CliRunner

import fessim
from fessim.analysis.metrics import RAD_S_TO
from fessim.cli.main import app
from fessim.execution.calibrate import RideError, read_ride

GROUPS = ("RQ", "LQ", "RH", "LH", "RG", "LG")
SCENARIO = {"subject": {"rider": "sci"},
            "equipment": {"preset": "ergometer", "resistance": "ergometer", "resistance_n_m": 2.0},
            "stimulation": {"model": "ding2007"}, "controller": {"name": "qhg-pi"},
            "reference": {"kind": "step", "initial_velocity_deg_s": 210.0, "final_velocity_deg_s": 210.0,
                          "change_time_s": 1000.0, "ramp_end_time_s": 1001.0},
            "simulation": {"engine": "reduced", "energetics": False}}
HIDDEN = {"Q": 0.30, "H": 0.40, "G": 0.28}
HIDDEN_FATIGUE = 2.2
# the recorded ride (s): the fit's horizons 2, 4 and 8 s and then all of it, as on a longer ride; 9 s give the
# hidden values back within 0.4 % (12 s within 0.25 %), in half the time
RIDE_S = 9.0


def _ride_table(rows: int = 4) -> pd.DataFrame:
    table = pd.DataFrame({"time_s": np.arange(rows) * 0.02, "cadence_rpm": np.full(rows, 30.0)})
    for column in ("pulse_width_us", "current_ma", "frequency_hz"):
        table[f"{column}_RQ"] = 0.0
    return table


@pytest.mark.parametrize("change, message", [
    (lambda t: t.drop(columns=["time_s"]), "no column 'time_s'"),
    (lambda t: t.drop(columns=["cadence_rpm"]), "no column 'cadence_rpm' or 'crank_angle_deg'"),
    (lambda t: t.drop(columns=["current_ma_RQ"]), "no column 'current_ma_RQ'"),
    (lambda t: t.assign(time_s=[0.0, 0.02, 0.02, 0.06]), "row 4: time_s 0.02 s is not after 0.02 s"),
    (lambda t: t.assign(cadence_rpm=[30.0, np.nan, 30.0, 30.0]), "row 3: column 'cadence_rpm' is 'nan'"),
    (lambda t: t.assign(cadence_rpm=[30.0, 30.0, 30.0, 900.0]), "row 5: cadence_rpm gives a cadence of 900.0 rpm"),
    (lambda t: t.drop(columns=[c for c in t.columns if c.endswith("_RQ")]), "no channel columns"),
])
def test_a_bad_ride_is_one_line_naming_the_column_or_row(tmp_path, change, message):
    path = tmp_path / "ride.csv"
    change(_ride_table()).to_csv(path, index=False)
    with pytest.raises(RideError) as error:
        read_ride(path)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_calibrate_command_exits_2_on_a_bad_ride(tmp_path):
    (tmp_path / "ride.csv").write_text("time_s,cadence_rpm\n0,30\n0,30\n")
    (tmp_path / "s.toml").write_bytes(tomli_w.dumps(SCENARIO).encode())
    result = CliRunner().invoke(app, ["calibrate", str(tmp_path / "ride.csv"), "--scenario", str(tmp_path / "s.toml"),
                                      "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "time_s 0 s is not after 0 s" in result.output


def test_calibrate_refuses_a_motor_in_one_line():
    """The ride's crank load is replayed on the muscles alone: a motor would take part of it unseen."""
    from fessim.config.scenario import ScenarioError
    from fessim.execution.calibrate import Calibrator

    scenario = fessim.build_scenario({**SCENARIO, "equipment": {**SCENARIO["equipment"],
                                                               "motor": {"mode": "cadence", "cadence_rpm": 30.0}}})
    with pytest.raises(ScenarioError, match="^equipment.motor: calibrate replays"):
        Calibrator(scenario, None)


@pytest.mark.opensim
def test_calibrate_recovers_hidden_strengths_and_fatigue_within_5_percent(tmp_path):
    hidden = {**SCENARIO, "duration_s": RIDE_S,
              "subject": {"rider": "sci", "strength": HIDDEN, "ding_fatigue_rate_factor": HIDDEN_FATIGUE}}
    trace = fessim.simulate(fessim.build_scenario(hidden)).trace
    noise = np.random.default_rng(3).uniform(-0.5, 0.5, len(trace))  # a cadence sensor's +-0.5 rpm
    ride = {"time_s": trace["time_s"], "cadence_rpm": trace["crank_velocity_rad_s"] * RAD_S_TO["rpm"] + noise}
    for group in GROUPS:
        for column in ("pulse_width_us", "current_ma", "frequency_hz"):
            ride[f"{column}_{group}"] = trace[f"{column}_{group}"]
    pd.DataFrame(ride).to_csv(tmp_path / "ride.csv", index=False)
    (tmp_path / "s.toml").write_bytes(tomli_w.dumps({**SCENARIO, "duration_s": RIDE_S}).encode())
    result = CliRunner().invoke(app, ["calibrate", str(tmp_path / "ride.csv"), "--scenario", str(tmp_path / "s.toml"),
                                      "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    fit = json.loads((tmp_path / "out" / "calibration.json").read_text())["parameters"]
    for kind, value in HIDDEN.items():
        assert fit[f"strength_{kind}"]["value"] == pytest.approx(value, rel=0.05)
    assert fit["ding_fatigue_rate_factor"]["value"] == pytest.approx(HIDDEN_FATIGUE, rel=0.05)
    fitted = fessim.load_scenario(tmp_path / "out" / "scenario.toml")
    assert fitted.subject.strength["Q"] == fit["strength_Q"]["value"]
    assert (tmp_path / "out" / "calibration.png").stat().st_size > 0


def test_standard_errors_by_hand_and_a_value_the_ride_does_not_move():
    from fessim.execution.calibrate import standard_errors

    jacobian = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    residuals = np.array([1.0, -1.0, 1.0])  # s^2 = 3 / (3 - 2) = 3; (J^T J)^-1 = diag(1, 1/4)
    errors, identifiable = standard_errors(jacobian, residuals, np.array([10.0, 1.0]))
    assert errors == pytest.approx([math.sqrt(3.0), math.sqrt(0.75)])
    assert identifiable == [True, False]  # 1.73 is 17 % of 10; 0.87 is 87 % of 1
    flat = np.array([[1.0, 0.0], [2.0, 0.0], [0.5, 0.0]])  # the second value moves no residual
    errors, identifiable = standard_errors(flat, residuals, np.array([10.0, 1.0]))
    assert math.isinf(errors[1]) and identifiable[1] is False and math.isfinite(errors[0])
