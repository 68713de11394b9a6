"""Muscle energetics: the Umberger probe on the tricycle, checked against an independent
implementation of the Umberger et al. (2003) equations, and the efficiency of eq 4.5."""

import math

import numpy as np
import opensim as osim
import pandas as pd
import pytest

from fessim.analysis.metrics import efficiency_percent
from fessim.exercises import cycling
from fessim.sim import metabolics as energetics
from fessim.sim.opensim_plant import OpenSimPlant

CONTROL_PERIOD_S = 0.02
STEPS = 30
EQUIPMENT_BODIES = ("crankset", "pedal_r", "pedal_l", "foot_support_r", "foot_support_l")


def stimulation(k: int) -> dict[str, float]:
    """Right quadriceps on for 0.3 s then off (activation decays: u <= a), left hamstrings in between."""
    return {"RQ": 0.8 if k < 15 else 0.0, "LH": 0.5 if 5 <= k < 20 else 0.0}


@pytest.fixture(scope="module")
def run():
    """0.6 s of the tricycle (elastic tendons): per step, the reader's row and each muscle's states,
    read before the next stimulation is applied, with the excitation that drove the state."""
    model = cycling.build_tricycle()
    energetics.add_metabolics_probe(model, cycling.DRIVEN_MUSCLES)
    groups = {g: cycling.group_muscles(g) for g in cycling.ALL_GROUPS}
    plant = OpenSimPlant(model, groups, accuracy=1e-4, constraint_gap_m=cycling.pedal_gap_m,
                  extra_actuators=(cycling.LOAD_ACTUATOR,))
    reader = energetics.MetabolicsReader(model, cycling.DRIVEN_MUSCLES)
    muscles = {m: model.getMuscles().get(m) for m in cycling.DRIVEN_MUSCLES}
    excitation = {m: 0.0 for m in muscles}
    rows, states = [], []
    for k in range(STEPS):
        state = plant.state
        rows.append(reader.read(state))
        states.append({m: dict(
            u=excitation[m], a=muscle.getActivation(state),
            l_norm=muscle.getNormalizedFiberLength(state), v_m_s=muscle.getFiberVelocity(state),
            f_active_n=muscle.getActiveFiberForce(state), f_iso=muscle.getActiveForceLengthMultiplier(state),
            f_max_n=muscle.getMaxIsometricForce(), l_opt_m=muscle.getOptimalFiberLength(),
            v_max_lopt_s=muscle.getMaxContractionVelocity()) for m, muscle in muscles.items()})
        plant.apply(stimulation(k))
        for group, level in stimulation(k).items():
            for m in groups[group]:
                excitation[m] = level
        plant.advance((k + 1) * CONTROL_PERIOD_S)
    return model, reader, rows, states


def umberger_2003(u, a, l_norm, v_m_s, f_active_n, f_iso, f_max_n, l_opt_m, v_max_lopt_s, r):
    """Independent Umberger et al. (2003) per-muscle rates (W/kg), as OpenSim's Umberger2010 probe
    documents them, with the Umberger (2010) choices: lengthening heat 0.3 alpha_S,slow and no
    negative work; fixed fibre-type fraction r (no recruitment model); S = 1.5; no basal rate;
    total heat at least 1 W/kg. Fibre velocity v < 0 is shortening."""
    s = 1.5
    mass_kg = f_max_n / 0.25e6 * 1059.7 * l_opt_m
    big_a = u if u > a else (u + a) / 2
    v = v_m_s / l_opt_m  # optimal fibre lengths per second
    h_am = s * big_a**0.6 * (128 * (1 - r) + 25)
    if l_norm > 1:
        h_am *= 0.4 + 0.6 * f_iso
    alpha_slow = 100 / (v_max_lopt_s / 2.5)
    alpha_fast = 153 / v_max_lopt_s
    if v <= 0:
        h_sl = s * big_a**2 * (min(-alpha_slow * v, 100.0) * r - alpha_fast * v * (1 - r))
    else:
        h_sl = s * big_a * 0.3 * alpha_slow * v
    if l_norm > 1:
        h_sl *= f_iso
    work = max(-f_active_n * v_m_s, 0.0) / mass_kg
    return {"heat_am": h_am, "heat_sl": h_sl, "work_rate": work,
            "metabolic": max(h_am + h_sl, 1.0) + work, "mass_kg": mass_kg}


