"""The reduced plant against OpenSim on the same tricycle: muscles on a prescribed crank motion,
the crank equation at one state, a 2 s open-loop run, and the reduction's cache."""

from __future__ import annotations

import math

import numpy as np
import opensim as osim
import pytest

pytestmark = pytest.mark.opensim  # every test compares with OpenSim

from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.presets import PRESETS
from fessim.exercises import cycling
from fessim.exercises.machines import DEFAULT_DRIVETRAIN_INERTIA_KG_M2
from fessim.sim.reduced import ReducedBatch, ReducedPlant, reduce_model
from fessim.sim.reduced import reduction as reduction_module
from fessim.sim.reduced.batch import kernel_tables
from fessim.sim.reduced.dynamics import remember, stage
from fessim.sim.reduced.prescribed import muscle_trajectory, opensim_trajectory

GROUPS = {g: cycling.group_muscles(g) for g in cycling.ALL_GROUPS}
BUSHING_N_M_S_RAD = 0.5


def tricycle(**options) -> osim.Model:
    return cycling.build_tricycle(cycling.TricycleOptions(**options))


def opensim_plant(model, accuracy: float, drive_points: int | None = None):
    """fessim's OpenSim plant (the referee) on a model."""
    from fessim.sim.opensim_plant import OpenSimPlant

    return OpenSimPlant(model, GROUPS, accuracy, cycling.pedal_gap_m, extra_actuators=(cycling.LOAD_ACTUATOR,),
                        drive_points=drive_points)


def bypassed(model: osim.Model) -> osim.Model:
    """The model with the driven muscles' activation dynamics bypassed, as under an FES model."""
    from fessim.sim.opensim_plant import bypass_activation_dynamics

    bypass_activation_dynamics(model, cycling.DRIVEN_MUSCLES)
    return model


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("reduced_cache")


@pytest.fixture(scope="module")
def reduction(cache_dir):
    return reduce_model(tricycle(), cache_dir=cache_dir)


def held_inputs(model, level: float) -> None:
    """Every muscle's excitation held at `level` by a PrescribedController."""
    controller = osim.PrescribedController()
    for i in range(model.getMuscles().getSize()):
        muscle = model.getMuscles().get(i)
        controller.addActuator(muscle)
        controller.prescribeControlForActuator(muscle.getName(), osim.Constant(level))
    model.addController(controller)


def test_muscles_follow_opensim_on_a_prescribed_crank(reduction):
    """Fibre length and tendon force of every muscle within 1e-4 of OpenSim's (relative; forces
    below 1e-3 F_iso compared to 1e-3 F_iso) over one second at 450 deg/s, through the switches of
    gastroc's, rect_fem's and vasti's conditional path points."""
    q0_rad, speed_rad_s, level = 0.13164497932633598, -math.radians(450.0), 0.5
    times_s = np.arange(1, 51) * 0.02
    fibre0, activation0, fibre, tendon = opensim_trajectory(
        tricycle(), cycling.CRANK_COORDINATE, reduction.muscle_names, q0_rad, speed_rad_s, level, times_s)
    reduced_fibre, reduced_tendon = muscle_trajectory(
        reduction, q0_rad, speed_rad_s, fibre0, activation0, np.full(len(fibre0), level), times_s, 100)
    floor_n = 1e-3 * reduction.parameters[:, 0]
    assert np.max(np.abs(reduced_fibre - fibre) / fibre) < 1e-4
    assert np.max(np.abs(reduced_tendon - tendon) / np.maximum(np.abs(tendon), floor_n)) < 1e-4


def with_probes(model: osim.Model) -> osim.Model:
    """The model with fessim's Umberger 2010 probes on the driven muscles."""
    from fessim.sim.metabolics import add_metabolics_probe

    add_metabolics_probe(model, cycling.DRIVEN_MUSCLES)
    return model


def moving_state(cache_dir, level: float, load_n_m: float, **options):
    """A reduced plant 0.3 s into a run with every muscle's input at `level`, and OpenSim's model
    (bushing, probes, the same inputs and load, other TricycleOptions) set to its state."""
    options = {"bushing_damping_n_m_s_rad": BUSHING_N_M_S_RAD, **options}
    reduction = reduce_model(with_probes(tricycle(**options)), cache_dir=cache_dir)
    batch = ReducedBatch(reduction, 1)
    batch.hold(np.full((1, len(reduction.muscle_names)), level))
    batch.advance(0.3)  # moving, fibres and activations off their initial values
    model = with_probes(tricycle(**options))
    held_inputs(model, level)
    load = osim.PrescribedController()
    load.addActuator(model.getActuators().get(cycling.LOAD_ACTUATOR))
    load.prescribeControlForActuator(cycling.LOAD_ACTUATOR, osim.Constant(load_n_m))
    model.addController(load)
    state = model.initSystem()
    model.setStateVariableValues(state, osim.Vector(batch.state_values(0).tolist()))
    return reduction, batch, model, state


