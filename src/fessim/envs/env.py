"""FESCycling-v0 and FESRowing-v0: the closed loop of `fessim run` with an agent in the controller's place.

FESEnv itself runs the scenario's exercise, whichever it is (a plugin's too: its observation and
reward are the Exercise's defaults unless it overrides env_observation and step_reward).

Each reset builds the scenario's model, plant, stimulation layer and environment modifications
afresh (about 0.1 s), after drawing the reset's randomised values from the environment's seeded
generator; each step is one control period of fessim.sim.stepping.ControlPeriod, the code
`fessim run` steps. An episode lasts the scenario's duration and then ends as truncated; a
PlantFailure ends it as terminated, with the reason in info['failure'].
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from pydantic import ValidationError

from fessim.config.gym_spec import BUILTIN_REWARD, GymSpec
from fessim.config.scenario import Scenario, ScenarioError, build_scenario, load_scenario
from fessim.core.documents import cut
from fessim.envs.observations import observation_bounds, observation_names, observation_vector
from fessim.envs.rewards import Transition, checked_reward, reward_function
from fessim.exercises import exercise_for
from fessim.inputs import build
from fessim.sim.opensim_log import quiet_opensim
from fessim.sim.plant import PlantFailure
from fessim.sim.stepping import ControlPeriod, build_plant, fes_layer_for, prepare_model

# Scenario fields a reset may not randomise: they would change the spaces or the episode's length.
FIXED_FIELDS = ("exercise", "duration_s", "simulation.control_period_s", "controller", "stimulation.model", "gym")

quiet_opensim()  # no ./opensim.log, errors only: an environment writes no results folder


class FESEnv(gym.Env):
    """The closed loop of one exercise as a gymnasium environment (see the module docstring).

    scenario: a TOML file, a dict of scenario data, a Scenario, or None for the exercise's default;
    gym_fields: fields of the scenario's [gym] table (fessim.config.gym_spec.GymSpec), over the file's.
    Observations and actions: fessim.envs.observations and GymSpec.action; `observation_names`
    and `action_names` name their entries; after a reset, `episode_scenario` is the scenario of
    the episode, its drawn values written in.
    """

    metadata = {"render_modes": [], "render_fps": 50}
    exercise: str | None = None  # the exercise a subclass is for; None: the scenario's

    def __init__(self, scenario: str | Path | dict | Scenario | None = None, render_mode: str | None = None,
                 **gym_fields: Any):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: the environments do not render; "
                             "`fessim run` writes a run's figure")
        self.render_mode = None
        self._data, self.scenario = self._load(scenario, gym_fields)
        self.gym_spec = self.scenario.gym or GymSpec()
        self._check_randomize()
        self.control_period_s = self.scenario.simulation.control_period_s
        self.n_steps = round(self.scenario.duration_s / self.control_period_s)
        _, fsc = self.scenario.controller.build(self.control_period_s)
        self.groups = fsc.groups
        self._reward = reward_function(self.gym_spec)
        self._reward_sampled = False
        if self.gym_spec.action == "through_fsc":
            self.action_names = ("u",)
            braking = getattr(fsc, "opposing_gain", 0.0) > 0 or getattr(fsc, "routing", "") == "sign"
            low, high = np.array([-1.0 if braking else 0.0]), np.array([1.0])
        else:
            self.action_names = tuple(self.groups)
            low, high = np.zeros(len(self.groups)), np.ones(len(self.groups))
        self.action_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.state_names = self._state_names()
        self.observation_names = observation_names(self.exercise, self.action_names, self.state_names)
        obs_low, obs_high = observation_bounds(self.observation_names, self.scenario.duration_s, low, high)
        self.observation_space = gym.spaces.Box(obs_low, obs_high, dtype=np.float32)
        self._period: ControlPeriod | None = None

    def _load(self, scenario, gym_fields) -> tuple[dict, Scenario]:
        overrides = {f"gym.{name}": value for name, value in gym_fields.items()}
        if isinstance(scenario, Scenario):
            data = scenario.to_dict()
        elif isinstance(scenario, (str, Path)):
            data = load_scenario(Path(scenario)).to_dict()
        else:
            data = dict(scenario or {})
            if self.exercise is not None:
                data.setdefault("exercise", self.exercise)
        built = build_scenario(data, overrides)
        if self.exercise is not None and built.exercise != self.exercise:
            raise ScenarioError(f"scenario field 'exercise': {type(self).__name__} needs a {self.exercise} "
                                f"scenario, got {built.exercise!r}")
        self.exercise = built.exercise
        if built.gym and built.gym.initial_crank_angle_deg is not None:
            _check_initial_pose(built.exercise, "scenario field 'gym.initial_crank_angle_deg'")
        return built.to_dict(), built

    def _check_randomize(self, spec: GymSpec | None = None) -> None:
        """Every randomised field must be a number the scenario accepts at both ends of its range."""
        for name, (low, high) in (spec or self.gym_spec).randomize.items():
            fixed = next((f for f in FIXED_FIELDS if name == f or name.startswith(f + ".")), None)
            if fixed:
                raise ScenarioError(f"scenario field 'gym.randomize.{cut(name)}': {fixed} cannot change between "
                                    "episodes (the spaces and the episode length depend on it)")
            for value in (low, high):
                build_scenario(self._data, {name: value})

    def _state_names(self) -> tuple[str, ...]:
        if not self.gym_spec.observe_fatigue:
            return ()
        if self.scenario.environment.fatigue.enabled:
            return tuple(f"fatigue_{group}" for group in self.groups)
        if self.scenario.stimulation_model != "excitation":
            return tuple(f"force_capacity_{group}" for group in self.groups)
        raise ScenarioError("scenario field 'gym.observe_fatigue': the scenario has no fatigue to observe "
                            "(enable environment.fatigue or choose an FES stimulation model)")

    def _ranges(self, options: dict | None) -> GymSpec:
        """The [gym] ranges for one reset: options may set `randomize` and `initial_crank_angle_deg`."""
        if not options:
            return self.gym_spec
        unknown = sorted(set(options) - {"randomize", "randomize_step", "initial_crank_angle_deg"})
        if unknown:
            raise ValueError(f"reset option {unknown[0]!r}: the options are randomize, randomize_step and "
                             "initial_crank_angle_deg")
        try:
            fields = {**self.gym_spec.model_dump(), **options}
            if "randomize_step" not in options:  # the table's steps, for the fields still randomised
                fields["randomize_step"] = {name: step for name, step in fields["randomize_step"].items()
                                            if name in fields["randomize"]}
            spec = GymSpec.model_validate(fields)
        except ValidationError as error:
            raise ScenarioError(f"reset options: {error.errors()[0]['msg']}") from None
        if spec.initial_crank_angle_deg is not None:
            _check_initial_pose(self.exercise, "reset option 'initial_crank_angle_deg'")
        self._check_randomize(spec)
        return spec

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; options may replace the [gym] table's `randomize` and
        `initial_crank_angle_deg` ranges for this reset."""
        super().reset(seed=seed)
        ranges = self._ranges(options)
        draws = {name: ranges.draw(name, float(self.np_random.uniform(low, high)))
                 for name, (low, high) in sorted(ranges.randomize.items())}
        angle_range = ranges.initial_crank_angle_deg
        angle_deg = float(self.np_random.uniform(*angle_range)) if angle_range else None
        draws["seed"] = int(self.np_random.integers(2**31))  # the sensor noise's generator
        scenario = build_scenario(self._data, draws)
        self.episode_scenario = scenario
        exercise = exercise_for(scenario.exercise)
        initial_pose = None if angle_deg is None else _failing_as_the_plant(exercise.initial_pose(angle_deg))
        _, fsc = scenario.controller.build(self.control_period_s)
        fes_layer = fes_layer_for(scenario, fsc.groups, self.control_period_s)
        plant = self._build_plant(scenario, exercise, fsc.groups, fes_layer, initial_pose, angle_deg)
        environment = build.environment(scenario.environment, scenario.seed, build.crank_motor(scenario))
        self._period = ControlPeriod(
            plant, exercise, environment, fsc,
            lambda truth, fsc: exercise.actuator_controls(truth, fsc, environment, scenario),
            self.control_period_s, fes_layer)
        self._fsc = fsc
        fsc.reset(self._period.observation)
        self._reference = build.reference(scenario.reference)
        self._k = 0
        self._previous_action = np.zeros(len(self.action_names))
        self._done = False
        self._last_observation = self._observe()
        if not self._reward_sampled and self.gym_spec.reward != BUILTIN_REWARD:  # a user's: first call on a sample
            observation = self._period.truth  # a Transition holds the true observations
            idle = {group: 0.0 for group in self.groups}
            checked_reward(self._reward, self.gym_spec, Transition(
                self.exercise, 0.0, self.control_period_s, observation, observation, self._reference(0.0), idle,
                idle, self.n_steps, None), sample=True)
            self._reward_sampled = True
        return self._last_observation, {"time_s": 0.0}

    def _build_plant(self, scenario: Scenario, exercise, groups, fes_layer, initial_pose, angle_deg):
        """The episode's plant on the scenario's engine (fessim.envs.vector puts it in a batch instead)."""
        model, _ = prepare_model(scenario, exercise, groups, fes_layer, energetics=False)
        return build_plant(scenario, exercise, model, groups, fes_layer, initial_pose, initial_phase_deg=angle_deg)

    def _observe(self) -> np.ndarray:
        t_s = self._k * self.control_period_s
        return observation_vector(self.exercise, self._period.observation, self._reference(t_s), t_s,
                                  self._previous_action, self._states())

    def _states(self) -> list[float]:
        if not self.state_names:
            return []
        if self._period.environment.fatigue:
            return [self._period.environment.fatigue.factors.get(g, 0.0) for g in self.groups]
        return [self._period.fes_layer.models[g].force_capacity for g in self.groups]

    def step(self, action):
        pending = self._send(action)
        failure = None
        try:
            self._period.advance(self._k)
        except PlantFailure as error:
            failure = str(error)
        return self._finish(pending, failure)

    def _send(self, action) -> tuple:
        """The first half of a step: the action checked and through the FSC, sent to the plant side
        (fatigue, actuators, stimulator); returns what _finish needs once the plant has advanced."""
        if self._period is None or self._done:
            raise RuntimeError("call reset() first: the episode has not started or has ended")
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.isfinite(action).all():
            raise ValueError(f"action {action.tolist()} is not finite")
        # np.clip's values, without its overhead
        action = np.minimum(np.maximum(action, self.action_space.low), self.action_space.high)
        period, k = self._period, self._k
        t_s = k * self.control_period_s
        if self.gym_spec.action == "through_fsc":
            stimulation = self._fsc.step(period.observation, float(action[0]))
        else:
            self._fsc.step(period.observation, 0.0)  # keeps the FSC's state (rowing: the arm pull)
            stimulation = {group: float(level) for group, level in zip(self.groups, action)}
        before = period.truth
        applied, _ = period.send(t_s, stimulation)
        return action, t_s, stimulation, applied, before

    def _finish(self, pending: tuple, failure: str | None):
        """The second half of a step, after the plant advanced (and sensed) or failed: the reward,
        the next observation and the step's flags and info."""
        action, t_s, stimulation, applied, before = pending
        period = self._period
        self._k += 1
        self._previous_action = action
        reference_rad_s = self._reference(self._k * self.control_period_s)
        reward = checked_reward(self._reward, self.gym_spec, Transition(
            self.exercise, t_s, self.control_period_s, before, None if failure else period.truth,
            reference_rad_s, stimulation, applied, self.n_steps - self._k, failure))
        terminated = failure is not None
        truncated = not terminated and self._k >= self.n_steps
        self._done = terminated or truncated
        info = {"time_s": self._k * self.control_period_s, "stimulation": dict(stimulation)}
        if failure:
            info["failure"] = failure
        else:
            self._last_observation = self._observe()
        return self._last_observation, reward, terminated, truncated, info

    def close(self) -> None:
        self._period = None
        super().close()


def _check_initial_pose(exercise: str, where: str) -> None:
    """ScenarioError when the exercise cannot start at another angle (it has no initial_pose)."""
    if exercise_for(exercise).initial_pose is None:
        raise ScenarioError(f"{where}: the {exercise_for(exercise).name} exercise has no initial_pose to "
                            "start its phase angle elsewhere")


def _failing_as_the_plant(pose):
    """The exercise's pose(model, state), its RuntimeError a PlantFailure (the episode's reset fails)."""
    def initial_pose(model, state) -> None:
        try:
            pose(model, state)
        except RuntimeError as error:
            raise PlantFailure(str(error)) from error
    return initial_pose


class FESCyclingEnv(FESEnv):
    """FES cycling on the tricycle (scenario exercise 'cycling'), FESCycling-v0."""

    exercise = "cycling"


class FESRowingEnv(FESEnv):
    """FES rowing on the ergometer (scenario exercise 'rowing'), FESRowing-v0."""

    exercise = "rowing"
