"""The contract of a muscle response model, and the steady force that normalises it."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import ClassVar

from fessim.stimulation.device import Channel, StimulationError
from fessim.stimulation.stimulator import Pulse

# A saturating train this long reaches its periodic steady state in every model here (the slowest force time
# constant, Ding 2003's tau1 + tau2 = 0.11 s, leaves e^-18 of the transient).
REFERENCE_TRAIN_S = 2.0
# Sampling step of the mean over one inter-pulse interval (trapezoid rule, relative error below 1e-6).
MEAN_SAMPLE_STEP_S = 2e-5


class ResponseModel:
    """A muscle's response to a channel's pulses.

    advance(t_end_s, pulses, command) integrates the states from the model's time to t_end_s through the pulses
    (time_s, pulse_width_us, current_ma) that fire in that interval, in time order; command is the controller's
    latest u, which models driven by u (excitation, veltink-riener, three-compartment) read.
    normalised_force: force over the model's unfatigued steady force at the channel's saturation.
    force_capacity: the fraction of the rested force the muscle can still give (1 rested).
    force_n: the force in N, or None for a model without a force scale.
    states: name -> value, for the trace.
    """

    name: ClassVar[str]

    def __init__(self, channel: Channel):
        self.channel = channel
        self.t_s = 0.0

    def reset(self) -> None:
        """Back to rest at t = 0."""
        raise NotImplementedError

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float) -> None:
        raise NotImplementedError

    @property
    def normalised_force(self) -> float:
        raise NotImplementedError

    @property
    def force_capacity(self) -> float:
        raise NotImplementedError

    @property
    def force_n(self) -> float | None:
        return None

    @property
    def states(self) -> dict[str, float]:
        raise NotImplementedError


def with_overrides(defaults, overrides: dict, model_name: str):
    """The parameters dataclass defaults with some fields replaced; an unknown field is a StimulationError."""
    fields = [field.name for field in dataclasses.fields(defaults)]
    for name in overrides:
        if name not in fields:
            raise StimulationError(name, f"not a parameter of {model_name}; its parameters: {', '.join(fields)}")
    return dataclasses.replace(defaults, **overrides)


def saturating_train(channel: Channel, duration_s: float) -> list[Pulse]:
    """The pulses of a train at the channel's saturation (u = 1) from t = 0 for duration_s."""
    pulse_width_us, current_ma, frequency_hz = channel.parameters(1.0)
    return [(k / frequency_hz, pulse_width_us, current_ma) for k in range(int(duration_s * frequency_hz) + 1)
            if k / frequency_hz < duration_s]


def steady_force_n(model: ResponseModel) -> float:
    """Mean force over the last inter-pulse interval of a REFERENCE_TRAIN_S train at the channel's saturation.

    The model should be rested and fatigue-free; it is left at the end of that interval.
    """
    model.reset()
    train = saturating_train(model.channel, REFERENCE_TRAIN_S)
    last_s = train[-1][0]
    model.advance(last_s, train[:-1], 1.0)
    interval_s = 1.0 / model.channel.parameters(1.0)[2]
    steps = max(1, round(interval_s / MEAN_SAMPLE_STEP_S))
    total = 0.5 * model.force_n  # the force is continuous through a pulse
    pending = train[-1:]
    for i in range(1, steps + 1):
        model.advance(last_s + interval_s * i / steps, pending, 1.0)
        pending = ()
        total += model.force_n if i < steps else 0.5 * model.force_n
    return total / steps
