"""The Ding force-fatigue model (Ding, Wexler & Binder-Macleod 2003), shared by ding2003, ding2007 and hmed2018.

    dCN/dt = (1/tau_c) sum_i lambda_i R_i exp(-(t - t_i)/tau_c) - CN/tau_c
    R_i = 1 + (R0 - 1) exp(-(t_i - t_{i-1})/tau_c),  R_1 = 1,  R0 = Km + 1.04
    dF/dt = A g x - F / (tau1 + tau2 x),  x = CN / (Km + CN)
    dA/dt = -(A - A_rest)/tau_fat + alpha_A F, and the same for tau1 and Km
(Ding et al. 2003 eqs 1, 2, 5, 9, 11). lambda_i (a pulse's calcium gain, Hmed et al. 2018) and g (the force
gain of the latest pulse, Ding et al. 2007's A(pw) / A) are 1 in the 2003 model. R0 follows the current,
fatigued Km.

Integration: the sum S = sum_i lambda_i R_i exp(-(t - t_i)/tau_c) and CN are linear between pulses and advance
exactly, S(t0 + s) = S0 e^(-s/tau_c), CN(t0 + s) = e^(-s/tau_c) (CN0 + S0 s/tau_c); F and the fatigue states
advance by classic RK4 in equal steps of at most max_step_s between pulses, compiled by numba
(fessim.stimulation.ding_kernel, which also advances a whole stimulation layer's muscles in one call).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from fessim.stimulation.device import Channel, StimulationError
from fessim.stimulation.ding_layout import A, CN, F, KM, STATE_FIELDS, T, TAU1
from fessim.stimulation.model import ResponseModel, steady_force_n, with_overrides
from fessim.stimulation.stimulator import Pulse

# Advanced in 5 ms spans, as in the loop, 1 ms RK4 steps keep the force within 1.5e-5 of its peak of a tight
# solve_ivp at 20-50 Hz (ding2007, the fastest, worst); 2.5 ms steps leave 3e-4.
MAX_STEP_S = 1e-3


@dataclass(frozen=True)
class DingParameters:
    """tau_c_s: calcium time constant; a_rest_n_per_s: A at rest; tau1_rest_s, tau2_s: force decline time
    constants; km_rest: cross-bridge sensitivity at rest; r0_km_offset: R0 = Km + r0_km_offset;
    alpha_a_per_s2, alpha_tau1_per_n, alpha_km_per_s_n: fatigue rates; tau_fat_s: fatigue time constant."""

    tau_c_s: float
    a_rest_n_per_s: float
    tau1_rest_s: float
    tau2_s: float
    km_rest: float
    r0_km_offset: float
    alpha_a_per_s2: float
    alpha_tau1_per_n: float
    alpha_km_per_s_n: float
    tau_fat_s: float


# Ding et al. 2003's fatigue rates (their Table 1, in SI units), which cocofest also uses with the 2007 and 2018
# force models; cocofest notes alpha_A's sign and power of ten as corrected by Doll et al. 2015.
DING2003_FATIGUE = dict(alpha_a_per_s2=-0.4, alpha_tau1_per_n=2.1e-5, alpha_km_per_s_n=1.9e-5, tau_fat_s=127.0)


FATIGUE_RATES = ("alpha_a_per_s2", "alpha_tau1_per_n", "alpha_km_per_s_n")


def fatigue_rate_overrides(parameters: DingParameters, factor: float) -> dict[str, float]:
    """The overrides that multiply a Ding model's three fatigue rates (alpha_A, alpha_tau1, alpha_Km) by factor."""
    return {name: factor * getattr(parameters, name) for name in FATIGUE_RATES}


