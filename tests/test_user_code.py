"""A user's code is executed once per process for each content of its file, without touching sys.path."""

import sys

import pytest

from fessim.core.user_code import load_user_object


def test_a_file_runs_once_per_content_and_again_when_edited(tmp_path, monkeypatch):
    log = tmp_path / "log.txt"
    source = tmp_path / "law.py"
    source.write_text(f"open({str(log)!r}, 'a').write('x')\nGAIN = 1\n")
    assert load_user_object(f"{source}:GAIN") == 1
    assert load_user_object(f"{source}:GAIN") == 1
    assert log.read_text() == "x"  # executed once
    source.write_text(f"open({str(log)!r}, 'a').write('y')\nGAIN = 2\n")
    assert load_user_object(f"{source}:GAIN") == 2
    assert log.read_text() == "xy"


def test_a_module_in_the_working_directory_is_found_without_editing_sys_path(tmp_path, monkeypatch):
    (tmp_path / "labcode_for_test").mkdir()
    (tmp_path / "labcode_for_test" / "__init__.py").write_text("")
    (tmp_path / "labcode_for_test" / "laws.py").write_text("KP = 3.5\n")
    monkeypatch.chdir(tmp_path)
    path_before = list(sys.path)
    assert load_user_object("labcode_for_test.laws:KP") == 3.5
    assert sys.path == path_before


def test_a_missing_module_is_one_line():
    with pytest.raises(ValueError, match="cannot import 'no_such_module_here'"):
        load_user_object("no_such_module_here:thing")
