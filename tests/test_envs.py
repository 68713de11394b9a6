"""The gymnasium environments on the real OpenSim models: spaces, steps of `fessim run`, seeds,
vectorisation, failures, rewards and trained policies as controllers."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from typer.testing import CliRunner

import fessim
import fessim.envs  # registers the ids
from fessim.cli.main import app
from fessim.config.scenario import ScenarioError, build_scenario
from fessim.envs.env import FESCyclingEnv, FESRowingEnv
from fessim.envs.mlp_policy import MLPPolicy
from fessim.envs.observations import observation_names

SHORT = {"duration_s": 0.2}
QH_GROUPS = ("RQ", "LQ", "RH", "LH")


def _rollout(env, seed, actions):
    observations, rewards = [env.reset(seed=seed)[0]], []
    for action in actions:
        observation, reward, terminated, truncated, _ = env.step(action)
        observations.append(observation)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


@pytest.mark.opensim
@pytest.mark.parametrize("env_id, action", [("fessim/FESCycling-v0", "through_fsc"),
                                            ("fessim/FESCycling-v0", "per_channel"),
                                            ("fessim/FESRowing-v0", "through_fsc")])
def test_check_env_passes(env_id, action):
    env = gym.make(env_id, scenario=SHORT, action=action)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_spaces_name_their_entries():
    cycling = FESCyclingEnv(SHORT, action="per_channel")
    assert cycling.action_names == QH_GROUPS and cycling.action_space.shape == (4,)
    assert cycling.observation_names == ("sin_crank_angle", "cos_crank_angle", "crank_velocity_rad_s",
                                         "reference_velocity_rad_s", "time_s", *(f"previous_{g}" for g in QH_GROUPS))
    braking = FESCyclingEnv({**SHORT, "controller": {"name": "qhg-pi"}})  # opposing gain 0.242: u may be negative
    assert braking.action_space.low.tolist() == [-1.0] and braking.action_space.high.tolist() == [1.0]
    rowing = FESRowingEnv(SHORT, action="per_channel")
    assert rowing.action_names == ("Q", "H") and rowing.observation_space.shape == (10,)
    fatigued = FESCyclingEnv({**SHORT, "environment": {"fatigue": {"enabled": True}}}, observe_fatigue=True)
    assert fatigued.observation_names[-4:] == tuple(f"fatigue_{g}" for g in QH_GROUPS)


@pytest.mark.opensim
def test_an_env_step_is_a_step_of_fessim_run():
    """A constant u through QH-Manual's windows: the env's crank velocities are the trace's."""
    scenario = {"duration_s": 0.3, "simulation": {"energetics": False},
                "environment": {"noise": {"enabled": True}},
                "controller": {"name": "fessim.controllers.constant:ConstantLevel", "parameters": {"level": 0.4},
                               "windows_deg": {"RQ": [250.0, 90.0], "RH": [20.0, 220.0]}}}
    run = fessim.simulate(build_scenario(scenario))
    env = FESCyclingEnv({**scenario, "seed": 0})
    env.reset(seed=0)
    period = env._period
    period.environment.noise.rng = np.random.default_rng(0)  # the run's noise generator (scenario seed 0)
    period.sense()  # the initial measurement, drawn from it as the run did
    velocities, stims = [period.truth.crank_velocity_rad_s], []
    for _ in range(15):
        _, _, _, truncated, info = env.step([0.4])
        velocities.append(period.truth.crank_velocity_rad_s)
        stims.append([info["stimulation"][g] for g in QH_GROUPS])
    assert truncated
    assert velocities[:15] == run.trace["crank_velocity_rad_s"].tolist()  # bit for bit
    assert np.array_equal(np.array(stims), run.trace[[f"stim_{g}" for g in QH_GROUPS]].to_numpy())


@pytest.mark.opensim
def test_same_seed_and_actions_give_the_same_trajectory():
    scenario = {"duration_s": 0.3, "environment": {"noise": {"enabled": True}, "fatigue": {"enabled": True}}}
    fields = {"randomize": {"reference.initial_velocity_deg_s": (150.0, 250.0),
                            "environment.fatigue.fatigue_time_constant_s": (20.0, 40.0)},
              "initial_crank_angle_deg": (0.0, 360.0), "observe_fatigue": True}
    env = FESCyclingEnv(scenario, **fields)
    actions = np.random.default_rng(7).uniform(0, 1, size=(15, 1))
    first, first_rewards = _rollout(env, 3, actions)
    again, again_rewards = _rollout(FESCyclingEnv(scenario, **fields), 3, actions)
    assert np.array_equal(first, again) and np.array_equal(first_rewards, again_rewards)
    other, _ = _rollout(env, 4, actions)
    assert not np.array_equal(first[0], other[0])  # another seed: another start angle and reference
    reference_rad_s = first[0, 3]
    assert math.radians(150.0) <= reference_rad_s <= math.radians(250.0)


