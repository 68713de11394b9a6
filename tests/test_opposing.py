"""Opposing-muscle braking (section 5.3.2): a negative command goes to the other leg's group."""

import math

import pytest

from fessim.controllers.contract import Observation
from fessim.controllers.fsc import CrankAngleFSC

QH_PI2 = {"RQ": (237.001, 42.02), "RH": (66.23, 226.38)}  # LQ window: 57.001..222.02
BRAKE = 0.5 * 0.9294


def at(angle_deg):
    return Observation(time_s=0.0, crank_angle_rad=math.radians(angle_deg), crank_velocity_rad_s=0.0)


@pytest.mark.parametrize("angle, braking_group", [
    (0.0, "LQ"), (30.0, "LQ"), (45.0, None), (60.0, "RQ"), (90.0, "RQ"), (150.0, "RQ"),
    (200.0, "RQ"), (230.0, None), (240.0, "LQ"), (270.0, "LQ"), (300.0, "LQ"), (350.0, "LQ"),
])
def test_qh_pi2_brakes_with_the_leg_that_pushes_against_the_motion(angle, braking_group):
    fsc = CrankAngleFSC(QH_PI2, opposing_gain=0.9294, opposing_groups=("Q",))
    stimulation = fsc.step(at(angle), -0.5)
    expected = {g: 0.0 for g in ("RQ", "LQ", "RH", "LH")}
    if braking_group:
        expected[braking_group] = pytest.approx(BRAKE)
    assert stimulation == expected


def test_positive_command_is_unchanged_by_the_opposing_setting():
    fsc = CrankAngleFSC(QH_PI2, opposing_gain=0.9294)
    assert fsc.step(at(0.0), 0.4) == {"RQ": 0.4, "LQ": 0.0, "RH": 0.0, "LH": 0.4}


def test_qhg_brakes_with_quadriceps_and_gluteus_of_the_other_leg():
    windows = {"RQ": (303.0, 41.02), "RH": (60.71, 233.85), "RG": (54.38, 109.29)}
    fsc = CrankAngleFSC(windows, opposing_gain=0.59, opposing_groups=("Q", "G"))
    # 80 deg: RG's window (LQ 123..221 and RQ are not): the left gluteus brakes
    assert {g for g, v in fsc.step(at(80.0), -1.0).items() if v > 0} == {"LG"}
    assert fsc.step(at(80.0), -1.0)["LG"] == pytest.approx(0.59)
    # 250 deg: LG's window 234.38..289.29: the right gluteus brakes
    assert {g for g, v in fsc.step(at(250.0), -1.0).items() if v > 0} == {"RG"}
    # 10 deg: RQ's window: LQ brakes, hamstrings never do
    assert {g for g, v in fsc.step(at(10.0), -1.0).items() if v > 0} == {"LQ"}


def test_without_opposing_gain_a_negative_command_stimulates_nothing():
    fsc = CrankAngleFSC(QH_PI2)
    assert set(fsc.step(at(0.0), -0.5).values()) == {0.0}


def test_opposing_group_needs_a_window():
    with pytest.raises(ValueError, match="no window"):
        CrankAngleFSC(QH_PI2, opposing_gain=0.5, opposing_groups=("G",))
