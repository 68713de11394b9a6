"""The stimulator: channels that fire on their own clock with the parameters the controller last asked for."""

from __future__ import annotations

import math
from collections.abc import Mapping

from fessim.stimulation.device import Channel

Pulse = tuple[float, float, float]  # (time_s, pulse_width_us, current_ma)
OFF = (0.0, 0.0, 0.0)


class Stimulator:
    """Channels by group name ("RQ", "LH", "Q", ...).

    A channel at a fixed frequency f fires pulse k at exactly k / f s from t = 0, whatever the control clock. A
    frequency-modulated channel starts its train at the command that switches it on and fires each next pulse
    1 / f after the previous one, f being the latest frequency asked (at once if that instant has passed).
    Every pulse carries the latest latched parameters; a channel at u <= 0 does not fire.
    """

    def __init__(self, channels: Mapping[str, Channel]):
        self.channels = dict(channels)
        self._latched: dict[str, tuple[float, float, float] | None] = {}
        self._anchor: dict[str, tuple[float, int]] = {}  # frequency-modulated: (anchor_s, next k)
        self._commanded: dict[str, float] = {}  # the u each channel's latched parameters are for
        self.reset()

    def reset(self) -> None:
        """All channels off, clocks at t = 0."""
        self._latched = {group: None for group in self.channels}
        self._anchor = {}
        self._commanded = {}

    def command(self, t_s: float, u_by_group: Mapping[str, float]) -> None:
        """Latch each named channel's parameters for the controller's u at control instant t_s (a channel
        commanded the u it holds keeps its parameters as they are: latching them again changes nothing)."""
        commanded = self._commanded
        for group, u in u_by_group.items():
            if commanded.get(group) == u:
                continue
            channel = self.channels.get(group)
            if channel is None:
                raise ValueError(f"stimulation group {group!r} has no channel; channels: "
                                 f"{', '.join(self.channels)}")
            self.latch(t_s, group, channel.parameters(u))
            commanded[group] = u

    def latch(self, t_s: float, group: str, parameters: tuple[float, float, float] | None) -> None:
        """Latch a channel's (pulse_width_us, current_ma, frequency_hz) at t_s as they are, None for off
        (a recorded session replayed: fessim.sim.calibration)."""
        self._commanded.pop(group, None)
        if self.channels[group].modulated == "frequency":
            self._retime(group, t_s, self._latched[group], parameters)
        self._latched[group] = parameters

    def _retime(self, group: str, t_s: float, old, new) -> None:
        if new is None:
            self._anchor.pop(group, None)
        elif old is None:
            self._anchor[group] = (t_s, 0)
        elif new[2] != old[2]:
            anchor_s, next_k = self._anchor[group]
            if next_k == 0:
                return
            last_s = anchor_s + (next_k - 1) / old[2]
            self._anchor[group] = (last_s, 1) if last_s + 1.0 / new[2] >= t_s else (t_s, 0)

    def pulses(self, t_start_s: float, t_end_s: float) -> dict[str, list[Pulse]]:
        """Per channel, the pulses (time_s, pulse_width_us, current_ma) that fire in [t_start_s, t_end_s)."""
        fired = {}
        for group, latched in self._latched.items():
            if latched is None:
                fired[group] = []
                continue
            pulse_width_us, current_ma, frequency_hz = latched
            if group in self._anchor:
                anchor_s, k = self._anchor[group]
            else:
                anchor_s, k = 0.0, math.ceil(t_start_s * frequency_hz)
                while k > 0 and (k - 1) / frequency_hz >= t_start_s:
                    k -= 1
            while anchor_s + k / frequency_hz < t_start_s:
                k += 1
            train = []
            while (time_s := anchor_s + k / frequency_hz) < t_end_s:
                train.append((time_s, pulse_width_us, current_ma))
                k += 1
            if group in self._anchor:
                self._anchor[group] = (anchor_s, k)
            fired[group] = train
        return fired

    def sent(self, group: str) -> tuple[float, float, float]:
        """(pulse_width_us, current_ma, frequency_hz) latched on a channel, zeros when it is off."""
        return self._latched[group] or OFF
