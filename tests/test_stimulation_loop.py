"""The stimulation layer in the closed loop: scenario fields, the plant's drive, the trace and metrics."""

import json

import numpy as np
import pandas as pd
import pytest

import fessim
from fessim.analysis.metrics import stimulator_metrics
from fessim.config.scenario import ScenarioError
from fessim.exercises import cycling
from fessim.sim.opensim_plant import OpenSimPlant, bypass_activation_dynamics
from fessim.stimulation import MODELS


@pytest.mark.parametrize("stimulation, named", [
    ({"model": "ding2007", "channel": {"current_range_ma": [0.0, 140.0]}},
     "'stimulation.channel.current_range_ma': 140 mA is outside the device's 0-130 mA"),
    ({"model": "ding2007", "channels": {"RQ": {"frequency_hz": 60.0}}},
     "'stimulation.channels.RQ.frequency_hz': 60 Hz is outside the device's 1-50 Hz"),
    ({"model": "ding2007", "channels": {"Q": {}}}, "'Q' is not a cycling muscle group"),
    ({"model": "ding2007", "update_period_s": 0.003}, "does not divide the control period"),
    ({"model": "ding2099"}, "stimulation.model"),
])
def test_bad_stimulation_settings_are_one_line_naming_the_field(stimulation, named):
    with pytest.raises(ScenarioError) as error:
        fessim.build_scenario({"stimulation": stimulation})
    assert named in str(error.value) and "\n" not in str(error.value)


def test_the_thesis_fatigue_and_an_fes_model_are_not_stacked():
    with pytest.raises(ScenarioError, match="'environment.fatigue'.*has its own fatigue"):
        fessim.build_scenario({"stimulation": {"model": "ding2007"}, "environment": {"fatigue": {"enabled": True}}})
    fessim.build_scenario({"stimulation": {"model": "excitation"}, "environment": {"fatigue": {"enabled": True}}})


@pytest.mark.opensim
def test_excitation_model_is_the_thesis_loop_bit_for_bit():
    plain = fessim.simulate(fessim.build_scenario({"duration_s": 0.4}))
    named = fessim.simulate(fessim.build_scenario({"duration_s": 0.4, "stimulation": {"model": "excitation"}}))
    pd.testing.assert_frame_equal(plain.trace, named.trace, check_exact=True)
    assert not any(c.startswith("pulse_width_us_") for c in named.trace.columns)


@pytest.mark.opensim
def test_a_drive_profile_is_the_activation_linearly_between_its_points():
    groups = {g: cycling.group_muscles(g) for g in ("RQ", "RH")}
    model = cycling.build_tricycle()
    bypass_activation_dynamics(model, [m for muscles in groups.values() for m in muscles])
    plant = OpenSimPlant(model, groups, 1e-4, cycling.pedal_gap_m, drive_points=3)
    plant.apply_profile([0.0, 0.01, 0.02], {"RQ": [0.0, 0.4, 0.4], "RH": [0.0, 0.0, 0.0]})
    plant.advance(0.005)
    assert plant.activations()["vasti_r"] == pytest.approx(0.2, abs=1e-12)  # halfway up the first segment
    plant.advance(0.02)
    activations = plant.activations()
    assert activations["vasti_r"] == pytest.approx(0.4, abs=1e-12)
    assert activations["rect_fem_r"] == pytest.approx(0.4, abs=1e-12)
    assert activations["hamstrings_r"] == pytest.approx(0.01, abs=1e-12)  # Millard's minimum activation


@pytest.mark.opensim
def test_ding2007_run_records_the_channels_and_builds_force_slowly(tmp_path):
    scenario = fessim.build_scenario({"duration_s": 0.5, "stimulation": {"model": "ding2007"}})
    run = fessim.simulate(scenario, out_dir=tmp_path)
    trace = run.trace
    on = trace["stim_RQ"] > 0
    # u maps from threshold 150 us to saturation 500 us at a fixed 100 mA, 33 Hz (the default channel)
    expected_us = np.clip(150.0 + trace["stim_RQ"] * 350.0, 20.0, 500.0)
    assert np.allclose(trace.loc[on, "pulse_width_us_RQ"], expected_us[on])
    assert (trace.loc[on, "current_ma_RQ"] == 100.0).all() and (trace.loc[on, "frequency_hz_RQ"] == 33.0).all()
    assert (trace.loc[~on, ["pulse_width_us_RQ", "current_ma_RQ", "frequency_hz_RQ"]] == 0.0).all().all()
    # full stimulation from t = 0: the FES force, not the excitation, sets the activation, so it
    # takes tens of ms to build (the excitation model's activation is at 0.5 within 20 ms)
    assert trace["stim_RQ"].iloc[0] == 1.0
    assert trace["fes_force_RQ"].iloc[0] == 0.0
    assert 0.0 < trace["activation_vasti_r"].iloc[2] < 0.5
    assert json.loads((tmp_path / "metrics.json").read_text())["stimulation_model"] == "ding2007"
    assert run.metrics["force_capacity_end_RQ"] < 1.0


