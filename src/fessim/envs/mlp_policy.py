"""A trained policy as a small file fessim runs without its training library: an MLP in numpy.

The file (.npz) holds the layers' weights and biases, the hidden activation, the observation
normalisation if training used one, and what the policy was trained on: the exercise, the action
mode, the observation and action names and the action bounds. `examples/train_ppo.py` writes one
from a stable-baselines3 PPO policy (its deterministic action: the Gaussian's mean).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0)}


@dataclass
class MLPPolicy:
    """action = W_n act(... act(W_1 normalise(obs) + b_1) ...) + b_n, clipped to [action_low, action_high]
    (output 'linear', PPO's Gaussian mean), or that last layer's tanh scaled onto the bounds (output
    'tanh', SAC's squashed mean).

    weights[i]: (outputs, inputs) of layer i; observation_mean / observation_var / clip_observation:
    the running normalisation training applied (None: none).
    """

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    activation: str
    exercise: str
    action_mode: str
    observation_names: tuple[str, ...]
    action_names: tuple[str, ...]
    action_low: np.ndarray
    action_high: np.ndarray
    observation_mean: np.ndarray | None = None
    observation_var: np.ndarray | None = None
    clip_observation: float = 10.0
    info: dict = field(default_factory=dict)
    output: str = "linear"

    def __post_init__(self) -> None:
        if self.output not in ("linear", "tanh"):
            raise ValueError(f"output must be linear or tanh, got {self.output!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {', '.join(ACTIVATIONS)}, got {self.activation!r}")
        if len(self.weights) != len(self.biases) or not self.weights:
            raise ValueError("a policy needs as many bias vectors as weight matrices, at least one")
        inputs = len(self.observation_names)
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases)):
            if weight.ndim != 2 or weight.shape[1] != inputs or bias.shape != (weight.shape[0],):
                raise ValueError(f"layer {i} has weights {weight.shape} and bias {bias.shape}; "
                                 f"expected ({len(bias)}, {inputs}) and ({weight.shape[0]},)")
            inputs = weight.shape[0]
        if inputs != len(self.action_names):
            raise ValueError(f"the last layer gives {inputs} outputs for {len(self.action_names)} actions")

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        x = np.asarray(observation, dtype=np.float64)
        if self.observation_mean is not None:
            x = np.clip((x - self.observation_mean) / np.sqrt(self.observation_var + 1e-8),
                        -self.clip_observation, self.clip_observation)
        act = ACTIVATIONS[self.activation]
        for weight, bias in zip(self.weights[:-1], self.biases[:-1]):
            x = act(weight @ x + bias)
        y = self.weights[-1] @ x + self.biases[-1]
        if self.output == "tanh":
            y = self.action_low + (np.tanh(y) + 1.0) * 0.5 * (self.action_high - self.action_low)
        return np.clip(y, self.action_low, self.action_high)

    def save(self, path: Path | str) -> None:
        meta = {"activation": self.activation, "exercise": self.exercise, "action_mode": self.action_mode,
                "observation_names": list(self.observation_names), "action_names": list(self.action_names),
                "clip_observation": self.clip_observation, "layers": len(self.weights), "info": self.info,
                "output": self.output}
        arrays = {f"weight_{i}": w for i, w in enumerate(self.weights)}
        arrays.update({f"bias_{i}": b for i, b in enumerate(self.biases)})
        arrays.update(action_low=self.action_low, action_high=self.action_high)
        if self.observation_mean is not None:
            arrays.update(observation_mean=self.observation_mean, observation_var=self.observation_var)
        with open(path, "wb") as file:  # np.savez would append .npz to a name without it
            np.savez(file, meta=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path: Path | str) -> "MLPPolicy":
        """Read a policy file; ValueError with one line if it is missing or not one."""
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {name: data[name] for name in data.files}
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"cannot read policy file {path}: {error}") from None
        layers = range(meta["layers"])
        return cls([arrays[f"weight_{i}"] for i in layers], [arrays[f"bias_{i}"] for i in layers],
                   meta["activation"], meta["exercise"], meta["action_mode"],
                   tuple(meta["observation_names"]), tuple(meta["action_names"]),
                   arrays["action_low"], arrays["action_high"], arrays.get("observation_mean"),
                   arrays.get("observation_var"), meta["clip_observation"], meta.get("info", {}),
                   meta.get("output", "linear"))
