"""Integration: the closed loop on the real OpenSim tricycle."""

import numpy as np
import pytest

import fessim


@pytest.fixture(scope="module")
def three_seconds():
    return fessim.simulate(fessim.build_scenario({"duration_s": 3.0}))


@pytest.mark.opensim
def test_crank_turns_forward_under_the_default_controller(three_seconds):
    run = three_seconds
    assert run.status == "completed"
    trace = run.trace
    assert len(trace) == 150
    assert np.allclose(np.diff(trace.time_s), 0.02)
    turned_rad = np.sum(trace.crank_velocity_rad_s) * 0.02
    assert turned_rad > 2 * np.pi  # more than one forward turn in 3 s at 200 deg/s
    assert (trace.crank_velocity_rad_s.iloc[10:] > 0).all()
    unwrapped = np.unwrap(trace.crank_angle_rad)
    assert unwrapped[-1] - unwrapped[0] == pytest.approx(turned_rad, rel=0.05)


@pytest.mark.opensim
def test_trace_holds_every_signal(three_seconds):
    columns = set(three_seconds.trace.columns)
    assert {"time_s", "reference_velocity_rad_s", "crank_angle_rad", "ideal_crank_angle_rad",
            "crank_velocity_rad_s", "command", "stim_RQ", "stim_LQ", "stim_RH", "stim_LH",
            "fsc_state", "activation_vasti_r", "activation_hamstrings_l", "load_torque_n_m",
            "constraint_gap_m"} <= columns
    trace = three_seconds.trace
    assert trace.stim_RQ.max() > 0 and trace.stim_LH.max() > 0
    assert trace.constraint_gap_m.max() < 1e-3
    # muscles follow their stimulation: activation rises where the group is stimulated
    assert trace.activation_vasti_r[trace.stim_RQ > 0.2].mean() > trace.activation_vasti_r[trace.stim_RQ == 0].mean()


@pytest.mark.opensim
def test_failure_keeps_the_trace_and_marks_it_failed(tmp_path, plant_fails_after):
    plant_fails_after(0.5)
    run = fessim.simulate(fessim.build_scenario({"duration_s": 2.0}), out_dir=tmp_path)
    assert run.status == "failed"
    assert "integrator failed" in run.reason
    assert len(run.trace) == 26
    saved = __import__("pandas").read_parquet(tmp_path / "trace.parquet")
    assert len(saved) == 26 and saved.attrs["status"] == "failed"
    metrics = __import__("json").loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "integrator failed" in metrics["reason"]


@pytest.mark.opensim
def test_ctrl_c_stops_cleanly_and_keeps_what_was_written(tmp_path):
    def interrupt(t_s):
        if t_s >= 0.4:
            raise KeyboardInterrupt

    run = fessim.simulate(fessim.build_scenario({"duration_s": 2.0}), out_dir=tmp_path,
                          on_step=interrupt)
    assert run.status == "interrupted"
    assert len(run.trace) == 20
    for name in ("trace.parquet", "metrics.json", "states.sto", "model.osim", "scenario.toml"):
        assert (tmp_path / name).exists(), name
