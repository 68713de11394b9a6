"""FESCyclingVectorEnv as a stable-baselines3 VecEnv (the `rl` extra): SB3's algorithms train on the
batched reduced plant without subprocesses.

    from fessim.envs.sb3 import SB3VecEnv
    venv = SB3VecEnv(FESCyclingVectorEnv(8, scenario))
    PPO("MlpPolicy", venv).learn(100_000)

SB3's conventions: the episode that ended resets in the same step (`infos[i]["terminal_observation"]`
holds its last observation, `"TimeLimit.truncated"` whether it ran out of time), and each ended
episode's return and length are in `infos[i]["episode"]` as its Monitor wrapper writes them, so
`model.ep_info_buffer` and the logger's ep_rew_mean work. `seed(s)` then `reset()` seeds environment i
with s + i, as the gymnasium vector does.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv

from fessim.envs.vector import FESCyclingVectorEnv


class SB3VecEnv(VecEnv):
    """stable-baselines3's VecEnv over an FESCyclingVectorEnv (built here in same-step autoreset mode
    from num_envs, scenario and gym_fields, or given)."""

    def __init__(self, vector: FESCyclingVectorEnv | None = None, *, num_envs: int = 1, scenario=None,
                 **gym_fields: Any):
        if vector is None:
            vector = FESCyclingVectorEnv(num_envs, scenario, autoreset_mode=AutoresetMode.SAME_STEP, **gym_fields)
        if vector.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("SB3VecEnv needs a vector in same_step autoreset mode (SB3 resets in the step)")
        self.vector = vector
        super().__init__(vector.num_envs, vector.single_observation_space, vector.single_action_space)
        self._actions = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=int)
        self._started = time.time()

    def reset(self):
        seed = None if all(s is None for s in self._seeds) else [
            s if s is not None else int(np.random.randint(2**31)) for s in self._seeds]
        options = self._options[0] or None
        observations, _ = self.vector.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        observations, rewards, terminated, truncated, vector_infos = self.vector.step(self._actions)
        self._returns += rewards
        self._lengths += 1
        dones = terminated | truncated
        infos: list[dict] = [{"time_s": float(vector_infos["time_s"][i])} for i in range(self.num_envs)]
        failures = vector_infos.get("failure")
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = vector_infos["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]),
                                   "t": round(time.time() - self._started, 6)}
            final_info = vector_infos["final_info"][i]
            if "failure" in final_info:
                infos[i]["failure"] = final_info["failure"]
            self._returns[i], self._lengths[i] = 0.0, 0
        if failures is not None:
            for i in np.flatnonzero(vector_infos["_failure"]):
                infos[i].setdefault("failure", failures[i])
        return observations, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.vector.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.vector.envs[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for i in self._get_indices(indices):
            setattr(self.vector.envs[i], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.vector.envs[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        return [None for _ in range(self.num_envs)]