@pytest.mark.opensim
def test_initial_crank_angle_is_the_drawn_one():
    env = FESCyclingEnv(SHORT, initial_crank_angle_deg=(90.0, 90.0))
    observation, _ = env.reset(seed=0)
    assert observation[0] == pytest.approx(1.0, abs=1e-6) and observation[1] == pytest.approx(0.0, abs=1e-6)
    assert env._period.plant.constraint_gap_m < 1e-6  # the feet are still on the pedals
    observation, _ = env.reset(seed=0, options={"initial_crank_angle_deg": (180.0, 180.0)})
    assert observation[0] == pytest.approx(0.0, abs=1e-6) and observation[1] == pytest.approx(-1.0, abs=1e-6)
    with pytest.raises(ValueError, match="reset option 'speed'"):
        env.reset(options={"speed": 1})


@pytest.mark.opensim
def test_thesis_reward_is_velocity_error_and_stimulation():
    env = FESCyclingEnv(SHORT, velocity_weight=2.0, stimulation_weight=0.5)
    env.reset(seed=0)
    for _ in range(10):
        observation, reward, _, _, info = env.step([0.3])
        error_rad_s = abs(observation[3] - observation[2])  # no noise: the true velocity
        assert reward == pytest.approx(-(2.0 * error_rad_s + 0.5 * sum(info["stimulation"].values())), rel=1e-5)
    assert 0.3 in info["stimulation"].values() or sum(info["stimulation"].values()) == 0.0


@pytest.mark.opensim
def test_a_user_reward_function(tmp_path, monkeypatch):
    (tmp_path / "my_reward.py").write_text(
        "def stimulation_only(transition):\n    return -sum(transition.stimulation.values())\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    env = FESCyclingEnv(SHORT, action="per_channel", reward="my_reward:stimulation_only")
    env.reset(seed=0)
    assert env.step([0.1, 0.2, 0.3, 0.4])[1] == pytest.approx(-1.0)


@pytest.mark.opensim
def test_async_vector_env_of_two_steps_like_two_single_envs():
    vector = gym.vector.AsyncVectorEnv([lambda: gym.make("fessim/FESCycling-v0", scenario=SHORT)] * 2)
    observations, _ = vector.reset(seed=[11, 12])
    actions = np.array([[0.2], [0.6]], dtype=np.float32)
    steps = [observations]
    for _ in range(10):
        observations, rewards, terminated, truncated, infos = vector.step(actions)
        steps.append(observations)
    vector.close()
    assert truncated.tolist() == [True, True] and terminated.tolist() == [False, False]
    for i, seed in enumerate((11, 12)):
        single, _ = _rollout(FESCyclingEnv(SHORT), seed, [actions[i]] * 10)
        assert np.array_equal(np.array(steps)[:, i], single)
    assert not np.array_equal(steps[-1][0], steps[-1][1])


@pytest.mark.opensim
def test_a_plant_failure_ends_the_episode_cleanly(plant_fails_after):
    plant_fails_after(0.1)
    env = FESCyclingEnv({"duration_s": 0.4}, stimulation_weight=0.0)
    observation, _ = env.reset(seed=0)
    for _ in range(5):
        last, reward, terminated, truncated, info = env.step([0.5])
        assert not terminated
    observation, reward, terminated, truncated, info = env.step([0.5])
    assert terminated and not truncated and "integrator failed" in info["failure"]
    assert np.array_equal(observation, last)  # the last valid observation
    # as if the crank stood still to the end: 200 deg/s of error for this and the 14 remaining samples
    assert reward == pytest.approx(-math.radians(200.0) * 15)
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.5])
    plant_fails_after(None)
    env.reset(seed=0)
    assert not env.step([0.5])[2]


