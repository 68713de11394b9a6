"""excitation: no FES model; the controller's u is the muscle's excitation, as before the stimulation layer."""

from __future__ import annotations

from collections.abc import Sequence

from fessim.stimulation.device import Channel, StimulationError
from fessim.stimulation.model import ResponseModel
from fessim.stimulation.stimulator import Pulse


class Excitation(ResponseModel):
    """normalised_force = the command u clipped to [0, 1] (OpenSim's activation dynamics then act on it);
    force_capacity = 1 (no fatigue here; the environment's own fatigue option still applies)."""

    name = "excitation"

    def __init__(self, channel: Channel, **overrides):
        if overrides:
            raise StimulationError(next(iter(overrides)), "not a parameter: excitation has none")
        super().__init__(channel)
        self.reset()

    def reset(self) -> None:
        self.t_s = 0.0
        self.u = 0.0

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float) -> None:
        self.t_s = t_end_s
        self.u = min(max(command, 0.0), 1.0)

    @property
    def normalised_force(self) -> float:
        return self.u

    @property
    def force_capacity(self) -> float:
        return 1.0

    @property
    def states(self) -> dict[str, float]:
        return {"u": self.u}