@pytest.mark.parametrize("rigid", [(), ("vasti", "glut_max", "iliopsoas")])
def test_crank_acceleration_is_opensims(cache_dir, rigid):
    """At a moving state with every muscle active, a load and a bushing, the kernel's crank
    acceleration is OpenSim's: every force OpenSim applies is applied (also with some muscles'
    tendons rigid, whose forces then depend on the crank's speed)."""
    load_n_m = 3.0
    reduction, batch, model, state = moving_state(cache_dir, 0.4, load_n_m, rigid_tendon_muscles=rigid)
    assert reduction.damping_n_m_s_rad == BUSHING_N_M_S_RAD
    muscles = len(reduction.muscle_names)
    y = batch.states[0].copy()
    dy, muscles_part = np.empty_like(y), np.empty_like(y)
    stage(y, batch.time_s, 0.0, kernel_tables(reduction), np.zeros(1), np.full((muscles, 1), 0.4),
          -load_n_m, np.zeros(muscles), np.zeros(muscles), np.zeros(1), dy, muscles_part)
    model.realizeAcceleration(state)
    opensim_rad_s2 = model.getCoordinateSet().get(cycling.CRANK_COORDINATE).getAccelerationValue(state)
    assert abs(y[1]) > 0.5  # rad/s: the crank turns
    assert dy[1] == pytest.approx(opensim_rad_s2, rel=1e-6, abs=1e-6)
    # ReducedPlant.record's bushing torque, forward-positive, is Cycling.record's
    assert reduction.damping_n_m_s_rad * y[1] == pytest.approx(cycling.bushing_torque_n_m(model, state), rel=1e-9)


def test_metabolic_probes_are_opensims(cache_dir):
    """Every Umberger 2010 probe fessim adds (total and each term alone), per muscle, as OpenSim's
    computeProbeInputs at the same moving state, excitation ahead of activation."""
    reduction, batch, model, state = moving_state(cache_dir, 0.4, 0.0)
    model.realizeDynamics(state)
    reduced = batch.probe_inputs()
    assert len(reduced) == 4
    for i in range(model.getProbeSet().getSize()):
        probe = osim.Umberger2010MuscleMetabolicsProbe.safeDownCast(model.getProbeSet().get(i))
        expected = probe.computeProbeInputs(state).to_numpy()
        assert reduced[probe.getName()][0] == pytest.approx(expected, rel=1e-6, abs=1e-9)
    assert np.ptp(reduced["umberger2010_heat_sl"][0][2:]) > 1.0  # the muscles differ: not all at a floor


def test_the_loops_reads_in_one_call_are_the_pieces(cache_dir):
    """The loop's reads of a reduced plant come from one compiled call (sim.reduced.reads): the energetics row is
    the probes' values (checked against OpenSim above) per kg of the probes' masses and summed, the activations are
    the batch's, and the knee moment is JointMomentColumns' (checked by hand in test_knee_moments) of the tendon
    forces."""
    from fessim.sim.metabolics import PROBES
    from fessim.sim.reduced.joint_moments import JointMomentColumns
    from fessim.sim.reduced.outputs import TENDON_FORCE_N
    from fessim.sim.reduced.reads import StateReader

    muscles = tuple(cycling.DRIVEN_MUSCLES)
    plant = ReducedPlant(with_probes(tricycle()), GROUPS, ignore_activation_dynamics=False, cache_dir=cache_dir,
                         metabolics_muscles=muscles)
    plant.apply({group: 0.4 for group in GROUPS})
    plant.advance(0.3)
    row, probes, masses_kg = plant.energetics(), plant.probe_inputs(), plant.masses["muscle_masses_kg"]
    for kind, (probe, _) in PROBES.items():
        power_w = probes[probe][2:]  # the probe's muscles, in the order they were added
        for muscle, muscle_w in zip(muscles, power_w):
            assert row[f"{kind}_{muscle}_w_kg"] == pytest.approx(muscle_w / masses_kg[muscle], rel=1e-12)
        assert row[f"{kind}_total_w_kg"] == pytest.approx(power_w.sum() / sum(masses_kg.values()), rel=1e-12)
    assert row["metabolic_total_w"] == pytest.approx(probes[PROBES["metabolic"][0]][0], rel=1e-12)
    assert row["work_rate_positive_w"] == pytest.approx(probes[PROBES["work_rate"][0]][0], rel=1e-12)
    assert row["metabolic_total_w"] > 10.0 and row["work_rate_negative_w"] <= 0.0
    activations = plant.activations()
    assert all(0.1 < a < 0.45 for a in activations.values())  # rising towards 0.4
    reduction, batch, _, _ = moving_state(cache_dir, 0.4, 0.0)
    knee = JointMomentColumns(reduction, {"knee_moment_r_n_m": "knee_angle_r"})
    reads = StateReader(batch, None, knee.tables, [0, 1])()
    expected = knee(batch.states[0, 0], np.ascontiguousarray(batch.muscle_outputs()[0, :, TENDON_FORCE_N]))
    assert reads.joint_moments.tolist() == [expected["knee_moment_r_n_m"]]
    assert abs(expected["knee_moment_r_n_m"]) > 1.0  # N m: the muscles pull about the knee
    assert reads.activations.tolist() == batch.activations()[0, :2].tolist()
    assert reads.energetics.size == 0