@pytest.mark.opensim
def test_probe_is_finite_non_negative_and_has_no_basal_rate(run):
    model, reader, rows, _ = run
    totals = np.array([row["metabolic_total_w_kg"] for row in rows])
    assert np.isfinite(totals).all() and (totals >= 0).all()
    stimulated = rows[14]  # right quadriceps at 0.8 for 0.28 s
    assert stimulated["heat_am_vasti_r_w_kg"] > 100
    # an unstimulated muscle keeps only the heat of Millard's minimum activation 0.01 (u = 0):
    # S (a / 2)^0.6 (128 (1 - r) + 25) <= 5.2 W/kg, not zero, and nothing basal
    assert 0 < stimulated["heat_am_vasti_l_w_kg"] < 1.5 * 0.005**0.6 * (128 * (1 - 0.543) + 25) + 1e-9
    assert stimulated["heat_am_vasti_l_w_kg"] < 0.05 * stimulated["heat_am_vasti_r_w_kg"]
    probe = osim.Umberger2010MuscleMetabolicsProbe.safeDownCast(
        model.getProbeSet().get(energetics.PROBES["metabolic"][0]))
    assert probe.get_basal_rate_on() is False
    per_muscle_w = sum(stimulated[f"metabolic_{m}_w_kg"] * reader.masses_kg[m] for m in reader.muscle_names)
    assert stimulated["metabolic_total_w"] == pytest.approx(per_muscle_w, rel=1e-12)
    assert stimulated["metabolic_total_w_kg"] == pytest.approx(
        per_muscle_w / sum(reader.masses_kg.values()), rel=1e-12)


@pytest.mark.opensim
def test_probe_agrees_with_an_independent_umberger_2003_implementation(run):
    _, reader, rows, states = run
    covered = {"u>a": 0, "u<=a": 0, "shortening": 0, "lengthening": 0, "l>l_opt": 0, "l<=l_opt": 0}
    worst = 0.0
    for row, muscles in zip(rows, states):
        for m, st in muscles.items():
            r = energetics.SLOW_TWITCH_FRACTION[m[:-2]]
            expected = umberger_2003(**st, r=r)
            assert reader.masses_kg[m] == pytest.approx(expected["mass_kg"], rel=1e-12)
            for kind in ("heat_am", "heat_sl", "work_rate", "metabolic"):
                got = row[f"{kind}_{m}_w_kg"]
                assert got == pytest.approx(expected[kind], rel=1e-9, abs=1e-9), (kind, m)
                worst = max(worst, abs(got - expected[kind]))
            covered["u>a" if st["u"] > st["a"] else "u<=a"] += 1
            covered["shortening" if st["v_m_s"] < 0 else "lengthening"] += 1
            covered["l>l_opt" if st["l_norm"] > 1 else "l<=l_opt"] += 1
    assert min(covered.values()) >= 20, covered  # every branch of the equations is exercised
    assert worst < 1e-9


@pytest.mark.opensim
def test_work_rate_is_split_into_positive_and_negative_fibre_power(run):
    _, reader, rows, states = run
    for row, muscles in zip(rows, states):
        power_w = [-st["f_active_n"] * st["v_m_s"] for st in muscles.values()]
        assert row["work_rate_positive_w"] == pytest.approx(sum(p for p in power_w if p > 0), abs=1e-9)
        assert row["work_rate_negative_w"] == pytest.approx(sum(p for p in power_w if p < 0), abs=1e-9)
    assert max(row["work_rate_positive_w"] for row in rows) > 100
    assert min(row["work_rate_negative_w"] for row in rows) < -10


@pytest.mark.opensim
def test_masses_of_the_driven_muscles_and_of_the_body(run):
    model, _, _, _ = run
    masses = energetics.muscle_masses_kg(model, cycling.DRIVEN_MUSCLES)
    # vasti: 5000 N / 0.25 MPa * 1059.7 kg/m^3 * 0.087 m
    assert masses["vasti_r"] == pytest.approx(1.8438780, rel=1e-9)
    assert sum(masses.values()) == pytest.approx(10.9143, abs=1e-4)
    assert energetics.body_mass_kg(model, EQUIPMENT_BODIES) == pytest.approx(75.1646, abs=1e-4)


@pytest.mark.opensim
def test_unknown_muscle_needs_a_slow_twitch_fraction():
    with pytest.raises(ValueError, match="soleus_r"):
        energetics.add_metabolics_probe(osim.Model(), ["soleus_r"])


def test_efficiency_is_mean_work_over_mean_metabolic_rate():
    trace = pd.DataFrame({
        "time_s": [0.0, 0.5, 1.0, 1.5, 2.0],
        "work_rate_positive_w": [100.0, 10.0, 30.0, 0.0, 100.0],
        "metabolic_total_w": [1.0, 50.0, 70.0, 80.0, 1.0],
    })
    # window 0.5-1.5 s: mean work (10 + 30 + 0) / 3, mean metabolic (50 + 70 + 80) / 3 -> 40 / 200
    assert efficiency_percent(trace, 0.5, 1.5) == pytest.approx(20.0)
    assert math.isnan(efficiency_percent(trace, 1.5, 3.0))


@pytest.mark.opensim
def test_reading_the_energetics_does_not_change_the_simulation():
    """The reader realizes the state to Dynamics before the next stimulation is applied; the plant
    then forgets what that cached, so the crank moves bit for bit as it does without energetics."""
    import fessim

    velocities = []
    for energetics_on in (True, False):
        run = fessim.simulate(fessim.build_scenario({"duration_s": 1.0, "simulation": {"energetics": energetics_on}}))
        assert run.ok and ("metabolic_total_w" in run.trace) == energetics_on
        velocities.append(run.trace["crank_velocity_rad_s"].to_numpy())
    assert np.array_equal(velocities[0], velocities[1])
