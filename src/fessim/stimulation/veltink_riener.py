"""veltink-riener: current recruitment, first-order activation and Riener's fitness, driven by the command.

Veltink, Chizeck, Crago & El-Bialy 1992, "Nonlinear joint angle control for artificially stimulated muscle",
IEEE Trans Biomed Eng 39:368-380: recruitment u_r = (I - 20 mA)/40 mA clipped to [0, 1], a' = (u_r - a)/0.26 s.
Riener, Quintern & Schmidt 1996, "Biomechanical model of the human knee evaluated by neuromuscular
stimulation", J Biomech 29:1157-1167: the frequency factor a_f = (f/f0)^2 / (1 + (f/f0)^2) with f0 = 10 Hz
and the fitness fit' = (fit_min - fit) a lambda(f)/T_fat + (1 - fit)(1 - a lambda(f))/T_rec,
lambda(f) = 1 - beta + beta (f/100 Hz)^2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fessim.stimulation.device import Channel, StimulationError
from fessim.stimulation.model import ResponseModel, with_overrides
from fessim.stimulation.stimulator import Pulse

# Riener's fitness changes over tens of seconds; 10 ms RK4 steps are exact to ~1e-12 on it.
MAX_STEP_S = 0.01


@dataclass(frozen=True)
class VeltinkRienerParameters:
    """Veltink 1992: activation_time_constant_s 0.26 s, current_threshold_ma 20 mA, current_saturation_ma
    60 mA. Riener 1996: frequency_scale_hz f0 10 Hz, beta 0.6, fit_min 0.2; fatigue_time_constant_s 30 s and
    recovery_time_constant_s 50 s as cocofest v1.1 gives them (its Riener & Veltink 1998 model)."""

    activation_time_constant_s: float = 0.26
    current_threshold_ma: float = 20.0
    current_saturation_ma: float = 60.0
    frequency_scale_hz: float = 10.0
    beta: float = 0.6
    fit_min: float = 0.2
    fatigue_time_constant_s: float = 30.0
    recovery_time_constant_s: float = 50.0


class VeltinkRiener(ResponseModel):
    """normalised_force = a fit a_f(f) / (u_r a_f(f)) at the channel's saturation; force_capacity = fit.

    The command sets I and f through the channel (I = 0 when off; f keeps its last value). fatigue: False holds
    fit at 1.
    """

    name = "veltink-riener"

    def __init__(self, channel: Channel, *, fatigue: bool = True, **overrides):
        super().__init__(channel)
        self.parameters = with_overrides(VeltinkRienerParameters(), overrides, self.name)
        self.fatigue = fatigue
        _, current_ma, frequency_hz = channel.parameters(1.0)
        self.reference = self.recruitment(current_ma) * self.frequency_factor(frequency_hz)
        if self.reference <= 0.0:
            raise StimulationError("saturation", f"{current_ma:g} mA recruits nothing in veltink-riener "
                                                 f"(threshold {self.parameters.current_threshold_ma:g} mA)")
        self.reset()

    def reset(self) -> None:
        self.t_s = 0.0
        self.activation = 0.0
        self.fitness = 1.0
        self.frequency_hz = self.channel.parameters(1.0)[2]

    def recruitment(self, current_ma: float) -> float:
        """Veltink 1992's u_r for a current, clipped to [0, 1]."""
        p = self.parameters
        return min(max((current_ma - p.current_threshold_ma)
                       / (p.current_saturation_ma - p.current_threshold_ma), 0.0), 1.0)

    def frequency_factor(self, frequency_hz: float) -> float:
        """Riener 1996's a_f: the fraction of the fused force at a frequency."""
        ratio = (frequency_hz / self.parameters.frequency_scale_hz) ** 2
        return ratio / (1.0 + ratio)

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float) -> None:
        sent = self.channel.parameters(command)
        if sent is None:
            self.advance_input(t_end_s, 0.0, self.frequency_hz)
        else:
            self.advance_input(t_end_s, sent[1], sent[2])

    def advance_input(self, t_end_s: float, current_ma: float, frequency_hz: float) -> None:
        """Advance to t_end_s under a train of current_ma at frequency_hz (current 0: no stimulation)."""
        span_s = t_end_s - self.t_s
        if span_s <= 0.0:
            return
        target = self.recruitment(current_ma)
        self.frequency_hz = frequency_hz
        p = self.parameters
        a0 = self.activation
        rate = 1.0 / p.activation_time_constant_s
        self.activation = target + (a0 - target) * math.exp(-span_s * rate)
        if self.fatigue:
            self.fitness = self._fitness(span_s, a0, target, rate)
        self.t_s = t_end_s

    def _fitness(self, span_s: float, a0: float, target: float, rate: float) -> float:
        p = self.parameters
        load = 1.0 - p.beta + p.beta * (self.frequency_hz / 100.0) ** 2
        inv_fat, inv_rec, fit_min = 1.0 / p.fatigue_time_constant_s, 1.0 / p.recovery_time_constant_s, p.fit_min

        def slope(t_s: float, fit: float) -> float:
            drive = (target + (a0 - target) * math.exp(-t_s * rate)) * load
            return (fit_min - fit) * drive * inv_fat + (1.0 - fit) * (1.0 - drive) * inv_rec

        steps = max(1, math.ceil(span_s / MAX_STEP_S - 1e-9))
        h = span_s / steps
        fit = self.fitness
        for i in range(steps):
            t = i * h
            k1 = slope(t, fit)
            k2 = slope(t + 0.5 * h, fit + 0.5 * h * k1)
            k3 = slope(t + 0.5 * h, fit + 0.5 * h * k2)
            k4 = slope(t + h, fit + h * k3)
            fit += h * (k1 + 2.0 * (k2 + k3) + k4) / 6.0
        return fit

    @property
    def normalised_force(self) -> float:
        return self.activation * self.fitness * self.frequency_factor(self.frequency_hz) / self.reference

    @property
    def force_capacity(self) -> float:
        return self.fitness

    @property
    def states(self) -> dict[str, float]:
        return {"a": self.activation, "fit": self.fitness}