def run_open_loop(plant, observe, duration_s: float, profile: bool = False, points: int = 3) -> np.ndarray:
    """Constant command 0.5 through QHG-PI's windows; crank velocity (rad/s) at each control
    instant. profile: drive through 3-point piecewise-linear profiles ramping from the previous
    level to the new one in 5 ms, as an FES model's force; with points > 3, ramping over the whole period
    through that many evenly spaced points (the FES layer's 4 ms updates at 6)."""
    preset = PRESETS["qhg-pi"]
    fsc = CrankAngleFSC(preset.windows_deg, opposing_gain=preset.opposing_gain, opposing_groups=preset.opposing_groups)
    velocities = []
    previous = {g: 0.0 for g in GROUPS}
    for k in range(round(duration_s / 0.02)):
        observation = observe()
        velocities.append(observation.crank_velocity_rad_s)
        stimulation = fsc.step(observation, 0.5)
        levels = {g: stimulation.get(g, 0.0) for g in GROUPS}
        t0_s, t1_s = k * 0.02, (k + 1) * 0.02
        if profile and points > 3:
            ramp = np.linspace(0.0, 1.0, points)
            plant.apply_profile(list(t0_s + ramp * 0.02), {g: list(previous[g] + (levels[g] - previous[g]) * ramp)
                                                           for g in GROUPS}, {cycling.LOAD_ACTUATOR: 0.0})
        elif profile:
            plant.apply_profile([t0_s, t0_s + 0.005, t1_s], {g: [previous[g], levels[g], levels[g]] for g in GROUPS},
                                {cycling.LOAD_ACTUATOR: 0.0})
        else:
            plant.apply(levels, {cycling.LOAD_ACTUATOR: 0.0})
        plant.advance(t1_s)
        previous = levels
    return np.array(velocities)


def test_open_loop_two_seconds_like_opensim(cache_dir):
    """2 s of open loop, excitation mode: crank velocity within 0.1 deg/s RMS of OpenSim at
    accuracy 1e-6 with the default integrator (ARK4 10 ms, measured 0.052 deg/s) and within
    0.01 with the RK4 1 ms referee (measured 0.0013); OpenSim's own default settings are 0.3-0.6
    deg/s off such a reference over 30 s, so both leave the reduction well inside OpenSim's spread."""
    reference = opensim_plant(tricycle(), 1e-6)
    opensim_rad_s = run_open_loop(reference, lambda: cycling.observe(reference.model, reference.state), 2.0)
    assert np.degrees(opensim_rad_s[-1]) > 100.0  # the crank was driven, not resting
    for method, bound_deg_s in (("ark", 0.1), ("ark4", 0.1), ("rk4", 0.01)):
        reduced = ReducedPlant(tricycle(), GROUPS, ignore_activation_dynamics=False, cache_dir=cache_dir,
                               method=method)
        reduced_rad_s = run_open_loop(reduced, reduced.observe, 2.0)
        assert np.degrees(np.sqrt(np.mean((reduced_rad_s - opensim_rad_s) ** 2))) < bound_deg_s, method
    assert reduced.state_values().shape == (len(reference.state_labels),)
    assert reduced.state_labels == reference.state_labels


