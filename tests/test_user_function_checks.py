"""A user's reward or fitness is checked when it is loaded (signature, a first call on a sample) and its
results while it runs: a non-finite reward or cost is an error naming the function (issue 27)."""

from __future__ import annotations

import math
import re
import sys
from types import SimpleNamespace

import pandas as pd
import pytest

from fessim.analysis.fitness import fitness_function
from fessim.config.scenario import ScenarioError, build_scenario
from fessim.core.user_code import check_signature, checked_number, first_call
from fessim.envs.env import FESCyclingEnv
from fessim.execution import tuning_run

USER_CODE = """
import math

def no_argument():
    return 1.0

def nan_cost(trace):
    return math.nan

def reads_a_missing_column(trace):
    return float(trace["no_such_column"].sum())

def weighted(trace, weight=1.0):
    return weight * len(trace)

def nan_reward(transition):
    return math.nan

def fine_reward(transition):
    return -sum(transition.stimulation.values())
"""


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    (tmp_path / "user_functions.py").write_text(USER_CODE)
    monkeypatch.chdir(tmp_path)
    return "user_functions.py"


def test_a_fitness_that_takes_no_trace_is_refused_when_the_scenario_is_read(user_module):
    with pytest.raises(ScenarioError, match=r"tuning.fitness.*fitness function 'user_functions.py:no_argument' "
                                            r"cannot be called with one argument"):
        build_scenario({"tuning": {"fitness": f"{user_module}:no_argument"}})
    fitness_function(f"{user_module}:weighted", weight=2.0)  # its option is a keyword it takes


def test_a_reward_that_takes_no_transition_is_refused_when_the_environment_is_built(user_module):
    with pytest.raises(ValueError, match="reward function 'user_functions.py:no_argument' cannot be called"):
        FESCyclingEnv({"duration_s": 0.1}, reward=f"{user_module}:no_argument")


def test_a_results_number_must_be_finite_and_names_the_function():
    assert checked_number(2, "m:f", "fitness function", "a trace") == 2.0
    for value, said in ((math.nan, "returned nan"), (math.inf, "returned inf"), ("x", "returned str 'x'"),
                        (None, "returned NoneType")):
        with pytest.raises(ValueError, match=f"fitness function 'm:f' {said}"):
            checked_number(value, "m:f", "fitness function", "a trace")
    with pytest.raises(ValueError, match="reward function 'm:r' failed on a sample: ZeroDivisionError"):
        first_call(lambda t: 1 / 0, "m:r", "reward function", None, "a sample")
    with pytest.raises(ValueError, match="cannot be called with one argument"):
        check_signature(lambda: 0.0, "m:f", "fitness function", None)
    with pytest.raises(ValueError, match=r"fitness function 'm:f' called sys.exit\(3\) on a sample"):
        first_call(lambda t: sys.exit(3), "m:f", "fitness function", None, "a sample")


@pytest.mark.parametrize("function, said", [("nan_cost", "returned nan on a sample trace"),
                                            ("reads_a_missing_column", "failed on a sample trace (2 rows): KeyError")])
def test_tune_calls_a_users_cost_on_a_sample_trace_before_any_work(user_module, monkeypatch, function, said):
    """The sample is the scenario's first control periods (simulate is replaced here by its trace)."""
    import fessim.sim.loop

    asked = []

    def sample_run(scenario):
        asked.append(scenario.duration_s)
        return SimpleNamespace(trace=pd.DataFrame({"time_s": [0.0, 0.02]}))

    monkeypatch.setattr(fessim.sim.loop, "simulate", sample_run)
    name = f"{user_module}:{function}"
    scenario = build_scenario({"tuning": {"fitness": name}})
    with pytest.raises(ScenarioError, match=re.escape(f"tuning.fitness': fitness function '{name}' {said}")):
        tuning_run._check_cost_on_sample(fitness_function(name), scenario, name)
    assert asked == [pytest.approx(3 * scenario.simulation.control_period_s)]


@pytest.mark.opensim
def test_a_reward_that_returns_nan_stops_at_the_first_reset(user_module):
    env = FESCyclingEnv({"duration_s": 0.1}, reward=f"{user_module}:nan_reward")
    with pytest.raises(ValueError, match="reward function 'user_functions.py:nan_reward' returned nan on a sample "
                                         "transition"):
        env.reset(seed=0)
    fine = FESCyclingEnv({"duration_s": 0.1}, action="per_channel", reward=f"{user_module}:fine_reward")
    fine.reset(seed=0)
    assert fine.step([0.1, 0.2, 0.3, 0.4])[1] == pytest.approx(-1.0)
