"""The rowing ergometer: builds, assembles at Table 6.1, stops the knees, rows one open-loop stroke."""

import math

import opensim as osim
import pytest

from fessim.exercises import machines, rowing
from fessim.sim.opensim_plant import OpenSimPlant

osim.Logger.setLevelString("error")

ACCURACY = 1e-5  # tighter is faster on this model (see rowing's module docstring)
CONTROL_PERIOD_S = 0.02


def make_plant() -> OpenSimPlant:
    return OpenSimPlant(rowing.build_ergometer(), {g: rowing.group_muscles(g) for g in rowing.ALL_GROUPS},
                 ACCURACY, rowing.constraint_gap_m,
                 extra_actuators=(rowing.CHAIN_MUSCLE, rowing.ARM_PULL_ACTUATOR))


@pytest.fixture(scope="module")
def assembled():
    return make_plant()


def locked_coordinate_errors(model, state) -> dict[str, float]:
    """How far each Table 6.1 locked coordinate is from its table value (rad)."""
    coordinates = model.getCoordinateSet()
    return {name: abs(coordinates.get(name).getValue(state) - math.radians(value))
            for name, (value, locked) in rowing.TABLE_6_1_POSE.items() if locked}


@pytest.fixture(scope="module")
def stroke():
    """Drive (quadriceps 0.5 for 1 s), arm pull (quadriceps hold, ARM_PULL_FORCE_N for one
    ARM_PULL_STROKE_M, at most 0.8 s), recovery (hamstrings 0.5 for 1.2 s); one row per step."""
    plant = make_plant()
    rows, phase, phase_start_s, pull_start_m = [], "drive", 0.0, None
    for k in range(round(3.0 / CONTROL_PERIOD_S)):
        t_s = k * CONTROL_PERIOD_S
        observation = rowing.observe(plant.model, plant.state)
        if phase == "drive" and t_s >= 1.0:
            phase, phase_start_s, pull_start_m = "pull", t_s, observation.handle_position_m
        elif phase == "pull" and (observation.handle_position_m <= pull_start_m - machines.ARM_PULL_STROKE_M
                                  or t_s - phase_start_s >= 0.8):
            phase, phase_start_s = "recovery", t_s
        elif phase == "recovery" and t_s - phase_start_s >= 1.2:
            break
        quadriceps = 0.0 if phase == "recovery" else 0.5
        pull_n = machines.ARM_PULL_FORCE_N if phase == "pull" else 0.0
        plant.apply({"Q": quadriceps, "H": 0.5 - quadriceps},
                    {rowing.CHAIN_MUSCLE: rowing.CHAIN_EXCITATION, rowing.ARM_PULL_ACTUATOR: pull_n})
        plant.advance(t_s + CONTROL_PERIOD_S)
        knees_deg = [math.degrees(plant.model.getCoordinateSet().get(c).getValue(plant.state))
                     for c in rowing.KNEE_COORDINATES]
        rows.append({"phase": phase,
                     "observation": rowing.observe(plant.model, plant.state),
                     "knee_deg": knees_deg,
                     "knee_limit_n_m": rowing.knee_limit_moments(plant.model, plant.state),
                     "gap_m": plant.constraint_gap_m,
                     "locked_error_rad": max(locked_coordinate_errors(plant.model, plant.state).values())})
    return rows


def phase_rows(stroke, phase):
    return [row for row in stroke if row["phase"] == phase]


@pytest.mark.opensim
def test_assembles_at_table_6_1(assembled):
    model, state = assembled.model, assembled.state
    assert assembled.constraint_gap_m < 1e-6
    coordinates = model.getCoordinateSet()
    for name, (value, _) in rowing.TABLE_6_1_POSE.items():
        expected = value if name in rowing.TRANSLATIONS else math.radians(value)
        assert coordinates.get(name).getValue(state) == pytest.approx(expected, abs=1e-6), name
        assert coordinates.get(name).getLocked(state) == rowing.TABLE_6_1_POSE[name][1], name
    assert not any(coordinates.get(i).getName().startswith("pelvis_") for i in range(coordinates.getSize()))


@pytest.mark.opensim
def test_only_the_eight_leg_muscles_and_the_chain_are_muscles(assembled):
    muscles = assembled.model.getMuscles()
    names = {muscles.get(i).getName() for i in range(muscles.getSize())}
    assert names == set(rowing.LEG_MUSCLES) | {rowing.CHAIN_MUSCLE}
    assert len(rowing.LEG_MUSCLES) == 8
    assert all(muscles.get(i).getConcreteClassName() == "Thelen2003Muscle" for i in range(muscles.getSize()))
    chain = muscles.get(rowing.CHAIN_MUSCLE)
    assert chain.getOptimalFiberLength() == pytest.approx(1.01)
    assert chain.getTendonSlackLength() == pytest.approx(0.30)
    assert chain.getActivation(assembled.state) == pytest.approx(rowing.CHAIN_EXCITATION)


