"""Every group's Ding model of a stimulation layer, advanced through a control period in one compiled call."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from fessim.stimulation.ding import DingModel, compiled_kernel
from fessim.stimulation.ding_layout import A, A_REST, F, REFERENCE
from fessim.stimulation.stimulator import Pulse


class DingBank:
    """The models' states as the rows of one array (each model keeps a view of its row, so its properties
    and the trace read the bank's states) and their parameters, normalising force included, read once when
    the bank is made."""

    def __init__(self, models: Mapping[str, DingModel]):
        self.models = dict(models)
        self.states = np.stack([model.state for model in self.models.values()])
        for row, model in zip(self.states, self.models.values()):
            model.state = row
        self.parameters = np.stack([model.kernel_parameters(model.reference_force_n)
                                    for model in self.models.values()])
        self._reference_force_n = self.parameters[:, REFERENCE].copy()
        self._a_rest = self.parameters[:, A_REST].copy()

    def advance(self, update_times_s: Sequence[float], pulses: Mapping[str, list[Pulse]]) -> np.ndarray:
        """Fire each group's pulses and integrate through update_times_s (s, from the models' time on);
        each group's drive, F over its reference force clipped to [0, 1], at each instant (groups, times)."""
        times_s, calcium_gains, force_gains, first_pulse = [], [], [], [0]
        for group, model in self.models.items():
            sent = None
            for time_s, pulse_width_us, current_ma in pulses[group]:
                if sent != (pulse_width_us, current_ma):  # a period's pulses share the latched parameters
                    sent, gains = (pulse_width_us, current_ma), model.pulse_gains(pulse_width_us, current_ma)
                times_s.append(time_s)
                calcium_gains.append(gains[0])
                force_gains.append(gains[1])
            first_pulse.append(len(times_s))
        levels = np.empty((len(self.models), len(update_times_s)))
        compiled_kernel().advance(self.states, self.parameters, np.array(times_s, dtype=float),
                          np.array(calcium_gains, dtype=float), np.array(force_gains, dtype=float),
                          np.array(first_pulse), np.array(update_times_s, dtype=float), levels)
        return levels

    def forces_and_capacities(self) -> tuple[list[float], list[float]]:
        """Each group's F over its reference force (unclipped), and its A over A at rest."""
        return (self.states[:, F] / self._reference_force_n).tolist(), (self.states[:, A] / self._a_rest).tolist()
