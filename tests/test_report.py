"""Study report and the thesis's claims, on a synthetic summary and on a tiny real study."""

import pandas as pd
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.execution.study import run_study, study_runs
from fessim.reporting import report
from fessim.reporting.report import POOL_FROM_FIGURES, bar_chart, draw_all
from fessim.thesis.checks import opposing_overshoot_below_50, value
from fessim.thesis.claim import Missing
from fessim.thesis.claims import check_claims, claims_markdown


def summary(rows):
    base = {"subject": "1.80 m", "seed": 0, "status": "completed", "reason": None, "run": "x"}
    return pd.DataFrame([{**base, **row} for row in rows])


def test_a_claim_holds_or_not_from_the_measured_values():
    table = summary([{"controller": "qh-pi2", "environment": e, "overshoot_deg_s": v}
                     for e, v in (("none", 20.0), ("noise", 30.0), ("torque", 10.0))])
    measured, holds = opposing_overshoot_below_50(table)
    assert holds is True and "none 20" in measured
    table.loc[1, "overshoot_deg_s"] = 55.0
    assert opposing_overshoot_below_50(table)[1] is False


def test_failed_or_absent_runs_make_a_claim_unknown_not_false():
    table = summary([{"controller": "qh-pi2", "environment": "none", "overshoot_deg_s": 20.0, "status": "failed"}])
    with pytest.raises(Missing):
        value(table, "qh-pi2", "none", "overshoot_deg_s")
    results = check_claims(table)
    assert all(r.holds is None for r in results)
    assert claims_markdown(results).count("| ? |") == len(results)


def test_bar_chart_skips_metrics_nobody_has(tmp_path):
    table = summary([{"controller": c, "environment": e, "overshoot_deg_s": 1.0}
                     for c in ("a", "b") for e in ("none", "noise")])
    assert bar_chart(table, [("overshoot_deg_s", "overshoot")], "t", tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    assert not bar_chart(table, [("t1_rmse_rad_s", "RMSE")], "t", tmp_path / "b.png")


def test_a_reports_figures_drawn_in_a_pool_are_the_figures_drawn_here(tmp_path, monkeypatch):
    monkeypatch.setattr(report.os, "cpu_count", lambda: 2)  # the pool, even on a machine of one core
    table = summary([{"controller": c, "environment": e, "overshoot_deg_s": 1.0 + i}
                     for i, c in enumerate("abc") for e in ("none", "noise")])
    jobs = [(bar_chart, (table, [("overshoot_deg_s", "overshoot")], f"chart {i}", tmp_path / f"pool-{i}.png"))
            for i in range(POOL_FROM_FIGURES)]
    assert draw_all(jobs) == [True] * POOL_FROM_FIGURES
    for i in range(POOL_FROM_FIGURES):
        assert bar_chart(table, [("overshoot_deg_s", "overshoot")], f"chart {i}", tmp_path / f"here-{i}.png")
        assert (tmp_path / f"pool-{i}.png").read_bytes() == (tmp_path / f"here-{i}.png").read_bytes()


@pytest.mark.dask
@pytest.mark.opensim
def test_report_command_writes_charts_and_links_every_run(tmp_path, dask_scheduler):
    runs = study_runs({"base": {"duration_s": 0.3}, "grid": [{
        "controllers": ["qh-manual", "qh-pi2"],
        "environments": {"none": {}, "noise": {"noise": {"enabled": True}}}}]})
    run_study(runs, tmp_path, scheduler=dask_scheduler)
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 0, result.output
    page = (tmp_path / "report.html").read_text()
    assert page.count("<figure>") == 4
    assert (tmp_path / "report" / "base-performance.png").exists()
    assert (tmp_path / "report" / "base-stimulation.png").exists()

    # a bad entry: one run's trace cut short, and summary.parquet unreadable (summary.csv remains)
    first = pd.read_csv(tmp_path / "summary.csv").run.iloc[0]
    trace = tmp_path / "runs" / first / "trace.parquet"
    trace.write_bytes(trace.read_bytes()[:100])
    (tmp_path / "summary.parquet").write_bytes(b"\xff not parquet")
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 0, result.output
    page = (tmp_path / "report.html").read_text()
    assert page.count("<figure>") == 3 and "1 unreadable" in page
    assert "trace.parquet is not the file the run wrote" in page


def test_report_of_a_folder_without_a_study_is_bad_input(tmp_path):
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "no summary.parquet" in result.output


def test_angle_plots_break_at_each_wrap_instead_of_drawing_across():
    import math

    import numpy as np

    from fessim.analysis.figures import wrapped_degrees

    degrees = wrapped_degrees(pd.Series([math.radians(d) for d in (350.0, 355.0, 2.0, 7.0, 12.0)]))
    assert np.isnan(degrees[2])
    assert degrees[[0, 1, 3, 4]] == pytest.approx([350.0, 355.0, 7.0, 12.0])


def test_a_metric_a_short_run_cannot_measure_says_so_not_missing_run():
    table = summary([{"controller": "qh-pi2", "environment": "none", "overshoot_deg_s": float("nan"),
                      "status": "completed"}])
    with pytest.raises(Missing, match="overshoot_deg_s of qh-pi2 / none / 1.80 m not measured: is the run shorter"):
        value(table, "qh-pi2", "none", "overshoot_deg_s")
    with pytest.raises(Missing, match="run qh-pi1 / none / 1.80 m is not in the study"):
        value(table, "qh-pi1", "none", "overshoot_deg_s")
