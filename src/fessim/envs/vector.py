"""FESCycling-v0 as a native gymnasium VectorEnv: N environments on the reduced engine, their plants
stepped together in one compiled call (fessim.sim.reduced.ReducedBatch) each control period.

    from fessim.envs.vector import FESCyclingVectorEnv
    envs = FESCyclingVectorEnv(8, scenario="my.toml", action="through_fsc")
    observations, infos = envs.reset(seed=0)        # environment i is seeded seed + i
    observations, rewards, terminated, truncated, infos = envs.step(actions)

Each of the N environments is an FESCyclingEnv (fessim.envs.env) in all but its plant: its
observation, FSC, stimulation layer, fatigue, noise, reward and randomised draws are the single
environment's, so environment i gives exactly what FESCyclingEnv(scenario).reset(seed=seed + i)
and the same actions give (tests/test_vector_env.py checks it step by step). Its plant is a row of
a ReducedBatch shared by every environment on the same reduced model (subject, equipment, bushing);
rows at the same episode step go through one `advance` call, so N lock-stepped environments of one
body are one call. The scenario's engine is set to "reduced".

Reductions are kept by what the model depends on, so a reset builds no OpenSim model after the
first of each body (`[gym] randomize_step` keeps the bodies few when their size is randomised).
Autoreset: gymnasium's next-step mode (the step after an episode ends resets that environment and
returns its first observation, reward 0), or "same_step" (the new episode's first observation at
once, the last one in infos["final_obs"]), which fessim.envs.sb3 uses.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from fessim.config.scenario import Scenario, ScenarioError, load_scenario
from fessim.controllers.contract import Observation
from fessim.envs.env import FESCyclingEnv
from fessim.exercises.cycling import CRANK_COORDINATE, LOAD_ACTUATOR, crank_angle_rad
from fessim.sim.plant import PlantFailure
from fessim.sim.reduced import millard
from fessim.sim.reduced.batch import ReducedBatch
from fessim.sim.reduced.dynamics import CRANK_Q, CRANK_U, inputs_at
from fessim.sim.reduced.group_drive import GroupDrive
from fessim.sim.reduced.reduction import DEFAULT_CACHE_DIR, reduce_model
from fessim.sim.stepping import prepare_model


def model_key(scenario: Scenario, bypassed: bool) -> str:
    """What the cycling model (and so its reduction) is built from: the exercise's build_model fields."""
    data = scenario.to_dict()
    return json.dumps({"exercise": data["exercise"], "subject": data.get("subject"),
                       "equipment": data.get("equipment"), "exercise_options": data.get("exercise_options"),
                       "bushing": data["environment"]["load"].get("bushing_damping_n_m_s_rad"),
                       "tendons": [data["simulation"].get("rigid_tendons"),
                                   data["simulation"].get("rigid_tendon_muscles")],
                       "bypassed": bypassed}, sort_keys=True, default=str)


class SharedBatch:
    """One ReducedBatch of `rows` plants of a reduction; each environment on it owns a row."""

    def __init__(self, reduction, rows: int):
        self.reduction = reduction
        self.batch = ReducedBatch(reduction, rows)
        self.muscles = len(reduction.muscle_names)

    def advance(self, plants: list["BatchRowPlant"], t_end_s: float) -> list[bool]:
        """Integrate these rows (all at one time) to t_end_s in one call; whether each is still alive."""
        batch = self.batch
        rows = [plant.row for plant in plants]
        knots = max(plant.times_s.size for plant in plants)
        times_s = np.zeros((batch.plants, knots))
        levels = np.zeros((batch.plants, self.muscles, knots))
        for plant in plants:
            times, profile = plant.times_s, plant.profile
            if times.size < knots:  # another row has more knots: this one's last level held beyond its end
                pad = knots - times.size
                times = np.concatenate([times, times[-1] + 1.0 + np.arange(pad)])
                profile = np.concatenate([profile, np.repeat(profile[:, -1:], pad, axis=1)], axis=1)
            times_s[plant.row], levels[plant.row] = times, profile
            batch.actuator_n_m[plant.row] = plant.actuator_n_m
        batch.alive[:] = False
        batch.alive[rows] = True
        batch.follow(times_s, levels)
        batch.time_s = plants[0].time_s
        batch.advance(t_end_s)
        alive = [bool(batch.alive[row]) for row in rows]
        for plant in plants:
            plant.time_s = t_end_s
        return alive


