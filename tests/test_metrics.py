import math

import numpy as np
import pandas as pd
import pytest

from fessim.analysis.metrics import first_crossing_time_s, stimulation_averages
from fessim.exercises.cycling_exercise import Cycling

DEG = math.pi / 180


def synthetic_trace() -> pd.DataFrame:
    """30 s at 0.02 s: rises 250 deg/s^2 to 250 deg/s at 1 s, holds 205 in t1, 290 in t2."""
    time_s = np.arange(1500) * 0.02
    reference = np.where(time_s < 20.0, 200.0, 300.0)
    velocity = np.select([time_s <= 1.0, time_s < 2.0, time_s < 20.0],
                         [250.0 * time_s, 250.0, 205.0], 290.0)
    k = np.arange(1500)
    return pd.DataFrame({
        "time_s": time_s,
        "reference_velocity_rad_s": reference * DEG,
        "crank_velocity_rad_s": velocity * DEG,
        "stim_RQ": np.where(k % 4 == 0, 0.5, 0.0),
        "stim_LQ": np.where(k % 4 == 2, 0.5, 0.0),
    })


def test_rise_time_from_10_to_90_percent_of_200_deg_s():
    # 20 deg/s reached at 0.08 s, 180 deg/s at 0.72 s
    assert Cycling().metrics(synthetic_trace())["rise_time_s"] == pytest.approx(0.64, abs=1e-9)


def test_overshoot_is_peak_minus_200_before_the_step():
    metrics = Cycling().metrics(synthetic_trace())
    assert metrics["overshoot_deg_s"] == pytest.approx(50.0)
    assert metrics["overshoot_rad_s"] == pytest.approx(50.0 * DEG)
    assert metrics["overshoot_rpm"] == pytest.approx(50.0 / 6.0)


def test_steady_state_windows():
    metrics = Cycling().metrics(synthetic_trace())
    assert metrics["t1_mean_velocity_deg_s"] == pytest.approx(205.0)
    assert metrics["t1_max_error_deg_s"] == pytest.approx(5.0)
    assert metrics["t1_rmse_deg_s"] == pytest.approx(5.0)
    assert metrics["t1_rmse_rad_s"] == pytest.approx(5.0 * DEG)
    assert metrics["t2_mean_velocity_rpm"] == pytest.approx(290.0 / 6.0)
    assert metrics["t2_max_error_deg_s"] == pytest.approx(10.0)
    assert metrics["t2_rmse_deg_s"] == pytest.approx(10.0)


def test_rmse_and_max_error_of_an_alternating_error():
    trace = synthetic_trace()
    inside = (trace.time_s >= 24.0 - 1e-9) & (trace.time_s <= 29.0 + 1e-9)
    alternating = np.where(np.arange(inside.sum()) % 2 == 0, 303.0, 296.0)
    trace.loc[inside, "crank_velocity_rad_s"] = alternating * DEG
    metrics = Cycling().metrics(trace)
    errors = 300.0 - alternating
    assert metrics["t2_max_error_deg_s"] == pytest.approx(4.0)
    assert metrics["t2_rmse_deg_s"] == pytest.approx(math.sqrt(np.mean(errors**2)))


def test_windows_beyond_the_run_are_nan():
    metrics = Cycling().metrics(synthetic_trace().iloc[:500])  # 10 s
    assert math.isnan(metrics["t1_rmse_deg_s"])
    assert math.isnan(metrics["t2_mean_velocity_deg_s"])


def test_thesis_example_of_a_quarter_cycle_at_0_5():
    # section 5.3: 0.50 during a quarter of a cycle -> nonzero average 0.50, average 0.13 per
    # leg and 0.25 for the two legs
    metrics = Cycling().metrics(synthetic_trace())
    assert metrics["stim_mean_RQ"] == pytest.approx(0.125)
    assert metrics["stim_nonzero_mean_RQ"] == pytest.approx(0.5)
    assert metrics["stim_mean_Q"] == pytest.approx(0.25)
    assert metrics["stim_nonzero_mean_Q"] == pytest.approx(0.5)


def test_helpers_on_edge_cases():
    assert math.isnan(first_crossing_time_s(np.array([0.0, 1.0]), np.array([0.0, 0.5]), 1.0))
    assert stimulation_averages(np.zeros(10)) == (0.0, 0.0)
