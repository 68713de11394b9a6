"""Muscle energetics of sections 4.5, 5.4 and 6.3: metabolic rate, work rate, efficiency (eq 4.4-4.5).

The metabolic rate is OpenSim's Umberger2010MuscleMetabolicsProbe (Umberger et al. 2003 with the
lengthening heat and the positive-only work of Umberger 2010), over the muscles the FSC drives only,
normalised to W/kg of their muscle tissue as the thesis reports it. The probe reports one total per
muscle (W), not its terms, so `add_metabolics_probe` adds the reported probe and three copies with
one term each switched on (activation-maintenance heat, shortening-lengthening heat, work).

Settings (all probes), and why:
- basal_rate_on = False: the thesis counts the FSC muscles only, no whole-body basal heat.
- include_negative_mechanical_work = False: "the negative work was not calculated" (section 5.4);
  this also sets the lengthening heat coefficient to 0.3 alpha_S,slow (Umberger 2010).
  The negative fibre power is reported separately (`work_rate_negative_w`).
- forbid_negative_total_power = False: as published (Umberger 2010); with no negative work in the
  sum the total cannot go negative anyway.
- use_Bhargava_recruitment_model = False: the thesis cites Umberger et al. (2003), whose fibre-type
  fractions are fixed; Bhargava's orderly (slow-first) recruitment does not describe FES, which
  recruits fibres non-selectively or fast-first (thesis section 3.2).
- enforce_minimum_heat_rate_per_muscle = True: Umberger et al. (2003) p 104, total heat of a muscle
  at least 1 W/kg (OpenSim's default). In the reported probe only; the term probes are unclamped,
  so metabolic = max(heat_am + heat_sl, 1) + work_rate per muscle.
- aerobic_factor S = 1.5 (primarily aerobic, OpenSim's default); muscle_effort_scaling_factor = 1.
- Muscle mass m = F_max / sigma * rho * l_opt with the probe's defaults sigma = 0.25 MPa,
  rho = 1059.7 kg/m^3, unless explicit masses are given.
- Slow-twitch fractions: SLOW_TWITCH_FRACTION (Johnson et al. 1973, as compiled by Uchida et al.
  2016; a lumped muscle takes the value of its main component).
- use_force_dependent_shortening_prop_constant does not exist on this probe (it belongs to
  Bhargava2004MuscleMetabolicsProbe); the shortening heat here depends on velocity, not force.

The probe uses the muscle's excitation u and activation a (A = u if u > a, else (u + a) / 2), so a
state must be read with the excitation that drove it: read before applying the next stimulation.
"""

from __future__ import annotations

from typing import Mapping

import numba
import numpy as np
import opensim as osim

SLOW_TWITCH_FRACTION: dict[str, float] = {
    # gait10dof18musc (cycling)
    "rect_fem": 0.3865, "vasti": 0.543, "hamstrings": 0.5425, "bifemsh": 0.529, "glut_max": 0.55,
    # Hamner 2010 (rowing)
    "vas_int": 0.543, "bifemlh": 0.5425,
}
AEROBIC_FACTOR = 1.5

# One probe per quantity: the reported total and each term alone (activation-maintenance heat,
# shortening-lengthening heat, mechanical work), as (name, (am_on, sl_on, work_on)).
PROBES: dict[str, tuple[str, tuple[bool, bool, bool]]] = {
    "metabolic": ("umberger2010_metabolic", (True, True, True)),
    "heat_am": ("umberger2010_heat_am", (True, False, False)),
    "heat_sl": ("umberger2010_heat_sl", (False, True, False)),
    "work_rate": ("umberger2010_work_rate", (False, False, True)),
}

KINDS = tuple(PROBES)  # the probe kinds in the order of EnergeticsRow's rows
METABOLIC, WORK_RATE = KINDS.index("metabolic"), KINDS.index("work_rate")


def _base_name(muscle: str) -> str:
    return muscle.rsplit("_", 1)[0] if muscle.endswith(("_r", "_l")) else muscle


