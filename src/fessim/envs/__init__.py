"""Gymnasium environments of the closed loop: FESCycling-v0 and FESRowing-v0.

    import fessim.envs, gymnasium
    env = gymnasium.make("fessim/FESCycling-v0", scenario="my.toml", action="per_channel")

Importing this package registers both ids with gymnasium (when gymnasium is installed); the
`gymnasium.envs` entry point does the same for gymnasium's plugin loader, and
`gymnasium.make("fessim.envs:fessim/FESCycling-v0")` imports it on the way. An environment is
built from a scenario (file, dict or Scenario) and its `[gym]` table (fessim.config.gym_spec.GymSpec),
whose fields may also be given as keyword arguments.
"""

from __future__ import annotations

ENV_IDS = {"fessim/FESCycling-v0": "fessim.envs.env:FESCyclingEnv",
           "fessim/FESRowing-v0": "fessim.envs.env:FESRowingEnv"}


def register_envs() -> None:
    """Register FESCycling-v0 and FESRowing-v0 in gymnasium's registry (once)."""
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in ENV_IDS.items():
        if env_id not in registry:
            # no max_episode_steps: an episode is the scenario's duration and ends itself (truncated)
            register(id=env_id, entry_point=entry_point)


def __getattr__(name: str):
    if name in ("FESCyclingEnv", "FESRowingEnv", "FESEnv"):
        from fessim.envs import env

        return getattr(env, name)
    if name == "Transition":
        from fessim.envs.rewards import Transition

        return Transition
    raise AttributeError(f"module 'fessim.envs' has no attribute {name!r}")


try:
    import gymnasium  # noqa: F401  (an optional dependency: `pip install "fessim[gym]"`)
except ImportError:
    pass
else:
    register_envs()
