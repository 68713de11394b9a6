"""Umberger2010MuscleMetabolicsProbe's computeProbeInputs, on the reduced plant's muscle outputs.

As OpenSim 4.6 computes it, per muscle (W/kg, then times the probe's muscle mass):
- A = u if u > a else (u + a) / 2 (u, a scaled by the muscle effort scaling factor);
- activation-maintenance heat: S A^0.6 (128 (1 - f_slow) + 25), times (0.4 + 0.6 f_al) when the
  normalised fibre length exceeds 1 (Bhargava's recruitment replaces f_slow when switched on);
- shortening heat (v/l_opt <= 0): S A^2 (min(-100/(V_max/2.5) v_n, 100) f_slow - 153/V_max v_n (1 - f_slow)),
  lengthening heat: S A (4.0 or, without negative work, 0.3) 100/(V_max/2.5) v_n; both times f_al
  beyond optimal length;
- work: -F_active v when shortening (or always, with negative work), per kg;
- forbid_negative_total_power raises the shortening heat to keep the total >= 0; the total heat
  is at least 1 W/kg when enforce_minimum_heat_rate_per_muscle and both heats are on;
- the probe's vector: [total, basal, muscles...] (basal = coefficient x system mass^exponent).

`probe_tables` packs the probes' settings into arrays once (per reduction); `probe_values` then
computes every probe for N plants in one compiled call: the three terms of a muscle once for all
probes that share its settings (muscles, fibre fractions, masses, factors, negative work and
recruitment model: fessim's four probes differ in their term switches only), in the same
operations and order as the formulas above, then each probe from its switches; a probe's total
sums its muscles in order.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.outputs import (
    ACTIVATION,
    ACTIVE_FL,
    ACTIVE_FORCE_N,
    EXCITATION,
    FIBER_VELOCITY_M_S,
    NORM_FIBER_LENGTH,
)

# columns of ProbeTables.switches (per probe) and .group_switches, .group_factors (per group of probes)
AM_ON, SL_ON, WORK_ON, FORBID_NEGATIVE, MINIMUM_HEAT = range(5)
NEGATIVE_WORK, BHARGAVA = range(2)
AEROBIC, SCALING = range(2)


class ProbeTables(NamedTuple):
    """The probes' settings as arrays. Probes sharing everything but their switches form a group:
    group g's muscles are entries first[g]:first[g + 1] of muscle (indices into the reduction's
    muscles), slow_fraction and mass_kg, its probes probe[probe_first[g]:probe_first[g + 1]].
    Probe p's vector is columns column[p]: column[p] + width[p] of the kernel's one output array."""
    names: tuple[str, ...]
    width: tuple[int, ...]  # 1 when the probe reports its total only, else 2 + its muscles
    column: np.ndarray  # (P,) int64
    switches: np.ndarray  # (P, 5) bool
    basal_w: np.ndarray  # (P,) the probe's basal rate (W), 0 when off
    first: np.ndarray  # (G + 1,) int64
    probe_first: np.ndarray  # (G + 1,) int64
    probe: np.ndarray  # (P,) int64: the probes by group
    group_switches: np.ndarray  # (G, 2) bool
    group_factors: np.ndarray  # (G, 2): aerobic factor, muscle effort scaling factor
    muscle: np.ndarray  # (muscles of all groups,) int64
    slow_fraction: np.ndarray
    mass_kg: np.ndarray
    optimal_m: np.ndarray  # (M,) every muscle's optimal fibre length
    alpha_slow: np.ndarray  # (M,) 100 / (V_max / 2.5), V_max in optimal lengths/s
    alpha_fast: np.ndarray  # (M,) 153 / V_max
    columns: int


def probe_tables(probes: list[dict], muscle_names: list[str], parameters: np.ndarray) -> ProbeTables:
    """The probes (sim.reduced.probes dicts) packed for probe_inputs."""
    column, width, switches, basal_w, groups = [], [], [], [], {}
    columns = 0
    for p, probe in enumerate(probes):
        column.append(columns)
        columns += 2 + len(probe["muscles"])
        width.append(1 if probe["report_total_metabolics_only"] else 2 + len(probe["muscles"]))
        switches.append([probe["activation_maintenance_rate_on"], probe["shortening_rate_on"],
                         probe["mechanical_work_rate_on"], probe["forbid_negative_total_power"],
                         probe["enforce_minimum_heat_rate_per_muscle"]])
        basal_w.append(probe["basal_coefficient"] * probe["system_mass_kg"] ** probe["basal_exponent"]
                       if probe["basal_rate_on"] else 0.0)
        key = (tuple(muscle_names.index(m) for m in probe["muscles"]), tuple(probe["slow_twitch_fraction"]),
               tuple(probe["mass_kg"]), probe["aerobic_factor"], probe["muscle_effort_scaling_factor"],
               probe["include_negative_mechanical_work"], probe["use_Bhargava_recruitment_model"])
        groups.setdefault(key, []).append(p)
    first, probe_first, order, group_switches, group_factors, muscle, slow, mass = [0], [0], [], [], [], [], [], []
    vmax = np.array(parameters[:, millard.VMAX_OPTIMAL_S], dtype=float)
    for (index, fractions, masses, aerobic, scaling, negative, bhargava), members in groups.items():
        muscle += index
        slow += fractions
        mass += masses
        first.append(len(muscle))
        order += members
        probe_first.append(len(order))
        group_switches.append([negative, bhargava])
        group_factors.append([aerobic, scaling])
    return ProbeTables(
        names=tuple(probe["name"] for probe in probes), width=tuple(width), column=np.array(column, dtype=np.int64),
        switches=np.array(switches, dtype=bool).reshape(-1, 5), basal_w=np.array(basal_w, dtype=float),
        first=np.array(first, dtype=np.int64), probe_first=np.array(probe_first, dtype=np.int64),
        probe=np.array(order, dtype=np.int64), group_switches=np.array(group_switches, dtype=bool).reshape(-1, 2),
        group_factors=np.array(group_factors, dtype=float).reshape(-1, 2), muscle=np.array(muscle, dtype=np.int64),
        slow_fraction=np.array(slow, dtype=float), mass_kg=np.array(mass, dtype=float),
        optimal_m=np.ascontiguousarray(parameters[:, millard.OPTIMAL_M], dtype=float),
        alpha_slow=100 / (vmax / 2.5), alpha_fast=153 / vmax, columns=columns)


@numba.njit(cache=True, inline="always")
def _maximum(a, b):
    """np.maximum: NaN if either is."""
    return a if a >= b or math.isnan(a) else b


@numba.njit(cache=True, inline="always")
def _minimum(a, b):
    """np.minimum: NaN if either is."""
    return a if a <= b or math.isnan(a) else b


@numba.njit(cache=True, error_model="numpy")  # numpy's floating-point errors: 0/0 is NaN, not an exception
def compute_probes(outputs, column, switches, basal_w, first, probe_first, probe, group_switches, group_factors,
                   muscle, slow_fraction, mass_kg, optimal_m, alpha_slow, alpha_fast, columns):
    """(N, columns): each probe's [total, basal, muscles...] (W) at its columns."""
    plants = outputs.shape[0]
    out = np.empty((plants, columns))
    sum_w = np.empty(probe.shape[0])
    for g in range(first.shape[0] - 1):
        negative, bhargava = group_switches[g, NEGATIVE_WORK], group_switches[g, BHARGAVA]
        aerobic, scaling = group_factors[g, AEROBIC], group_factors[g, SCALING]
        lengthening = 4.0 if negative else 0.3
        for i in range(plants):
            for k in range(probe_first[g], probe_first[g + 1]):
                sum_w[k] = 0.0
            for j in range(first[g], first[g + 1]):
                m = muscle[j]
                activation = scaling * outputs[i, m, ACTIVATION]
                excitation = scaling * outputs[i, m, EXCITATION]
                active_force_n = _maximum(scaling * outputs[i, m, ACTIVE_FORCE_N], 0.0)
                length_n = outputs[i, m, NORM_FIBER_LENGTH]
                velocity_m_s = outputs[i, m, FIBER_VELOCITY_M_S]
                active_fl = outputs[i, m, ACTIVE_FL]
                slow = slow_fraction[j]
                if bhargava:
                    if excitation == 0:
                        slow = 1.0
                    else:
                        u_slow = slow * np.sin(0.5 * np.pi * excitation)
                        u_fast = (1 - slow) * (1 - np.cos(0.5 * np.pi * excitation))
                        slow = u_slow / (u_slow + u_fast)
                a_dep = excitation if excitation > activation else 0.5 * (excitation + activation)
                beyond_optimal = length_n > 1.0
                # the three terms, whichever probe of the group uses them
                unscaled = 128 * (1 - slow) + 25
                maintenance = aerobic * a_dep ** 0.6 * (0.4 * unscaled + 0.6 * unscaled * active_fl
                                                        if beyond_optimal else unscaled)
                v_n = velocity_m_s / optimal_m[m]
                if v_n <= 0:
                    shortening = aerobic * (a_dep * a_dep) * (_minimum(-alpha_slow[m] * v_n, 100.0) * slow
                                                              - alpha_fast[m] * v_n * (1 - slow))
                else:
                    shortening = aerobic * a_dep * lengthening * alpha_slow[m] * v_n
                if beyond_optimal:
                    shortening = shortening * active_fl
                work = -active_force_n * velocity_m_s / mass_kg[j] if negative or velocity_m_s <= 0 else 0.0
                # each probe from its switches
                for k in range(probe_first[g], probe_first[g + 1]):
                    p = probe[k]
                    am_on, sl_on, work_on = switches[p, AM_ON], switches[p, SL_ON], switches[p, WORK_ON]
                    heat_sl = shortening
                    if switches[p, FORBID_NEGATIVE]:
                        heat_sl = shortening - _minimum(maintenance + shortening + work, 0.0)
                    if am_on and sl_on:
                        total = maintenance + heat_sl
                        if switches[p, MINIMUM_HEAT]:
                            total = _maximum(total, 1.0)
                    else:
                        total = (maintenance if am_on else 0.0) + (heat_sl if sl_on else 0.0)
                    if work_on:
                        total = total + work
                    per_muscle_w = total * mass_kg[j]
                    out[i, column[p] + 2 + j - first[g]] = per_muscle_w
                    sum_w[k] += per_muscle_w
            for k in range(probe_first[g], probe_first[g + 1]):
                p = probe[k]
                out[i, column[p]] = basal_w[p] + sum_w[k]
                out[i, column[p] + 1] = basal_w[p]
    return out


