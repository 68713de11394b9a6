"""Atomic writes (fessim.core.atomic) from two processes at once, as two studies in one folder do."""

from __future__ import annotations

import subprocess
import sys

WRITER = """
import sys
from pathlib import Path
from fessim.core.atomic import write_text_atomically
for _ in range(300):
    write_text_atomically(Path(sys.argv[1]), sys.argv[2] * 2000)
"""


def test_two_processes_writing_one_file_both_finish_and_leave_it_whole(tmp_path):
    target = tmp_path / "summary.csv"
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(target), text], stderr=subprocess.PIPE)
               for text in ("a", "b")]
    errors = [writer.communicate()[1].decode() for writer in writers]
    assert [writer.returncode for writer in writers] == [0, 0], errors
    assert target.read_text() in ("a" * 2000, "b" * 2000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.csv"]  # no temporary left behind
