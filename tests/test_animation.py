"""`fessim animate` (issue 29): what is drawn is where OpenSim puts it, frame counts, files, bad input."""

import math
import shutil
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import opensim as osim
import pandas as pd
import pytest
from PIL import Image
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.config.scenario import build_scenario
from fessim.exercises import exercise_for
from fessim.exercises.cycling import CRANK_ARM_LENGTH_M, FOOT_SUPPORT_ON_CALCN_M, PEDAL_LATERAL_OFFSET_M
from fessim.reporting.animation.animate import animate, frame_signals, frame_times, run_scene
from fessim.reporting.animation.scene import Scene
from fessim.sim.loop import simulate
from fessim.sim.states_file import read_states

KNEE_SCENARIO = Path(__file__).resolve().parents[1] / "examples" / "knee_extension" / "scenario.toml"
SPINDLE_R_M = (0.0, CRANK_ARM_LENGTH_M, PEDAL_LATERAL_OFFSET_M)


@pytest.fixture(scope="module")
def cycling_run(tmp_path_factory):
    """1 s of the standard cycling scenario on OpenSim: the crank turns about 60 deg."""
    folder = tmp_path_factory.mktemp("cycling")
    simulate(build_scenario({"exercise": "cycling", "duration_s": 1.0}), out_dir=folder)
    return folder


def test_the_frames_are_duration_times_fps_over_speed():
    assert len(frame_times(0.0, 30.0, 25.0, 1.0)) == 750
    assert len(frame_times(0.2, 1.0, 20.0, 2.0)) == 8  # 0.8 s x 20 / 2
    np.testing.assert_allclose(frame_times(0.2, 1.0, 20.0, 2.0)[:3], [0.2, 0.3, 0.4])


def test_muscles_show_their_activation_or_under_an_fes_model_their_groups_stimulation():
    cycling = exercise_for("cycling")
    trace = pd.DataFrame({"time_s": [0.0, 0.02, 0.04], "reference_velocity_rad_s": 3.0,
                          "crank_velocity_rad_s": [2.0, 2.5, 3.0], "fsc_state": ["RQ", "RQ", "RQ+LH"],
                          "stim_RQ": [0.2, 0.4, 0.6], "stim_LH": [0.0, 0.0, 1.0],
                          "activation_vasti_r": [0.1, 0.3, 0.5], "activation_bifemsh_l": [0.0, 0.1, 0.2]})
    muscles = ("vasti_r", "bifemsh_l", "glut_max_r")
    time_s = np.array([0.01, 0.04])
    excitation = frame_signals(cycling, trace, muscles, ["RQ", "LH"], "excitation", time_s)
    np.testing.assert_allclose(excitation.levels, [[0.2, 0.05, np.nan], [0.5, 0.2, np.nan]])  # halfway at 0.01 s
    fes = frame_signals(cycling, trace, muscles, ["RQ", "LH"], "ding2007", time_s)
    np.testing.assert_allclose(fes.levels, [[0.3, 0.0, np.nan], [0.6, 1.0, np.nan]])
    assert fes.fsc_state == ("RQ", "RQ+LH") and "ding2007" in fes.level_label
    np.testing.assert_allclose(fes.frame_measured_rad_s, [2.25, 3.0])


@pytest.mark.opensim
def test_the_drawn_crank_and_foot_are_where_the_trace_and_opensim_put_them(cycling_run):
    scene = run_scene(cycling_run, fps=25.0)  # frames at 0, 0.04, ... 0.96 s: on the trace's rows
    trace = pd.read_parquet(cycling_run / "trace.parquet")
    states = read_states(cycling_run / "states.sto")
    model = osim.Model(str(cycling_run / "model.osim"))
    state = model.initSystem()
    names = [model.getStateVariableNames().get(i) for i in range(model.getNumStateVariables())]
    calcn, crank = model.getBodySet().get("calcn_r"), model.getBodySet().get("crankset")
    assert len(scene.replay.time_s) == 25
    for frame, t_s in enumerate(scene.replay.time_s):
        scene.update(frame)
        row = int(round(t_s / 0.02))
        # the crank arms: centre to each spindle; thesis angle 0 = right pedal up, clockwise seen from the right
        spindle_xy = scene.replay.station_m("crankset", SPINDLE_R_M)[frame, :2]
        (cx, cy), (x, y) = next(arm for arm in scene.drawn_segments("crankset") if np.allclose(arm[1], spindle_xy))
        drawn_deg = math.degrees(math.atan2(x - cx, y - cy)) % 360
        trace_deg = math.degrees(trace.crank_angle_rad.iloc[row])
        assert abs((drawn_deg - trace_deg + 180) % 360 - 180) < 1.0, (t_s, drawn_deg, trace_deg)
        # the foot point (calcn's segment to the foot support) lies on the drawn pedal spindle, both where
        # OpenSim's station locations say
        foot = next(end for start, end in scene.drawn_segments("calcn_r")
                    if np.allclose(end, scene.replay.station_m("foot_support_r")[frame, :2]))
        model.setStateVariableValues(state, osim.Vector([states.values[row, states.labels.index(n)] for n in names]))
        model.realizePosition(state)
        foot_opensim = calcn.findStationLocationInGround(state, osim.Vec3(*FOOT_SUPPORT_ON_CALCN_M)).to_numpy()
        spindle_opensim = crank.findStationLocationInGround(state, osim.Vec3(*SPINDLE_R_M)).to_numpy()
        assert np.linalg.norm(foot - np.array([x, y])) < 1e-3
        assert np.linalg.norm(foot - foot_opensim[:2]) < 1e-3
        assert np.linalg.norm(np.array([x, y]) - spindle_opensim[:2]) < 1e-3


