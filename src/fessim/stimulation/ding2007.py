"""ding2007: the Ding force-fatigue model with the pulse width setting A.

Ding, Chou, Kesar, Lee, Johnston, Wexler & Binder-Macleod 2007, "Mathematical model that predicts the
force-intensity and force-frequency relationships after spinal cord injuries", Muscle Nerve 36:214-222.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fessim.stimulation.ding import DING2003_FATIGUE, DingModel, DingParameters


@dataclass(frozen=True)
class Ding2007Parameters(DingParameters):
    """pd0_us: the pulse width at which A(pw) is zero; pdt_us: A(pw)'s width scale."""

    pd0_us: float
    pdt_us: float


# Ding et al. 2007's parameters (values as cocofest v1.1 transcribes them): a_scale 4920 N/s (the rested A),
# pd0 131.405 µs, pdt 194.138 µs, tau_c 11 ms, tau2 1 ms, Km 0.137; tau1 60.601 ms, which cocofest credits to
# Ding et al. 2003; R0 = Km + 1.04 and the fatigue rates are Ding et al. 2003's.
DING2007 = Ding2007Parameters(tau_c_s=0.011, a_rest_n_per_s=4920.0, tau1_rest_s=0.060601, tau2_s=0.001,
                              km_rest=0.137, r0_km_offset=1.04, pd0_us=131.405, pdt_us=194.138,
                              **DING2003_FATIGUE)


class Ding2007(DingModel):
    """Ding et al. 2007: A(pw) = A (1 - exp(-(pw - pd0)/pdt)), zero below pd0, set by the latest pulse."""

    name = "ding2007"
    PARAMETERS = DING2007

    def pulse_gains(self, pulse_width_us: float, current_ma: float) -> tuple[float, float]:
        p = self.parameters
        return 1.0, max(0.0, 1.0 - math.exp(-(pulse_width_us - p.pd0_us) / p.pdt_us))