def test_groups_drive_both_legs():
    assert rowing.group_muscles("Q") == ("rect_fem_r", "vas_int_r", "rect_fem_l", "vas_int_l")
    assert rowing.group_muscles("H") == ("bifemlh_r", "bifemsh_r", "bifemlh_l", "bifemsh_l")


@pytest.mark.opensim
def test_ergometer_parts(assembled):
    model, state = assembled.model, assembled.state
    assert math.degrees(model.getCoordinateSet().get("pro_sup_r").getRangeMax()) == pytest.approx(180.0)
    assert math.degrees(model.getCoordinateSet().get("pro_sup_l").getRangeMax()) == pytest.approx(180.0)
    constraints = model.getConstraintSet()
    assert sorted(constraints.get(i).getConcreteClassName() for i in range(constraints.getSize())) == [
        "PointConstraint", "PointConstraint", "WeldConstraint", "WeldConstraint"]
    rail = model.getBodySet().get("ergometer_base").getTransformInGround(state).R()
    rail_x = rail.multiply(osim.Vec3(1, 0, 0))
    assert math.degrees(math.atan2(rail_x.get(1), rail_x.get(0))) == pytest.approx(1.0)
    base_model = osim.Model(rowing.base_model_path())
    original = base_model.getBodySet().get("hand_r").getInertia().getMoments()
    scaled = model.getBodySet().get("hand_r").getInertia().getMoments()
    assert scaled.get(0) == pytest.approx(1000 * original.get(0))
    pull = osim.PointActuator.safeDownCast(model.getForceSet().get(rowing.ARM_PULL_ACTUATOR))
    assert pull.getOptimalForce() == 1.0 and pull.getMinControl() == 0.0  # control = pull in N


@pytest.mark.opensim
def test_observation_at_the_pose(assembled):
    observation = rowing.observe(assembled.model, assembled.state)
    assert observation.seat_position_m == pytest.approx(0.272)
    assert observation.handle_position_m == pytest.approx(0.226)
    assert observation.seat_velocity_m_s == 0.0 and observation.handle_velocity_m_s == 0.0
    assert observation.motion_angle_rad == 0.0


@pytest.mark.opensim
def test_knee_limit_forces_push_back_beyond_the_limits(assembled):
    model = assembled.model
    state = osim.State(assembled.state)
    knee = model.getCoordinateSet().get("knee_angle_r")
    moments = {}
    for knee_deg in (-120.0, -113.0, -70.0, -32.0, -25.0):
        knee.setValue(state, math.radians(knee_deg), False)
        moments[knee_deg] = rowing.knee_limit_moments(model, state)["knee_angle_r"]
    assert moments[-120.0] > 100.0  # beyond -115: pushed towards extension
    assert moments[-25.0] < -100.0  # beyond -30: pushed towards flexion
    assert moments[-113.0] == moments[-70.0] == moments[-32.0] == 0.0


@pytest.mark.opensim
def test_catch_and_handle_pull_seat_positions_are_this_geometrys_knee_stops():
    def seat_with_knees_at(model, knee_deg):
        trial = model.clone()
        for coordinate in rowing.KNEE_COORDINATES:
            trial.updCoordinateSet().get(coordinate).setDefaultValue(math.radians(knee_deg))
            trial.updCoordinateSet().get(coordinate).setDefaultLocked(True)
        state = trial.initSystem()
        assert rowing.constraint_gap_m(trial, state) < 1e-6
        trial.setPropertiesFromState(state)
        return trial, trial.getCoordinateSet().get(rowing.SEAT_COORDINATE).getValue(state)

    model = rowing.build_ergometer()
    _, catch_m = seat_with_knees_at(model, rowing.KNEE_FLEXION_LIMIT_DEG)
    halfway, _ = seat_with_knees_at(model, -70.0)  # the assembler needs a stepping stone
    _, handle_pull_m = seat_with_knees_at(halfway, rowing.KNEE_EXTENSION_LIMIT_DEG)
    assert catch_m == pytest.approx(rowing.CATCH_SEAT_POSITION_M, abs=1e-3)
    assert handle_pull_m == pytest.approx(rowing.HANDLE_PULL_SEAT_POSITION_M, abs=1e-3)


