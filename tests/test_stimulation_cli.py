"""`fessim stimulation response` through the CLI."""

from __future__ import annotations

from typer.testing import CliRunner

from fessim.cli.main import app

runner = CliRunner()


def test_response_prints_the_train_and_writes_the_figure(tmp_path):
    out = tmp_path / "ding2007.png"
    result = runner.invoke(app, ["stimulation", "response", "--model", "ding2007", "--frequency", "33",
                                 "--pulse-width", "300", "--duration", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 1000
    assert "plateau force (N" in result.output and "time to 90 %" in result.output


def test_sweep_prints_the_curve(tmp_path):
    out = tmp_path / "curve.png"
    result = runner.invoke(app, ["stimulation", "response", "--model", "hmed2018", "--sweep", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.exists()
    assert "current (mA)" in result.output and "130" in result.output


def test_bad_input_exits_2_with_one_line_naming_the_option(tmp_path):
    result = runner.invoke(app, ["stimulation", "response", "--model", "hmed2018", "--current", "200",
                                 "--out", str(tmp_path / "x.png")])
    assert result.exit_code == 2
    assert result.output.strip() == "error: --current: 200 mA is outside the device's 0-130 mA"
    result = runner.invoke(app, ["stimulation", "response", "--model", "ding2099"])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error: --model: unknown stimulation model 'ding2099'")
    assert len(result.output.strip().splitlines()) == 1
