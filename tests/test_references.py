import math

import pytest

from fessim.inputs.references import RampReference, StepReference


def test_step_changes_at_its_time():
    step = StepReference(initial_rad_s=1.0, final_rad_s=2.0, change_time_s=20.0)
    assert step(0.0) == 1.0
    assert step(19.98) == 1.0
    assert step(20.0) == 2.0
    assert step(29.98) == 2.0


def test_ramp_follows_eq_4_1():
    ramp = RampReference(math.radians(200), math.radians(300), start_time_s=20.0, end_time_s=22.0)
    assert ramp(10.0) == pytest.approx(math.radians(200))
    # (300 - 200) * (21 - 20) / (22 - 20) + 200 = 250 deg/s
    assert ramp(21.0) == pytest.approx(math.radians(250))
    assert ramp(20.5) == pytest.approx(math.radians(225))
    assert ramp(25.0) == pytest.approx(math.radians(300))
