"""hmed2018: the Ding force-fatigue model with the current scaling each pulse's calcium term.

Hmed, Bakir, Garnier, Sakly, Lepers & Binczak 2018, "An approach to a muscle force model with force-pulse
amplitude relationship of human quadriceps muscles", Comput Biol Med 101:218-228.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fessim.stimulation.ding import DingModel, DingParameters
from fessim.stimulation.ding2003 import DING2003


@dataclass(frozen=True)
class Hmed2018Parameters(DingParameters):
    """lambda(I) = ar (tanh(bs (I - is_ma)) + cr): ar, cr axis translations, bs_per_ma recruitment constant,
    is_ma saturation current."""

    ar: float
    bs_per_ma: float
    is_ma: float
    cr: float


# Hmed et al. 2018's force-pulse amplitude relationship (values as cocofest v1.1 transcribes them): ar 0.586,
# bs 0.026 /mA, Is 63.1 mA, cr 0.833; lambda is zero at 17.0 mA. The force and fatigue parameters are Ding et al.
# 2003's, as in cocofest.
HMED2018 = Hmed2018Parameters(**vars(DING2003), ar=0.586, bs_per_ma=0.026, is_ma=63.1, cr=0.833)


class Hmed2018(DingModel):
    """Hmed et al. 2018: pulse i adds lambda(I_i) R_i to the calcium sum; lambda < 0 (below 17 mA) counts as 0."""

    name = "hmed2018"
    PARAMETERS = HMED2018

    def pulse_gains(self, pulse_width_us: float, current_ma: float) -> tuple[float, float]:
        p = self.parameters
        return max(0.0, p.ar * (math.tanh(p.bs_per_ma * (current_ma - p.is_ma)) + p.cr)), 1.0
