import pytest

from fessim.controllers.contract import Observation
from fessim.controllers.pid import PIDController


def moving(velocity_rad_s: float) -> Observation:
    return Observation(time_s=0.0, crank_angle_rad=0.0, crank_velocity_rad_s=velocity_rad_s)


def test_proportional_and_integral_terms():
    pi = PIDController(kp=2.0, ki=1.0, control_period_s=0.02)
    pi.reset(moving(0.0))
    # e = 0.1 rad/s: u = 2 * 0.1 + 1 * (0.1 * 0.02) = 0.202
    assert pi.step(0.0, moving(3.39), 3.49) == pytest.approx(0.202)
    # second step, same error: integral 0.004 -> u = 0.204
    assert pi.step(0.02, moving(3.39), 3.49) == pytest.approx(0.204)


def test_disabled_while_output_is_negative():
    pi = PIDController(kp=2.0, ki=1.0)
    pi.reset(moving(0.0))
    assert pi.step(0.0, moving(4.0), 3.49) == 0.0


def test_integral_does_not_wind_up_at_saturation():
    pi = PIDController(kp=2.0, ki=1.0, control_period_s=0.02)
    pi.reset(moving(0.0))
    for k in range(500):  # 10 s far below the reference: output saturated at 1
        assert pi.step(k * 0.02, moving(0.0), 3.49) == 1.0
    assert pi.integral_rad == 0.0
    # as soon as the velocity passes the reference the output leaves saturation
    assert pi.step(10.0, moving(3.6), 3.49) == 0.0


def test_integral_does_not_wind_down_while_disabled():
    pi = PIDController(kp=2.0, ki=1.0, control_period_s=0.02)
    pi.reset(moving(0.0))
    pi.step(0.0, moving(3.0), 3.49)
    stored = pi.integral_rad
    for k in range(100):
        pi.step(k * 0.02, moving(5.0), 3.49)
    assert pi.integral_rad == pytest.approx(stored)


def test_reset_clears_the_integral():
    pi = PIDController()
    pi.step(0.0, moving(3.0), 3.49)
    pi.reset(moving(0.0))
    assert pi.integral_rad == 0.0


@pytest.mark.parametrize("kwargs", [{"kp": -1.0}, {"ki": -0.1}, {"u_min": 1.0, "u_max": 0.0}])
def test_bad_gains_are_rejected(kwargs):
    with pytest.raises(ValueError):
        PIDController(**kwargs)


def test_derivative_term_acts_on_the_change_of_error():
    pid = PIDController(kp=0.0, ki=0.0, kd=0.07, u_min=-1.0, control_period_s=0.02)
    pid.reset(moving(0.0))
    assert pid.step(0.0, moving(3.39), 3.49) == 0.0  # no derivative on the first step
    # e goes 0.1 -> 0.2 rad/s in 0.02 s: de/dt = 5 rad/s^2, u = 0.07 * 5 = 0.35
    assert pid.step(0.02, moving(3.29), 3.49) == pytest.approx(0.35)
    # e back to 0.1: de/dt = -5, u = -0.35
    assert pid.step(0.04, moving(3.39), 3.49) == pytest.approx(-0.35)


def test_pid_sums_its_three_terms():
    pid = PIDController(kp=0.67, ki=1.01, kd=0.07, control_period_s=0.02)
    pid.reset(moving(0.0))
    pid.step(0.0, moving(3.39), 3.49)  # e = 0.1, integral 0.002
    # e = 0.15: P 0.1005, I 1.01 * 0.005 = 0.00505, D 0.07 * 2.5 = 0.175
    assert pid.step(0.02, moving(3.34), 3.49) == pytest.approx(0.1005 + 0.00505 + 0.175)
