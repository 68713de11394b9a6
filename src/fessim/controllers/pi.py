"""The PI(D) low-level controller of section 5.3.1: command from the velocity error."""

from __future__ import annotations

from dataclasses import dataclass, field

from fessim.controllers.contract import Observation


@dataclass
class PIController:
    """Discrete PI on the velocity error e = reference - measured (rad/s).

    u = kp * e + ki * integral(e dt), clipped to [u_min, u_max]. The thesis disables the controller
    while its output is negative: with u_min = 0 a negative output stimulates nothing.
    Anti-windup by conditional integration: the integral stops growing while the output is
    saturated and the error pushes it further into saturation, so the controller leaves the
    limits as soon as the error changes sign.

    kp: proportional gain (1 per rad/s); ki: integral gain (1 per rad); u_min, u_max: output limits.
    """

    kp: float = 2.0
    ki: float = 1.0
    u_min: float = 0.0
    u_max: float = 1.0
    control_period_s: float = 0.02
    integral_rad: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        for name in ("kp", "ki"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.u_min < self.u_max:
            raise ValueError(f"u_min ({self.u_min}) must be below u_max ({self.u_max})")

    def reset(self, observation: Observation) -> None:
        self.integral_rad = 0.0

    def step(self, t_s: float, observation: Observation, reference_rad_s: float) -> float:
        error_rad_s = reference_rad_s - observation.crank_velocity_rad_s
        candidate_integral = self.integral_rad + error_rad_s * self.control_period_s
        unclipped = self.kp * error_rad_s + self.ki * candidate_integral
        saturated_high = unclipped > self.u_max and error_rad_s > 0
        saturated_low = unclipped < self.u_min and error_rad_s < 0
        if not (saturated_high or saturated_low):
            self.integral_rad = candidate_integral
        command = self.kp * error_rad_s + self.ki * self.integral_rad
        return min(max(command, self.u_min), self.u_max)
