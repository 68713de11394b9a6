"""Subject models: a participant's model scaled by OpenSim's Scale Tool, fitted to the tricycle.

The participant is made up: a marker set on gait10dof18musc's thighs and shanks and a static trial
whose marker distances are the model's times THIGH and SHANK, so the Scale Tool's measurements
give those factors (OpenSim divides the trial's distance by the model's).
"""

import json
import math
import xml.etree.ElementTree as ElementTree

import opensim as osim
import pandas as pd
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.config.scenario import ScenarioError, build_scenario, load_scenario
from fessim.execution.study import study_runs
from fessim.exercises import cycling, subject_fit
from fessim.exercises.subjects import default_mass_kg, scale_model

runner = CliRunner()
THIGH, SHANK = 1.15, 0.95  # the participant's factors: longer thighs, shorter shanks
MASS_KG = 72.0
# Made-up markers: two on each segment, along its long axis (metres below the segment's origin).
SEGMENT_MARKERS_M = {"thigh": ("femur", 0.40), "shank": ("tibia", 0.43)}
ANKLE_IN_TIBIA_M = 0.43  # gait10dof18musc's ankle_r joint, below the tibia's origin


def scale_with_scale_tool(folder, factors: dict[str, float], mass_kg: float = MASS_KG):
    """Run OpenSim's Scale Tool (measurement-based, marker placer off) from a setup file it wrote;
    returns the scaled model's path."""
    base = osim.Model(cycling.base_model_path())
    markers, labels, trial_points = osim.MarkerSet(), [], []
    for side, z_m in (("r", 0.1), ("l", -0.1)):
        for segment, (body, length_m) in SEGMENT_MARKERS_M.items():
            assert base.getBodySet().contains(f"{body}_{side}")
            for end, y_m in (("top", 0.0), ("bottom", -length_m)):
                marker = osim.Marker()
                marker.setName(f"{side.upper()}.{segment}.{end}")
                marker.setParentFrameName(f"/bodyset/{body}_{side}")
                marker.set_location(osim.Vec3(0, y_m, 0))
                markers.cloneAndAppend(marker)
                labels.append(marker.getName())
                x_m = 0.3 if segment == "shank" else 0.0  # the trial's segments apart: only distances count
                trial_points.append(osim.Vec3(x_m, 1.0 + y_m * factors[segment], z_m))
    markers.printToXML(str(folder / "markers.xml"))
    trial = osim.TimeSeriesTableVec3()
    trial.setColumnLabels(labels)
    for time_s in (0.0, 0.01):
        trial.appendRow(time_s, osim.RowVectorVec3(trial_points))
    trial.addTableMetaDataString("DataRate", "100")
    trial.addTableMetaDataString("Units", "m")
    osim.TRCFileAdapter.write(trial, str(folder / "static.trc"))

    tool = osim.ScaleTool()
    tool.setName("participant")
    tool.setSubjectMass(mass_kg)
    tool.getGenericModelMaker().setModelFileName(cycling.base_model_path())
    tool.getGenericModelMaker().setMarkerSetFileName("markers.xml")
    scaler = tool.getModelScaler()
    scaler.setApply(True)
    order = osim.ArrayStr()
    order.append("measurements")
    scaler.setScalingOrder(order)
    measurements = osim.MeasurementSet()
    for segment, (body, _) in SEGMENT_MARKERS_M.items():
        measurement = osim.Measurement()
        measurement.setName(segment)
        measurement.setApply(True)
        for side in ("r", "l"):
            measurement.getMarkerPairSet().adoptAndAppend(
                osim.MarkerPair(f"{side.upper()}.{segment}.top", f"{side.upper()}.{segment}.bottom"))
            body_scale = osim.BodyScale()
            body_scale.setName(f"{body}_{side}")
            axes = osim.ArrayStr()
            for axis in "XYZ":
                axes.append(axis)
            body_scale.setAxisNames(axes)
            measurement.getBodyScaleSet().cloneAndAppend(body_scale)
        measurements.cloneAndAppend(measurement)
    scaler.setMeasurementSet(measurements)
    scaler.setMarkerFileName("static.trc")
    times = osim.ArrayDouble()
    times.append(0.0)
    times.append(0.01)
    scaler.setTimeRange(times)
    scaler.setPreserveMassDist(True)
    scaler.setOutputModelFileName("participant.osim")
    tool.getMarkerPlacer().setApply(False)
    tool.printToXML(str(folder / "setup_scale.xml"))
    # run() reports False with the marker placer off, after writing the scaled model
    osim.ScaleTool(str(folder / "setup_scale.xml")).run()
    assert (folder / "participant.osim").is_file()
    return folder / "participant.osim"


