"""The environments' observation vectors, built from what the loop's controllers see.

First what the exercise observes of its sensors (Exercise.env_observation: cycling's sin and cos
of the crank angle and the crank velocity, rad/s; rowing's sin and cos of the motion angle, seat
and handle position, m, and velocity, m/s), then the reference (rad/s), the time in the episode
(s), the previous action, and optionally each group's fatigue or force capacity. The policy adapter (fessim.envs.policy) builds the same
vectors inside `fessim run`, so a trained policy sees there what it saw in training.
"""

from __future__ import annotations

import numpy as np

from fessim.exercises import exercise_for


def observation_names(exercise: str, action_names, state_names=()) -> tuple[str, ...]:
    """Names of the vector's entries, in order, for the exercise of that (scenario) name."""
    return (*exercise_for(exercise).env_observation_names(), "reference_velocity_rad_s", "time_s",
            *(f"previous_{name}" for name in action_names), *state_names)


def observation_vector(exercise: str, observation, reference_rad_s: float, t_s: float,
                       previous_action, states=()) -> np.ndarray:
    """The vector (float32) of a sensor observation, the reference, the time and the previous action."""
    leading = exercise_for(exercise).env_observation(observation)
    return np.array([*leading, reference_rad_s, t_s, *previous_action, *states], dtype=np.float32)


# Generous physical limits of the unbounded entries (gymnasium expects finite Box bounds).
LIMITS = {"_rad_s": 100.0, "_m_s": 50.0, "_m": 5.0}


def observation_bounds(names, duration_s: float, action_low, action_high) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) per entry: sin and cos in [-1, 1], time in [0, duration + 1 s], the previous action
    in the action space, fatigue and force capacity in [0, 1], the rest within LIMITS by unit."""
    previous = iter(zip(action_low, action_high))
    bounds = []
    for name in names:
        if name.startswith(("sin_", "cos_")):
            bounds.append((-1.0, 1.0))
        elif name == "time_s":
            bounds.append((0.0, duration_s + 1.0))
        elif name.startswith("previous_"):
            bounds.append(next(previous))
        elif name.startswith(("fatigue_", "force_capacity_")):
            bounds.append((0.0, 1.0))
        else:
            limit = next(v for unit, v in LIMITS.items() if name.endswith(unit))
            bounds.append((-limit, limit))
    low, high = np.array(bounds, dtype=np.float64).T
    return low.astype(np.float32), high.astype(np.float32)
