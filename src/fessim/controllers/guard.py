"""Calling a controller's code from the loop: whatever it raises, exits or returns ends the run as
'failed' with one line saying what and when, never with a traceback that loses the trace.
"""

from __future__ import annotations

import math
from contextlib import contextmanager


class ControllerFailure(RuntimeError):
    """The controller raised, called sys.exit or returned a command that is not a finite number."""


@contextmanager
def controller_errors(t_s: float):
    """Turn whatever a controller's code raises inside the block into a one-line ControllerFailure."""
    try:
        yield
    except ControllerFailure:
        raise
    except Exception as error:
        raise ControllerFailure(f"controller raised {type(error).__name__} at t={t_s:.2f} s: "
                                f"{_first_line(error)}") from error
    except SystemExit as exit_request:
        raise ControllerFailure(f"controller called sys.exit({exit_request.code!r}) at t={t_s:.2f} s") from None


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
