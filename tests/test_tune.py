"""fessim tune end to end: a tiny GA through a real local Dask cluster, resume, best scenario."""

import json
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.config.scenario import ScenarioError, TuningSpec, build_scenario, load_scenario
from fessim.execution.tuning_run import declared_space, initial_parameters, tuning_space, with_parameters

runner = CliRunner()
TINY = 'duration_s = 0.5\n[controller]\nname = "qh-manual"\n'


def test_declared_space_holds_law_windows_and_opposing_gain():
    space = declared_space(build_scenario({"controller": {"name": "qh-pi2"}}))
    assert space.bounds["kp"] == (0.0, 10.0)
    assert space.bounds["windows_deg.RQ.0"] == (0.0, 360.0)
    assert space.bounds["windows_deg.RH.1"] == (0.0, 360.0)
    assert space.bounds["opposing_gain"] == (0.0, 1.0)
    assert "opposing_gain" not in declared_space(build_scenario({})).bounds


def test_subset_and_bounds_from_the_file_and_unknown_names_rejected():
    scenario = build_scenario({"controller": {"name": "qh-pi1@thesis"}})
    space = tuning_space(scenario, TuningSpec(parameters=("kp", "windows_deg.RQ.1"), bounds={"kp": (1.0, 5.0)}))
    assert space.bounds == {"kp": (1.0, 5.0), "windows_deg.RQ.1": (0.0, 360.0)}
    # QH-PI 1's RQ end 367.61 deg is the same arc as 7.61 deg
    assert initial_parameters(scenario, space) == {"kp": 4.10, "windows_deg.RQ.1": pytest.approx(7.61)}
    with pytest.raises(ScenarioError, match="'u_min' is not tunable"):
        tuning_space(build_scenario({"controller": {"name": "qh-pi1"}}), TuningSpec(parameters=("u_min",)))


def test_tuned_values_land_in_the_controller():
    scenario = build_scenario({"controller": {"name": "qh-pi2@thesis"}, "tuning": {"population": 4}})
    tuned = with_parameters(scenario, {"kp": 3.0, "windows_deg.RQ.0": 200.0, "opposing_gain": 0.5})
    assert tuned.controller.parameters["kp"] == 3.0
    assert tuned.controller.windows_deg["RQ"] == (200.0, 42.02)
    assert tuned.controller.opposing_gain == 0.5
    assert tuned.tuning is None


def tune_in(folder, generations, scenario_file, on=("--workers", "2")):
    """`fessim tune` of 4 individuals; on two local workers of its own unless `on` gives a --scheduler."""
    return runner.invoke(app, ["tune", str(scenario_file), "--population", "4", "--generations",
                               str(generations), "--seed", "5", "--out", str(folder), *on])


@pytest.fixture(scope="module")
def tiny_tuning(tmp_path_factory):
    base = tmp_path_factory.mktemp("tune")
    scenario_file = base / "tiny.toml"
    scenario_file.write_text(TINY + '[tuning]\nparameters = ["kp", "ki"]\n')
    result = tune_in(base / "whole", 2, scenario_file)
    assert result.exit_code == 0, result.output
    return base, scenario_file


