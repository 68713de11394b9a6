"""The learned presets: policies trained by `fessim learn` on the reduced plant, shipped as files.

Each is a policy file (fessim.envs.mlp_policy, numpy only) and the scenario it was trained on, in
fessim/controllers/data/learned/, with the command that trains it. Its law, LearnedPolicy, runs
the policy as `fessim.envs.policy:PolicyController` does for a user (that class is named, as a
user's controller is, and loaded when the preset is built: the controllers layer imports nothing
above it), through the windows it was trained through. The file's SHA-256 is a parameter, so the
scenario hash changes when a policy is retrained, and a file that does not match is refused.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from fessim.core.user_code import load_user_object

POLICY_CONTROLLER = "fessim.envs.policy:PolicyController"


def learned_file(name: str) -> Path:
    """A file of fessim/controllers/data/learned."""
    return Path(str(resources.files("fessim.controllers.data.learned").joinpath(name)))


@dataclass(frozen=True)
class Training:
    """How a learned preset was trained: `fessim learn SCENARIO --algorithm A --steps N --envs E --seed S`."""

    scenario: str
    algorithm: str
    steps: int
    envs: int
    seed: int

    @property
    def command(self) -> str:
        return (f"fessim learn src/fessim/controllers/data/learned/{self.scenario} --algorithm {self.algorithm} "
                f"--steps {self.steps} --envs {self.envs} --seed {self.seed}")


class LearnedPolicy:
    """A shipped policy file as a low-level law (the module docstring).

    policy: the file's name in fessim/controllers/data/learned (or a path); sha256: its SHA-256
    (refused when the file differs); gain: scales the action (PolicyController's).
    """

    TUNABLE = {"gain": (0.0, 2.0)}

    def __init__(self, policy: str = "", sha256: str = "", gain: float = 1.0):
        path = Path(policy) if Path(policy).is_absolute() else learned_file(policy)
        if not path.is_file():
            raise ValueError(f"parameter policy: no learned policy file {policy!r}")
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if sha256 and digest != sha256:
            raise ValueError(f"parameter sha256: {path.name} has SHA-256 {digest[:12]}..., the preset "
                             f"names {sha256[:12]}...")
        self._policy = load_user_object(POLICY_CONTROLLER)(policy=str(path), gain=gain)

    def reset(self, observation) -> None:
        self._policy.reset(observation)

    def step(self, t_s: float, observation, reference_rad_s: float) -> float:
        return self._policy.step(t_s, observation, reference_rad_s)


def file_sha256(name: str) -> str:
    """SHA-256 of a shipped learned policy file ('' when it is not there)."""
    path = learned_file(name)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""


@dataclass(frozen=True)
class LearnedPreset:
    """A learned preset: its policy file (in fessim/controllers/data/learned) with its SHA-256, what
    it was trained under (drive) and how (training)."""

    policy: str
    sha256: str
    drive: str
    training: Training

    @property
    def training_file(self) -> Path:
        return learned_file(self.training.scenario)

    def description(self) -> str:
        return (f"{self.training.algorithm.upper()} policy, one u through QHG-PI's windows, trained on the reduced "
                f"plant under {self.drive}: {self.training.steps} steps, {self.training.envs} environments, "
                f"seed {self.training.seed}, scenario {self.training.scenario} ({self.training.command})")
