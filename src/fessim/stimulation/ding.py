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
advance by classic RK4 in equal steps of at most max_step_s between pulses, compiled by numba.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from fessim.stimulation.device import Channel, StimulationError
from fessim.stimulation.model import ResponseModel, steady_force_n, with_overrides
from fessim.stimulation.stimulator import Pulse

# Advanced in 5 ms spans, as in the loop, 1 ms RK4 steps keep the force within 1.5e-5 of its peak of a tight
# solve_ivp at 20-50 Hz (ding2007, the fastest, worst); 2.5 ms steps leave 3e-4.
MAX_STEP_S = 1e-3
# Below these the muscle is at rest: CN, S and F are set to zero and only the fatigue states recover.
_REST_CN = 1e-10
_REST_F_N = 1e-6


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
        super().__init__(channel)
        self.parameters = with_overrides(self.PARAMETERS, overrides, self.name)
        self.fatigue = fatigue
        self.max_step_s = max_step_s
        self._reference: tuple[DingParameters, float] | None = None
        self.reset()

    def reset(self) -> None:
        p = self.parameters
        self.t_s = 0.0
        self.cn = self.calcium_sum = self.f_n = 0.0
        self.a_n_per_s, self.tau1_s, self.km = p.a_rest_n_per_s, p.tau1_rest_s, p.km_rest
        self.force_gain = 0.0
        self.last_pulse_s: float | None = None

    def pulse_gains(self, pulse_width_us: float, current_ma: float) -> tuple[float, float]:
        """(calcium gain lambda, force gain g) of a pulse."""
        return 1.0, 1.0

    def advance(self, t_end_s: float, pulses: Sequence[Pulse], command: float = 0.0) -> None:
        for time_s, pulse_width_us, current_ma in pulses:
            self._integrate(time_s)
            self._pulse(time_s, pulse_width_us, current_ma)
        self._integrate(t_end_s)

    def _pulse(self, time_s: float, pulse_width_us: float, current_ma: float) -> None:
        calcium_gain, self.force_gain = self.pulse_gains(pulse_width_us, current_ma)
        p = self.parameters
        if self.last_pulse_s is None:
            r = 1.0
        else:
            r = 1.0 + (self.km + p.r0_km_offset - 1.0) * math.exp(-(time_s - self.last_pulse_s) / p.tau_c_s)
        self.calcium_sum += calcium_gain * r
        self.last_pulse_s = time_s

    def _integrate(self, t_target_s: float) -> None:
        span_s = t_target_s - self.t_s
        if span_s <= 0.0:
            if span_s < -1e-12:
                raise ValueError(f"cannot advance back in time, from {self.t_s} s to {t_target_s} s")
            return
        p = self.parameters
        if self.calcium_sum < _REST_CN and self.cn < _REST_CN and abs(self.f_n) < _REST_F_N:
            self.cn = self.calcium_sum = self.f_n = 0.0
            if self.fatigue:
                decay = math.exp(-span_s / p.tau_fat_s)
                self.a_n_per_s = p.a_rest_n_per_s + (self.a_n_per_s - p.a_rest_n_per_s) * decay
                self.tau1_s = p.tau1_rest_s + (self.tau1_s - p.tau1_rest_s) * decay
                self.km = p.km_rest + (self.km - p.km_rest) * decay
            self.t_s = t_target_s
            return
        steps = max(1, math.ceil(span_s / self.max_step_s - 1e-9))
        h = span_s / steps
        if self.fatigue:
            self._rk4_fatigue(steps, h)
        else:
            self._rk4(steps, h)
        self.t_s = t_target_s

    def _rk4(self, steps: int, h: float) -> None:
        p = self.parameters
        self.cn, self.calcium_sum, self.f_n = _compiled(_rk4_force)(
            steps, h, p.tau_c_s, p.tau2_s, self.a_n_per_s * self.force_gain, self.tau1_s, self.km,
            self.cn, self.calcium_sum, self.f_n)

    def _rk4_fatigue(self, steps: int, h: float) -> None:
        p = self.parameters
        (self.cn, self.calcium_sum, self.f_n, self.a_n_per_s, self.tau1_s, self.km) = _compiled(_rk4_force_fatigue)(
            steps, h, p.tau_c_s, p.tau2_s, self.force_gain, p.a_rest_n_per_s, p.tau1_rest_s, p.km_rest,
            1.0 / p.tau_fat_s, p.alpha_a_per_s2, p.alpha_tau1_per_n, p.alpha_km_per_s_n,
            self.cn, self.calcium_sum, self.f_n, self.a_n_per_s, self.tau1_s, self.km)

    @property
    def reference_force_n(self) -> float:
        """The unfatigued steady force at the channel's saturation (see the class docstring)."""
        if self._reference is None or self._reference[0] is not self.parameters:  # read at every drive sample
            self._reference = (self.parameters, _reference_force_n(type(self), self.parameters, self.channel,
                                                                   self.max_step_s))
        return self._reference[1]

    @property
    def force_n(self) -> float:
        return self.f_n

    @property
    def normalised_force(self) -> float:
        return self.f_n / self.reference_force_n

    @property
    def force_capacity(self) -> float:
        return self.a_n_per_s / self.parameters.a_rest_n_per_s

    @property
    def states(self) -> dict[str, float]:
        return {"cn": self.cn, "f_n": self.f_n, "a_n_per_s": self.a_n_per_s, "tau1_s": self.tau1_s, "km": self.km}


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
def _compiled(kernel):
    """The kernel compiled by numba without fast-math (the same arithmetic, in the same order, about 30x
    faster: a 30-minute session takes millions of these steps); numba is imported at the first pulse, not
    by every command that reads a scenario."""
    import numba

    return numba.njit(cache=True)(kernel)


