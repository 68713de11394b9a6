"""FESCyclingVectorEnv: N reduced plants in one call, against N single environments step by step;
and its stable-baselines3 adapter (skipped without stable-baselines3, which the `test` extra leaves
out: it pulls PyTorch)."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from fessim.config.scenario import ScenarioError
from fessim.envs.env import FESCyclingEnv
from fessim.envs.vector import FESCyclingVectorEnv

pytestmark = pytest.mark.opensim  # the reduction is sampled from (or found by) the built model

# 0.3 s episodes (15 steps): noise, a viscous load drawn per episode, the crank's start drawn too
SCENARIO = {"duration_s": 0.3, "controller": {"name": "qhg-pi"}, "simulation": {"engine": "reduced"},
            "environment": {"noise": {"enabled": True}, "load": {"kind": "viscous"}}}
GYM = {"initial_crank_angle_deg": (0.0, 360.0),
       "randomize": {"environment.load.damping_n_m_s_rad": (0.0, 3.0),
                     "reference.initial_velocity_deg_s": (150.0, 300.0)}}  # fields with an effect under either drive


def actions(steps: int, n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (steps, n, 1)).astype(np.float32)


def test_spaces_and_gymnasium_checks():
    vector = FESCyclingVectorEnv(3, SCENARIO, **GYM)
    assert vector.observation_space.shape == (3, *vector.single_observation_space.shape)
    assert vector.action_space.shape == (3, 1)
    observations, infos = vector.reset(seed=1)
    assert observations in vector.observation_space and observations.dtype == np.float32
    assert infos["time_s"].tolist() == [0.0, 0.0, 0.0]
    for _ in range(4):
        observations, rewards, terminated, truncated, infos = vector.step(vector.action_space.sample())
        assert observations in vector.observation_space
        assert rewards.shape == (3,) and terminated.dtype == bool and truncated.dtype == bool
    check_env(vector.envs[0], skip_render_check=True)  # one of its environments, on its batch row
    assert vector.scenario.simulation.engine == "reduced"


def test_same_seed_same_trajectory():
    runs = []
    for _ in range(2):
        vector = FESCyclingVectorEnv(2, SCENARIO, **GYM)
        observations = [vector.reset(seed=7)[0]]
        for action in actions(20, 2):  # across the autoreset at step 15
            observations.append(vector.step(action)[0])
        runs.append(np.array(observations))
    assert np.array_equal(runs[0], runs[1])
    other = FESCyclingVectorEnv(2, SCENARIO, **GYM)
    assert not np.array_equal(other.reset(seed=8)[0], runs[0][0])


@pytest.mark.parametrize("stimulation", ["excitation", "ding2007"])
def test_matches_single_environments_step_by_step(stimulation):
    scenario = {**SCENARIO, "stimulation": {"model": stimulation}}
    n, seed = 3, 11
    vector = FESCyclingVectorEnv(n, scenario, **GYM)
    singles = [FESCyclingEnv(scenario, **GYM) for _ in range(n)]
    observations, _ = vector.reset(seed=seed)
    expected = np.array([env.reset(seed=seed + i)[0] for i, env in enumerate(singles)])
    assert np.array_equal(observations, expected)
    needs_reset = False
    for action in actions(31, n, seed=3):  # two episodes and the next-step autoreset between them
        observations, rewards, terminated, truncated, _ = vector.step(action)
        if needs_reset:  # gymnasium's next-step autoreset: the new episode's first observation, reward 0
            expected = np.array([env.reset()[0] for env in singles])
            assert np.array_equal(observations, expected) and not rewards.any()
            needs_reset = False
            continue
        steps = [env.step(a) for env, a in zip(singles, action)]
        assert np.array_equal(observations, np.array([s[0] for s in steps]))
        assert np.array_equal(rewards, np.array([s[1] for s in steps]))
        assert truncated.tolist() == [s[3] for s in steps]
        needs_reset = bool(truncated.any())


def test_same_step_autoreset_and_one_batch_per_body():
    vector = FESCyclingVectorEnv(2, SCENARIO, autoreset_mode=AutoresetMode.SAME_STEP, **GYM)
    vector.reset(seed=0)
    for _ in range(14):
        vector.step(np.full((2, 1), 0.3))
    observations, _, _, truncated, infos = vector.step(np.full((2, 1), 0.3))
    assert truncated.all() and infos["_final_obs"].all()
    assert observations[:, 4].tolist() == [0.0, 0.0]  # time_s: the next episode's first observation
    assert infos["final_obs"][0][4] == pytest.approx(0.3)
    assert len(vector._reductions) == 1  # the load's damping is an actuator, not another model


def test_randomised_body_on_a_grid():
    vector = FESCyclingVectorEnv(2, SCENARIO, randomize={"subject.height_m": (1.75, 1.85)},
                                 randomize_step={"subject.height_m": 0.1})
    vector.reset(seed=0)
    heights = {env.episode_scenario.subject.height_m for env in vector.envs}
    assert heights <= {1.8} or heights <= {1.8, 1.7, 1.9}  # drawn, then on the 0.1 m grid inside the range
    assert all(round(h * 10) == h * 10 for h in heights)
    with pytest.raises(ScenarioError, match="randomize_step"):
        FESCyclingVectorEnv(1, SCENARIO, randomize_step={"subject.height_m": 0.1})


def test_sb3_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: F401
    from fessim.envs.sb3 import SB3VecEnv

    venv = SB3VecEnv(num_envs=2, scenario=SCENARIO, **GYM)
    venv.seed(4)
    first = venv.reset()
    vector = FESCyclingVectorEnv(2, SCENARIO, autoreset_mode="same_step", **GYM)
    assert np.array_equal(first, vector.reset(seed=4)[0])
    total = np.zeros(2)
    for step in range(15):
        observations, rewards, dones, infos = venv.step(np.full((2, 1), 0.2, dtype=np.float32))
        total += rewards
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)
    assert [info["episode"]["l"] for info in infos] == [15, 15]
    assert [info["episode"]["r"] for info in infos] == pytest.approx(total.tolist(), rel=1e-6)
    assert infos[0]["terminal_observation"][4] == pytest.approx(0.3) and observations[0][4] == 0.0