@pytest.mark.opensim
def test_gif_and_mp4_hold_the_frames_they_claim(cycling_run, tmp_path):
    gif = animate(cycling_run, tmp_path / "ride.gif", fps=20.0, speed=2.0, start_s=0.2, end_s=1.0)
    with Image.open(gif.path) as image:
        assert (image.n_frames, image.size) == (8, (640, 480)) == (gif.frames, image.size)
        assert image.info["duration"] == 50  # ms: 20 fps
    mp4 = animate(cycling_run, tmp_path / "ride.mp4", fps=25.0, speed=0.5, start_s=0.5, end_s=0.9)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(mp4.path))
    assert frames == mp4.frames == 20  # 0.4 s x 25 / 0.5
    assert seconds == pytest.approx(0.8, abs=0.05)


@pytest.mark.opensim
def test_a_stopped_animation_leaves_no_file(cycling_run, tmp_path, monkeypatch):
    drawn = Scene.draw

    def stop_at_frame_3(scene, frame):
        if frame == 3:
            raise KeyboardInterrupt
        return drawn(scene, frame)

    monkeypatch.setattr(Scene, "draw", stop_at_frame_3)
    with pytest.raises(KeyboardInterrupt):
        animate(cycling_run, tmp_path / "ride.gif", start_s=0.0, end_s=0.4)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.opensim
@pytest.mark.parametrize("damage, message", [
    ("no states", "no states.sto"),
    ("no model", "no model.osim"),
    ("truncated", "states.sto is truncated"),
    ("last value cut", "states.sto is not the file the run wrote"),
    ("late window", "not a window within the run's 0-1 s"),
    ("avi", "cannot write .avi"),
])
def test_bad_input_is_exit_2_on_one_line(cycling_run, tmp_path, damage, message):
    run = tmp_path / "run"
    shutil.copytree(cycling_run, run)
    arguments = ["animate", str(run), "--out", str(tmp_path / "ride.gif")]
    if damage == "no states":
        (run / "states.sto").unlink()
    elif damage == "no model":
        (run / "model.osim").unlink()
    elif damage == "truncated":
        text = (run / "states.sto").read_bytes()
        (run / "states.sto").write_bytes(text[: len(text) // 2])
    elif damage == "last value cut":  # every row whole, the last number shorter: the run's record tells
        (run / "states.sto").write_bytes((run / "states.sto").read_bytes()[:-5])
    elif damage == "late window":
        arguments += ["--from", "0.5", "--to", "2"]
    else:
        arguments[-1] = str(tmp_path / "ride.avi")
    result = CliRunner().invoke(app, arguments)
    assert result.exit_code == 2, result.output
    assert message in result.output and len(result.output.strip().splitlines()) == 1, result.output


@pytest.mark.opensim
def test_a_plugin_exercise_animates_from_its_own_model(tmp_path):
    """fessim run --animate on the knee-extension example: its lever pad and chair are drawn, the
    muscles it names, and the drawn shank's angle is the knee flexion of its trace."""
    run = tmp_path / "knee"
    result = CliRunner().invoke(app, ["run", str(KNEE_SCENARIO), "--duration", "1", "--out", str(run),
                                      "--no-progress", "--animate"])
    assert result.exit_code == 0, result.output
    with Image.open(run / "animation.gif") as image:
        assert image.n_frames == 25
    scene = run_scene(run, fps=10.0)
    bodies = {station.body for station in scene.replay.stations}
    assert {"lever_pad", "chair", "tibia_r"} <= bodies
    assert scene.replay.muscles == ("rect_fem_r", "vasti_r", "hamstrings_r", "bifemsh_r", "gastroc_r")
    trace = pd.read_parquet(run / "trace.parquet")
    for frame, t_s in enumerate(scene.replay.time_s):
        scene.update(frame)
        knee = scene.replay.station_m("tibia_r")[frame, :2]  # the shank from the knee centre to the ankle
        ankle = scene.replay.station_m("talus_r")[frame, :2]
        (start, end), = [s for s in scene.drawn_segments("tibia_r") if np.allclose(s[1], ankle)]
        np.testing.assert_allclose(start, knee)
        # thigh horizontal (hip at 90 deg), so the shank points along (cos flexion, -sin flexion)
        drawn_flexion_deg = math.degrees(math.atan2(-(end[1] - start[1]), end[0] - start[0]))
        trace_deg = math.degrees(trace.knee_flexion_rad.iloc[int(round(t_s / 0.02))])
        assert abs(drawn_flexion_deg - trace_deg) < 1.0, (t_s, drawn_flexion_deg, trace_deg)


@pytest.mark.opensim
def test_the_report_embeds_a_short_animation_of_each_run(cycling_run, tmp_path):
    shutil.copytree(cycling_run, tmp_path / "runs" / "abc")
    pd.DataFrame([{"run": "abc", "controller": "qh-manual", "environment": "none", "subject": "1.80 m", "seed": 0,
                   "status": "completed", "reason": ""}]).to_csv(tmp_path / "summary.csv", index=False)
    result = CliRunner().invoke(app, ["report", str(tmp_path), "--animations"])
    assert result.exit_code == 0, result.output
    assert "<img src='report/abc.gif'>" in (tmp_path / "report.html").read_text()
    with Image.open(tmp_path / "report" / "abc.gif") as image:
        assert image.n_frames == 10  # the whole 1 s run (shorter than 3 s) at 10 fps
