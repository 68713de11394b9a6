"""Rewards of one environment step, from the thesis's cost terms, or a user's function.

`thesis` (the default) is the exercise's step_reward, minus the tuning costs of
fessim.analysis.fitness per step (their terms: fessim.analysis.costs):
- cycling: -(velocity_weight |reference - crank velocity| + stimulation_weight sum_groups stimulation),
  the velocity error taken after the step (the state the action led to), the stimulation sent;
  summed over an episode this is minus `velocity-error` with `stimulation_weight`, sample for sample
  but shifted by one step;
- rowing: velocity_weight (|seat velocity| + |d motion angle / dt|) - stimulation_weight sum stimulation,
  the thesis's rowing speed (section 6.2), maximised.
A step that ends the episode with a PlantFailure scores as if the crank then stood still to the
episode's end (cycling: the reference as velocity error for every remaining sample; rowing: no
further speed), so failing is never a way out of a costly episode.
A user's reward is 'package.module:function', called with the step's Transition, returning a float: its
signature is checked when it is loaded, it is first called on a sample Transition at the first reset (the
episode's start, no stimulation, before = after), and a reward that is not a finite number, then or at any
step, is a ValueError naming it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from fessim.config.gym_spec import BUILTIN_REWARD, GymSpec
from fessim.core.user_code import check_signature, checked_number, first_call, load_user_function
from fessim.exercises import exercise_for


@dataclass(frozen=True)
class Transition:
    """One environment step, for a reward function.

    before, after: the true observations (fessim.controllers.contract) at the step's start and end
    (after is None when the step failed); reference_rad_s: the reference at the step's end;
    stimulation: each group's level as sent (after the FSC); applied: what reached the muscles
    (after fatigue); remaining_steps: steps left in the episode after this one;
    failure: the PlantFailure's reason, or None.
    """

    exercise: str
    t_s: float
    control_period_s: float
    before: object
    after: object | None
    reference_rad_s: float
    stimulation: Mapping[str, float]
    applied: Mapping[str, float]
    remaining_steps: int
    failure: str | None = None


def thesis_reward(transition: Transition, velocity_weight: float, stimulation_weight: float) -> float:
    """The thesis's cost terms as a reward (see the module docstring): the exercise's step_reward."""
    return exercise_for(transition.exercise).step_reward(transition, velocity_weight, stimulation_weight)


def reward_function(spec: GymSpec) -> Callable[[Transition], float]:
    """The spec's reward as a function of a Transition; ValueError if a user's cannot be loaded."""
    if spec.reward == BUILTIN_REWARD:
        return lambda transition: thesis_reward(transition, spec.velocity_weight, spec.stimulation_weight)
    reward = load_user_function(spec.reward, "reward function")
    check_signature(reward, spec.reward, "reward function", None)  # called with one Transition
    return reward


def reward_name(spec: GymSpec) -> str:
    """How errors name the spec's reward."""
    return spec.reward if spec.reward != BUILTIN_REWARD else "the thesis reward"


def checked_reward(reward: Callable[[Transition], float], spec: GymSpec, transition: Transition, sample: bool = False) -> float:
    """reward(transition) as a finite float; ValueError naming the reward otherwise (on a sample, any error
    the function raises too)."""
    name = reward_name(spec)
    if sample:
        return first_call(reward, name, "reward function", transition, "a sample transition (the episode's start)")
    return checked_number(reward(transition), name, "reward function", f"the step at t = {transition.t_s:g} s")
