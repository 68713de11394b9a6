"""The PID low-level controller of section 5.3.1 / 5.3.4 (a PI when kd = 0)."""

from __future__ import annotations

from dataclasses import dataclass, field

from fessim.controllers.contract import CONTROL_PERIOD_S, Observation


@dataclass
class PIDController:
    """Discrete PID on the velocity error e = reference - measured (rad/s).

    u = kp * e + ki * sum(e * dt) + kd * (e - e_previous) / dt, clipped to [u_min, u_max]
    (eq 5.5-5.7 with a derivative term). The derivative is zero on the first step. With
    u_min = 0 a negative output stimulates nothing: the thesis's "disabled while negative";
    u_min = -1 lets an opposing-muscle FSC brake with the negative part.
    Anti-windup by conditional integration: the integral stops growing while the output is
    saturated and the error pushes it further, so the controller leaves the limits as soon as the
    error changes sign.

    kp: 1 per rad/s; ki: 1 per rad; kd: s per rad; u_min, u_max: output limits.
    """

    TUNABLE = {"kp": (0.0, 10.0), "ki": (0.0, 10.0), "kd": (0.0, 1.0)}

    kp: float = 2.0
    ki: float = 1.0
    kd: float = 0.0
    u_min: float = 0.0
    u_max: float = 1.0
    control_period_s: float = CONTROL_PERIOD_S
    integral_rad: float = field(default=0.0, init=False)
    previous_error_rad_s: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.u_min < self.u_max:
            raise ValueError(f"u_min ({self.u_min}) must be below u_max ({self.u_max})")

    def reset(self, observation: Observation) -> None:
        self.integral_rad = 0.0
        self.previous_error_rad_s = None

    def step(self, t_s: float, observation: Observation, reference_rad_s: float) -> float:
        error_rad_s = reference_rad_s - observation.crank_velocity_rad_s
        previous = error_rad_s if self.previous_error_rad_s is None else self.previous_error_rad_s
        derivative_rad_s2 = (error_rad_s - previous) / self.control_period_s
        self.previous_error_rad_s = error_rad_s
        proportional_and_derivative = self.kp * error_rad_s + self.kd * derivative_rad_s2
        candidate_integral = self.integral_rad + error_rad_s * self.control_period_s
        unclipped = proportional_and_derivative + self.ki * candidate_integral
        saturated_high = unclipped > self.u_max and error_rad_s > 0
        saturated_low = unclipped < self.u_min and error_rad_s < 0
        if not (saturated_high or saturated_low):
            self.integral_rad = candidate_integral
        command = proportional_and_derivative + self.ki * self.integral_rad
        return min(max(command, self.u_min), self.u_max)
