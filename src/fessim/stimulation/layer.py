"""The stimulation layer of the loop: each group's u in, each group's muscle drive out.

    u (FSC) -> Stimulator (pulses on its own clock) -> response model per group -> normalised force

The loop commands it at each control instant, then asks for the drive over the coming control
period: the layer advances in update periods and returns each group's normalised force at the start
and after each update. The FES models are isometric (their force does not depend on the plant's
state), so the whole period's force is known before OpenSim integrates it; the plant follows it
linearly between the samples, as the activation of the group's OpenSim muscles. Ding models (ding2003,
ding2007, hmed2018) advance all together, a period in one compiled call (fessim.stimulation.ding_bank).
"""

from __future__ import annotations

from collections.abc import Mapping

from fessim.stimulation.device import Channel
from fessim.stimulation.ding import DingModel, fatigue_rate_overrides
from fessim.stimulation.ding_bank import DingBank
from fessim.stimulation.registry import MODELS, make_model
from fessim.stimulation.stimulator import Stimulator

# The drive profile's sample spacing, chosen by measurement (bench/bench_stimulation_update.py, ding2007,
# 30 s of cycling): every spacing costs the same within noise (one integrate call per control period;
# 12-15 s wall); against 1 ms, 4 ms moves the crank velocity 0.016 % RMS in open loop and 0.04 % over
# the closed loop's first 5 s, 5 ms 0.24 % and 0.04 %, 10 ms 0.24 % and 0.87 %, 20 ms 0.56 % and 2.8 %.
DEFAULT_UPDATE_PERIOD_S = 0.004


class StimulationLayer:
    """The stimulator's channels and one response model per stimulated group.

    model_name: a name of fessim.stimulation.MODELS; channels: group -> Channel;
    control_period_s / update_period_s: how many drive updates a control period holds.
    ding_fatigue_rate_factor: multiplies a Ding model's three fatigue rates (a rider's muscles, e.g.
    paralysed ones); the other models keep their own fatigue.
    """

    def __init__(self, model_name: str, channels: Mapping[str, Channel], control_period_s: float,
                 update_period_s: float, ding_fatigue_rate_factor: float = 1.0):
        self.model_name = model_name
        self.stimulator = Stimulator(channels)
        model_class = MODELS[model_name]
        overrides = (fatigue_rate_overrides(model_class.PARAMETERS, ding_fatigue_rate_factor)
                     if ding_fatigue_rate_factor != 1.0 and issubclass(model_class, DingModel) else {})
        self.models = {group: make_model(model_name, channel, **overrides) for group, channel in channels.items()}
        for model in self.models.values():
            model.reset()
        self._bank = DingBank(self.models) if issubclass(model_class, DingModel) else None
        self.updates_per_control_period = round(control_period_s / update_period_s)
        self.t_s = 0.0
        self._command = {group: 0.0 for group in channels}
        self._signal_names = [f"{signal}_{group}" for group in self.models for signal in
                              ("pulse_width_us", "current_ma", "frequency_hz", "fes_force", "force_capacity")]

    def command(self, t_s: float, u_by_group: Mapping[str, float]) -> None:
        """The controller's u per group at control instant t_s: the stimulator latches its parameters."""
        self.stimulator.command(t_s, u_by_group)
        self._command.update(u_by_group)

    def drive(self) -> dict[str, float]:
        """Each group's muscle drive now: its normalised force, within [0, 1]."""
        return {group: min(max(model.normalised_force, 0.0), 1.0) for group, model in self.models.items()}

    def drive_profile(self, t_end_s: float) -> tuple[list[float], dict[str, list[float]]]:
        """Advance to t_end_s in update periods; the times (s) and each group's drive there, from now."""
        t_start_s = self.t_s
        times_s = [t_start_s] + [t_start_s + (t_end_s - t_start_s) * j / self.updates_per_control_period
                                 for j in range(1, self.updates_per_control_period + 1)]
        if self._bank:
            levels = self._bank.advance(times_s, self.stimulator.pulses(t_start_s, t_end_s))
            self.t_s = times_s[-1]  # where the models are, as advance() leaves it
            return times_s, dict(zip(self.models, levels))
        profile = {group: [level] for group, level in self.drive().items()}
        for t_s in times_s[1:]:
            self.advance(t_s)
            for group, level in self.drive().items():
                profile[group].append(level)
        return times_s, profile

    @property
    def drive_points(self) -> int:
        """Samples of the drive per control period: its start and each update."""
        return self.updates_per_control_period + 1

    def advance(self, t_end_s: float) -> None:
        """Fire the pulses due up to t_end_s and integrate every group's response through them."""
        pulses = self.stimulator.pulses(self.t_s, t_end_s)
        for group, model in self.models.items():
            model.advance(t_end_s, pulses[group], self._command[group])
        self.t_s = t_end_s

    def signals(self) -> dict[str, float]:
        """What each channel sends (pulse width in us, current in mA, frequency in Hz), each group's
        normalised force and force capacity (1 rested), for the trace."""
        if self._bank:
            forces, capacities = self._bank.forces_and_capacities()
        else:
            forces = [model.normalised_force for model in self.models.values()]
            capacities = [model.force_capacity for model in self.models.values()]
        values = []
        for group, force, capacity in zip(self.models, forces, capacities):
            values += (*self.stimulator.sent(group), force, capacity)
        return dict(zip(self._signal_names, values))
