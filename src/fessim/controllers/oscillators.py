"""Coupled oscillators of section 5.2: the controller adapts the PI's target to the crank's rhythm.

Three oscillators on a circle: the model m (the crank, measured), the controller c1 (nonuniform)
and c2 (constant, at the desired frequency):

    theta_c2 <- theta_c2 + omega_ref * dt                                   (eq 5.8)
    dtheta_c1/dt = omega_ref + a_c1 * sin(theta_c2 - theta_m)               (eq 5.9)
    theta_c1 <- theta_c1 + dtheta_c1/dt * dt                                (eq 5.4)

and the PI tracks dtheta_c1/dt instead of omega_ref: e = dtheta_c1/dt - measured velocity (the
text's reading of eq 5.5; see README). When the crank lags c2 the target rises, when it leads the
target falls, until the crank locks to omega_ref.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fessim.controllers.contract import CONTROL_PERIOD_S, Observation
from fessim.controllers.pid import PIDController


def phase_rate(phi_rad: float, omega_1: float, omega_2: float, a_1: float, a_2: float) -> float:
    """d(phi)/dt of two coupled oscillators, phi = theta_1 - theta_2 (eq 5.11), rad/s."""
    return omega_1 - omega_2 - (a_1 + a_2) * math.sin(phi_rad)


def phase_fixed_points(omega_1: float, omega_2: float, a_1: float, a_2: float) -> tuple[float, float] | None:
    """(attractor, repulsor) phase differences in rad of eq 5.11, or None when the pair cannot lock.

    Locking needs |omega_1 - omega_2| <= a_1 + a_2 (eq 5.3).
    """
    coupling = a_1 + a_2
    if coupling <= 0 or abs(omega_1 - omega_2) > coupling:
        return None
    attractor = math.asin((omega_1 - omega_2) / coupling)  # where d(phi_rate)/d(phi) < 0
    return attractor, math.pi - attractor


@dataclass
class CoupledOscillators:
    """The c1 and c2 oscillators of eq 5.4, 5.8, 5.9, advanced one control period at a time."""

    a_c1: float
    theta_c1_rad: float = 0.0
    theta_c2_rad: float = 0.0
    omega_c1_rad_s: float = 0.0

    def reset(self, theta_m_rad: float) -> None:
        """Start both controller oscillators on the crank."""
        self.theta_c1_rad = self.theta_c2_rad = theta_m_rad
        self.omega_c1_rad_s = 0.0

    def step(self, theta_m_rad: float, omega_ref_rad_s: float, dt_s: float) -> float:
        """Advance by dt; return dtheta_c1/dt (rad/s), the PI's new target."""
        self.omega_c1_rad_s = omega_ref_rad_s + self.a_c1 * math.sin(self.theta_c2_rad - theta_m_rad)
        self.theta_c1_rad += self.omega_c1_rad_s * dt_s
        self.theta_c2_rad += omega_ref_rad_s * dt_s
        return self.omega_c1_rad_s


class TracksOscillator:
    """A law (self.law) whose target is the controller oscillator c1's frequency dtheta_c1/dt instead of
    the reference (eq 5.8-5.9): the +OSC controllers. A subclass builds self.law and self.oscillators."""

    law: object
    oscillators: CoupledOscillators
    control_period_s: float

    def reset(self, observation: Observation) -> None:
        self.law.reset(observation)
        self.oscillators.reset(observation.crank_angle_rad)

    def step(self, t_s: float, observation: Observation, reference_rad_s: float) -> float:
        # The crank angle is wrapped to [0, 2 pi); sin() makes the wrap harmless.
        target_rad_s = self.oscillators.step(observation.crank_angle_rad, reference_rad_s,
                                             self.control_period_s)
        return self.law.step(t_s, observation, target_rad_s)

    def signals(self) -> dict[str, float]:
        """Oscillator c1 for the trace: angle (wrapped) and frequency. c2 is the trace's ideal angle."""
        return {
            "oscillator_angle_rad": self.oscillators.theta_c1_rad % (2 * math.pi),
            "oscillator_velocity_rad_s": self.oscillators.omega_c1_rad_s,
        }


@dataclass
class OscillatorPIController(TracksOscillator):
    """PI (QHG-PI+OSC) whose target is the controller oscillator's frequency (section 5.3.4).

    kp, ki, u_min, u_max as PIDController; a_c1: coupling of c1 to the crank (rad/s).
    """

    TUNABLE = {"kp": (0.0, 10.0), "ki": (0.0, 10.0), "a_c1": (0.0, 5.0)}

    kp: float = 0.35
    ki: float = 0.31
    a_c1: float = 1.42
    u_min: float = -1.0
    u_max: float = 1.0
    control_period_s: float = CONTROL_PERIOD_S
    law: PIDController = field(init=False)
    oscillators: CoupledOscillators = field(init=False)

    def __post_init__(self) -> None:
        if self.a_c1 < 0:
            raise ValueError(f"a_c1 must be >= 0, got {self.a_c1}")
        self.law = PIDController(kp=self.kp, ki=self.ki, u_min=self.u_min, u_max=self.u_max,
                                 control_period_s=self.control_period_s)
        self.oscillators = CoupledOscillators(self.a_c1)
