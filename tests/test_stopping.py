"""A run stopped from outside or by its controller keeps its trace and says why in one line."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import fessim
from fessim.config.scenario import ScenarioError
from fessim.core.stopping import StopSignals

CONTROLLERS = '''
import sys

class DividesByZero:
    def reset(self, observation):
        pass
    def step(self, t_s, observation, reference_rad_s):
        return 1 / 0 if t_s >= 0.5 else 0.3

class ReturnsNan:
    def reset(self, observation):
        pass
    def step(self, t_s, observation, reference_rad_s):
        return float("nan") if t_s >= 0.1 else 0.2

class ReturnsText:
    def reset(self, observation):
        pass
    def step(self, t_s, observation, reference_rad_s):
        return "full"

class Exits:
    def reset(self, observation):
        sys.exit(3)
    def step(self, t_s, observation, reference_rad_s):
        return 0.0

class BrokenConstructor:
    def __init__(self):
        raise RuntimeError("no calibration file")
    def reset(self, observation):
        pass
    def step(self, t_s, observation, reference_rad_s):
        return 0.0
'''


@pytest.fixture
def controllers(tmp_path):
    path = tmp_path / "bad_controllers.py"
    path.write_text(CONTROLLERS)
    return path


@pytest.mark.parametrize("name, reason, steps", [
    ("DividesByZero", "controller raised ZeroDivisionError at t=0.50 s: division by zero", 25),
    ("ReturnsNan", "controller returned nan at t=0.10 s", 5),
    ("ReturnsText", "controller returned 'full' at t=0.00 s, not a number", 0),
    ("Exits", "controller called sys.exit(3) at t=0.00 s", 0),
])
@pytest.mark.opensim
def test_a_failing_controller_fails_the_run_and_keeps_the_trace(tmp_path, controllers, name, reason, steps):
    scenario = fessim.build_scenario({"duration_s": 1.0, "controller": {"name": f"{controllers}:{name}"}})
    run = fessim.simulate(scenario, out_dir=tmp_path / name)
    assert (run.status, run.reason) == ("failed", reason)
    assert len(run.trace) == steps
    metrics = json.loads((tmp_path / name / "metrics.json").read_text())
    assert (metrics["status"], metrics["reason"]) == ("failed", reason)


def test_a_failing_constructor_is_one_line_of_bad_input(controllers):
    with pytest.raises(ScenarioError, match=r"BrokenConstructor\(\) raised RuntimeError: no calibration file"):
        fessim.build_scenario({"controller": {"name": f"{controllers}:BrokenConstructor"}})


def test_stop_signals_ask_for_the_shell_exit_codes():
    signals = StopSignals()
    assert signals.exit_code == 130
    signals.received.append(signal.SIGHUP)
    assert signals.exit_code == 129  # 128 + 1
    signals.received.append(signal.SIGTERM)
    assert signals.exit_code == 143  # 128 + 15


@pytest.mark.opensim
def test_sigterm_stops_fessim_run_like_ctrl_c(tmp_path):
    folder = tmp_path / "run"
    fessim_command = Path(sys.executable).with_name("fessim")
    # the reduced engine writes the first chunk in about a second (OpenSim: 10 s); an hour is never done before
    # the signal (the loop and its stop are the same on both engines, test_loop stops an OpenSim run)
    process = subprocess.Popen([str(fessim_command), "run", "cycling", "--engine", "reduced", "--duration", "3600",
                                "--out", str(folder), "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (folder / ".trace.parquet.partial").exists() and time.monotonic() < deadline:
        time.sleep(0.2)  # the first 1000-step chunk is on disk: the loop is running
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 143
    assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and "SIGTERM" in metrics["reason"]
    trace = pd.read_parquet(folder / "trace.parquet")
    assert len(trace) >= 1000 and trace.attrs["status"] == "interrupted"


def test_an_unexpected_error_is_one_line_unless_debug(monkeypatch, capsys):
    import fessim.cli.main as cli

    def broken_app(**click_options):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(cli, "app", broken_app)
    monkeypatch.setattr(sys, "argv", ["fessim", "run", "cycling"])
    with pytest.raises(SystemExit) as stop:
        cli.main()
    assert stop.value.code == 1
    err = capsys.readouterr().err
    assert err.strip() == ("error: fessim stopped on an unexpected RuntimeError: boom "
                           "(run again with --debug for the traceback)")
    monkeypatch.setattr(sys, "argv", ["fessim", "run", "--debug", "cycling"])
    with pytest.raises(RuntimeError, match="boom"):
        cli.main()
    assert sys.argv == ["fessim", "run", "cycling"]


@pytest.mark.dask
@pytest.mark.opensim
def test_sigterm_stops_fessim_study_with_its_summary_written(tmp_path):
    study_file = tmp_path / "study.toml"
    study_file.write_text('[base]\nduration_s = 0.2\n[[grid]]\nseeds = [0, 1, 2, 3, 4, 5, 6, 7]\n'
                          '[grid.environments]\nnoise = { noise = { enabled = true } }\n')
    folder = tmp_path / "study"
    fessim_command = Path(sys.executable).with_name("fessim")
    process = subprocess.Popen([str(fessim_command), "study", str(study_file), "--out", str(folder), "--workers", "1"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180
    while not (folder / "summary.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.2)  # the first run has finished: the summary is written after each one
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 143, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    summary = pd.read_csv(folder / "summary.csv")
    assert len(summary) == 8 and 1 <= (summary.status == "completed").sum() < 8


BOXING_SPY = """
import sys
import numba.core.serialize as serialize  # spied before any compiled function loads: they keep what they find
boxed, unpickle = [], serialize._numba_unpickle
serialize._numba_unpickle = lambda *args: boxed.append(args) or unpickle(*args)
import fessim
from fessim.envs.env import FESCyclingEnv
scenarios = [fessim.build_scenario({"duration_s": 0.2, "simulation": {"engine": "reduced"},
                                    "stimulation": {"model": model}}) for model in ("excitation", "ding2007")]
scenarios.append(fessim.build_scenario({"duration_s": 0.1}))  # OpenSim: its energetics row is the same call
environment = FESCyclingEnv({"controller": {"name": "qhg-pi"}, "simulation": {"engine": "reduced"}})
environment.reset(seed=0)
for steps in (1, 10):  # first calls load what they need; then count
    boxed.clear()
    for scenario in scenarios:
        fessim.simulate(scenario)
    for _ in range(steps):
        environment.step([0.2])
print(len(boxed))
"""


@pytest.mark.opensim
def test_no_compiled_call_of_a_step_boxes_its_result_through_python():
    # numba boxes a returned array by calling numba.core.serialize._numba_unpickle, a Python function: a Ctrl-C or
    # SIGTERM handled there leaves its exception set under a valid result, and the run ends on a SystemError instead
    # of stopping (one CI run in many). So the compiled calls of every step fill arrays made by their callers.
    result = subprocess.run([sys.executable, "-c", BOXING_SPY], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split()[-1] == "0"
