"""The learned presets: their files are the ones named (SHA-256), they record the windows the preset
runs them through, `fessim controllers` lists them with how they were trained, and they run."""

import hashlib

import numpy as np
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.controllers.learned import learned_file
from fessim.controllers.presets import LEARNED_PRESETS, PRESETS
from fessim.envs.mlp_policy import MLPPolicy


@pytest.mark.parametrize("name", sorted(LEARNED_PRESETS))
def test_learned_preset_files(name):
    learned = LEARNED_PRESETS[name]
    assert hashlib.sha256(learned_file(learned.policy).read_bytes()).hexdigest() == learned.sha256
    assert learned.training_file.is_file()
    policy = MLPPolicy.load(learned_file(learned.policy))
    trained = policy.info["training_scenario"]
    preset = PRESETS[name]
    assert {g: tuple(w) for g, w in trained["windows_deg"].items()} == dict(preset.windows_deg)
    assert trained["opposing_gain"] == preset.opposing_gain
    assert tuple(trained["opposing_groups"]) == preset.opposing_groups
    assert policy.info["timesteps"] >= learned.training.steps and policy.info["seed"] == learned.training.seed


def test_controllers_lists_them_with_their_training(monkeypatch):
    import fessim.cli.main as cli

    monkeypatch.setattr(cli.console, "width", 600)  # one line per preset
    output = CliRunner().invoke(app, ["controllers"]).output
    for name, learned in LEARNED_PRESETS.items():
        assert name in output and f"{learned.training.steps} steps" in output
        assert f"seed {learned.training.seed}" in output and learned.training.scenario in output


@pytest.mark.opensim
@pytest.mark.parametrize("name", sorted(LEARNED_PRESETS))
def test_learned_preset_runs(name, tmp_path):
    import fessim

    drive = MLPPolicy.load(learned_file(LEARNED_PRESETS[name].policy)).info["training_scenario"]["stimulation_model"]
    scenario = fessim.build_scenario({"duration_s": 1.0, "controller": {"name": name},
                                      "simulation": {"engine": "reduced"}, "stimulation": {"model": drive}})
    run = fessim.simulate(scenario)
    assert run.status == "completed" and np.isfinite(run.trace["command"]).all()
