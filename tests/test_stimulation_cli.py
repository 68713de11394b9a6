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


def test_the_table_says_whether_fatigue_was_on_and_fatigue_changes_the_train(tmp_path):
    plateaus = {}
    for flag in ("--fatigue", "--no-fatigue"):
        result = runner.invoke(app, ["stimulation", "response", "--model", "ding2007", "--pulse-width", "300",
                                     flag, "--out", str(tmp_path)])
        assert result.exit_code == 0, result.output
        assert f"({flag})" in result.output
        line = next(line for line in result.output.splitlines() if "plateau force" in line)
        plateaus[flag] = float(line.split("│")[-2])
    assert plateaus["--fatigue"] != plateaus["--no-fatigue"]
    assert (tmp_path / "stimulation-response.png").stat().st_size > 1000  # a folder is taken as a folder


def test_out_is_checked_before_any_train(tmp_path):
    for out, expected in ((tmp_path / "x.txt", "'x.txt' is not a .png or .pdf or .svg file"),
                          ("/proc/fessim/x.png", "--out: cannot write in /proc/fessim")):
        result = runner.invoke(app, ["stimulation", "response", "--out", str(out)])
        assert result.exit_code == 2
        assert expected in result.output and len(result.output.strip().splitlines()) == 1


def test_train_durations_are_bounded_and_hold_a_whole_interval(tmp_path):
    for duration, expected in (("inf", "inf s is not a train"), ("1e9", "longer than 120 s"),
                               ("0.1", "holds no whole inter-pulse interval at 3.04 Hz")):
        result = runner.invoke(app, ["stimulation", "response", "--frequency", "3.04", "--duration", duration,
                                     "--out", str(tmp_path / "x.png")])
        assert result.exit_code == 2, result.output
        assert expected in result.output
    result = runner.invoke(app, ["stimulation", "response", "--sweep", "--duration", "20",
                                 "--out", str(tmp_path / "x.png")])
    assert result.exit_code == 2 and "longer than 10 s" in result.output