def add_metabolics_probe(model: osim.Model, muscle_names, slow_twitch_fraction:
                         Mapping[str, float] | None = None,
                         muscle_mass_kg: Mapping[str, float] | None = None) -> None:
    """Add the Umberger 2010 probes over `muscle_names`, configured as the module docstring says.

    Call on a built model before its system is initialised (before Plant).
    slow_twitch_fraction: per muscle, overrides SLOW_TWITCH_FRACTION (0-1).
    muscle_mass_kg: explicit masses (kg) per muscle; the others get the probe's computed mass.
    """
    fractions = dict(slow_twitch_fraction or {})
    masses = dict(muscle_mass_kg or {})
    for muscle in muscle_names:
        if muscle not in fractions and _base_name(muscle) not in SLOW_TWITCH_FRACTION:
            raise ValueError(f"no slow-twitch fraction for muscle '{muscle}': pass slow_twitch_fraction")
        fractions.setdefault(muscle, SLOW_TWITCH_FRACTION[_base_name(muscle)])
    for name, (am_on, sl_on, work_on) in PROBES.values():
        probe = osim.Umberger2010MuscleMetabolicsProbe(am_on, sl_on, False, work_on)
        probe.setName(name)
        model.addProbe(probe)  # first add it, then its muscles (they need the model)
        probe.set_report_total_metabolics_only(False)
        probe.set_include_negative_mechanical_work(False)
        probe.set_forbid_negative_total_power(False)
        probe.set_use_Bhargava_recruitment_model(False)
        probe.set_enforce_minimum_heat_rate_per_muscle(True)
        probe.set_aerobic_factor(AEROBIC_FACTOR)
        probe.set_muscle_effort_scaling_factor(1.0)
        for muscle in muscle_names:
            if muscle in masses:
                probe.addMuscle(muscle, fractions[muscle], masses[muscle])
            else:
                probe.addMuscle(muscle, fractions[muscle])


def _probe(model: osim.Model, kind: str) -> osim.Umberger2010MuscleMetabolicsProbe:
    return osim.Umberger2010MuscleMetabolicsProbe.safeDownCast(
        model.getProbeSet().get(PROBES[kind][0]))


def muscle_masses_kg(model: osim.Model, muscle_names) -> dict[str, float]:
    """Mass of each muscle as the probe uses it (kg); the model's system must be initialised."""
    probe = _probe(model, "metabolic")
    return {muscle: probe.getMuscleMass(muscle) for muscle in muscle_names}


def body_mass_kg(model: osim.Model, exclude_bodies=()) -> float:
    """Total mass of the model's bodies (kg), leaving out equipment bodies such as the crank."""
    bodies = model.getBodySet()
    excluded = set(exclude_bodies)
    return sum(bodies.get(i).getMass() for i in range(bodies.getSize())
               if bodies.get(i).getName() not in excluded)


def energetics_names(muscle_names) -> list[str]:
    """The energetics columns of the trace, in EnergeticsRow's order."""
    return [name for kind in PROBES
            for name in [f"{kind}_{muscle}_w_kg" for muscle in muscle_names] + [f"{kind}_total_w_kg"]] + [
        "metabolic_total_w", "work_rate_positive_w", "work_rate_negative_w"]


class EnergeticsRow:
    """The trace's energetics columns (MetabolicsReader's docstring lists them) of one run's muscles, the same row
    for every engine: the reduced engine computes row_values inside its one read (fessim.sim.reduced.reads). Column
    names and the muscles' total mass are made once, and a step's values come from one compiled call."""

    def __init__(self, muscle_names, masses_kg: np.ndarray):
        self.muscle_names = tuple(muscle_names)
        self._masses_kg = np.asarray(masses_kg, dtype=float)
        self._total_mass_kg = float(self._masses_kg.sum())
        self.names = energetics_names(self.muscle_names)

    def __call__(self, per_muscle_w: np.ndarray, fibre_power_w: np.ndarray) -> dict[str, float]:
        """The row from each probe kind's per-muscle power (W; (kinds, muscles) in PROBES and
        muscle_names order) and the muscles' fibre power -F_active v_fibre (W)."""
        values = np.empty(len(self.names))
        row_values(np.asarray(per_muscle_w, dtype=float), np.asarray(fibre_power_w, dtype=float), self._masses_kg,
                   self._total_mass_kg, values)
        return dict(zip(self.names, values.tolist()))


