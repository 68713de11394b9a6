"""A results folder counts as a finished run only if its files are the ones the run wrote."""

import json

import pytest
from typer.testing import CliRunner

import fessim
from fessim.cli.main import app
from fessim.execution.study import final_status
from fessim.store.results_folder import ResultsFolder


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    scenario = fessim.build_scenario({"duration_s": 0.1})
    fessim.simulate(scenario, out_dir=folder)
    return folder, scenario


def _copy(folder, tmp_path):
    import shutil
    return shutil.copytree(folder, tmp_path / "copy")


@pytest.mark.opensim
def test_a_finished_run_records_its_files_and_passes(finished):
    folder, scenario = finished
    content, why_not = ResultsFolder(folder).finished(scenario.digest())
    assert why_not is None and content["trace_rows"] == 5
    assert set(content["files"]) == {"scenario.toml", "model.osim", "trace.parquet", "states.sto", "figure.png"}


@pytest.mark.parametrize("damage, why", [
    (lambda f: (f / "trace.parquet").write_bytes(b""), "trace.parquet is not the file the run wrote"),
    (lambda f: (f / "states.sto").unlink(), "states.sto is missing"),
    (lambda f: (f / "metrics.json").write_bytes(b'{"status": "completed"\xff}'), "metrics.json is unreadable"),
    (lambda f: (f / "metrics.json").write_text("[1, 2]"), "the run did not finish"),
    (lambda f: (f / "figure.png").write_bytes((f / "figure.png").read_bytes()[:-10]), "figure.png is not the file"),
])
@pytest.mark.opensim
def test_a_damaged_folder_is_not_a_finished_run(finished, tmp_path, damage, why):
    copy = _copy(finished[0], tmp_path)
    damage(copy)
    content, why_not = ResultsFolder(copy).finished(finished[1].digest())
    assert content is None and why_not.startswith(why)
    assert final_status(copy) is None  # a study computes it again


@pytest.mark.opensim
def test_a_folder_of_an_older_fessim_is_computed_again(finished, tmp_path):
    copy = _copy(finished[0], tmp_path)
    content = json.loads((copy / "metrics.json").read_text())
    del content["files"]
    (copy / "metrics.json").write_text(json.dumps(content))
    assert ResultsFolder(copy).finished()[1] == "metrics.json records no files (an older fessim wrote it)"


@pytest.mark.opensim
def test_fessim_run_says_why_it_computes_a_damaged_run_again(finished, tmp_path):
    copy = _copy(finished[0], tmp_path)
    (copy / "trace.parquet").write_bytes(b"")
    result = CliRunner().invoke(app, ["run", "cycling", "--duration", "0.1", "--out", str(copy), "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "computing again: trace.parquet is not the file the run wrote" in result.output
    assert ResultsFolder(copy).finished(finished[1].digest())[1] is None  # whole again


@pytest.mark.opensim
def test_a_run_without_replay_files_is_finished_and_traces_the_same(finished, tmp_path):
    # a tuning's individual: read for its cost, so neither figure.png nor states.sto is written
    folder, scenario = finished
    fessim.simulate(scenario, out_dir=tmp_path / "lean", figure=False, states=False)
    content, why_not = ResultsFolder(tmp_path / "lean").finished(scenario.digest())
    assert why_not is None
    assert set(content["files"]) == {"scenario.toml", "model.osim", "trace.parquet"}
    assert not (tmp_path / "lean" / "states.sto").exists() and not list((tmp_path / "lean").glob(".*body"))
    assert ResultsFolder(tmp_path / "lean").trace().equals(ResultsFolder(folder).trace())
