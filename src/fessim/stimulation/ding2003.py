"""ding2003: the Ding force-fatigue model driven by pulse timing (frequency) alone.

Ding, Wexler & Binder-Macleod 2003, "Mathematical models for fatigue minimization during functional electrical
stimulation", J Electromyogr Kinesiol 13:575-588.
"""

from __future__ import annotations

from fessim.stimulation.ding import DING2003_FATIGUE, DingModel, DingParameters

# Ding et al. 2003's identified force parameters (values as cocofest v1.1 transcribes them): tau_c 20 ms,
# A_rest 3009 N/s, tau1 50.957 ms, Km 0.103, R0 = Km + 1.04. tau2 0.060 s is cocofest's "close value" from
# Doll, Kirsch & Sharma 2015 (IFAC-PapersOnLine 48:338); other sources give 0.1 s.
DING2003 = DingParameters(tau_c_s=0.020, a_rest_n_per_s=3009.0, tau1_rest_s=0.050957, tau2_s=0.060,
                          km_rest=0.103, r0_km_offset=1.04, **DING2003_FATIGUE)


class Ding2003(DingModel):
    """Ding et al. 2003: every pulse has the same effect, whatever its width or current."""

    name = "ding2003"
    PARAMETERS = DING2003
