"""fessim compare on hand-made results folders with hand-computed figures."""

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.reporting.compare import CompareError, compare_row
from fessim.store.results_folder import file_record


def fake_run(folder, exercise, duration_s, metabolic_w_kg, work_w_kg, muscle_masses, body_mass):
    folder.mkdir(parents=True)
    time_s = np.arange(round(duration_s / 0.02)) * 0.02
    total_muscle = sum(muscle_masses.values())
    trace = pd.DataFrame({
        "time_s": time_s,
        "stim_Q": np.where(np.arange(len(time_s)) % 2 == 0, 0.4, 0.0),
        "metabolic_total_w_kg": np.full(len(time_s), metabolic_w_kg),
        "work_rate_total_w_kg": np.full(len(time_s), work_w_kg),
        "metabolic_total_w": np.full(len(time_s), metabolic_w_kg * total_muscle),
        "work_rate_positive_w": np.full(len(time_s), work_w_kg * total_muscle),
    })
    trace.to_parquet(folder / "trace.parquet")
    (folder / "scenario.toml").write_text(f'exercise = "{exercise}"\n[controller]\nname = "x"\n')
    (folder / "metrics.json").write_text(json.dumps({
        "status": "completed", "metrics": {}, "trace_rows": len(trace),
        "files": {name: file_record(folder / name) for name in ("trace.parquet", "scenario.toml")},
        "masses": {"muscle_masses_kg": muscle_masses, "body_mass_kg": body_mass}}))
    return folder


def test_rates_per_body_mass_use_the_muscle_masses(tmp_path):
    # 230 W/kg of 3 kg of muscle in a 75.16 kg body: 230 * 3 / 75.16 = 9.18 W/kg (section 7.4)
    folder = fake_run(tmp_path / "row", "rowing", 10.0, 230.0, 46.0, {"a": 1.0, "b": 2.0}, 75.16)
    row = compare_row(folder)
    assert row["window_s"] == "4-9"
    assert row["metabolic_rate_w_kg_body"] == pytest.approx(230 * 3 / 75.16)
    assert row["metabolic_rate_w_kg_body"] == pytest.approx(9.18, abs=0.005)
    assert row["work_rate_w_kg_body"] == pytest.approx(46 * 3 / 75.16)
    assert row["efficiency_percent"] == pytest.approx(20.0)
    assert row["average_stimulation"] == pytest.approx(0.2, abs=0.01)
    assert row["nonzero_average_stimulation"] == pytest.approx(0.4)


def test_cycling_uses_t1_and_a_short_run_is_refused(tmp_path):
    row = compare_row(fake_run(tmp_path / "cyc", "cycling", 20.0, 100.0, 26.51, {"a": 2.0}, 75.16))
    assert row["window_s"] == "14-19" and row["efficiency_percent"] == pytest.approx(26.51)
    with pytest.raises(CompareError, match="before its window"):
        compare_row(fake_run(tmp_path / "short", "cycling", 10.0, 100.0, 20.0, {"a": 2.0}, 75.16))


def test_compare_command_writes_table_and_chart(tmp_path):
    cycling = fake_run(tmp_path / "cyc", "cycling", 20.0, 100.0, 26.51, {"a": 2.0}, 75.16)
    rowing = fake_run(tmp_path / "row", "rowing", 10.0, 230.0, 46.0, {"a": 3.0}, 75.16)
    result = CliRunner().invoke(app, ["compare", str(cycling), str(rowing), "--out", str(tmp_path / "out")],
                                env={"COLUMNS": "250"})
    assert result.exit_code == 0, result.output
    table = pd.read_csv(tmp_path / "out" / "comparison.csv")
    assert list(table.exercise) == ["cycling", "rowing"]
    assert (tmp_path / "out" / "comparison.png").read_bytes()[:4] == b"\x89PNG"
    bad = CliRunner().invoke(app, ["compare", str(tmp_path / "nothing")])
    assert bad.exit_code == 2 and "not a results folder" in bad.output


def test_a_failed_comparison_leaves_no_output_folder(tmp_path):
    out = tmp_path / "comparison"
    result = CliRunner().invoke(app, ["compare", str(tmp_path / "no-such-run"), "--out", str(out)])
    assert result.exit_code == 2
    assert not out.exists()