def test_fes_mode_two_seconds_like_opensim(cache_dir):
    """Activation bypassed and driven through piecewise-linear profiles (FES model mode): crank
    velocity within 0.25 deg/s RMS of OpenSim at 1e-6 with the default integrator (measured 0.145
    deg/s: the 5 ms ramp from rest to 0.5 is a stiff transient) and 0.02 with the RK4 referee
    (measured 0.0048), and the same activations at the end."""
    reference = opensim_plant(bypassed(tricycle()), 1e-6, drive_points=3)
    opensim_rad_s = run_open_loop(reference, lambda: cycling.observe(reference.model, reference.state), 2.0,
                                  profile=True)
    for method, bound_deg_s in (("ark", 0.25), ("ark4", 0.25), ("rk4", 0.02)):
        reduced = ReducedPlant(bypassed(tricycle()), GROUPS, ignore_activation_dynamics=True, cache_dir=cache_dir,
                               method=method)
        reduced_rad_s = run_open_loop(reduced, reduced.observe, 2.0, profile=True)
        assert np.degrees(np.sqrt(np.mean((reduced_rad_s - opensim_rad_s) ** 2))) < bound_deg_s, method
        assert reduced.activations() == pytest.approx(reference.activations(), abs=1e-12)
    assert max(reduced.activations().values()) == pytest.approx(0.5)


def test_fes_layer_steps_take_ark3_as_close_to_opensim(cache_dir):
    """The FES layer's drive: a breakpoint every 4 ms (here ramping over each period), so every step is 4 ms and the
    default takes ARK3 on them: within 0.1 deg/s RMS of OpenSim at 1e-6 over 2 s (measured 0.049; ARK4 on the same
    steps 0.032, RK4 0.0024), at about 600 deg/s; ARK3 is what the default integrated."""
    reference = opensim_plant(bypassed(tricycle()), 1e-6, drive_points=6)
    opensim_rad_s = run_open_loop(reference, lambda: cycling.observe(reference.model, reference.state), 2.0,
                                  profile=True, points=6)
    runs = {}
    for method, bound_deg_s in (("ark", 0.1), ("ark3", 0.1), ("ark4", 0.1), ("rk4", 0.01)):
        reduced = ReducedPlant(bypassed(tricycle()), GROUPS, ignore_activation_dynamics=True, cache_dir=cache_dir,
                               method=method)
        runs[method] = run_open_loop(reduced, reduced.observe, 2.0, profile=True, points=6)
        assert np.degrees(np.sqrt(np.mean((runs[method] - opensim_rad_s) ** 2))) < bound_deg_s, method
    assert np.array_equal(runs["ark"], runs["ark3"]) and not np.array_equal(runs["ark"], runs["ark4"])


def test_cache_is_reused_and_rebuilt_when_the_model_changes(cache_dir, monkeypatch):
    reduce_model(tricycle(), cache_dir=cache_dir)  # built by the fixture or here

    def no_build(*args, **kwargs):
        raise AssertionError("rebuilt a cached reduction")

    original = reduction_module.build_reduction
    monkeypatch.setattr(reduction_module, "build_reduction", no_build)
    reduce_model(tricycle(), cache_dir=cache_dir)
    builds = []
    monkeypatch.setattr(reduction_module, "build_reduction", lambda *a, **k: builds.append(1) or original(*a, **k))
    added_kg_m2 = 0.25
    heavier = reduce_model(tricycle(drivetrain_inertia_kg_m2=DEFAULT_DRIVETRAIN_INERTIA_KG_M2 + added_kg_m2),
                           cache_dir=cache_dir)
    assert builds == [1]
    # freshly built, its tables are C-ordered as a loaded one's (numba compiles once per layout)
    assert [name for name, value in vars(heavier).items() if isinstance(value, np.ndarray)
            and not value.flags.c_contiguous] == []
    base = reduce_model(tricycle(), cache_dir=cache_dir)
    assert heavier.inertia[:, 0] - base.inertia[:, 0] == pytest.approx(np.full(base.inertia.shape[0], added_kg_m2))


def test_bypassed_activation_must_match_the_model(cache_dir):
    with pytest.raises(ValueError, match="ignore_activation_dynamics"):
        ReducedPlant(tricycle(), GROUPS, ignore_activation_dynamics=True, cache_dir=cache_dir)


