import re

import pydantic
import pytest

from fessim.config.scenario import Scenario, ScenarioError, build_scenario, load_scenario


def test_defaults_are_the_thesis_standard_cycling_scenario():
    scenario = build_scenario({})
    assert scenario.exercise == "cycling"
    assert scenario.duration_s == 30.0
    assert scenario.simulation.control_period_s == 0.02
    assert (scenario.reference.kind, scenario.reference.initial_velocity_deg_s,
            scenario.reference.final_velocity_deg_s, scenario.reference.change_time_s) == (
        "step", 200.0, 300.0, 20.0)
    assert scenario.controller.name == "qh-manual"


@pytest.mark.parametrize("data, field", [
    ({"controller": {"name": "nope"}}, "controller.name"),
    ({"duration_s": -1.0}, "duration_s"),
    ({"exercise": "swimming"}, "exercise"),
    ({"controller": {"windows_deg": {"RQ": [370.0, 20.0]}}}, "controller.windows_deg"),
    ({"controller": {"windows_deg": {"RQ": [-5.0, 90.0]}}}, "controller.windows_deg"),
    ({"controller": {"parameters": {"kx": 1.0}}}, "controller.parameters"),
    ({"controller": {"opposing_gain": 1.5}}, "controller.opposing_gain"),
    ({"controller": {"name": "no_such_module:Thing"}}, "controller.name"),
    ({"controller": {"parameters": {"kp": -1.0}}}, "controller.parameters"),
    ({"reference": {"kind": "sine"}}, "reference.kind"),
    ({"simulation": {"accuracy": 0.0}}, "simulation.accuracy"),
    ({"durations": 3.0}, "durations"),
])
def test_bad_values_are_one_line_naming_the_field(data, field):
    with pytest.raises(ScenarioError) as caught:
        build_scenario(data)
    message = str(caught.value)
    assert f"'{field}'" in message
    assert "\n" not in message


def test_overrides_win_over_file_values(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('duration_s = 12.0\n[controller]\nname = "qh-manual"\n')
    scenario = load_scenario(path, {"duration_s": 3.0, "controller.name": None})
    assert scenario.duration_s == 3.0
    assert scenario.controller.name == "qh-manual"


def test_written_scenario_reproduces_the_same_hash(tmp_path):
    scenario = build_scenario({"duration_s": 4.0, "controller": {"parameters": {"kp": 3.0}}})
    scenario.write_toml(tmp_path / "s.toml")
    again = load_scenario(tmp_path / "s.toml")
    assert again.digest() == scenario.digest()
    assert again.controller.parameters == {"kp": 3.0, "ki": 1.0}
    assert again.controller.windows_deg == {"RQ": (250.0, 90.0), "RH": (20.0, 220.0)}


def test_hash_tells_scenarios_apart_and_ignores_spelled_out_defaults():
    assert build_scenario({}).digest() == build_scenario({"controller": {"parameters": {"kp": 2.0}}}).digest()
    assert build_scenario({}).digest() != build_scenario({"duration_s": 29.0}).digest()


def test_bad_toml_is_a_scenario_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("duration_s = = 3")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "missing.toml")


def test_scenario_is_frozen():
    scenario = Scenario()
    with pytest.raises(pydantic.ValidationError, match="duration_s\n  Instance is frozen") as error:
        scenario.duration_s = 3.0
    assert error.value.errors()[0]["type"] == "frozen_instance"
    assert scenario.duration_s == 30.0


@pytest.mark.parametrize("data, named", [
    ({"duration_s": float("inf")}, "'duration_s': Input should be a finite number"),
    ({"environment": {"noise": {"velocity_amplitude_deg_s": float("nan")}}},
     "'environment.noise.velocity_amplitude_deg_s': Input should be a finite number"),
    ({"duration_s": 1e9}, "'duration_s': at most 86400 s (24 h), a limit on a run's size"),
    ({"simulation": {"control_period_s": 1e-4}}, "'simulation.control_period_s': at least 1 ms"),
])
def test_infinite_nan_and_oversized_runs_are_bad_input_naming_the_field(data, named):
    with pytest.raises(ScenarioError, match=re.escape(named)):
        build_scenario(data)


def test_echoed_input_is_cut_to_about_200_characters():
    with pytest.raises(ScenarioError) as error:
        build_scenario({"controller": {"name": "x" * 5000}})
    assert len(str(error.value)) < 1000 and "x" * 81 not in str(error.value)
    with pytest.raises(ScenarioError) as error:
        build_scenario({"seed": "y" * 5000})
    assert "y" * 200 not in str(error.value) and "y" * 150 in str(error.value)


@pytest.mark.opensim
def test_runs_integrate_with_runge_kutta_3_unless_the_thesis_fidelity_is_asked_for(tmp_path):
    import tomllib
    from importlib import resources

    from typer.testing import CliRunner

    from fessim.cli.main import app
    from fessim.execution.study import study_runs
    assert build_scenario({}).simulation.integrator == "runge-kutta-3"
    assert build_scenario({"exercise": "rowing"}).simulation.integrator == "runge-kutta-3"
    runner = CliRunner()
    result = runner.invoke(app, ["run", "cycling", "--duration", "0.04", "--fidelity", "thesis",
                                 "--out", str(tmp_path / "run"), "--no-progress"])
    assert result.exit_code == 0, result.output
    assert load_scenario(tmp_path / "run" / "scenario.toml").simulation.integrator == "runge-kutta-merson"
    bad = runner.invoke(app, ["run", "cycling", "--fidelity", "fast", "--out", str(tmp_path / "bad")])
    assert bad.exit_code == 2 and "--fidelity: 'fast' is not one of default, thesis" in bad.output
    for study in ("cycling_thesis.toml", "rowing_thesis.toml"):
        thesis_study = tomllib.loads(resources.files("fessim.thesis.studies").joinpath(study).read_text())
        assert {run.scenario.simulation.integrator for run in study_runs(thesis_study)} == {"runge-kutta-merson"}


@pytest.mark.parametrize("working_directory", ["..", "../examples"])
def test_an_example_scenario_finds_its_controller_from_the_repository_and_from_beside_it(working_directory,
                                                                                         monkeypatch):
    from pathlib import Path

    from fessim.config.scenario import load_scenario

    examples = Path(__file__).resolve().parent.parent / "examples"
    monkeypatch.chdir(Path(__file__).resolve().parent / working_directory)
    scenario = load_scenario(examples / "hysteresis.toml")
    assert scenario.controller.name.endswith("hysteresis_controller.py:HysteresisController")
