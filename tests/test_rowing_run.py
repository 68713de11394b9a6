"""FES rowing end to end: the loop, the results folder and the CLI on the OpenSim ergometer."""

import itertools
import json

import opensim as osim
import pandas as pd
import pytest
from typer.testing import CliRunner

import fessim
from fessim.cli.main import app
from fessim.controllers.rowing_fsc import RowingFSC
from fessim.exercises import machines, rowing

runner = CliRunner()


def test_fsc_positions_are_this_ergometers_knee_stops():
    fsc = RowingFSC()
    assert fsc.seat_catch_m == rowing.CATCH_SEAT_POSITION_M
    assert fsc.seat_handle_pull_m == rowing.HANDLE_PULL_SEAT_POSITION_M
    assert fsc.handle_pull_stroke_m == machines.ARM_PULL_STROKE_M


@pytest.fixture(scope="module")
def rowing_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rowing")
    result = runner.invoke(app, ["run", "rowing", "--duration", "3", "--out", str(folder), "--no-progress"])
    assert result.exit_code == 0, result.output
    return folder, result.output


@pytest.mark.opensim
def test_rowing_run_strokes_with_the_arm_pull(rowing_folder):
    folder, output = rowing_folder
    trace = pd.read_parquet(folder / "trace.parquet")
    assert len(trace) == 150
    sequence = [state for state, _ in itertools.groupby(trace.fsc_state)]
    assert sequence[:5] == ["catch", "drive", "handle_pull", "recovery", "catch"]  # a whole stroke in 3 s
    pulling = trace.fsc_state == "handle_pull"
    assert (trace.arm_pull_force_n[pulling] == 200.0).all() and (trace.arm_pull_force_n[~pulling] == 0.0).all()
    assert trace.seat_position_m.min() < rowing.HANDLE_PULL_SEAT_POSITION_M + 0.02
    assert (trace.stim_Q[trace.fsc_state == "drive"] == 0.5).all()
    assert (trace.stim_H[trace.fsc_state == "recovery"] == 0.5).all()
    assert {"chain_force_n", "knee_limit_moment_r_n_m", "ideal_motion_angle_rad", "metabolic_total_w"} <= set(trace)
    metrics = json.loads((folder / "metrics.json").read_text())["metrics"]
    assert metrics["max_seat_velocity_m_s"] > 0.3
    assert metrics["strokes"] >= 1
    assert "strokes per minute" in output
    assert (folder / "figure.png").read_bytes()[:4] == b"\x89PNG"
    osim.Model(str(folder / "model.osim")).initSystem()


@pytest.mark.opensim
def test_attractor_controller_rows_a_stroke_on_the_ergometer():
    run = fessim.simulate(fessim.build_scenario({"exercise": "rowing", "duration_s": 2.0,
                                                 "controller": {"name": "att"}}))
    assert run.status == "completed", run.reason
    trace = run.trace
    sequence = [state for state, _ in itertools.groupby(trace.fsc_state)]
    assert sequence == ["catch", "drive", "handle_pull", "recovery"]
    # from Catch (0.283 m) the drive pushes the seat back to Handle Pull (-0.096 m)
    assert trace.seat_position_m.iloc[0] > rowing.CATCH_SEAT_POSITION_M - 0.02
    assert trace.seat_position_m.min() < rowing.HANDLE_PULL_SEAT_POSITION_M + 0.02
    assert trace.seat_velocity_m_s[trace.fsc_state == "drive"].min() < -0.2
    assert run.metrics["strokes"] == 1  # one start of Drive
    # the sign routing: x > 0 stimulates the quadriceps, x < 0 the hamstrings
    assert ((trace.stim_Q > 0) == (trace.attractor_x > 0)).all() and ((trace.stim_H > 0) == (trace.attractor_x < 0)).all()


@pytest.mark.parametrize("args, field", [
    (["run", "rowing", "--controller", "qh-manual"], "controller.name"),
    (["run", "rowing", "--height", "1.7"], "subject"),
    (["run", "rowing", "--load", "viscous"], "environment.load.kind"),
])
def test_cycling_only_settings_are_rejected_for_rowing(args, field):
    result = runner.invoke(app, args)
    assert result.exit_code == 2 and f"'{field}'" in result.output


@pytest.mark.opensim
def test_model_command_writes_the_ergometer(tmp_path):
    result = runner.invoke(app, ["model", "rowing", "--out", str(tmp_path / "ergometer.osim")])
    assert result.exit_code == 0, result.output
    model = osim.Model(str(tmp_path / "ergometer.osim"))
    model.initSystem()
    assert model.getMuscles().getSize() == 9  # 8 leg muscles and the chain