def test_a_batch_steps_independent_plants(reduction):
    """Plants of one batch with different inputs move as each would alone; a reset plant starts over."""
    muscles = len(reduction.muscle_names)
    levels = np.array([np.full(muscles, 0.2), np.full(muscles, 0.6)])
    together = ReducedBatch(reduction, 2)
    together.hold(levels)
    together.advance(0.2)
    for i in range(2):
        alone = ReducedBatch(reduction, 1)
        alone.hold(levels[i:i + 1])
        alone.advance(0.2)
        np.testing.assert_array_equal(alone.states[0], together.states[i])
    assert together.crank_velocity_rad_s()[0] != together.crank_velocity_rad_s()[1]
    together.reset([1])
    np.testing.assert_array_equal(together.states[1], ReducedBatch(reduction, 1).states[0])


@pytest.mark.parametrize("angle_deg", [120.0, 300.0])
def test_reset_at_another_crank_angle_is_opensims(reduction, angle_deg):
    """A plant reset to another crank angle has OpenSim's state there: the legs assembled onto the
    turned crank (fessim.exercises.crank_pose) and the muscles equilibrated."""
    from fessim.exercises.crank_pose import crank_turned_to
    from fessim.sim.opensim_plant import OpenSimPlant

    reference = OpenSimPlant(tricycle(), GROUPS, 1e-6, cycling.pedal_gap_m, extra_actuators=(cycling.LOAD_ACTUATOR,),
                               check_fits=crank_turned_to(angle_deg))
    batch = ReducedBatch(reduction, 1)
    batch.reset([0], math.radians(angle_deg))
    assert batch.crank_angle_rad()[0] == pytest.approx(math.radians(angle_deg), abs=1e-9)
    np.testing.assert_allclose(batch.state_values(0), reference.state_values(), rtol=1e-6, atol=1e-8)


def test_ark4_tableau_is_fourth_order():
    """ARK4(3)6L[2]SA as typed: nodes are the row sums, and every order condition up to 4 holds for
    each part and for their coupling (b.c = 1/2, b.A.c = 1/6, b.c^2 = 1/3, b.(c*A.c) = 1/8,
    b.A.c^2 = 1/12, b.A.B.c = 1/24, b.c^3 = 1/4, for A, B either part)."""
    from fessim.sim.reduced.integration import ARK4_TABLEAU

    explicit, implicit, b, c, diagonal = ARK4_TABLEAU
    assert np.allclose(explicit.sum(axis=1), c, atol=1e-15) and np.allclose(implicit.sum(axis=1), c, atol=1e-15)
    assert np.all(np.triu(explicit) == 0.0) and np.all(np.diag(implicit)[1:] == diagonal) and implicit[0, 0] == 0.0
    assert np.array_equal(implicit[-1], b)  # stiffly accurate
    for a in (explicit, implicit):
        assert [b @ c, b @ a @ c, b @ c ** 2, b @ (c * (a @ c)), b @ a @ c ** 2, b @ c ** 3] == pytest.approx(
            [1 / 2, 1 / 6, 1 / 3, 1 / 8, 1 / 12, 1 / 4], abs=1e-15)
        for other in (explicit, implicit):
            assert b @ a @ other @ c == pytest.approx(1 / 24, abs=1e-15)


def test_ark3_tableau_is_third_order_and_l_stable():
    """ARK3(2)4L[2]SA as typed: nodes the row sums, the order conditions up to 3 for each part (b.c = 1/2,
    b.A.c = 1/6, b.c^2 = 1/3), stiffly accurate, and its implicit part's stability function
    R(z) = 1 + z b.(I - z A)^-1 1 going to 0 as z -> -infinity (L-stable: a stiff fibre is damped in one step)."""
    from fessim.sim.reduced.integration import ARK3_TABLEAU

    explicit, implicit, b, c, diagonal = ARK3_TABLEAU
    assert np.allclose(explicit.sum(axis=1), c, atol=1e-15) and np.allclose(implicit.sum(axis=1), c, atol=1e-15)
    assert np.all(np.triu(explicit) == 0.0) and np.all(np.diag(implicit)[1:] == diagonal) and implicit[0, 0] == 0.0
    assert np.array_equal(implicit[-1], b)
    for a in (explicit, implicit):
        assert [b.sum(), b @ c, b @ a @ c, b @ c ** 2] == pytest.approx([1, 1 / 2, 1 / 6, 1 / 3], abs=1e-15)
    for z in (-1e3, -1e6):  # R(z) falls as 1/z: about 2.9/|z|
        stability = 1 + z * b @ np.linalg.solve(np.eye(len(b)) - z * implicit, np.ones(len(b)))
        assert abs(stability) < 5 / -z


