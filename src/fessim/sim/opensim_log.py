"""OpenSim's own log: into the run's results folder (opensim.log), never onto the terminal.

OpenSim 4.6 logs through spdlog to the process's standard output (file descriptor 1), through a
console sink that Python cannot remove, and by default also into ./opensim.log of whatever the
working directory is. fessim removes that file sink, keeps the console at errors only, and while a
run writes a results folder points descriptor 1 at the folder's opensim.log with the full log
(level info). Python's own sys.stdout moves to a copy of the terminal's descriptor meanwhile, so
progress bars and a controller's prints still show.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

import opensim as osim

CONSOLE_LEVEL = "error"  # what OpenSim may print when no run redirects it
FILE_LEVEL = "info"
_redirecting = threading.Lock()  # descriptor 1 is the process's: one redirection at a time
_libc = ctypes.CDLL(ctypes.util.find_library("c")) if ctypes.util.find_library("c") else None


def quiet_opensim() -> None:
    """No ./opensim.log in the working directory, and only errors on the console."""
    osim.Logger.removeFileSink()
    osim.Logger.setLevelString(CONSOLE_LEVEL)


def _flush_c_stdout() -> None:
    if _libc is not None:
        _libc.fflush(None)


def _writes_to_descriptor_1(stream) -> bool:
    try:
        return stream.fileno() == 1
    except (AttributeError, OSError, ValueError):  # a pytest capture, a notebook, a CliRunner
        return False


@contextmanager
def opensim_log_to(path: Path):
    """Within this block, OpenSim logs (level info) into `path`, which is truncated first."""
    if not _redirecting.acquire(blocking=False):  # another run of this process redirects: its file gets it
        yield
        return
    previous_level = osim.Logger.getLevelString()
    python_stdout = sys.stdout
    swap_python = _writes_to_descriptor_1(python_stdout)
    if python_stdout is not None:
        python_stdout.flush()
    _flush_c_stdout()
    terminal = os.dup(1)
    log = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        if swap_python:
            sys.stdout = os.fdopen(os.dup(terminal), "w", buffering=1, encoding=python_stdout.encoding,
                                   errors=python_stdout.errors)
        os.dup2(log, 1)
        osim.Logger.setLevelString(FILE_LEVEL)
        yield
    finally:
        osim.Logger.setLevelString(previous_level)
        _flush_c_stdout()
        os.dup2(terminal, 1)
        if swap_python:
            sys.stdout.close()
            sys.stdout = python_stdout
        os.close(terminal)
        os.close(log)
        _redirecting.release()
