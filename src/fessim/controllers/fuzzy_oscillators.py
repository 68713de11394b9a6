"""QHG-Fuzzy+OSC: the fuzzy controller tracking the coupled oscillators of section 5.2.

The thesis's future work (section 7): "a new study is necessary to evaluate if the addition of
coupled oscillators in the fuzzy logic controller would achieve better results". As QHG-PI+OSC
does for the PI, the fuzzy law's target is the controller oscillator's frequency dtheta_c1/dt
(eq 5.8-5.9) instead of omega_ref; with a_c1 = 0 the target is omega_ref and the law is QHG-Fuzzy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fessim.controllers.contract import CONTROL_PERIOD_S
from fessim.controllers.fuzzy import LAB_SIGMA, FuzzyController
from fessim.controllers.oscillators import CoupledOscillators, TracksOscillator


@dataclass
class OscillatorFuzzyController(TracksOscillator):
    """FuzzyController on e = dtheta_c1/dt - measured velocity (rad/s).

    g_e, g_de, rule_table, sigma, out_of_range as FuzzyController; a_c1: coupling of c1 to the
    crank (rad/s), 0 for plain QHG-Fuzzy.
    """

    TUNABLE = {**FuzzyController.TUNABLE, "a_c1": (0.0, 5.0)}

    g_e: float = 1.3
    g_de: float = 0.022
    a_c1: float = 1.42
    rule_table: str = "antisymmetric"
    sigma: float = LAB_SIGMA
    out_of_range: str = "saturate"
    control_period_s: float = CONTROL_PERIOD_S
    law: FuzzyController = field(init=False)
    oscillators: CoupledOscillators = field(init=False)

    def __post_init__(self) -> None:
        if not self.a_c1 >= 0:
            raise ValueError(f"a_c1 must be >= 0, got {self.a_c1}")
        self.law = FuzzyController(g_e=self.g_e, g_de=self.g_de, rule_table=self.rule_table, sigma=self.sigma,
                                   out_of_range=self.out_of_range, control_period_s=self.control_period_s)
        self.oscillators = CoupledOscillators(self.a_c1)
