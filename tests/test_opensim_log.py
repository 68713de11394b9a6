"""OpenSim's own log goes into the run's folder, not onto the terminal or the working directory."""

import os

import pytest

from fessim.config.scenario import build_scenario
from fessim.sim.loop import simulate


@pytest.mark.opensim
def test_a_run_with_a_folder_logs_opensim_into_it_and_prints_nothing_of_it(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    run = simulate(build_scenario({"duration_s": 0.1}), out_dir=tmp_path / "run")
    print("python's own output still shows")
    os.write(1, b"descriptor 1 is the terminal's again\n")
    captured = capfd.readouterr()
    assert run.ok
    log = (tmp_path / "run" / "opensim.log").read_text()
    assert "Loaded model gait10dof18musc.osim" in log and "[warning]" in log  # level info: everything
    assert "[info]" not in captured.out + captured.err and "[warning]" not in captured.out + captured.err
    assert "python's own output still shows" in captured.out
    assert not (tmp_path / "opensim.log").exists()  # OpenSim's default file sink in the working directory
    assert "descriptor 1 is the terminal's again" in captured.out
