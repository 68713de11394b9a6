"""What a plugin exercise gets from the Exercise base class: a run summary, report sections,
environment observations and a gymnasium environment (the knee-extension example)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fessim.envs.env import FESEnv
from fessim.exercises import exercise_for
from fessim.exercises.presentation import SummaryTable

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "knee_extension" / "knee_extension.py"
KNEE = f"{EXAMPLE}:KneeExtension"


def test_a_plugin_summary_is_its_metric_labels_or_every_metric():
    knee = exercise_for(KNEE)
    [table] = knee.summary({"repetitions": 4, "range_of_motion_deg": 84.71234})
    assert (table.title, table.columns, table.right_aligned) == ("knee-extension", ("measure", "value"), ("value",))
    assert table.rows[:3] == (("repetitions", "4"), ("repetitions per minute", "-"),
                              ("range of motion (deg)", "84.712"))
    assert len(table.rows) == len(knee.metric_labels)
    unlabelled = type("Unlabelled", (type(knee),), {"metric_labels": {}})()
    assert unlabelled.summary({"a_m": 1.0}) == [SummaryTable("knee-extension", ("measure", "value"),
                                                             (("a_m", "1.000"),), ("value",))]
    assert knee.report_sections() == {"knee-extension": knee.report_panels}


def test_a_plugin_observes_sin_and_cos_of_its_angles_then_its_other_floats():
    knee = exercise_for(KNEE)
    assert knee.env_observation_names() == ("sin_knee_flexion", "cos_knee_flexion", "knee_extension_velocity_rad_s")
    reading = knee.observation_class()(1.0, 0.5, -2.0)
    assert knee.env_observation(reading) == (math.sin(0.5), math.cos(0.5), -2.0)


def stimulation_only(transition) -> float:
    return -sum(transition.stimulation.values())


@pytest.mark.opensim
def test_a_plugin_runs_as_an_environment():
    env = FESEnv({"exercise": KNEE, "duration_s": 0.1}, reward=f"{Path(__file__)}:stimulation_only")
    assert env.observation_names == ("sin_knee_flexion", "cos_knee_flexion", "knee_extension_velocity_rad_s",
                                     "reference_velocity_rad_s", "time_s", "previous_u")
    observation, _ = env.reset(seed=0)
    assert observation[0] == np.float32(math.sin(math.radians(90.0)))  # the knee starts bent 90 deg
    _, reward, _, _, info = env.step([0.4])
    assert reward == -sum(info["stimulation"].values()) and info["stimulation"] == {"RQ": 0.4}


def test_the_default_reward_tracks_the_phase_angles_velocity():
    from types import SimpleNamespace

    import pytest

    knee = type("Tracked", (type(exercise_for(KNEE)),), {"phase_field": "knee_flexion_rad"})()
    step = SimpleNamespace(before=SimpleNamespace(knee_flexion_rad=0.10), after=SimpleNamespace(knee_flexion_rad=0.14),
                           reference_rad_s=1.0, control_period_s=0.02, stimulation={"RQ": 0.5}, remaining_steps=3)
    assert knee.step_reward(step, 2.0, 0.1) == pytest.approx(-(2.0 * abs(1.0 - 2.0) + 0.05))
    failed = SimpleNamespace(**{**vars(step), "after": None})
    assert knee.step_reward(failed, 2.0, 0.1) == pytest.approx(-(2.0 * 1.0 * 4 + 0.05))
    with pytest.raises(NotImplementedError, match="knee-extension exercise has no phase_field"):
        exercise_for(KNEE).step_reward(step, 2.0, 0.1)
