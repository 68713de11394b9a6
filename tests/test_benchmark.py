"""`fessim benchmark controllers` on a small matrix: the table comes from real runs (reduced engine,
20 s), its charge and saturation read from the traces, and a rerun reuses the finished runs."""

import math

import pandas as pd
import pytest
from typer.testing import CliRunner

import fessim.reporting.benchmark as bench
from fessim.cli.main import app

pytestmark = pytest.mark.opensim  # the reduced engine reduces the built model (cached)


def test_small_matrix_from_real_runs(tmp_path, monkeypatch):
    out = tmp_path / "bench"
    table = bench.benchmark({"qh-manual": "qh-manual"}, ["default", "ding2007"], out, engine="reduced",
                            base={"duration_s": 20.0})
    assert table.status.tolist() == ["completed", "completed"]
    default, ding = table.to_dict("records")
    assert math.isnan(default["charge_per_turn_uc"]) and ding["charge_per_turn_uc"] > 0
    trace = pd.read_parquet(out / "runs" / "qh-manual" / "ding2007" / "trace.parquet")
    assert ding["saturated_fraction"] == bench.saturated_fraction(trace)
    knees = trace[["knee_moment_r_n_m", "knee_moment_l_n_m"]].abs().to_numpy().max()
    assert ding["peak_knee_moment_n_m"] == pytest.approx(knees) and knees > 100.0
    assert 0 < ding["t1_rmse_deg_s"] < 200 and default["t1_rmse_deg_s"] < ding["t1_rmse_deg_s"]
    assert (out / "benchmark.png").stat().st_size > 0
    assert "| qh-manual | ding2007 |" in (out / "benchmark.md").read_text()

    monkeypatch.setattr(bench, "simulate", lambda *a, **k: pytest.fail("a finished run was simulated again"))
    again = bench.benchmark({"qh-manual": "qh-manual"}, ["default", "ding2007"], out, engine="reduced",
                            base={"duration_s": 20.0})
    pd.testing.assert_frame_equal(again, table)


def test_charge_per_turn_by_hand():
    trace = pd.DataFrame({"current_ma_RQ": [50.0, 0.0], "pulse_width_us_RQ": [300.0, 0.0],
                          "frequency_hz_RQ": [33.0, 0.0], "crank_velocity_rad_s": [math.pi, math.pi]})
    # 50 mA x 300 us x 33 Hz x 0.02 s = 9.9 uC over (2 pi x 0.02) / 2 pi = 0.02 turns
    assert bench.charge_per_turn_uc(trace, 0.02) == pytest.approx(9.9 / 0.02)


def test_cli_refuses_an_unknown_variation(tmp_path):
    result = CliRunner().invoke(app, ["benchmark", "controllers", "--variation", "moon", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "moon" in result.output


def test_a_variation_that_does_not_apply_to_the_drive_is_refused_before_any_run(tmp_path):
    # the thesis's fatigue scales the excitation: under ding2007 its own fatigue is the variation instead
    assert "fatigue-tr30" not in bench.applicable_variations({"stimulation": {"model": "ding2007"}})
    assert "ding-fatigue-x2" in bench.applicable_variations({"stimulation": {"model": "ding2007"}})
    assert "fatigue-tr30" in bench.applicable_variations({})
    assert "ding-fatigue-x2" in bench.applicable_variations({"stimulation": {"model": "hmed2018"}})  # a Ding model
    assert "ding-fatigue-x2" not in bench.applicable_variations({}) + bench.applicable_variations(
        {"stimulation": {"model": "veltink-riener"}})
    out = tmp_path / "bench"
    result = CliRunner().invoke(app, ["benchmark", "controllers", "--stimulation", "ding2007", "--controller",
                                      "qh-manual", "--retune", "qh-manual", "--variation", "fatigue-tr30",
                                      "--out", str(out)])
    assert result.exit_code == 2
    assert "qh-manual on variation 'fatigue-tr30'" in result.output and "environment.fatigue" in result.output
    assert not (out / "retune").exists() and not (out / "runs").exists()
