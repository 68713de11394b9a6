"""Error lines are short (issue 27): a bad value is quoted to about 200 characters, the line to 1000."""

from __future__ import annotations

import sys

import pytest

from fessim.cli.inputs import LONGEST_LINE, SHORT, short_line
from fessim.cli.main import main


def test_short_line_cuts_quoted_values_and_long_words():
    quoted = "a b " * 10_000
    line = short_line(f"controller.name: unknown controller '{quoted}'; known: qh-manual\nsecond line")
    assert "\n" not in line and len(line) < SHORT + 120
    assert line.startswith("controller.name: unknown controller 'a b a b")
    assert line.endswith("a b ...'; known: qh-manual second line")
    assert len(short_line("x" * 1_000_000)) == SHORT + 3
    assert len(short_line(" ".join(["word"] * 1000))) == LONGEST_LINE + 3
    assert short_line("scenario field 'duration_s': must be > 0 (got -1.0)") == \
        "scenario field 'duration_s': must be > 0 (got -1.0)"


def test_a_10_kb_flag_value_comes_back_cut(tmp_path, monkeypatch, capsys):
    """As the `fessim` command runs (fessim.cli.main.main): a flag's bad value and a bad option value alike."""
    for arguments in (["run", "cycling", "--controller", "q" * 10_000, "--out", str(tmp_path)],
                      ["run", "cycling", "--duration", "9" * 10_000 + "x", "--out", str(tmp_path)],
                      ["stimulation", "response", "--model", "m " * 5_000]):
        monkeypatch.setattr(sys, "argv", ["fessim", *arguments])
        with pytest.raises(SystemExit) as stop:
            main()
        assert stop.value.code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and len(lines[0]) < 600, lines[0][:300]
