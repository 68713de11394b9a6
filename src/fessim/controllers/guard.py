"""Calling a controller's code from the loop: whatever it raises, exits or returns ends the run as
'failed' with one line saying what and when, never with a traceback that loses the trace.
"""

from __future__ import annotations

import math


class ControllerFailure(RuntimeError):
    """The controller raised, called sys.exit or returned a command that is not a finite number."""


class controller_errors:
    """`with controller_errors(t_s):` turns whatever a controller's code raises inside the block into a one-line
    ControllerFailure (a class, not a generator's context manager: the loop enters one every step)."""

    __slots__ = ("t_s",)

    def __init__(self, t_s: float):
        self.t_s = t_s

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind, error, traceback) -> bool:
        if error is None or isinstance(error, ControllerFailure):
            return False
        if isinstance(error, SystemExit):
            raise ControllerFailure(f"controller called sys.exit({error.code!r}) at t={self.t_s:.2f} s") from None
        if isinstance(error, Exception):
            raise ControllerFailure(f"controller raised {type(error).__name__} at t={self.t_s:.2f} s: "
                                    f"{_first_line(error)}") from error
        return False


def finite_command(command, t_s: float) -> float:
    """The low-level controller's command as a float; ControllerFailure if it is not a finite number."""
    try:
        value = float(command)
    except (TypeError, ValueError):
        raise ControllerFailure(f"controller returned {repr(command)[:60]} at t={t_s:.2f} s, not a number") from None
    if not math.isfinite(value):
        raise ControllerFailure(f"controller returned {value} at t={t_s:.2f} s")
    return value


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0][:200] if text else "no message"