class BatchRowPlant:
    """The reduced plant's interface (fessim.sim.reduced.ReducedPlant, behind fessim.sim.plant) over
    one row of a SharedBatch; `advance` steps this row alone, FESCyclingVectorEnv all rows at once."""

    constraint_gap_m = 0.0

    def __init__(self, shared: SharedBatch, row: int, group_muscles, initial_crank_angle_rad: float | None):
        reduction = shared.reduction
        names = reduction.muscle_names
        self.shared, self.row, self.reduction = shared, row, reduction
        self._drive = GroupDrive(names, group_muscles)
        shared.batch.reset([row], initial_crank_angle_rad)
        self.time_s = reduction.initial_time_s
        self.times_s = np.zeros(1)
        self.profile = self._drive.levels[:, None].copy()
        self._controls = {name: 0.0 for name in reduction.actuators}
        self.actuator_n_m = 0.0
        self.state_labels = list(reduction.state_labels)

    def _set_controls(self, actuator_controls) -> None:
        self._controls.update(actuator_controls or {})
        self.actuator_n_m = sum(self.reduction.actuators[name] * control for name, control in self._controls.items())

    def apply(self, stimulation, actuator_controls=None) -> None:
        self.times_s = np.zeros(1)
        self.profile = self._drive.hold(stimulation)[:, None]
        self._set_controls(actuator_controls)

    def apply_profile(self, times_s, levels_by_group, actuator_controls=None) -> None:
        self.times_s, self.profile = self._drive.profile(times_s, levels_by_group)
        self._set_controls(actuator_controls)

    def advance(self, t_end_s: float) -> None:
        if not self.shared.advance([self], t_end_s)[0]:
            raise PlantFailure(f"reduced plant state became NaN or infinite before t={t_end_s:.3f} s")

    def observe(self) -> Observation:
        q, u = self.shared.batch.states[self.row, CRANK_Q], self.shared.batch.states[self.row, CRANK_U]
        return Observation(time_s=self.time_s, crank_angle_rad=crank_angle_rad(float(q)),
                           crank_velocity_rad_s=-float(u))

    def record(self, controls) -> dict[str, float]:
        bushing_n_m = self.reduction.damping_n_m_s_rad * float(self.shared.batch.states[self.row, CRANK_U])
        return {"load_torque_n_m": controls.get(LOAD_ACTUATOR, 0.0) + bushing_n_m}

    def activations(self) -> dict[str, float]:
        parameters = self.reduction.parameters
        muscles = parameters.shape[0]
        inputs = inputs_at(self.times_s[None, :], self.profile[None, :, :], self.time_s)[0]
        states = self.shared.batch.states[self.row, 2 + muscles:]
        raw = np.where(parameters[:, millard.BYPASS] > 0.5, inputs, states)
        values = np.clip(raw, parameters[:, millard.MIN_ACTIVATION], 1.0)
        return {self.reduction.muscle_names[m]: float(values[m]) for m in self._drive.driven}

    def energetics(self) -> dict[str, float]:
        return {}


class _RowEnv(FESCyclingEnv):
    """An FESCyclingEnv whose plant is a row of its vector's shared batch."""

    def __init__(self, vector: "FESCyclingVectorEnv", row: int, scenario, **gym_fields):
        self._vector, self._row = vector, row
        super().__init__(scenario, **gym_fields)

    def _build_plant(self, scenario, exercise, groups, fes_layer, initial_pose, angle_deg):
        shared = self._vector._shared_batch(scenario, exercise, groups, fes_layer)
        return BatchRowPlant(shared, self._row, {g: exercise.group_muscles(g) for g in groups},
                             None if angle_deg is None else math.radians(angle_deg))


