"""Environment modifications (section 4.3): noise, fatigue, crank load, body size."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fessim
from fessim.controllers.contract import Observation
from fessim.exercises import cycling
from fessim.exercises.subjects import SubjectError
from fessim.inputs.modifications import CrankLoad, Fatigue, SensorNoise, fatigue_after


def test_noise_is_uniform_within_its_amplitude_on_every_fed_back_signal():
    noise = SensorNoise(angle_rad=0.1, angular_velocity_rad_s=0.0873, position_m=0.0,
                        linear_velocity_m_s=0.0, seed=3)
    truth = Observation(time_s=1.0, crank_angle_rad=3.0, crank_velocity_rad_s=3.49)
    measured = [noise.measure(truth) for _ in range(20000)]
    velocity_error = np.array([m.crank_velocity_rad_s - 3.49 for m in measured])
    angle_error = np.array([m.crank_angle_rad - 3.0 for m in measured])
    assert np.abs(velocity_error).max() <= 0.0873
    assert np.abs(velocity_error).max() > 0.99 * 0.0873
    assert velocity_error.mean() == pytest.approx(0.0, abs=0.002)
    assert velocity_error.std() == pytest.approx(0.0873 / math.sqrt(3), rel=0.02)  # uniform
    assert angle_error.std() == pytest.approx(0.1 / math.sqrt(3), rel=0.02)
    assert np.corrcoef(velocity_error[:-1], velocity_error[1:])[0, 1] == pytest.approx(0.0, abs=0.03)
    assert all(m.time_s == 1.0 for m in measured)


def test_noisy_angle_stays_wrapped():
    noise = SensorNoise(angle_rad=0.5, angular_velocity_rad_s=0.0, position_m=0.0,
                        linear_velocity_m_s=0.0, seed=1)
    near_zero = Observation(time_s=0.0, crank_angle_rad=0.01, crank_velocity_rad_s=0.0)
    assert all(0.0 <= noise.measure(near_zero).crank_angle_rad < 2 * math.pi for _ in range(1000))


def short_noisy_run(seed):
    return fessim.simulate(fessim.build_scenario(
        {"duration_s": 0.6, "seed": seed, "environment": {"noise": {"enabled": True}}})).trace


@pytest.mark.opensim
def test_same_seed_same_trace_different_seed_different_trace():
    first, again, other = short_noisy_run(1), short_noisy_run(1), short_noisy_run(2)
    assert first.equals(again)
    assert not np.allclose(first.measured_crank_velocity_rad_s, other.measured_crank_velocity_rad_s)
    difference = first.measured_crank_velocity_rad_s.iloc[0] - first.crank_velocity_rad_s.iloc[0]
    assert 0 < abs(difference) <= math.radians(5.0)


def test_fatigue_matches_the_closed_form_for_constant_input():
    # u = 1, T_f = T_r = 30 s: f(t) = 0.5 (1 - exp(-t / 15)); 0.4323 after 30 s
    fatigue = Fatigue(fatigue_time_constant_s=30.0, rest_time_constant_s=30.0)
    applied = []
    for _ in range(1500):
        applied.append(fatigue.step({"RQ": 1.0}, 0.02)["RQ"])
    assert fatigue.factors["RQ"] == pytest.approx(0.5 * (1 - math.exp(-2.0)), rel=1e-12)
    assert fatigue.factors["RQ"] == pytest.approx(0.4323, abs=1e-4)
    assert applied[0] == 1.0
    assert applied[-1] == pytest.approx(1 - 0.5 * (1 - math.exp(-29.98 / 15)), rel=1e-9)


def test_fatigue_steps_agree_with_a_numerical_integration_of_eq_4_2():
    def stimulation(t_s):
        return 0.8 if (t_s % 2.0) < 1.0 else 0.0

    fatigue = Fatigue(fatigue_time_constant_s=30.0, rest_time_constant_s=60.0)
    for k in range(500):
        fatigue.step({"RH": stimulation(k * 0.02)}, 0.02)
    solution = solve_ivp(lambda t, f: [(1 - f[0]) * stimulation(t) / 30.0 - f[0] / 60.0], (0, 10.0),
                         [0.0], t_eval=[10.0], rtol=1e-10, atol=1e-12, max_step=0.005,
                         first_step=1e-4)
    assert fatigue.factors["RH"] == pytest.approx(solution.y[0, -1], rel=2e-3)
    assert fatigue_after(0.4, 0.0, 60.0, 30.0, 60.0) == pytest.approx(0.4 * math.exp(-1.0))


def test_load_torque_kinds():
    viscous = CrankLoad(kind="viscous", damping_n_m_s_rad=2.0)
    assert viscous.actuator_torque_n_m(3.0) == -6.0
    assert viscous.actuator_torque_n_m(-1.5) == 3.0
    constant = CrankLoad(kind="constant", torque_n_m=5.0, still_below_rad_s=0.02)
    assert constant.actuator_torque_n_m(0.0) == 0.0
    assert constant.actuator_torque_n_m(0.01) == 0.0
    assert constant.actuator_torque_n_m(2.0) == -5.0
    assert CrankLoad(kind="bushing", damping_n_m_s_rad=3.0).actuator_torque_n_m(3.0) == 0.0


@pytest.fixture(scope="module")
def free_trace():
    """1.5 s without a load: what both kinds of load are compared with (one run)."""
    return fessim.simulate(fessim.build_scenario({"duration_s": 1.5})).trace


@pytest.mark.opensim
@pytest.mark.parametrize("kind", ["viscous", "bushing"])
def test_load_opposes_the_crank_in_proportion_to_its_velocity(kind, free_trace):
    loaded = fessim.simulate(fessim.build_scenario({"duration_s": 1.5, "environment": {
        "load": {"kind": kind, "damping_n_m_s_rad": 3.0}}})).trace
    free = free_trace
    moving = loaded.crank_velocity_rad_s > 0.5
    ratio = loaded.load_torque_n_m[moving] / loaded.crank_velocity_rad_s[moving]
    assert ratio.to_numpy() == pytest.approx(-3.0, rel=1e-6)
    # the controller must work harder against the load
    assert loaded.command.mean() > free.command.mean()


@pytest.mark.opensim
def test_viscous_load_brakes_the_crank_in_open_loop():
    from fessim.sim.opensim_plant import OpenSimPlant

    def coast(torque_n_m):
        plant = OpenSimPlant(cycling.build_tricycle(), {}, 1e-4, cycling.pedal_gap_m,
                      extra_actuators=(cycling.LOAD_ACTUATOR,))
        plant.apply({}, {cycling.LOAD_ACTUATOR: torque_n_m})
        plant.advance(0.2)
        return cycling.observe(plant.model, plant.state).crank_velocity_rad_s

    # the actuator's control is the forward-positive torque: negative brakes, positive drives
    assert coast(-20.0) < coast(0.0) < coast(20.0)


def segment_lengths_m_and_mass_kg(model):
    """Hip-knee and knee-ankle distances (m) in the default pose, total mass (kg)."""
    state = model.initSystem()
    for i in range(model.getCoordinateSet().getSize()):
        model.getCoordinateSet().get(i).setLocked(state, False)
        model.getCoordinateSet().get(i).setValue(state, 0.0, False)
    model.realizePosition(state)

    def centre(joint):
        p = model.getJointSet().get(joint).getChildFrame().getPositionInGround(state)
        return [p.get(i) for i in range(3)]

    return (math.dist(centre("hip_r"), centre("knee_r")), math.dist(centre("knee_r"), centre("ankle_r")),
            model.getTotalMass(state))


@pytest.mark.opensim
def test_scaling_changes_lengths_and_mass_by_the_requested_factors():
    import opensim as osim

    from fessim.exercises.subjects import scale_model

    base = osim.Model(cycling.base_model_path())
    thigh, shank, _ = segment_lengths_m_and_mass_kg(base)
    scaled = osim.Model(cycling.base_model_path())
    scale_model(scaled, 1.90 / 1.80, 90.0)
    scaled_thigh, scaled_shank, mass = segment_lengths_m_and_mass_kg(scaled)
    assert scaled_thigh / thigh == pytest.approx(1.90 / 1.80, rel=1e-6)
    assert scaled_shank / shank == pytest.approx(1.90 / 1.80, rel=1e-6)
    assert mass == pytest.approx(90.0, rel=1e-9)
    fibre = scaled.getMuscles().get("vasti_r").getOptimalFiberLength()
    assert fibre / base.getMuscles().get("vasti_r").getOptimalFiberLength() == pytest.approx(1.90 / 1.80, rel=1e-3)


@pytest.mark.opensim
def test_default_mass_keeps_the_base_body_mass_index():
    def body_mass_kg(options):
        model = cycling.build_tricycle(options)
        equipment = {"crankset", "pedal_r", "pedal_l", "foot_support_r", "foot_support_l"}
        bodies = model.getBodySet()
        return sum(bodies.get(i).getMass() for i in range(bodies.getSize())
                   if bodies.get(i).getName() not in equipment)

    base_mass = body_mass_kg(cycling.TricycleOptions())
    assert body_mass_kg(cycling.TricycleOptions(height_m=1.70)) == pytest.approx(base_mass * (1.70 / 1.80) ** 2)
    assert body_mass_kg(cycling.TricycleOptions(height_m=1.70, mass_kg=60.0)) == pytest.approx(60.0)


@pytest.mark.opensim
@pytest.mark.parametrize("height_m, table", [(1.70, 1.70), (1.90, 1.90)])
def test_heights_1_70_and_1_90_run_and_assemble_near_tables_5_5_and_5_6(height_m, table):
    run = fessim.simulate(fessim.build_scenario({"duration_s": 1.0, "subject": {"height_m": height_m}}))
    assert run.status == "completed"
    model = cycling.build_tricycle(cycling.TricycleOptions(height_m=height_m))
    state = model.initSystem()
    for name in ("hip_flexion_r", "knee_angle_r", "hip_flexion_l", "knee_angle_l", cycling.CRANK_COORDINATE):
        assembled_deg = math.degrees(model.getCoordinateSet().get(name).getValue(state))
        assert assembled_deg == pytest.approx(cycling.POSE_BY_HEIGHT_M[table][name], abs=3.0), name


@pytest.mark.opensim
def test_a_subject_too_small_for_the_tricycle_is_a_clear_error(tmp_path):
    with pytest.raises(SubjectError, match="feet cannot reach the pedals"):
        fessim.simulate(fessim.build_scenario({"duration_s": 1.0, "subject": {"height_m": 1.2}}),
                        out_dir=tmp_path)
