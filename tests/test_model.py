"""The tricycle model: builds, assembles, keeps Table 5.1's locked joints and the pedals on the crank."""

import math

import opensim as osim
import pytest

from fessim.exercises import cycling
from fessim.sim.opensim_plant import OpenSimPlant


@pytest.fixture(scope="module")
def plant():
    model = cycling.build_tricycle()
    groups = {g: cycling.group_muscles(g) for g in cycling.ALL_GROUPS}
    return OpenSimPlant(model, groups, accuracy=1e-4, constraint_gap_m=cycling.pedal_gap_m,
                 extra_actuators=(cycling.LOAD_ACTUATOR,))


@pytest.mark.opensim
def test_model_has_the_tricycle_and_no_contact(plant):
    model = plant.model
    bodies = {model.getBodySet().get(i).getName() for i in range(model.getBodySet().getSize())}
    assert {"crankset", "pedal_r", "pedal_l", "foot_support_r", "foot_support_l"} <= bodies
    constraints = model.getConstraintSet()
    assert sorted(constraints.get(i).getConcreteClassName() for i in range(constraints.getSize())) == [
        "PointOnLineConstraint", "PointOnLineConstraint"]
    forces = model.getForceSet()
    names = {forces.get(i).getConcreteClassName() for i in range(forces.getSize())}
    assert not names & {"HuntCrossleyForce", "ElasticFoundationForce", "SmoothSphereHalfSpaceForce"}


@pytest.mark.opensim
def test_assembly_puts_the_pedals_on_the_crank_near_table_5_1(plant):
    state = plant.state
    coordinates = plant.model.getCoordinateSet()
    assert plant.constraint_gap_m < 1e-6
    for name in ("hip_flexion_r", "knee_angle_r", "hip_flexion_l", "knee_angle_l", "crankSetToGround"):
        table_deg = cycling.TABLE_5_1_POSE[name][0]
        assert math.degrees(coordinates.get(name).getValue(state)) == pytest.approx(table_deg, abs=3.0)


@pytest.mark.opensim
def test_locked_joints_stay_at_table_5_1_over_a_short_simulation(plant):
    plant.apply({g: 0.3 for g in cycling.ALL_GROUPS})
    max_gap_m = 0.0
    for k in range(1, 26):  # 0.5 s
        plant.advance(k * 0.02)
        max_gap_m = max(max_gap_m, plant.constraint_gap_m)
    state = plant.state
    coordinates = plant.model.getCoordinateSet()
    for name, (value, locked) in cycling.TABLE_5_1_POSE.items():
        if locked:
            expected = value if name in cycling.TRANSLATIONS else math.radians(value)
            assert coordinates.get(name).getValue(state) == pytest.approx(expected, abs=1e-9), name
    assert max_gap_m < 1e-3  # pedals on the crank circle within 1 mm
    for side, sign in (("r", 1.0), ("l", -1.0)):
        pedal = plant.model.getBodySet().get(f"pedal_{side}").getPositionInGround(state)
        assert math.hypot(pedal.get(0), pedal.get(1)) == pytest.approx(cycling.CRANK_ARM_LENGTH_M, abs=1e-3)


def test_crank_angle_follows_the_thesis_convention():
    # coordinate turns counter-clockwise about +Z; forward pedalling is clockwise
    assert math.degrees(cycling.crank_angle_rad(math.radians(-30.0))) == pytest.approx(30.0)
    assert math.degrees(cycling.crank_angle_rad(math.radians(7.5113))) == pytest.approx(352.4887)
    assert math.degrees(cycling.crank_angle_rad(math.radians(-390.0))) == pytest.approx(30.0)
    assert cycling.crank_angle_rad(1e-17) == 0.0  # never 2 pi


@pytest.mark.opensim
def test_written_model_loads_and_assembles_in_opensim(tmp_path):
    path = tmp_path / "tricycle.osim"
    cycling.build_tricycle().printToXML(str(path))
    loaded = osim.Model(str(path))
    state = loaded.initSystem()
    assert cycling.pedal_gap_m(loaded, state) < 1e-6
