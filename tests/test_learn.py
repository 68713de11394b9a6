"""`fessim learn` end to end: 2 000 steps of PPO on the batched reduced plant, stopped half-way and
resumed from its checkpoint, the learning curve, a policy file that `fessim run` takes, and the
evaluation on OpenSim. Needs stable-baselines3 (the `rl` extra; skipped without it: the `test` extra
leaves it out, as it pulls PyTorch)."""

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.envs.mlp_policy import MLPPolicy

pytest.importorskip("stable_baselines3")
pytestmark = pytest.mark.opensim

SCENARIO = """
duration_s = 2.0
[controller]
name = "qhg-pi"
[simulation]
engine = "reduced"
[gym]
initial_crank_angle_deg = [0.0, 360.0]
[learn]
n_steps = 128
batch_size = 128
n_epochs = 2
checkpoint_steps = 512
"""


def test_learn_resumes_and_writes_a_policy_fessim_runs(tmp_path):
    scenario = tmp_path / "train.toml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "learned"
    runner = CliRunner()
    command = ["learn", str(scenario), "--algorithm", "ppo", "--envs", "4", "--seed", "3", "--out", str(out),
               "--no-progress"]
    first = runner.invoke(app, [*command, "--steps", "1000", "--no-evaluate"])
    assert first.exit_code == 0, first.output
    state = json.loads((out / "checkpoint" / "state.json").read_text())
    assert state["timesteps"] == 1024  # whole rollouts: 2 of 4 x 128
    second = runner.invoke(app, [*command, "--steps", "2000"])
    assert second.exit_code == 0, second.output
    assert "resumed from the checkpoint at 1024 steps" in second.output
    assert json.loads((out / "checkpoint" / "state.json").read_text())["timesteps"] == 2048

    with open(out / "learning_curve.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    # each run: 256 steps per environment, 2 whole 100-step episodes each; the resumed run starts new episodes
    assert len(rows) == 16 and all(int(r["length"]) == 100 for r in rows)
    assert [int(r["episode"]) for r in rows] == list(range(1, 17))
    assert [int(r["timesteps"]) for r in rows[::4]] == [400, 800, 1424, 1824]
    assert (out / "learning_curve.png").stat().st_size > 0

    policy = MLPPolicy.load(out / "policy.npz")
    assert policy.info["timesteps"] == 2048 and policy.info["seed"] == 3
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize  # noqa: F401

    model = PPO.load(out / "checkpoint" / "model.zip", device="cpu")
    observations = np.random.default_rng(0).uniform(-2, 2, (20, len(policy.observation_names)))
    normalised = np.clip((observations - policy.observation_mean) / np.sqrt(policy.observation_var + 1e-8), -10, 10)
    expected, _ = model.predict(normalised.astype(np.float32), deterministic=True)
    assert np.abs(np.array([policy(x) for x in observations]) - expected).max() < 1e-5

    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["opensim"]["status"] == "completed" and evaluation["reduced"]["status"] == "completed"
    assert (out / "evaluation" / "opensim" / "trace.parquet").exists()

    run = runner.invoke(app, ["run", str(out / "policy.toml"), "--engine", "reduced", "--duration", "0.5",
                              "--out", str(tmp_path / "run"), "--no-progress"])
    assert run.exit_code == 0, run.output


def test_learn_refuses_unknown_options(tmp_path):
    scenario = tmp_path / "train.toml"
    scenario.write_text(SCENARIO + "bogus = 1\n")
    result = CliRunner().invoke(app, ["learn", str(scenario), "--steps", "10", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "learn.bogus" in result.output
