"""The model's Umberger2010MuscleMetabolicsProbes, read for the reduction (sim.reduced.energetics).

Each probe becomes a plain dict: its name, switches and factors, and per muscle its slow-twitch
fraction and mass (kg) as the initialised probe holds them. Other probes record nothing the
reduction needs (they apply no force) and are listed as skipped.
"""

from __future__ import annotations

import opensim as osim

SWITCHES = ("activation_maintenance_rate_on", "shortening_rate_on", "basal_rate_on", "mechanical_work_rate_on",
            "include_negative_mechanical_work", "forbid_negative_total_power", "use_Bhargava_recruitment_model",
            "enforce_minimum_heat_rate_per_muscle", "report_total_metabolics_only")
FACTORS = ("aerobic_factor", "muscle_effort_scaling_factor", "basal_coefficient", "basal_exponent")


def metabolic_probes(model: osim.Model, state: osim.State) -> tuple[list[dict], list[str]]:
    """Settings of every Umberger 2010 probe of an initialised model, and one line per other probe."""
    probes, skipped = [], []
    probe_set = model.getProbeSet()
    for i in range(probe_set.getSize()):
        probe = osim.Umberger2010MuscleMetabolicsProbe.safeDownCast(probe_set.get(i))
        if probe is None:
            skipped.append(f"{probe_set.get(i).getName()} ({probe_set.get(i).getConcreteClassName()}): "
                           "a probe the reduction does not compute")
            continue
        labels = probe.getProbeOutputLabels()
        prefix = probe.getName() + "_"
        muscles = [labels.get(j)[len(prefix):] for j in range(labels.getSize())
                   if labels.get(j).startswith(prefix) and labels.get(j) not in (prefix + "TOTAL", prefix + "BASAL")]
        probes.append({
            "name": probe.getName(),
            **{name: bool(getattr(probe, f"get_{name}")()) for name in SWITCHES},
            **{name: float(getattr(probe, f"get_{name}")()) for name in FACTORS},
            "muscles": muscles,
            "slow_twitch_fraction": [probe.getRatioSlowTwitchFibers(m) for m in muscles],
            "mass_kg": [probe.getMuscleMass(m) for m in muscles],
            "system_mass_kg": model.getTotalMass(state),
        })
    return probes, skipped
