"""check_exercise: fessim's exercises and the knee-extension example pass it, attributes and model;
a class that lacks a hook or gets an attribute wrong fails with one message naming what."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from fessim.config.scenario import ReferenceSpec, build_scenario
from fessim.controllers.constant import ConstantLevel
from fessim.controllers.law_and_fsc import LawAndFSC
from fessim.core.user_code import load_user_object
from fessim.exercises import Exercise, ExerciseCheckError, check_exercise, exercise_for
from fessim.exercises.conformance import REFERENCE_FIELDS
from fessim.exercises.cycling_exercise import Cycling
from fessim.exercises.rowing_exercise import Rowing

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "knee_extension" / "knee_extension.py"
KNEE = f"{EXAMPLE}:KneeExtension"


def test_the_reference_fields_are_the_scenarios():
    assert set(REFERENCE_FIELDS) == set(ReferenceSpec.model_fields)


@pytest.mark.parametrize("cls", [Cycling, Rowing, load_user_object(KNEE)], ids=["cycling", "rowing", "knee"])
def test_the_exercises_pass_on_their_attributes_and_hooks(cls):
    check_exercise(cls)


@pytest.mark.opensim
@pytest.mark.parametrize("name", ["cycling", "rowing", KNEE], ids=["cycling", "rowing", "knee"])
def test_the_exercises_pass_with_their_model(name):
    check_exercise(type(exercise_for(name)), scenario=build_scenario({"exercise": name}))


@dataclass(frozen=True)
class Reading:
    time_s: float
    lever_angle_rad: float


class HoldFSC:
    """An FSC that passes the command to the one group."""

    groups = ("RQ",)
    state = "hold"

    def reset(self, observation) -> None:
        pass

    def step(self, observation, command: float) -> dict[str, float]:
        return {"RQ": command}


class Lever(Exercise):
    """A minimal plugin that passes; the tests take pieces away from it."""

    name = "lever"
    duration_s = 4.0
    accuracy = 1e-4
    default_controller = "lever-0"
    reference = {"kind": "step"}
    groups = ("RQ",)
    presets = {"lever-0": LawAndFSC("nothing", ConstantLevel, {"level": 0.0}, HoldFSC, {})}

    def build_model(self, scenario):
        return None

    def group_muscles(self, group: str) -> tuple[str, ...]:
        return ("vasti_r",)

    def observe(self, model, state) -> Reading:
        return Reading(0.0, 0.0)

    def plot(self, trace, path, title: str = "") -> None:
        pass


def test_a_plugin_without_observe_fails_naming_the_hook():
    class NoObserve(Lever):
        observe = Exercise.observe

    with pytest.raises(ExerciseCheckError, match=r"^NoObserve\.observe: not overridden"):
        check_exercise(NoObserve)


@pytest.mark.parametrize("change, message", [
    ({"duration_s": -1.0}, r"Bad\.duration_s: -1.0 is not a positive number of seconds"),
    ({"metric_windows_s": {"late": (2.0, 9.0)}}, r"Bad\.metric_windows_s: window 'late' = \(2.0, 9.0\) is not 0 <= "
                                                  r"start < end <= duration_s \(4 s\)"),
    ({"reference": {"speed": 1.0}}, r"Bad\.reference: 'speed' is not a reference field"),
    ({"groups": ()}, r"Bad\.groups: \(\) is not a non-empty tuple"),
    ({"phase_field": "crank_angle_rad"}, r"Bad\.phase_field: 'crank_angle_rad' is not a field of Reading"),
    ({"velocity_field": "crank_velocity_rad_s"}, r"Bad\.velocity_field: 'crank_velocity_rad_s' is not a field of Reading"),
    ({"default_controller": "qh-manual"}, r"Bad\.default_controller: 'qh-manual' is none of the exercise's presets"),
    ({"energetics_window": "t1"}, r"Bad\.energetics_window: 't1' is not a label of metric_windows_s"),
])
def test_a_wrong_attribute_fails_naming_it(change, message):
    check_exercise(Lever)  # the class without the change passes
    with pytest.raises(ExerciseCheckError, match=message):
        check_exercise(type("Bad", (Lever,), change))


def test_an_observation_that_is_not_frozen_fails():
    @dataclass
    class Loose:
        time_s: float

    class Thawed(Lever):
        observation_type = Loose

    with pytest.raises(ExerciseCheckError, match=r"Thawed\.observe: its Loose is not a frozen dataclass"):
        check_exercise(Thawed)


def test_a_class_that_is_no_exercise_fails():
    with pytest.raises(ExerciseCheckError, match="not a subclass of fessim.exercises.Exercise"):
        check_exercise(int)
