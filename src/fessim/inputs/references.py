"""Reference inputs I of Figure 4.2: the desired crank velocity over time (rad/s)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StepReference:
    """Desired velocity jumping from `initial_rad_s` to `final_rad_s` at `change_time_s`."""

    initial_rad_s: float
    final_rad_s: float
    change_time_s: float

    def __call__(self, t_s: float) -> float:
        return self.initial_rad_s if t_s < self.change_time_s else self.final_rad_s


@dataclass(frozen=True)
class RampReference:
    """Desired velocity moving linearly between two values (eq 4.1).

    omega = (omega_2 - omega_1)(t - t_r1) / (t_r2 - t_r1) + omega_1 for t_r1 <= t <= t_r2.
    """

    initial_rad_s: float
    final_rad_s: float
    start_time_s: float
    end_time_s: float

    def __call__(self, t_s: float) -> float:
        if t_s <= self.start_time_s:
            return self.initial_rad_s
        if t_s >= self.end_time_s:
            return self.final_rad_s
        fraction = (t_s - self.start_time_s) / (self.end_time_s - self.start_time_s)
        return (self.final_rad_s - self.initial_rad_s) * fraction + self.initial_rad_s
