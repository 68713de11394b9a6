import math

import pytest

from fessim.controllers.contract import Observation
from fessim.controllers.fsc import CrankAngleFSC, in_window


def at(angle_deg: float) -> Observation:
    return Observation(time_s=0.0, crank_angle_rad=math.radians(angle_deg), crank_velocity_rad_s=0.0)


@pytest.mark.parametrize("angle, inside", [
    (250.0, True), (300.0, True), (359.9, True), (0.0, True), (45.0, True), (90.0, True),
    (90.1, False), (180.0, False), (249.9, False),
])
def test_window_wraps_through_360(angle, inside):
    assert in_window(angle, 250.0, 90.0) is inside


def test_window_written_past_360_is_the_same_arc():
    # QH-PI 1's RQ window [323.72, 367.61] is 323.72..360 and 0..7.61
    assert in_window(5.0, 323.72, 367.61)
    assert in_window(330.0, 323.72, 367.61)
    assert not in_window(10.0, 323.72, 367.61)
    assert not in_window(300.0, 323.72, 367.61)


def test_left_leg_is_right_leg_delayed_by_180():
    fsc = CrankAngleFSC({"RQ": (250.0, 90.0), "RH": (20.0, 220.0)})
    # left windows: LQ [430, 270] = 70..270, LH [200, 400] = 200..360 and 0..40
    assert fsc.active_groups(10.0) == {"RQ", "LH"}
    assert fsc.active_groups(30.0) == {"RQ", "RH", "LH"}
    assert fsc.active_groups(60.0) == {"RQ", "RH"}
    assert fsc.active_groups(100.0) == {"RH", "LQ"}
    assert fsc.active_groups(230.0) == {"LQ", "LH"}
    assert fsc.active_groups(260.0) == {"RQ", "LQ", "LH"}
    assert fsc.active_groups(280.0) == {"RQ", "LH"}


def test_positive_command_goes_to_active_groups_only_and_is_clipped():
    fsc = CrankAngleFSC({"RQ": (250.0, 90.0), "RH": (20.0, 220.0)})
    assert fsc.step(at(100.0), 0.4) == {"RQ": 0.0, "LQ": 0.4, "RH": 0.4, "LH": 0.0}
    assert fsc.step(at(100.0), 1.7)["LQ"] == 1.0
    assert set(fsc.step(at(100.0), -0.5).values()) == {0.0}


@pytest.mark.parametrize("window", [(-10.0, 90.0), (400.0, 20.0), (10.0, 400.0)])
def test_window_outside_0_360_is_rejected(window):
    with pytest.raises(ValueError, match="outside"):
        CrankAngleFSC({"RQ": window})


def test_unknown_group_is_rejected():
    with pytest.raises(ValueError, match="RQ, RH or RG"):
        CrankAngleFSC({"LQ": (0.0, 90.0)})