def test_bad_gym_fields_are_scenario_errors():
    with pytest.raises(ScenarioError, match="gym.action"):
        FESCyclingEnv(SHORT, action="both")
    with pytest.raises(ScenarioError, match="gym.randomize.duration_s"):
        FESCyclingEnv(SHORT, randomize={"duration_s": (1.0, 2.0)})
    with pytest.raises(ScenarioError, match="subject.height_m"):
        FESCyclingEnv(SHORT, randomize={"subject.height_m": (1.7, 9.0)})
    with pytest.raises(ScenarioError, match="gym.observe_fatigue"):
        FESCyclingEnv(SHORT, observe_fatigue=True)
    with pytest.raises(ScenarioError, match="exercise"):
        FESRowingEnv({"exercise": "cycling"})
    assert build_scenario({"gym": {"action": "per_channel"}}).digest() == build_scenario({}).digest()


def _constant_policy(path, action_mode, levels, action_names):
    """A one-layer policy whose action is `levels` whatever it observes."""
    names = observation_names("cycling", action_names)
    MLPPolicy([np.zeros((len(levels), len(names)))], [np.array(levels, dtype=float)], "tanh", "cycling",
              action_mode, names, tuple(action_names), np.zeros(len(levels)), np.ones(len(levels))).save(path)


def test_mlp_policy_computes_its_layers(tmp_path):
    names = observation_names("cycling", ("u",))
    w1 = np.zeros((2, len(names)))
    w1[0, 2], w1[1, 3] = 1.0, -1.0  # the crank velocity and minus the reference
    policy = MLPPolicy([w1, np.array([[0.5, 0.5]])], [np.zeros(2), np.array([0.1])], "tanh", "cycling",
                       "through_fsc", names, ("u",), np.array([0.0]), np.array([1.0]))
    policy.save(tmp_path / "p.npz")
    loaded = MLPPolicy.load(tmp_path / "p.npz")
    x = np.array([0.0, 1.0, 3.0, 2.0, 0.1, 0.0])
    assert loaded(x)[0] == pytest.approx(0.5 * math.tanh(3.0) + 0.5 * math.tanh(-2.0) + 0.1)
    x[2] = -5.0
    assert loaded(x)[0] == 0.0  # clipped to the action space


@pytest.mark.opensim
def test_a_policy_runs_in_fessim_run(tmp_path):
    _constant_policy(tmp_path / "u.npz", "through_fsc", [0.4], ("u",))
    (tmp_path / "ppo.toml").write_text(
        'duration_s = 0.2\n[controller]\nname = "fessim.envs.policy:PolicyController"\n'
        f'[controller.parameters]\npolicy = "{tmp_path / "u.npz"}"\n')
    result = CliRunner().invoke(app, ["run", str(tmp_path / "ppo.toml"), "--out", str(tmp_path / "run"),
                                      "--no-progress"])
    assert result.exit_code == 0, result.output
    trace = fessim.simulate(fessim.load_scenario(tmp_path / "ppo.toml")).trace
    assert (trace["command"] == 0.4).all()
    assert set(trace["stim_RQ"]) <= {0.0, 0.4} and (trace["stim_RQ"] == 0.4).any()


@pytest.mark.opensim
def test_a_per_channel_policy_routes_its_own_levels(tmp_path):
    _constant_policy(tmp_path / "levels.npz", "per_channel", [0.1, 0.2, 0.3, 0.4], QH_GROUPS)
    scenario = build_scenario({"duration_s": 0.1, "controller": {
        "name": "fessim.envs.policy:PolicyController", "parameters": {"policy": str(tmp_path / "levels.npz")}}})
    run = fessim.simulate(scenario)
    for group, level in zip(QH_GROUPS, (0.1, 0.2, 0.3, 0.4)):
        assert (run.trace[f"stim_{group}"] == level).all()
    assert (run.trace["command"] == 0.4).all()
    before = scenario.digest()
    _constant_policy(tmp_path / "levels.npz", "per_channel", [0.1, 0.2, 0.3, 0.5], QH_GROUPS)
    assert scenario.digest() != before  # a retrained policy is another run


@pytest.mark.opensim
def test_force_capacity_is_observed_under_an_fes_model():
    env = FESCyclingEnv({**SHORT, "stimulation": {"model": "ding2007"}}, action="per_channel", observe_fatigue=True)
    env.reset(seed=0)
    for _ in range(10):
        observation = env.step([1.0, 1.0, 0.0, 0.0])[0]
    assert env.observation_names[-4:] == tuple(f"force_capacity_{g}" for g in QH_GROUPS)
    models = env._period.fes_layer.models
    assert observation[-4:].tolist() == pytest.approx([models[g].force_capacity for g in QH_GROUPS])
    assert observation[-4] < 1.0 and observation[-1] == 1.0  # the stimulated quadriceps tire, the hamstrings rest