def test_motion_angle_follows_eq_6_1_and_6_2():
    catch_m, handle_pull_m = rowing.CATCH_SEAT_POSITION_M, rowing.HANDLE_PULL_SEAT_POSITION_M
    assert rowing.motion_angle_rad(catch_m, 0.0) == 0.0
    assert rowing.motion_angle_rad(handle_pull_m, 0.0) == pytest.approx(math.pi)
    assert rowing.motion_angle_rad(handle_pull_m, -0.0) == pytest.approx(math.pi)
    middle_m = (catch_m + handle_pull_m) / 2
    assert rowing.motion_angle_rad(middle_m, -0.5) == pytest.approx(math.pi / 2)  # mid-drive
    assert rowing.motion_angle_rad(middle_m, 0.5) == pytest.approx(3 * math.pi / 2)  # mid-recovery
    assert 0.0 <= rowing.motion_angle_rad(catch_m, 1e-17) < 2 * math.pi


@pytest.mark.opensim
def test_quadriceps_drive_the_seat_to_handle_pull(stroke):
    drive = phase_rows(stroke, "drive")
    seats = [row["observation"].seat_position_m for row in drive]
    at_stop = seats.index(min(seats))
    assert all(later < earlier for earlier, later in zip(seats[:at_stop], seats[1:at_stop + 1]))
    assert max(seats[at_stop:]) - min(seats) < 0.005  # little rebound off the stop
    assert seats[-1] == pytest.approx(rowing.HANDLE_PULL_SEAT_POSITION_M, abs=0.005)
    assert min(row["observation"].seat_velocity_m_s for row in drive) < -0.5
    assert min(row["knee_limit_n_m"]["knee_angle_r"] for row in drive) < -10.0  # the stop holds the legs
    assert max(max(row["knee_deg"]) for row in drive) < rowing.KNEE_EXTENSION_LIMIT_DEG + 4.0


@pytest.mark.opensim
def test_the_arm_pull_moves_the_handle_one_stroke_back(stroke):
    pull = phase_rows(stroke, "pull")
    assert len(pull) * CONTROL_PERIOD_S < 0.8
    start_m = stroke[stroke.index(pull[0]) - 1]["observation"].handle_position_m
    travel_m = start_m - pull[-1]["observation"].handle_position_m
    assert travel_m == pytest.approx(machines.ARM_PULL_STROKE_M, abs=0.05)
    for row in pull:  # the quadriceps hold the legs out while the arms pull
        seat_m = row["observation"].seat_position_m
        assert seat_m == pytest.approx(rowing.HANDLE_PULL_SEAT_POSITION_M, abs=0.01)


@pytest.mark.opensim
def test_hamstrings_bring_the_seat_back_to_catch(stroke):
    recovery = phase_rows(stroke, "recovery")
    assert max(row["observation"].seat_velocity_m_s for row in recovery) > 0.5
    assert max(row["observation"].seat_position_m for row in recovery) >= rowing.CATCH_SEAT_POSITION_M - 0.005
    assert max(row["knee_limit_n_m"]["knee_angle_r"] for row in recovery) > 10.0
    assert min(min(row["knee_deg"]) for row in recovery) > rowing.KNEE_FLEXION_LIMIT_DEG - 5.0
    seats = [row["observation"].seat_position_m for row in recovery]
    at_catch = next(i for i, seat_m in enumerate(seats) if seat_m >= rowing.CATCH_SEAT_POSITION_M - 0.005)
    assert all(later > earlier for earlier, later in zip(seats[5:at_catch], seats[6:at_catch + 1]))
    angles = [row["observation"].motion_angle_rad for row in recovery[5:at_catch]]
    assert all(math.pi < angle < 2 * math.pi for angle in angles)


@pytest.mark.opensim
def test_locked_joints_and_constraints_hold_over_the_stroke(stroke):
    assert max(row["locked_error_rad"] for row in stroke) < 1e-9
    assert max(row["gap_m"] for row in stroke) < 1e-4


@pytest.mark.opensim
def test_written_model_loads_and_assembles_in_opensim(tmp_path):
    path = tmp_path / "ergometer.osim"
    rowing.build_ergometer().printToXML(str(path))
    loaded = osim.Model(str(path))
    state = loaded.initSystem()
    assert rowing.constraint_gap_m(loaded, state) < 1e-6
    assert rowing.observe(loaded, state).seat_position_m == pytest.approx(0.272)
    assert loaded.getMuscles().getSize() == 9
