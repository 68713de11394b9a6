"""The fessim command: results folder, bad input, model export."""

import json
import subprocess
import sys

import opensim as osim
import pandas as pd
import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.config.scenario import load_scenario

runner = CliRunner()


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    result = runner.invoke(app, ["run", "cycling", "--duration", "1", "--out", str(folder), "--csv",
                                 "--no-progress"])
    assert result.exit_code == 0, result.output
    return folder, result.output


@pytest.mark.opensim
def test_results_folder_holds_everything(run_folder):
    folder, output = run_folder
    for name in ("trace.parquet", "trace.csv", "metrics.json", "figure.png", "states.sto",
                 "model.osim", "scenario.toml"):
        assert (folder / name).stat().st_size > 0, name
    assert (folder / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    trace = pd.read_parquet(folder / "trace.parquet")
    assert len(trace) == 50
    assert len(pd.read_csv(folder / "trace.csv")) == 50
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["status"] == "completed"
    assert metrics["metrics"]["rise_time_s"] > 0
    assert "rise time (s)" in output and "overshoot" in output


@pytest.mark.opensim
def test_folder_alone_reproduces_the_run(run_folder):
    folder, _ = run_folder
    scenario = load_scenario(folder / "scenario.toml")
    assert scenario.duration_s == 1.0
    assert scenario.digest() == json.loads((folder / "metrics.json").read_text())["scenario_hash"]
    again = runner.invoke(app, ["run", str(folder / "scenario.toml"), "--out", str(folder),
                                "--no-progress"])
    assert again.exit_code == 0 and "already computed" in again.output


@pytest.mark.opensim
def test_states_and_model_open_in_opensim(run_folder):
    folder, _ = run_folder
    model = osim.Model(str(folder / "model.osim"))
    model.initSystem()
    states = osim.TimeSeriesTable(str(folder / "states.sto"))
    # the start and the 50 control instants of 0.02 s, not every integrator step
    assert list(states.getIndependentColumn()) == pytest.approx([k * 0.02 for k in range(51)])
    assert "nRows=51\n" in (folder / "states.sto").read_text()
    assert osim.Storage(str(folder / "states.sto")).getSize() == 51
    assert "/jointset/crankSetToGround/crankSetToGround/value" in list(states.getColumnLabels())
    trajectory = osim.StatesTrajectory.createFromStatesTable(model, states, True)
    assert trajectory.getSize() == states.getNumRows()


@pytest.mark.parametrize("args, field", [
    (["run", "cycling", "--controller", "nope"], "controller.name"),
    (["run", "cycling", "--duration", "-2"], "duration_s"),
    (["run", "cycling", "--reference", "sine"], "reference.kind"),
])
def test_bad_input_exits_2_naming_the_field(args, field):
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert f"'{field}'" in result.output
    assert "Traceback" not in result.output


def test_window_outside_0_360_in_a_file_is_rejected(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[controller]\nname = "qh-manual"\n[controller.windows_deg]\nRQ = [370.0, 90.0]\n')
    result = runner.invoke(app, ["run", str(path)])
    assert result.exit_code == 2
    assert "controller.windows_deg" in result.output and "outside [0, 360]" in result.output


def test_installed_command_rejects_an_unknown_exercise_without_traceback():
    result = subprocess.run([sys.executable, "-m", "fessim", "run", "swimming"],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: unknown exercise 'swimming'; use one of cycling, rowing or a scenario .toml file"]


@pytest.mark.opensim
def test_model_command_writes_an_osim_file_and_nothing_of_opensim_s_log(tmp_path):
    out = tmp_path / "tricycle.osim"
    result = subprocess.run([sys.executable, "-m", "fessim", "model", "cycling", "--out", str(out)], cwd=tmp_path,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "".join(result.stdout.split()) == f"wrote{out}" and not result.stderr  # no geometry warnings
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tricycle.osim"]  # no ./opensim.log
    assert osim.Model(str(out)).getBodySet().contains("crankset")


@pytest.mark.opensim
def test_failed_simulation_exits_1_with_one_line(tmp_path, monkeypatch):
    from fessim.sim.opensim_plant import OpenSimPlant
    from fessim.sim.plant import PlantFailure

    def fail(self, t_end_s):
        raise PlantFailure("state became NaN or infinite at t=0.020 s")

    monkeypatch.setattr(OpenSimPlant, "advance", fail)
    result = runner.invoke(app, ["run", "cycling", "--duration", "1", "--out", str(tmp_path),
                                 "--no-progress"])
    assert result.exit_code == 1
    assert "simulation failed: state became NaN or infinite at t=0.020 s" in result.output
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "failed"


@pytest.mark.opensim
def test_ctrl_c_on_the_command_exits_130_and_keeps_the_trace(tmp_path):
    import signal
    import time

    # a shell's background job ignores SIGINT, and Python then never turns it into Ctrl-C:
    # give the child the default handler, as a terminal would
    # the reduced engine writes the first chunk in about a second (OpenSim: 10 s); an hour is never done before
    # the signal (the loop and its stop are the same on both engines, test_loop stops an OpenSim run)
    process = subprocess.Popen([sys.executable, "-m", "fessim", "run", "cycling", "--engine", "reduced",
                                "--duration", "3600", "--out", str(tmp_path), "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while not (tmp_path / ".trace.parquet.partial").exists() and time.monotonic() < deadline:
        time.sleep(0.1)  # the first 1000-step chunk is on disk: the loop is running
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130
    assert "interrupted" in stderr and "Traceback" not in stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    trace = pd.read_parquet(tmp_path / "trace.parquet")
    assert 1000 <= len(trace) < 3600 * 50  # stopped after the first chunk, before the 3600 s end


@pytest.mark.parametrize("command, shown", [
    ("tune", "[tuning] table"), ("tune", "[default: one per core]"), ("run", "[default: the base BMI]"),
    ("reproduce", "[default: the thesis's]"), ("animate", "(MP4: fessim[video])"),
    ("animate", "[default: RUN_DIR/animation.gif]"),
])
def test_help_keeps_bracketed_text_rich_would_eat(command, shown):
    result = runner.invoke(app, [command, "--help"], env={"COLUMNS": "250"})
    assert result.exit_code == 0 and shown in result.output


@pytest.mark.parametrize("columns", [80, 200])
def test_controllers_reads_at_80_and_200_columns_with_no_word_split(columns, monkeypatch):
    import fessim.cli.main as cli

    monkeypatch.setattr(cli.console, "_width", columns)
    result = CliRunner().invoke(cli.app, ["controllers"])
    assert result.exit_code == 0
    lines = result.output.splitlines()
    assert max(map(len, lines)) <= columns
    assert sum("PIDController" in line for line in lines) >= 7  # the law's name whole, once per PI/PID preset


def test_help_shows_flags_without_a_bool_metavar_and_arguments_by_name():
    result = runner.invoke(app, ["run", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    assert "<bool>" not in result.output and "{target}" not in result.output and "TARGET" in result.output


def test_every_help_text_shows_whole_and_a_listed_command_has_a_one_paragraph_summary():
    """Rich markup eats an unescaped [table] in a help text; Typer keeps the line breaks of a command's first
    docstring paragraph in the list of commands, so that paragraph is the summary and the rest follows it."""
    import typer

    def commands(command, path=()):
        yield path, command
        for name, sub in getattr(command, "commands", {}).items():
            yield from commands(sub, (*path, name))

    for path, command in commands(typer.main.get_command(app)):
        output = runner.invoke(app, [*path, "--help"], env={"COLUMNS": "200"}).output
        shown = " ".join(output.replace("│", " ").split())
        for param in command.params:
            text = " ".join((param.help or "").replace("\\[", "[").split()) if hasattr(param, "help") else ""
            assert text in shown, f"fessim {' '.join(path)} --help: {param.name}'s help is not shown whole"
        if path:
            summary = (command.help or "").split("\n\n")[0]
            assert "\n" not in summary.strip(), f"fessim {' '.join(path)}: a summary of several lines {summary!r}"
