"""--scheduler and --scheduler-timeout (issue 27): an address is parsed before any work, and a scheduler that
does not answer is one line, exit 2, after the timeout (10 s by default; the flag lengthens it)."""

from __future__ import annotations

import time

import pytest
from typer.testing import CliRunner

from fessim.cli.main import app
from fessim.core.documents import ScenarioError
from fessim.execution.cluster import DEFAULT_CONNECT_TIMEOUT_S, Scheduler, connect

runner = CliRunner()
NOBODY = "tcp://127.0.0.1:9"  # the discard port: nothing answers there


def test_a_bad_address_is_one_line_before_any_work(tmp_path):
    (tmp_path / "s.toml").write_text("[base]\nduration_s = 0.1\n")
    result = runner.invoke(app, ["study", str(tmp_path / "s.toml"), "--scheduler", "not a url",
                                 "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error: --scheduler: 'not a url' is not a scheduler address")
    assert not (tmp_path / "o").exists()  # nothing was started


@pytest.mark.dask
def test_a_scheduler_that_does_not_answer_is_one_line_after_the_timeout(tmp_path):
    assert DEFAULT_CONNECT_TIMEOUT_S == 10.0
    started = time.monotonic()
    with pytest.raises(ScenarioError, match=r"--scheduler tcp://127.0.0.1:9: no Dask scheduler answered within 1 s"):
        connect(Scheduler(NOBODY, 1.0))
    assert time.monotonic() - started < 8.0
    (tmp_path / "s.toml").write_text("[base]\nduration_s = 0.1\n")
    started = time.monotonic()
    result = runner.invoke(app, ["study", str(tmp_path / "s.toml"), "--scheduler", NOBODY, "--scheduler-timeout",
                                 "1", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "no Dask scheduler answered within 1 s" in errors[0]
    assert time.monotonic() - started < 15.0