@numba.njit(cache=True)
def row_values(per_muscle_w, fibre_power_w, masses_kg, total_mass_kg, values):
    """Fill values (kinds * (muscles + 1) + 3,) with EnergeticsRow's values in its names' order: per kind each
    muscle's W/kg, then the kind's total W/kg; then the metabolic and positive work totals (W) and the sum of the
    fibre power's negative parts (W); sums in order. It fills an array made by its caller and returns nothing:
    numba boxes a returned array by calling into Python, where a stop signal handled leaves its exception set under
    a valid result (a SystemError instead of the stop; tests/test_stopping.py)."""
    kinds, muscles = per_muscle_w.shape
    j = 0
    for k in range(kinds):
        total_w = 0.0
        for m in range(muscles):
            values[j] = per_muscle_w[k, m] / masses_kg[m]
            total_w += per_muscle_w[k, m]
            j += 1
        values[j] = total_w / total_mass_kg
        j += 1
        if k == METABOLIC:
            values[-3] = total_w
        if k == WORK_RATE:
            values[-2] = total_w
    negative_w = 0.0
    for m in range(muscles):
        negative_w += 0.0 if fibre_power_w[m] > 0.0 else fibre_power_w[m]  # np.minimum's NaN
    values[-1] = negative_w


class MetabolicsReader:
    """Reads the energetics of `muscle_names` from a state of a model holding the probes.

    Build it after the model's system is initialised (after OpenSimPlant). `read(state)` returns, per
    muscle m, in W/kg of that muscle: metabolic_{m}_w_kg (eq 4.4, reported probe), heat_am_{m}_w_kg
    (activation-maintenance heat), heat_sl_{m}_w_kg (shortening-lengthening heat), work_rate_{m}_w_kg
    (positive fibre work rate); the same four as *_total_w_kg over the muscles' total mass; and in W:
    metabolic_total_w, work_rate_positive_w (the probe's work, summed) and work_rate_negative_w (sum
    of the negative parts of the fibre power -F_active v_fibre, <= 0, not in the probe).
    """

    def __init__(self, model: osim.Model, muscle_names):
        self.muscle_names = tuple(muscle_names)
        self.masses_kg = muscle_masses_kg(model, self.muscle_names)
        self._model = model
        self._row = EnergeticsRow(self.muscle_names, np.array([self.masses_kg[m] for m in self.muscle_names]))
        self._probes = {kind: _probe(model, kind) for kind in PROBES}
        self._output_index = {}
        for kind, probe in self._probes.items():
            labels = probe.getProbeOutputLabels()
            index = {labels.get(i): i for i in range(labels.getSize())}
            self._output_index[kind] = np.array(
                [index[f"{PROBES[kind][0]}_{m}"] for m in self.muscle_names])
        self._muscles = [model.getMuscles().get(m) for m in self.muscle_names]

    def read(self, state: osim.State) -> dict[str, float]:
        """Energetics of the current state (W/kg of muscle and W, as the class docstring lists).

        Realizes the state to Dynamics first: about 0.3 ms a read on the tricycle.
        """
        self._model.realizeDynamics(state)
        per_muscle_w = np.array([probe.computeProbeInputs(state).to_numpy()[self._output_index[kind]]
                                 for kind, probe in self._probes.items()])
        fibre_power_w = np.array([-max(m.getActiveFiberForce(state), 0.0) * m.getFiberVelocity(state)
                                  for m in self._muscles])
        return self._row(per_muscle_w, fibre_power_w)