@pytest.mark.dask
@pytest.mark.opensim
def test_a_tiny_tuning_writes_its_folder(tiny_tuning):
    base, _ = tiny_tuning
    folder = base / "whole"
    evaluations = pd.read_parquet(folder / "evaluations.parquet")
    assert len(evaluations) == 8 and set(evaluations.generation) == {0, 1}
    assert ((evaluations.kp >= 0) & (evaluations.kp <= 10) & (evaluations.ki >= 0) & (evaluations.ki <= 10)).all()
    assert (evaluations.status == "ok").all()
    assert evaluations.iloc[0][["kp", "ki"]].tolist() == [2.0, 1.0]  # the preset seeds generation 0
    best = json.loads((folder / "best.json").read_text())
    assert best["best_cost"] == pytest.approx(evaluations.cost.min())
    assert (folder / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    best_scenario = load_scenario(folder / "best.toml")
    assert best_scenario.controller.parameters["kp"] == pytest.approx(best["best_parameters"]["kp"])
    # velocity-error reads no energetics: the individuals ran without the probes, best.toml keeps them
    trace = pd.read_parquet(evaluations.run_folder.iloc[0] + "/trace.parquet")
    assert "crank_velocity_rad_s" in trace and not any(c.startswith("metabolic") for c in trace)
    assert best_scenario.simulation.energetics
    # an individual's folder is read for its cost: no figure drawn, no states file for the GUI's replay
    assert not any((Path(f) / "figure.png").exists() for f in evaluations.run_folder)
    assert not any((Path(f) / "states.sto").exists() for f in evaluations.run_folder)
    assert all((Path(f) / "trace.parquet").exists() for f in evaluations.run_folder)


def test_a_user_fitness_may_read_energetics_so_its_runs_keep_them():
    from fessim.analysis.fitness import reads_energetics
    from fessim.execution.tuning_run import without_energetics

    assert not reads_energetics("velocity-error") and reads_energetics("my_costs:metabolic_cost")
    assert not without_energetics(build_scenario({})).simulation.energetics


@pytest.mark.dask
@pytest.mark.opensim
def test_best_scenario_runs_unchanged(tiny_tuning, tmp_path):
    base, _ = tiny_tuning
    result = runner.invoke(app, ["run", str(base / "whole" / "best.toml"), "--out", str(tmp_path), "--no-progress"])
    assert result.exit_code == 0, result.output


@pytest.mark.dask
@pytest.mark.opensim
def test_an_interrupted_tuning_resumes_to_the_same_result(tiny_tuning, dask_scheduler):
    """On the session's one worker: the same result as the whole tuning's two workers gave."""
    base, scenario_file = tiny_tuning
    elsewhere = ("--scheduler", dask_scheduler)
    assert tune_in(base / "split", 1, scenario_file, elsewhere).exit_code == 0  # stopped after generation 1
    assert tune_in(base / "split", 2, scenario_file, elsewhere).exit_code == 0  # resumed from its checkpoint
    whole = json.loads((base / "whole" / "best.json").read_text())
    split = json.loads((base / "split" / "best.json").read_text())
    assert split == whole
    first = pd.read_parquet(base / "whole" / "evaluations.parquet")
    second = pd.read_parquet(base / "split" / "evaluations.parquet")
    assert first[["kp", "ki", "cost"]].equals(second[["kp", "ki", "cost"]])


def test_a_pi_preset_does_not_tune_a_derivative_gain_but_a_pid_preset_does():
    assert "kd" not in declared_space(build_scenario({"controller": {"name": "qh-pi1"}})).bounds
    assert declared_space(build_scenario({"controller": {"name": "qhg-pid"}})).bounds["kd"] == (0.0, 1.0)


def test_a_user_law_tunes_everything_it_declares_from_its_defaults():
    from pathlib import Path

    example = Path(__file__).resolve().parent.parent / "examples" / "hysteresis_controller.py"
    scenario = build_scenario({"controller": {"name": f"{example}:HysteresisController"}})
    space = declared_space(scenario)
    assert {"on_level", "band_rad_s"} <= set(space.bounds)
    assert initial_parameters(scenario, space.subset(["on_level"])) == {"on_level": 0.3}
    # setting one parameter does not hide the others: a user's law tunes all it declares
    one_set = build_scenario({"controller": {"name": f"{example}:HysteresisController",
                                             "parameters": {"on_level": 0.5}}})
    assert {"on_level", "band_rad_s"} <= set(declared_space(one_set).bounds)


def test_fitness_options_reach_the_cost_and_a_wrong_one_is_bad_input(tmp_path):
    scenario = build_scenario({"tuning": {"fitness": "balanced", "fitness_options": {"unstimulated_weight": 0.1}}})
    assert scenario.tuning.fitness_options == {"unstimulated_weight": 0.1}
    scenario_file = tmp_path / "wrong.toml"
    scenario_file.write_text(TINY + '[tuning]\nfitness = "balanced"\nfitness_options = { weight = 0.1 }\n')
    result = runner.invoke(app, ["tune", str(scenario_file), "--out", str(tmp_path / "tuning")])
    assert result.exit_code == 2 and "takes no option 'weight'" in result.output
    assert not (tmp_path / "tuning" / "evaluations.parquet").exists()
