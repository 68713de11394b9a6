"""The Ding force-fatigue model's compiled kernel: any number of muscles advanced through their pulses and a
series of update instants in one call (fessim.stimulation.ding gives the equations).

A muscle is one row of `states` and one of `parameters` (fessim.stimulation.ding_layout). Compiled by numba
without fast-math; imported at the first pulse, not by every command that reads a scenario.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fessim.stimulation.ding_layout import (A, A_REST, ALPHA_A, ALPHA_KM, ALPHA_TAU1, CN, F, FATIGUE, GAIN, KM,
                                           KM_REST, LAST, MAX_STEP, R0_OFFSET, REFERENCE, S, T, TAU1, TAU1_REST, TAU2,
                                           TAU_C, TAU_FAT)

# Below these the muscle is at rest: CN, S and F are set to zero and only the fatigue states recover.
REST_CN = 1e-10
REST_F_N = 1e-6


@numba.njit(cache=True)
def advance(states: np.ndarray, parameters: np.ndarray, pulse_times_s: np.ndarray, calcium_gains: np.ndarray,
            force_gains: np.ndarray, first_pulse: np.ndarray, update_times_s: np.ndarray,
            levels: np.ndarray) -> None:
    """Advance every muscle g through its pulses first_pulse[g] to first_pulse[g + 1] - 1 (times, calcium gain
    lambda and force gain g, in time order) and through update_times_s, in place. A pulse before an update
    instant fires before it is reached. levels[g, j]: F / reference_force_n at update j, clipped to [0, 1]."""
    for g in range(states.shape[0]):
        state, p = states[g], parameters[g]
        k = first_pulse[g]
        for j in range(update_times_s.size):
            while k < first_pulse[g + 1] and pulse_times_s[k] < update_times_s[j]:
                _pulse(state, p, pulse_times_s[k], calcium_gains[k], force_gains[k])
                k += 1
            _integrate(state, p, update_times_s[j])
            levels[g, j] = min(max(state[F] / p[REFERENCE], 0.0), 1.0)
        while k < first_pulse[g + 1]:  # pulses at or after the last instant: due once time gets there
            _pulse(state, p, pulse_times_s[k], calcium_gains[k], force_gains[k])
            k += 1


@numba.njit(cache=True)
def _pulse(state: np.ndarray, p: np.ndarray, time_s: float, calcium_gain: float, force_gain: float) -> None:
    """Integrate to time_s, where a pulse adds lambda R to the calcium sum, R from the interval since the
    previous pulse."""
    _integrate(state, p, time_s)
    state[GAIN] = force_gain
    if math.isnan(state[LAST]):
        r = 1.0
    else:
        r = 1.0 + (state[KM] + p[R0_OFFSET] - 1.0) * math.exp(-(time_s - state[LAST]) / p[TAU_C])
    state[S] += calcium_gain * r
    state[LAST] = time_s


@numba.njit(cache=True)
def _integrate(state: np.ndarray, p: np.ndarray, t_target_s: float) -> None:
    """From the state's time to t_target_s without a pulse: exactly at rest, else RK4 in equal steps."""
    span_s = t_target_s - state[T]
    if span_s <= 0.0:
        if span_s < -1e-12:
            raise ValueError("a Ding model cannot advance back in time")
        return
    fatigue = p[FATIGUE] > 0.5
    if state[S] < REST_CN and state[CN] < REST_CN and abs(state[F]) < REST_F_N:
        state[CN] = state[S] = state[F] = 0.0
        if fatigue:
            decay = math.exp(-span_s / p[TAU_FAT])
            state[A] = p[A_REST] + (state[A] - p[A_REST]) * decay
            state[TAU1] = p[TAU1_REST] + (state[TAU1] - p[TAU1_REST]) * decay
            state[KM] = p[KM_REST] + (state[KM] - p[KM_REST]) * decay
        state[T] = t_target_s
        return
    steps = max(1, math.ceil(span_s / p[MAX_STEP] - 1e-9))
    h = span_s / steps
    if fatigue:
        (state[CN], state[S], state[F], state[A], state[TAU1], state[KM]) = rk4_force_fatigue(
            steps, h, p[TAU_C], p[TAU2], state[GAIN], p[A_REST], p[TAU1_REST], p[KM_REST], 1.0 / p[TAU_FAT],
            p[ALPHA_A], p[ALPHA_TAU1], p[ALPHA_KM], state[CN], state[S], state[F], state[A], state[TAU1], state[KM])
    else:
        state[CN], state[S], state[F] = rk4_force(steps, h, p[TAU_C], p[TAU2], state[A] * state[GAIN], state[TAU1],
                                                  state[KM], state[CN], state[S], state[F])
    state[T] = t_target_s


@numba.njit(cache=True)
def rk4_force(steps, h, tau_c, tau2, ag, tau1, km, cn, s, f):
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


@numba.njit(cache=True)
def rk4_force_fatigue(steps, h, tau_c, tau2, g, a_rest, tau1_rest, km_rest, rate, alpha_a, alpha_tau1, alpha_km,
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