class FESCyclingVectorEnv(VectorEnv):
    """N FESCycling-v0 environments on the reduced engine, stepped in one batched call (module docstring).

    num_envs: N; scenario and gym_fields: as FESCyclingEnv's; autoreset_mode: "next_step"
    (gymnasium's default) or "same_step".
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}
    exercise = FESCyclingEnv.exercise

    def __init__(self, num_envs: int, scenario: str | Path | dict | Scenario | None = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, **gym_fields: Any):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        names = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}
        self.autoreset_mode = names[autoreset_mode] if autoreset_mode in names else AutoresetMode(autoreset_mode)
        if self.autoreset_mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode: next_step or same_step")
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        data = _scenario_data(scenario)
        data.setdefault("simulation", {})["engine"] = "reduced"
        self._reductions: dict[str, SharedBatch] = {}
        self.num_envs = num_envs
        self.envs = [_RowEnv(self, i, data, **gym_fields) for i in range(num_envs)]
        first = self.envs[0]
        self.scenario, self.gym_spec = first.scenario, first.gym_spec
        self.observation_names, self.action_names = first.observation_names, first.action_names
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self.spec = None
        self._needs_reset = np.zeros(num_envs, dtype=bool)
        self._observations = np.zeros((num_envs, *self.single_observation_space.shape), dtype=np.float32)

    def _shared_batch(self, scenario: Scenario, exercise, groups, fes_layer) -> SharedBatch:
        key = model_key(scenario, fes_layer is not None)
        shared = self._reductions.get(key)
        if shared is None:
            model, _ = prepare_model(scenario, exercise, groups, fes_layer, energetics=False)
            reduction = reduce_model(model, CRANK_COORDINATE, exercise.actuators(scenario), DEFAULT_CACHE_DIR)
            names = reduction.muscle_names
            for group in groups:
                for muscle in exercise.group_muscles(group):
                    if bool(reduction.parameters[names.index(muscle), millard.BYPASS]) != (fes_layer is not None):
                        raise ScenarioError(f"{muscle}: the reduced model's activation bypass disagrees with "
                                            "the stimulation model")
            shared = self._reductions[key] = SharedBatch(reduction, self.num_envs)
        return shared

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Reset every environment: seed s seeds environment i with s + i (a list: one each)."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            if len(seed) != self.num_envs:
                raise ValueError(f"{len(seed)} seeds for {self.num_envs} environments")
            seeds = list(seed)
        for i, (env, env_seed) in enumerate(zip(self.envs, seeds)):
            self._observations[i], _ = env.reset(seed=env_seed, options=options)
        self._needs_reset[:] = False
        return self._observations.copy(), self._infos({})

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, *self.single_action_space.shape)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        failed: dict[int, str] = {}
        pending: dict[int, tuple] = {}
        for i, env in enumerate(self.envs):
            if self._needs_reset[i]:  # next-step autoreset
                self._observations[i], _ = env.reset()
                continue
            pending[i] = env._send(actions[i])
            env._period.drive(env._k)
        failures = self._advance(pending)
        finals, final_infos = {}, {}
        for i, step_pending in pending.items():
            env = self.envs[i]
            if failures[i] is None:
                env._period.sense()
            observation, rewards[i], terminated[i], truncated[i], info = env._finish(step_pending, failures[i])
            if "failure" in info:
                failed[i] = info["failure"]
            if (terminated[i] or truncated[i]) and self.autoreset_mode == AutoresetMode.SAME_STEP:
                finals[i], final_infos[i] = observation, info
                observation, _ = env.reset()
            self._observations[i] = observation
        infos = self._infos(failed)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._needs_reset = terminated | truncated
        elif finals:
            final_obs = np.empty(self.num_envs, dtype=object)
            final_info = np.empty(self.num_envs, dtype=object)
            mask = np.zeros(self.num_envs, dtype=bool)
            for i in finals:
                final_obs[i], final_info[i], mask[i] = finals[i], final_infos[i], True
            infos.update(final_obs=final_obs, _final_obs=mask, final_info=final_info, _final_info=mask.copy())
        return self._observations.copy(), rewards, terminated, truncated, infos

    def _infos(self, failed: dict[int, str]) -> dict:
        """Each environment's episode time (s), and where a plant failed, its reason (gymnasium's
        vector info: arrays with a `_name` mask)."""
        infos = {"time_s": np.array([env._k * env.control_period_s for env in self.envs]),
                 "_time_s": np.ones(self.num_envs, dtype=bool)}
        if failed:
            failure = np.full(self.num_envs, "", dtype=object)
            mask = np.zeros(self.num_envs, dtype=bool)
            for i, reason in failed.items():
                failure[i], mask[i] = reason, True
            infos.update(failure=failure, _failure=mask)
        return infos

    def _advance(self, pending: dict[int, tuple]) -> dict[int, str | None]:
        """Integrate every stepping environment's plant: one call per shared batch and episode step."""
        groups: dict[tuple, list[int]] = {}
        for i in pending:
            env = self.envs[i]
            groups.setdefault((id(env._period.plant.shared), env._k), []).append(i)
        failures: dict[int, str | None] = {}
        for (_, k), members in groups.items():
            plants = [self.envs[i]._period.plant for i in members]
            t_end_s = (k + 1) * self.envs[members[0]].control_period_s
            for i, alive in zip(members, plants[0].shared.advance(plants, t_end_s)):
                failures[i] = None if alive else f"reduced plant state became NaN or infinite before t={t_end_s:.3f} s"
        return failures

    def close_extras(self, **kwargs) -> None:
        for env in self.envs:
            env.close()


def _scenario_data(scenario) -> dict:
    if isinstance(scenario, Scenario):
        return scenario.to_dict()
    if isinstance(scenario, (str, Path)):
        return load_scenario(Path(scenario)).to_dict()
    data = dict(scenario or {})
    data.setdefault("exercise", FESCyclingEnv.exercise)
    data["simulation"] = dict(data.get("simulation") or {})
    return data