def test_each_newton_start_keeps_its_rate():
    """remember: the solved value is the next start, its rate the change since the last solve per second; a solve
    at the same time keeps the rate, a failed one (NaN) changes nothing."""
    guesses, rates = np.array([0.2, 0.5]), np.array([0.0, 3.0])
    remember.py_func(guesses, rates, 0, 0.25, 0.01)  # 0.05 in 10 ms
    assert guesses[0] == 0.25 and rates[0] == pytest.approx(5.0)
    remember.py_func(guesses, rates, 1, 0.6, 0.0)
    assert guesses[1] == 0.6 and rates[1] == 3.0
    remember.py_func(guesses, rates, 0, math.nan, 0.01)
    assert guesses[0] == 0.25 and rates[0] == pytest.approx(5.0)


def test_a_batch_has_no_rate_before_its_first_solve(reduction):
    """A new or reset plant's Newton starts are not extrapolated (no rate, no time); after a period they are,
    from the last stage's time, the period's end."""
    batch = ReducedBatch(reduction, 2)
    assert np.isnan(batch.guess_time_s).all() and not batch.guess_rates.any()
    batch.hold(np.full((2, len(reduction.muscle_names)), 0.4))
    batch.advance(batch.time_s + 0.02)
    assert batch.guess_time_s == pytest.approx([batch.time_s] * 2, abs=1e-12)
    assert np.abs(batch.guess_rates).max() > 0.1  # 1/s: the fibres move
    batch.reset([1])
    assert np.isnan(batch.guess_time_s[1]) and not batch.guess_rates[1].any() and batch.guess_rates[0].any()


def test_implicit_stage_solves_their_equations(reduction):
    """Each muscle's stage solve: its fibre length x satisfies x = known + hg * (millard.fibre's
    velocity at x), and an activation a = known + hg * (da/dt at a), which while activating is the
    root of 1.5 tau_a a^2 + (0.5 tau_a - 1.5 tau_a known + hg) a - (0.5 tau_a known + hg e) = 0."""
    from fessim.sim.reduced import millard
    from fessim.sim.reduced.implicit import implicit_activation, implicit_fibre

    r = reduction
    hg_s = 0.0025  # a 10 ms step's diagonal
    batch = ReducedBatch(r, 1)
    q = batch.states[0, 0] - 1.0
    for m, name in enumerate(r.muscle_names):
        path_m, _ = millard.path_length(r.length, r.split, r.splits, m, r.step_rad, q)
        known_m = batch.states[0, 2 + m]
        x, velocity, tendon_n, normalised = implicit_fibre(r.parameters, r.curves, r.curve_index, r.curve_x0,
                                                           r.curve_dx, m, known_m, hg_s, path_m, 0.6, 0.0)
        assert x != known_m, name  # the path moved: so does the fibre
        at_x = millard.fibre(r.parameters, r.curves, r.curve_index, r.curve_x0, r.curve_dx, m, x, path_m, 0.6, 0.0)
        # the solve stops under 2e-6 of F_iso (implicit.STAGE_LAST_STEP_BELOW): the fibre damping, 0.1 F_iso per
        # unit of normalised velocity, keeps its velocity within 2e-5 of lopt * vmax
        speed_m_s = r.parameters[m, millard.OPTIMAL_M] * r.parameters[m, millard.VMAX_OPTIMAL_S]
        assert at_x[0] == pytest.approx(velocity, abs=2e-5 * speed_m_s), name
        assert at_x[1] == pytest.approx(tendon_n, abs=2e-6 * r.parameters[m, millard.FISO_N]), name
        assert x == pytest.approx(known_m + hg_s * velocity, rel=1e-12), name
    m = r.muscle_names.index("vasti_r")
    tau_s, known, excitation = r.parameters[m, millard.TAU_ACT_S], 0.2, 0.9
    a = implicit_activation(r.parameters, m, known, hg_s, excitation)
    b_coefficient = 0.5 * tau_s - 1.5 * tau_s * known + hg_s
    root = (-b_coefficient + math.sqrt(b_coefficient ** 2 + 6 * tau_s * (0.5 * tau_s * known + hg_s * excitation))) \
        / (3 * tau_s)
    assert a == pytest.approx(root, rel=1e-12)
    assert known < a < excitation
