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
"""

from __future__ import annotations

import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.outputs import (ACTIVATION, ACTIVE_FL, ACTIVE_FORCE_N, EXCITATION, FIBER_VELOCITY_M_S,
                                        NORM_FIBER_LENGTH)


def probe_inputs(probe: dict, outputs: np.ndarray, muscle_names: list[str], parameters: np.ndarray) -> np.ndarray:
    """The probe's computeProbeInputs for each plant (N, 2 + its muscles, or N, 1 when it reports
    the total only), in W, from muscle_outputs (N, M, OUTPUTS) of sim.reduced.outputs."""
    index = [muscle_names.index(m) for m in probe["muscles"]]
    o = outputs[:, index, :]
    scaling = probe["muscle_effort_scaling_factor"]
    activation = scaling * o[..., ACTIVATION]
    excitation = scaling * o[..., EXCITATION]
    active_force_n = np.maximum(scaling * o[..., ACTIVE_FORCE_N], 0.0)
    length_n = o[..., NORM_FIBER_LENGTH]
    velocity_m_s = o[..., FIBER_VELOCITY_M_S]
    active_fl = o[..., ACTIVE_FL]
    optimal_m = parameters[index, millard.OPTIMAL_M]
    vmax = parameters[index, millard.VMAX_OPTIMAL_S]
    mass_kg = np.array(probe["mass_kg"])
    slow = np.broadcast_to(np.array(probe["slow_twitch_fraction"]), excitation.shape).copy()
    if probe["use_Bhargava_recruitment_model"]:
        u_slow = slow * np.sin(0.5 * np.pi * excitation)
        u_fast = (1 - slow) * (1 - np.cos(0.5 * np.pi * excitation))
        with np.errstate(invalid="ignore", divide="ignore"):
            slow = np.where(excitation == 0, 1.0, u_slow / (u_slow + u_fast))
    a_dep = np.where(excitation > activation, excitation, 0.5 * (excitation + activation))
    aerobic = probe["aerobic_factor"]
    forbid = probe["forbid_negative_total_power"]
    beyond_optimal = length_n > 1.0
    zero = np.zeros_like(excitation)
    maintenance = zero
    if forbid or probe["activation_maintenance_rate_on"]:
        unscaled = 128 * (1 - slow) + 25
        maintenance = aerobic * a_dep ** 0.6 * np.where(beyond_optimal, 0.4 * unscaled + 0.6 * unscaled * active_fl,
                                                        unscaled)
    shortening = zero
    v_n = velocity_m_s / optimal_m
    if forbid or probe["shortening_rate_on"]:
        alpha_slow = 100 / (vmax / 2.5)
        alpha_fast = 153 / vmax
        concentric = aerobic * a_dep ** 2 * (np.minimum(-alpha_slow * v_n, 100.0) * slow - alpha_fast * v_n * (1 - slow))
        eccentric = aerobic * a_dep * (4.0 if probe["include_negative_mechanical_work"] else 0.3) * alpha_slow * v_n
        shortening = np.where(v_n <= 0, concentric, eccentric) * np.where(beyond_optimal, active_fl, 1.0)
    work = zero
    if forbid or probe["mechanical_work_rate_on"]:
        work = np.where(probe["include_negative_mechanical_work"] | (velocity_m_s <= 0),
                        -active_force_n * velocity_m_s, 0.0) / mass_kg
    if forbid:
        shortening = shortening - np.minimum(maintenance + shortening + work, 0.0)
    if probe["activation_maintenance_rate_on"] and probe["shortening_rate_on"]:
        total = maintenance + shortening
        if probe["enforce_minimum_heat_rate_per_muscle"]:
            total = np.maximum(total, 1.0)
    else:
        total = ((maintenance if probe["activation_maintenance_rate_on"] else zero)
                 + (shortening if probe["shortening_rate_on"] else zero))
    if probe["mechanical_work_rate_on"]:
        total = total + work
    per_muscle_w = total * mass_kg
    basal_w = probe["basal_coefficient"] * probe["system_mass_kg"] ** probe["basal_exponent"] if probe["basal_rate_on"] else 0.0
    result = np.empty((outputs.shape[0], 2 + len(index)))
    result[:, 0] = basal_w + per_muscle_w.sum(axis=1)
    result[:, 1] = basal_w
    result[:, 2:] = per_muscle_w
    return result[:, :1] if probe["report_total_metabolics_only"] else result
