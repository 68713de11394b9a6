"""The trace and states are streamed in chunks, and the same scenario gives the same trace twice."""

import hashlib

import numpy as np
import opensim as osim
import pandas as pd
import pytest

import fessim
from fessim.sim.states_file import StatesFile
from fessim.store.trace import TraceRecorder


def _rows(n):
    return [{"time_s": 0.02 * k, "velocity_rad_s": float(k * k), "fsc_state": "RQ" if k % 2 else ""}
            for k in range(n)]


@pytest.mark.parametrize("on_disk", [False, True])
def test_chunks_add_up_to_every_row_in_order(tmp_path, on_disk):
    recorder = TraceRecorder(tmp_path / "trace.parquet" if on_disk else None, chunk_rows=3)
    for row in _rows(10):  # three full chunks and one of a single row
        recorder.append(row)
    trace = recorder.close({"status": "completed"})
    expected = pd.DataFrame(_rows(10))
    pd.testing.assert_frame_equal(trace, expected, check_dtype=False)
    assert trace.attrs == {"status": "completed"}
    if on_disk:
        saved = pd.read_parquet(tmp_path / "trace.parquet")
        pd.testing.assert_frame_equal(saved, trace)
        assert saved.attrs == {"status": "completed"}
        assert sorted(p.name for p in tmp_path.iterdir()) == ["trace.parquet"]  # no partial file left


def test_a_full_chunk_is_on_disk_before_the_run_ends(tmp_path):
    recorder = TraceRecorder(tmp_path / "trace.parquet", chunk_rows=4)
    for row in _rows(9):
        recorder.append(row)
    partial = tmp_path / ".trace.parquet.partial"
    assert partial.stat().st_size > 0  # two chunks written, the third one in memory
    recorder.close()


def test_missing_values_are_nan_and_new_columns_are_refused():
    recorder = TraceRecorder()
    recorder.append({"time_s": 0.0, "x_m": 1.0})
    recorder.append({"time_s": 0.02})
    with pytest.raises(ValueError, match="y_m"):
        recorder.append({"time_s": 0.04, "y_m": 2.0})
    trace = recorder.close()
    assert np.isnan(trace["x_m"].iloc[1])


def test_states_file_opens_in_opensim(tmp_path):
    labels = ["/jointset/a/q/value", "/jointset/a/q/speed"]
    states = StatesFile(tmp_path / "states.sto", "model", labels, chunk_rows=2)
    for k in range(5):
        states.append(0.02 * k, np.array([0.1 * k, 1.0 / 3.0]))
    states.close()
    table = osim.TimeSeriesTable(str(tmp_path / "states.sto"))
    assert list(table.getColumnLabels()) == labels
    assert list(table.getIndependentColumn()) == pytest.approx([0.0, 0.02, 0.04, 0.06, 0.08], abs=0)
    assert table.getMatrix().to_numpy()[4, 0] == 0.1 * 4
    assert table.getMatrix().to_numpy()[2, 1] == 1.0 / 3.0  # 17 digits: read back exactly


@pytest.mark.opensim
def test_the_same_scenario_gives_a_bit_identical_trace_twice(tmp_path):
    scenario = fessim.build_scenario({"duration_s": 0.6, "controller": {"name": "qhg-pi"},
                                      "environment": {"noise": {"enabled": True}}})
    first = fessim.simulate(scenario, out_dir=tmp_path / "a")
    second = fessim.simulate(scenario, out_dir=tmp_path / "b")
    pd.testing.assert_frame_equal(first.trace, second.trace, check_exact=True)
    digest = [hashlib.sha256((tmp_path / run / "trace.parquet").read_bytes()).hexdigest() for run in "ab"]
    assert digest[0] == digest[1]
    states = [(tmp_path / run / "states.sto").read_text() for run in "ab"]
    assert states[0] == states[1] and states[0].count("\n") == 8 + 1 + 31  # header, labels, 31 instants


@pytest.mark.opensim
def test_a_run_with_a_folder_measures_from_the_summary_and_reads_the_rest_when_asked(tmp_path):
    run = fessim.simulate(fessim.build_scenario({"duration_s": 0.2}), out_dir=tmp_path)
    assert "crank_velocity_rad_s" in run.summary and "metabolic_total_w_kg" in run.summary
    assert not any(c.startswith("activation_") or c == "metabolic_vasti_r_w_kg" for c in run.summary)
    assert "activation_vasti_r" in run.trace and "heat_sl_vasti_r_w_kg" in run.trace  # from trace.parquet
    assert run.trace.attrs["status"] == "completed"
    pd.testing.assert_frame_equal(run.trace[list(run.summary.columns)], run.summary)


def test_summary_columns_leave_out_per_muscle_signals_only():
    from fessim.store.trace import summary_columns
    columns = ["time_s", "activation_vasti_r", "metabolic_vasti_r_w_kg", "metabolic_total_w_kg",
               "work_rate_total_w_kg", "heat_am_glut_max_l_w_kg", "work_rate_positive_w", "stim_RQ"]
    assert summary_columns(columns) == ["time_s", "metabolic_total_w_kg", "work_rate_total_w_kg",
                                        "work_rate_positive_w", "stim_RQ"]


def test_a_ctrl_c_as_a_chunk_is_written_keeps_each_row_once(tmp_path, monkeypatch):
    """Ctrl-C arriving while a chunk is written (here: from inside the write) acts once the chunk is
    marked written, so closing the trace does not write it again (it once held the chunk twice)."""
    import os
    import signal

    import pyarrow.parquet as pq

    write_table = pq.ParquetWriter.write_table

    def write_then_ctrl_c(self, table, *args, **kwargs):
        write_table(self, table, *args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(pq.ParquetWriter, "write_table", write_then_ctrl_c)
    # Python's own Ctrl-C (dask_jobqueue, once imported by another test, makes SIGINT call sys.exit)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    recorder = TraceRecorder(tmp_path / "trace.parquet", chunk_rows=3)
    rows = _rows(4)
    with pytest.raises(KeyboardInterrupt):
        for row in rows:
            recorder.append(row)
    signal.signal(signal.SIGINT, previous)
    monkeypatch.setattr(pq.ParquetWriter, "write_table", write_table)
    trace = recorder.close({"status": "interrupted"})
    pd.testing.assert_frame_equal(trace, pd.DataFrame(rows[:3]), check_dtype=False)
