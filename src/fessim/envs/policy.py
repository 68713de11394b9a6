"""A trained policy as a fessim controller, for `fessim run`, `study` and `tune`:

    [controller]
    name = "fessim.envs.policy:PolicyController"
    [controller.parameters]
    policy = "runs/ppo/policy.npz"      # an MLPPolicy file (fessim.envs.mlp_policy)

It is a low-level law like any user's (fessim.controllers.contract): each step it builds the
observation vector the environment gave in training (fessim.envs.observations) from the
measured crank, the reference, the time and its own previous action, and returns the policy's
action. A 'through_fsc' policy's u goes through the scenario's FSC windows, which must be those it
was trained through (examples/train_ppo.py writes such a scenario); a 'per_channel' policy routes
its levels itself (its `fsc`), and its command in the trace is the largest level. OpenSim-free.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from fessim.controllers.factory import user_law_exercise
from fessim.envs.mlp_policy import MLPPolicy
from fessim.envs.observations import observation_names, observation_vector


class PolicyRouting:
    """The FSC of a per-channel policy: each group gets the level the policy chose this step."""

    def __init__(self, groups: tuple[str, ...]):
        self.groups = tuple(groups)
        self.levels = dict.fromkeys(self.groups, 0.0)
        self.state = "policy"

    def reset(self, observation) -> None:
        self.levels = dict.fromkeys(self.groups, 0.0)

    def step(self, observation, command: float) -> dict[str, float]:
        return dict(self.levels)


class PolicyController:
    """A trained policy as a low-level law (see the module docstring), of the exercise a user's law
    runs for (fessim's: cycling, under the crank-angle FSC).

    policy: path of the policy file (relative to the working directory);
    gain: scales the policy's action before it is clipped to the action bounds (1 = as trained).
    """

    TUNABLE = {"gain": (0.0, 2.0)}

    def __init__(self, policy: str = "", gain: float = 1.0):
        if not policy:
            raise ValueError("parameter policy: the path of a policy file is required")
        if gain < 0:
            raise ValueError(f"gain must be >= 0, got {gain}")
        self.network = MLPPolicy.load(Path(policy))
        self.gain = float(gain)
        network = self.network
        owner = user_law_exercise()
        if network.exercise != owner:
            raise ValueError(f"policy {policy}: a {network.exercise} policy; only {owner} policies run as "
                             f"controllers (user controllers drive the {owner} FSC)")
        expected = observation_names(network.exercise, network.action_names)
        if network.observation_names != expected:
            raise ValueError(f"policy {policy} observes {', '.join(network.observation_names)}; a controller "
                             f"can give {', '.join(expected)} (fatigue and force capacity are not observed)")
        self.previous_action = np.zeros(len(network.action_names))
        self.fsc = PolicyRouting(network.action_names) if network.action_mode == "per_channel" else None

    @classmethod
    def input_digest(cls, parameters) -> str:
        """SHA-256 of the policy file, so a retrained policy never reuses a stale result."""
        path = Path(str(parameters.get("policy", "")))
        return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""

    def reset(self, observation) -> None:
        self.previous_action = np.zeros(len(self.network.action_names))

    def step(self, t_s: float, observation, reference_rad_s: float) -> float:
        vector = observation_vector(self.network.exercise, observation, reference_rad_s, t_s, self.previous_action)
        action = np.clip(self.gain * self.network(vector), self.network.action_low, self.network.action_high)
        self.previous_action = action
        if self.fsc is None:
            return float(action[0])
        self.fsc.levels = {group: float(level) for group, level in zip(self.fsc.groups, action)}
        return float(action.max())