class DingModel(ResponseModel):
    """The Ding force-fatigue states driven by pulses. Subclasses give PARAMETERS and pulse_gains.

    fatigue: False holds A, tau1 and Km at rest. max_step_s: the longest RK4 step.
    Overrides: any field of the subclass's parameters, e.g. tau_fat_s=60.0.
    normalised_force = F / the mean force over the last inter-pulse interval of a 2 s train at the channel's
    saturation without fatigue (computed once per channel and parameters). force_capacity = A / A_rest.
    """

    PARAMETERS: ClassVar[DingParameters]

    def __init__(self, channel: Channel, *, fatigue: bool = True, max_step_s: float = MAX_STEP_S, **overrides):
        self.parameters = with_overrides(self.PARAMETERS, overrides, self.name)
        self.fatigue = fatigue
        self.max_step_s = max_step_s
        self._reference: tuple[DingParameters, float] | None = None
        # ding_layout's STATE_FIELDS; a view of a DingBank's row once a bank holds the model
        self.state = np.empty(len(STATE_FIELDS))
        super().__init__(channel)
        self.reset()

    def reset(self) -> None:
        p = self.parameters
        self.state[:] = (0.0, 0.0, 0.0, 0.0, p.a_rest_n_per_s, p.tau1_rest_s, p.km_rest, 0.0, math.nan)

    @property
    def t_s(self) -> float:
        return float(self.state[T])

    @t_s.setter
    def t_s(self, value: float) -> None:
        self.state[T] = value

    def pulse_gains(self, pulse_width_us: float, current_ma: float) -> tuple[float, float]:
        """(calcium gain lambda, force gain g) of a pulse."""
        return 1.0, 1.0

    def kernel_parameters(self, reference_force_n: float = 1.0) -> np.ndarray:
        """This model's row of the kernel's parameters (ding_layout's PARAMETER_FIELDS)."""
        p = self.parameters
        return np.array([p.tau_c_s, p.a_rest_n_per_s, p.tau1_rest_s, p.tau2_s, p.km_rest, p.r0_km_offset,
                         p.alpha_a_per_s2, p.alpha_tau1_per_n, p.alpha_km_per_s_n, p.tau_fat_s,
                         float(self.fatigue), self.max_step_s, reference_force_n])

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float = 0.0) -> None:
        kernel = compiled_kernel()
        gains = np.array([self.pulse_gains(pulse_width_us, current_ma) for _, pulse_width_us, current_ma in pulses],
                         dtype=float).reshape(-1, 2)
        kernel.advance(self.state[None, :], self.kernel_parameters()[None, :],
                       np.array([time_s for time_s, _, _ in pulses], dtype=float), gains[:, 0].copy(),
                       gains[:, 1].copy(), np.array([0, len(pulses)]), np.array([t_end_s]), np.empty((1, 1)))

    @property
    def reference_force_n(self) -> float:
        """The unfatigued steady force at the channel's saturation (see the class docstring)."""
        if self._reference is None or self._reference[0] is not self.parameters:
            self._reference = (self.parameters, _reference_force_n(type(self), self.parameters, self.channel,
                                                                   self.max_step_s))
        return self._reference[1]

    @property
    def force_n(self) -> float:
        return float(self.state[F])

    @property
    def normalised_force(self) -> float:
        return self.force_n / self.reference_force_n

    @property
    def force_capacity(self) -> float:
        return float(self.state[A]) / self.parameters.a_rest_n_per_s

    @property
    def states(self) -> dict[str, float]:
        return {"cn": float(self.state[CN]), "f_n": self.force_n, "a_n_per_s": float(self.state[A]),
                "tau1_s": float(self.state[TAU1]), "km": float(self.state[KM])}


@functools.lru_cache(maxsize=None)
def _reference_force_n(cls: type[DingModel], parameters: DingParameters, channel: Channel,
                       max_step_s: float) -> float:
    model = cls(channel, fatigue=False, max_step_s=max_step_s, **dataclasses.asdict(parameters))
    force_n = steady_force_n(model)
    if force_n <= 0.0:
        raise StimulationError("saturation", f"{channel.saturation:g} ({channel.modulated}) gives no force "
                                             f"in {cls.name}")
    return force_n


@functools.cache
def compiled_kernel():
    """fessim.stimulation.ding_kernel, imported (and so numba) at the first pulse, not by every command that
    reads a scenario."""
    from fessim.stimulation import ding_kernel

    return ding_kernel