def write_scenario(folder, model_name: str, duration_s: float = 0.3):
    path = folder / "scenario.toml"
    path.write_text(f'duration_s = {duration_s}\n[subject]\nmodel = "{model_name}"\n')
    return path


def thigh_length_m(model: osim.Model) -> float:
    """Hip centre (femur origin) to the tibia's origin with the knee straight (knee_angle 0)."""
    state = model.initSystem()
    model.getCoordinateSet().get("knee_angle_r").setValue(state, 0.0, False)
    model.realizePosition(state)
    tibia = model.getBodySet().get("tibia_r").findStationLocationInAnotherFrame(
        state, osim.Vec3(0), model.getBodySet().get("femur_r"))
    return math.hypot(tibia.get(0), tibia.get(1))


@pytest.fixture(scope="module")
def participant_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("participant")
    scale_with_scale_tool(folder, {"thigh": THIGH, "shank": SHANK})
    scenario_file = write_scenario(folder, "participant.osim")
    out = folder / "run"
    result = runner.invoke(app, ["run", str(scenario_file), "--out", str(out), "--no-progress"])
    assert result.exit_code == 0, result.output
    return folder, out


@pytest.mark.opensim
def test_the_participant_rides_with_the_feet_on_the_pedals(participant_run):
    _, out = participant_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "completed"
    assert metrics["simulated_time_s"] == pytest.approx(0.3)
    trace = pd.read_parquet(out / "trace.parquet")
    assert len(trace) == 15
    assert trace.constraint_gap_m.max() < 1e-5  # metres: both pedals on their spindles throughout
    assert metrics["masses"]["body_mass_kg"] == pytest.approx(MASS_KG)  # the Scale Tool's subject mass


@pytest.mark.opensim
def test_the_model_that_ran_has_the_participants_segments(participant_run):
    _, out = participant_run
    ran = osim.Model(str(out / "model.osim"))
    ran.initSystem()
    ankle = ran.getJointSet().get("ankle_r").getParentFrame()  # the ankle's offset frame on the tibia
    assert ankle.findTransformInBaseFrame().p().get(1) == pytest.approx(-ANKLE_IN_TIBIA_M * SHANK, abs=1e-9)
    base_thigh_m = thigh_length_m(osim.Model(cycling.base_model_path()))
    assert thigh_length_m(ran) == pytest.approx(THIGH * base_thigh_m, abs=1e-6)


@pytest.mark.opensim
def test_the_seat_is_fitted_so_the_far_pedal_bends_the_knee_as_table_5_1(participant_run, tmp_path):
    """OpenSim's assembler, with the crank locked where the right pedal is farthest from the hip,
    bends the participant's knee as much as the base model's on Table 5.1's seat (-39.9 deg)."""
    _, out = participant_run
    base_file = tmp_path / "base.osim"
    assert runner.invoke(app, ["model", "cycling", "--out", str(base_file)]).exit_code == 0

    def far_pedal_knee_deg(path) -> float:
        model = osim.Model(str(path))
        hip = model.getBodySet().get("femur_r").getPositionInGround(model.initSystem())
        crank = model.getCoordinateSet().get(cycling.CRANK_COORDINATE)
        crank.setDefaultValue(math.atan2(hip.get(0), -hip.get(1)))  # right spindle along axle - hip
        crank.setDefaultLocked(True)
        state = model.initSystem()
        assert cycling.pedal_gap_m(model, state) < 1e-6
        return math.degrees(model.getCoordinateSet().get("knee_angle_r").getValue(state))

    base_knee_deg = far_pedal_knee_deg(base_file)
    assert -45.0 < base_knee_deg < -35.0
    assert far_pedal_knee_deg(out / "model.osim") == pytest.approx(base_knee_deg, abs=0.05)
    ran = osim.Model(str(out / "model.osim"))
    seat_m = ran.getCoordinateSet().get("pelvis_tx").getDefaultValue()
    assert seat_m < cycling.TABLE_5_1_POSE["pelvis_tx"][0] - 0.02  # longer legs: the seat moved back


