"""Tricycle presets: the lab's bodies (Model/FESCyclingModel.osim) by name, fessim's by default."""

import pytest

from fessim.config.scenario import ScenarioError, build_scenario
from fessim.controllers.contract import Observation
from fessim.exercises import cycling, exercise_for
from fessim.inputs import build
from fessim.inputs.modifications import Environment


def bodies_of(model):
    bodies = model.getBodySet()
    out = {}
    for name in cycling.EQUIPMENT_BODIES:
        if not bodies.contains(name):  # the flywheel: the ergometer's only
            continue
        body = bodies.get(name)
        inertia = body.getInertia().getMoments()
        out[name] = (body.getMass(), tuple(inertia.get(i) for i in range(3)))
    return out


@pytest.mark.opensim
def test_lab_2016_builds_the_lab_release_bodies():
    bodies = bodies_of(cycling.build_tricycle(cycling.TricycleOptions(tricycle="lab-2016", drivetrain_inertia_kg_m2=1.0)))
    assert bodies["crankset"] == (2.0, (1.0, 1.0, 1.0))
    for side in "rl":
        assert bodies[f"pedal_{side}"] == (0.5, (1.0, 1.0, 1.0))
        assert bodies[f"foot_support_{side}"] == (0.25, (1.0, 1.0, 1.0))


@pytest.mark.opensim
def test_default_tricycle_is_unchanged():
    bodies = bodies_of(cycling.build_tricycle())
    assert bodies["crankset"] == (2.0, (1e-2, 1e-2, 2.0))
    assert bodies["pedal_r"] == (0.1, (1e-4,) * 3)


def test_scenario_preset_sets_the_lab_inertia_unless_given():
    assert build_scenario({"equipment": "lab-2016"}).equipment.drivetrain_inertia_kg_m2 == 1.0
    given = build_scenario({"equipment": {"preset": "lab-2016", "drivetrain_inertia_kg_m2": 3.0}})
    assert given.equipment.drivetrain_inertia_kg_m2 == 3.0
    assert given.equipment.tricycle == "lab-2016"
    default = build_scenario({})
    assert default.equipment.tricycle == "fessim" and "preset" not in default.to_dict()["equipment"]
    lab = build_scenario({"equipment": "lab-2016"})
    assert build_scenario(lab.to_dict()).digest() == lab.digest() != default.digest()


@pytest.mark.parametrize("data, field", [({"equipment": "lab-2015"}, "equipment.preset"),
                                         ({"exercise": "rowing", "equipment": "lab-2016"}, "equipment.preset")])
def test_bad_equipment_names_the_field(data, field):
    with pytest.raises(ScenarioError, match=field):
        build_scenario(data)


def test_trike_resistance_is_rolling_resistance_and_chain_loss_at_the_crank():
    # 0.008 x (75.1646 + 20) kg x 9.80665 m/s^2 x 0.254 m x 1 / 0.975 = 1.945 N m
    expected = 0.008 * 95.1646 * 9.80665 * 0.254 / 0.975
    resistance = cycling.RESISTANCES["trike"]
    assert resistance.torque_n_m(cycling.BASE_BODY_MASS_KG, 3.0) == pytest.approx(-expected)
    assert resistance.torque_n_m(cycling.BASE_BODY_MASS_KG, -3.0) == pytest.approx(expected)
    assert resistance.torque_n_m(cycling.BASE_BODY_MASS_KG, 0.01) == 0.0  # still: no torque
    scenario = build_scenario({"equipment": {"resistance": "trike"},
                               "environment": {"load": {"kind": "viscous", "damping_n_m_s_rad": 2.0}}})
    truth = Observation(time_s=0.0, crank_angle_rad=0.0, crank_velocity_rad_s=3.0)
    torque = exercise_for("cycling").actuator_controls(truth, None, Environment(load=build.crank_load(scenario.environment.load)), scenario)
    assert torque[cycling.LOAD_ACTUATOR] == pytest.approx(-2.0 * 3.0 - expected)
    assert build_scenario({}).equipment.resistance is None


@pytest.mark.parametrize("args, message", [(["reproduce", "cycling", "--equipment", "lab"], "not a tricycle preset"),
                                           (["reproduce", "rowing", "--equipment", "lab-2016"], "cycling only")])
def test_reproduce_names_a_bad_equipment_before_running(args, message):
    from typer.testing import CliRunner

    from fessim.cli.main import app

    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2 and message in result.output