def probe_arguments(tables: ProbeTables) -> tuple:
    """compute_probes' arguments after the outputs."""
    t = tables
    return (t.column, t.switches, t.basal_w, t.first, t.probe_first, t.probe, t.group_switches, t.group_factors,
            t.muscle, t.slow_fraction, t.mass_kg, t.optimal_m, t.alpha_slow, t.alpha_fast, t.columns)


def probe_values(tables: ProbeTables, outputs: np.ndarray) -> np.ndarray:
    """Every probe's computeProbeInputs for each plant side by side (N, columns), in W, from muscle_outputs
    (N, M, OUTPUTS) of sim.reduced.outputs; probe k's are columns tables.column[k] on, tables.width[k] wide."""
    return compute_probes(outputs, *probe_arguments(tables))


def probe_inputs(tables: ProbeTables, outputs: np.ndarray) -> dict[str, np.ndarray]:
    """Each probe's computeProbeInputs for each plant (N, 2 + its muscles, or N, 1 when it reports
    the total only), in W, by probe name (views of probe_values)."""
    out = probe_values(tables, outputs)
    return {name: out[:, c:c + w] for name, c, w in zip(tables.names, tables.column.tolist(), tables.width)}


@numba.njit(cache=True)
def energetics_inputs(values, columns, outputs, muscle):
    """EnergeticsRow's inputs (fessim.sim.metabolics) of one plant: each probe kind's power (W) per muscle,
    values[columns] (kinds, K) of its probe_values row, and the fibre power -max(F_active, 0) v_fibre (W, (K,))
    of muscles muscle (K,) of its muscle_outputs (M, OUTPUTS)."""
    kinds, count = columns.shape
    per_muscle_w = np.empty((kinds, count))
    for k in range(kinds):
        for j in range(count):
            per_muscle_w[k, j] = values[columns[k, j]]
    fibre_power_w = np.empty(count)
    for j in range(count):
        m = muscle[j]
        fibre_power_w[j] = -_maximum(outputs[m, ACTIVE_FORCE_N], 0.0) * outputs[m, FIBER_VELOCITY_M_S]
    return per_muscle_w, fibre_power_w