@pytest.mark.opensim
@pytest.mark.parametrize("height_m, table_seat_m, tolerance_m", [(1.80, -0.708, 0.001), (1.70, -0.663, 0.002)])
def test_the_fit_finds_the_thesis_seat_for_a_uniform_scaling(tmp_path, height_m, table_seat_m, tolerance_m):
    """Tables 5.1 and 5.5 placed the seat by hand; the fit lands within a millimetre or two of it.
    (Table 5.6, 1.90 m, is 16 mm farther back than the fit: the thesis straightened that knee more.)"""
    model = osim.Model(cycling.base_model_path())
    if height_m != cycling.BASE_HEIGHT_M:
        scale_model(model, height_m / cycling.BASE_HEIGHT_M,
                    default_mass_kg(height_m, cycling.BASE_HEIGHT_M, cycling.BASE_BODY_MASS_KG))
    model.printToXML(str(tmp_path / "uniform.osim"))
    _, pose = subject_fit.fitted_subject(str(tmp_path / "uniform.osim"))
    assert pose["pelvis_tx"] == pytest.approx(table_seat_m, abs=tolerance_m)


@pytest.mark.opensim
def test_a_model_missing_a_muscle_is_bad_input(participant_run, tmp_path):
    folder, _ = participant_run
    document = ElementTree.parse(folder / "participant.osim")
    forces = document.getroot().find("Model/ForceSet/objects")
    forces.remove(next(force for force in forces if force.get("name") == "vasti_r"))
    document.write(tmp_path / "no_vasti.osim")
    result = runner.invoke(app, ["run", str(write_scenario(tmp_path, "no_vasti.osim")),
                                 "--out", str(tmp_path / "run"), "--no-progress"])
    assert result.exit_code == 2, result.output
    assert "scenario field 'subject.model': no_vasti.osim lacks muscle vasti_r" in result.output


@pytest.mark.opensim
def test_a_model_whose_feet_cannot_reach_is_bad_input(tmp_path):
    """Shanks at half length: 21.5 cm shorter legs, while the seat comes forward 9.5 cm at most
    (its rail ends 5 cm past Table 5.5's -0.663 m), so the pedal at its farthest is about
    21.5 - 9.5 - 3 cm (the reach lost by the closer seat's angle) = 9 cm beyond the straight leg."""
    scale_with_scale_tool(tmp_path, {"thigh": 1.0, "shank": 0.5})
    result = runner.invoke(app, ["run", str(write_scenario(tmp_path, "participant.osim")),
                                 "--out", str(tmp_path / "run"), "--no-progress"])
    assert result.exit_code == 2, result.output
    assert "participant.osim cannot reach the pedals: gap" in result.output
    gap_cm = float(result.output.split("gap ")[1].split(" cm")[0])
    assert 7.0 < gap_cm < 11.0


@pytest.mark.opensim
def test_the_model_file_is_taken_from_the_scenario_folder_and_hashed_by_content(participant_run, tmp_path,
                                                                                monkeypatch):
    folder, _ = participant_run
    monkeypatch.chdir(tmp_path)  # elsewhere: the relative path is the scenario file's
    scenario = load_scenario(folder / "scenario.toml")
    assert scenario.subject.model == str(folder / "participant.osim")
    copy = tmp_path / "copy.osim"
    copy.write_bytes((folder / "participant.osim").read_bytes())
    same_content = build_scenario({"duration_s": 0.3, "subject": {"model": "copy.osim"}})
    assert same_content.digest() == scenario.digest()
    copy.write_bytes(copy.read_bytes().replace(b"<mass>", b"<mass>1", 1))  # another model: a pelvis 100 kg heavier
    assert build_scenario({"duration_s": 0.3, "subject": {"model": "copy.osim"}}).digest() != scenario.digest()
    study = {"base": {"duration_s": 0.3}, "grid": {"subjects": {"P01": {"model": "participant.osim"}}}}
    assert study_runs(study, base_dir=folder)[0].scenario.subject.model == str(folder / "participant.osim")


@pytest.mark.parametrize("subject, message", [
    ({"model": "missing.osim"}, "subject.model': no file"),
    ({"model": "scenario.toml"}, "is not an OpenSim model"),
    ({"model": "participant.osim", "height_m": 1.7}, "subject.height_m': a subject model brings its own size"),
])
@pytest.mark.opensim
def test_subject_model_fields_are_checked(participant_run, subject, message):
    folder, _ = participant_run
    with pytest.raises(ScenarioError, match=message):
        build_scenario({"subject": subject}, base_dir=folder)


@pytest.mark.opensim
def test_rowing_refuses_a_subject_model(participant_run):
    folder, _ = participant_run
    with pytest.raises(ScenarioError, match="subject.model': subject models are supported for cycling only"):
        build_scenario({"exercise": "rowing", "subject": {"model": "participant.osim"}}, base_dir=folder)
