"""three-compartment: the 3CC-r fatigue model, driven by the controller's u as the target load.

Xia & Frey Law 2008, "A theoretical approach for modeling peripheral muscle fatigue and recovery", J Biomech
41:3046-3052; the rest recovery multiplier r of Looft, Herkert & Frey-Law 2018 (J Biomech 77:16-25). Fractions
of the motor units active MA, resting MR and fatigued MF (MA + MR + MF = 1):
    dMA/dt = C - F MA,  dMR/dt = -C + rR MF,  dMF/dt = F MA - rR MF
    C = LD min(TL - MA, MR) while MA < TL, else LR (TL - MA)
with rR = R while MA < TL and r R otherwise, as MyoSuite's CumulativeFatigue applies it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fessim.stimulation.device import Channel
from fessim.stimulation.model import ResponseModel, with_overrides
from fessim.stimulation.stimulator import Pulse

# The recruitment rate LD reaches 200 /s; 1 ms RK4 steps resolve it.
MAX_STEP_S = 1e-3


@dataclass(frozen=True)
class ThreeCompartmentParameters:
    """MyoSuite (myosuite/envs/myo/fatigue.py, CumulativeFatigue): fatigue_per_s F 0.00912 /s and recovery_per_s
    R 9.4e-5 /s (0.1 x 0.00094, Frey-Law et al. 2012's elbow values), rest_multiplier r 150 (10 x 15, Looft et
    al. 2018). Recruitment LD = (0.5 + 1.5 MA)/tau_act and release LR = (0.5 + 1.5 MA)/tau_deact as MyoSuite
    sets them from MuJoCo's muscle activation dynamics, with MuJoCo's default time constants 10 ms and 40 ms."""

    fatigue_per_s: float = 0.00912
    recovery_per_s: float = 9.4e-5
    rest_multiplier: float = 150.0
    activation_time_constant_s: float = 0.01
    deactivation_time_constant_s: float = 0.04


class ThreeCompartment(ResponseModel):
    """normalised_force = MA (at u = 1 the unfatigued MA settles at 1); force_capacity = MA + MR = 1 - MF,
    the fraction of motor units not fatigued. The target load is the command u clipped to [0, 1].
    fatigue: False sets F to 0 (no unit ever fatigues)."""

    name = "three-compartment"

    def __init__(self, channel: Channel, *, fatigue: bool = True, **overrides):
        super().__init__(channel)
        self.parameters = with_overrides(ThreeCompartmentParameters(), overrides, self.name)
        self.fatigue = fatigue
        self.reset()

    def reset(self) -> None:
        self.t_s = 0.0
        self.active = 0.0
        self.fatigued = 0.0

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float) -> None:
        span_s = t_end_s - self.t_s
        if span_s <= 0.0:
            return
        p = self.parameters
        target = min(max(command, 0.0), 1.0)
        fatigue = p.fatigue_per_s if self.fatigue else 0.0
        recovery, rest_recovery = p.recovery_per_s, p.rest_multiplier * p.recovery_per_s
        inv_act, inv_deact = 1.0 / p.activation_time_constant_s, 1.0 / p.deactivation_time_constant_s

        def slopes(active: float, fatigued: float) -> tuple[float, float]:
            gain = 0.5 + 1.5 * active
            if active < target:
                flow = gain * inv_act * min(target - active, 1.0 - active - fatigued)
                rr = recovery
            else:
                flow = gain * inv_deact * (target - active)
                rr = rest_recovery
            return flow - fatigue * active, fatigue * active - rr * fatigued

        steps = max(1, math.ceil(span_s / MAX_STEP_S - 1e-9))
        h = span_s / steps
        ma, mf = self.active, self.fatigued
        for _ in range(steps):
            a1, f1 = slopes(ma, mf)
            a2, f2 = slopes(ma + 0.5 * h * a1, mf + 0.5 * h * f1)
            a3, f3 = slopes(ma + 0.5 * h * a2, mf + 0.5 * h * f2)
            a4, f4 = slopes(ma + h * a3, mf + h * f3)
            ma += h * (a1 + 2.0 * (a2 + a3) + a4) / 6.0
            mf += h * (f1 + 2.0 * (f2 + f3) + f4) / 6.0
        self.active, self.fatigued = ma, mf
        self.t_s = t_end_s

    @property
    def normalised_force(self) -> float:
        return self.active

    @property
    def force_capacity(self) -> float:
        return 1.0 - self.fatigued

    @property
    def states(self) -> dict[str, float]:
        return {"ma": self.active, "mr": 1.0 - self.active - self.fatigued, "mf": self.fatigued}
