"""The thesis's cost terms per sample, shared by tuning (fessim.analysis.fitness, summed over a
trace) and the environments' rewards (an Exercise's step_reward, one step at a time).

Each takes floats or numpy arrays alike and returns the same kind.
"""

from __future__ import annotations

import math

import numpy as np


def velocity_error_rad_s(reference_rad_s, velocity_rad_s):
    """|reference - velocity| (rad/s): section 5.3.1.2's tracking error."""
    return np.abs(reference_rad_s - velocity_rad_s)


def seat_speed_m_s(seat_velocity_m_s):
    """|seat velocity| (m/s): the first term of section 6.2's rowing speed."""
    return np.abs(seat_velocity_m_s)


def motion_speed_rad_s(angle_step_rad, step_s):
    """|d motion angle / dt| (rad/s) over a step: the second term of section 6.2's rowing speed."""
    return np.abs(angle_step_rad / step_s)


def angle_step_rad(before_rad: float, after_rad: float) -> float:
    """How far an angle turned over one step (rad), wrapped to [-pi, pi)."""
    return (after_rad - before_rad + math.pi) % (2 * math.pi) - math.pi


def stimulation_cost(weight: float, levels) -> float:
    """weight * the sum of one step's stimulation levels ({group: level})."""
    return weight * sum(levels.values())