def _rk4_force(steps, h, tau_c, tau2, ag, tau1, km, cn, s, f):
    """CN, S and F after `steps` RK4 steps of h with the fatigue states held (ag = A g)."""
    e_half = math.exp(-0.5 * h / tau_c)
    e_full = e_half * e_half
    half_h, h_over_tau_c = 0.5 * h, h / tau_c
    for _ in range(steps):
        cn_mid = e_half * (cn + 0.5 * s * h_over_tau_c)
        cn_end = e_full * (cn + s * h_over_tau_c)
        x = cn / (km + cn)
        k1 = ag * x - f / (tau1 + tau2 * x)
        x = cn_mid / (km + cn_mid)
        g_mid, d_mid = ag * x, tau1 + tau2 * x
        k2 = g_mid - (f + half_h * k1) / d_mid
        k3 = g_mid - (f + half_h * k2) / d_mid
        x = cn_end / (km + cn_end)
        k4 = ag * x - (f + h * k3) / (tau1 + tau2 * x)
        f += h * (k1 + 2.0 * (k2 + k3) + k4) / 6.0
        cn, s = cn_end, s * e_full
    return cn, s, f


def _rk4_force_fatigue(steps, h, tau_c, tau2, g, a_rest, tau1_rest, km_rest, rate, alpha_a, alpha_tau1, alpha_km,
                       cn, s, f, a, tau1, km):
    """CN, S, F, A, tau1 and Km after `steps` RK4 steps of h (rate = 1 / tau_fat)."""
    e_half = math.exp(-0.5 * h / tau_c)
    e_full = e_half * e_half
    half_h, h_over_tau_c, h_6 = 0.5 * h, h / tau_c, h / 6.0
    for _ in range(steps):
        cn_mid = e_half * (cn + 0.5 * s * h_over_tau_c)
        cn_end = e_full * (cn + s * h_over_tau_c)
        x = cn / (km + cn)
        f1 = a * g * x - f / (tau1 + tau2 * x)
        a1 = alpha_a * f - (a - a_rest) * rate
        t1 = alpha_tau1 * f - (tau1 - tau1_rest) * rate
        m1 = alpha_km * f - (km - km_rest) * rate
        f2s, a2s, t2s, m2s = f + half_h * f1, a + half_h * a1, tau1 + half_h * t1, km + half_h * m1
        x = cn_mid / (m2s + cn_mid)
        f2 = a2s * g * x - f2s / (t2s + tau2 * x)
        a2 = alpha_a * f2s - (a2s - a_rest) * rate
        t2 = alpha_tau1 * f2s - (t2s - tau1_rest) * rate
        m2 = alpha_km * f2s - (m2s - km_rest) * rate
        f3s, a3s, t3s, m3s = f + half_h * f2, a + half_h * a2, tau1 + half_h * t2, km + half_h * m2
        x = cn_mid / (m3s + cn_mid)
        f3 = a3s * g * x - f3s / (t3s + tau2 * x)
        a3 = alpha_a * f3s - (a3s - a_rest) * rate
        t3 = alpha_tau1 * f3s - (t3s - tau1_rest) * rate
        m3 = alpha_km * f3s - (m3s - km_rest) * rate
        f4s, a4s, t4s, m4s = f + h * f3, a + h * a3, tau1 + h * t3, km + h * m3
        x = cn_end / (m4s + cn_end)
        f4 = a4s * g * x - f4s / (t4s + tau2 * x)
        a4 = alpha_a * f4s - (a4s - a_rest) * rate
        t4 = alpha_tau1 * f4s - (t4s - tau1_rest) * rate
        m4 = alpha_km * f4s - (m4s - km_rest) * rate
        f += h_6 * (f1 + 2.0 * (f2 + f3) + f4)
        a += h_6 * (a1 + 2.0 * (a2 + a3) + a4)
        tau1 += h_6 * (t1 + 2.0 * (t2 + t3) + t4)
        km += h_6 * (m1 + 2.0 * (m2 + m3) + m4)
        cn, s = cn_end, s * e_full
    return cn, s, f, a, tau1, km