@pytest.mark.opensim
@pytest.mark.parametrize("model", sorted(set(MODELS) - {"excitation"}))
def test_every_model_drives_cycling_and_rowing(model):
    for exercise, controller in (("cycling", "qhg-pi-osc"), ("rowing", "att-osc-amp")):
        run = fessim.simulate(fessim.build_scenario({
            "exercise": exercise, "duration_s": 0.2, "controller": {"name": controller},
            "stimulation": {"model": model}}))
        assert run.status == "completed", (exercise, run.reason)
        assert run.trace.filter(like="force_capacity_").to_numpy().max() <= 1.0


def test_stimulator_metrics_by_hand():
    trace = pd.DataFrame({
        "time_s": [0.0, 0.02, 0.04, 0.06],
        "stim_RQ": [1.0, 0.5, 0.0, 0.2],
        "pulse_width_us_RQ": [500.0, 325.0, 0.0, 220.0],
        "current_ma_RQ": [100.0, 100.0, 0.0, 100.0],
        "frequency_hz_RQ": [33.0, 33.0, 0.0, 33.0],
        "force_capacity_RQ": [1.0, 0.99, 0.98, 0.97],
    })
    metrics = stimulator_metrics(trace)
    assert metrics["pulse_width_mean_RQ_us"] == pytest.approx((500 + 325 + 220) / 3)
    assert metrics["current_mean_ma"] == 100.0
    assert metrics["saturated_fraction"] == pytest.approx(1 / 3)
    assert metrics["force_capacity_end_RQ"] == 0.97
    assert stimulator_metrics(trace.drop(columns=[c for c in trace if "_us_" in c])) == {}


def test_the_written_scenario_holds_every_channel_value_and_the_same_hash(tmp_path):
    scenario = fessim.build_scenario({"stimulation": {"model": "hmed2018", "channels": {"RQ": {"threshold": 25.0}}}})
    scenario.write_toml(tmp_path / "scenario.toml")
    written = fessim.load_scenario(tmp_path / "scenario.toml")
    channel = written.to_dict()["stimulation"]["channel"]
    assert channel == {"modulated": "current", "frequency_hz": 33.0, "current_range_ma": [0.0, 130.0],
                       "pulse_width_range_us": [300.0, 300.0], "threshold": 20.0, "saturation": 100.0}
    assert written.stimulation.channel_for("RQ").threshold == 25.0
    assert written.digest() == scenario.digest()


def test_a_long_run_is_drawn_as_a_session(tmp_path, monkeypatch):
    import fessim.analysis.figures as figures
    drawn = []
    monkeypatch.setattr(figures, "plot_cycling_session", lambda trace, path, title="": drawn.append(len(trace)))
    n = 7000  # 140 s at 50 Hz: past SESSION_FIGURE_AFTER_S
    time_s = np.arange(n) * 0.02
    trace = pd.DataFrame({"time_s": time_s, "crank_velocity_rad_s": np.full(n, 5.0),
                          "reference_velocity_rad_s": np.full(n, 5.2), "stim_RQ": np.zeros(n)})
    figures.plot_cycling_run(trace, tmp_path / "figure.png")
    assert drawn == [n]
    monkeypatch.undo()
    trace["pulse_width_us_RQ"] = np.where(np.arange(n) % 3, 300.0, 0.0)
    trace["current_ma_RQ"] = 100.0
    trace["frequency_hz_RQ"] = np.where(np.arange(n) % 3, 33.0, 0.0)
    trace["force_capacity_RQ"] = np.linspace(1.0, 0.5, n)
    figures.plot_cycling_run(trace, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").stat().st_size > 10_000


@pytest.mark.opensim
def test_fessim_run_takes_the_stimulation_model_and_names_it(tmp_path):
    from typer.testing import CliRunner

    from fessim.cli.main import app
    runner = CliRunner()
    result = runner.invoke(app, ["run", "cycling", "--duration", "0.1", "--stimulation", "hmed2018",
                                 "--out", str(tmp_path / "run"), "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "stimulation model: hmed2018" in result.output and "current (mA)" in result.output
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["stimulation_model"] == "hmed2018"
    bad = runner.invoke(app, ["run", "cycling", "--stimulation", "ding2099", "--out", str(tmp_path / "bad")])
    assert bad.exit_code == 2 and "stimulation.model" in bad.output
