"""The `[gym]` table of a scenario, for fessim.envs: how the environments act, observe and reward.

Pure data (pydantic, like the rest of the scenario); `fessim run` ignores it and it is left out of
the scenario hash, as it changes no run.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from fessim.core.documents import cut

ACTION_MODES = ("through_fsc", "per_channel")
BUILTIN_REWARD = "thesis"


class GymSpec(BaseModel):
    """How an environment built from the scenario acts, observes, rewards and randomises.

    action: 'through_fsc' (one command u through the controller preset's FSC windows, as the
        thesis's controllers) or 'per_channel' (one stimulation level per muscle group);
    reward: 'thesis' (the cost terms below) or 'module:function' of a fessim.envs.Transition;
    velocity_weight: cycling, per rad/s of |reference - crank velocity| per step; rowing, per
        (m/s + rad/s) of the thesis's rowing speed per step;
    stimulation_weight: per unit of stimulation summed over the groups per step;
    observe_fatigue: add each group's fatigue (environment.fatigue) or force capacity (FES model);
    randomize: scenario fields (dotted, e.g. 'reference.initial_velocity_deg_s') drawn uniformly
        from [low, high] at each reset, from the environment's seeded generator;
    randomize_step: a grid for some randomised fields (e.g. {'subject.height_m': 0.05}): the
        draw is rounded to the nearest multiple of the step inside its range, so that randomised
        bodies reuse a few models (the reduced engine samples each new body once, 3.5-6 s);
    initial_crank_angle_deg: cycling, the crank's starting angle drawn uniformly from [low, high]
        (thesis convention) at each reset; None keeps the model's assembled angle.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    action: Literal[ACTION_MODES] = "through_fsc"  # type: ignore[valid-type]
    reward: str = BUILTIN_REWARD
    velocity_weight: float = Field(1.0, ge=0.0)
    stimulation_weight: float = Field(0.1, ge=0.0)
    observe_fatigue: bool = False
    randomize: dict[str, tuple[float, float]] = Field(default_factory=dict)
    randomize_step: dict[str, float] = Field(default_factory=dict)
    initial_crank_angle_deg: tuple[float, float] | None = None

    @model_validator(mode="after")
    def _steps_of_randomised_fields(self) -> "GymSpec":
        for name, step in self.randomize_step.items():
            if name not in self.randomize:
                raise ValueError(f"randomize_step.{name}: not a randomised field (randomize has no {name!r})")
            if not step > 0:
                raise ValueError(f"randomize_step.{name}: a step must be > 0, got {step}")
        return self

    def draw(self, name: str, uniform: float) -> float:
        """A randomised field's value from a uniform draw in its range, on its step's grid if it has one."""
        step = self.randomize_step.get(name)
        if step is None:
            return uniform
        low, high = self.randomize[name]
        return float(min(max(round(uniform / step) * step, low), high))

    @field_validator("reward")
    @classmethod
    def _named_reward(cls, reward: str) -> str:
        if reward != BUILTIN_REWARD and ":" not in reward:
            raise ValueError(f"'{BUILTIN_REWARD}' or 'module:function', got {cut(repr(reward))}")
        return reward

    @field_validator("randomize", "initial_crank_angle_deg")
    @classmethod
    def _ranges_ordered(cls, value):
        ranges = value if isinstance(value, dict) else {"": value} if value is not None else {}
        for name, (low, high) in ranges.items():
            if low > high:
                raise ValueError(f"{name + ': ' if name else ''}range [{low}, {high}] has low > high")
        return value
