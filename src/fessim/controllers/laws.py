"""Instantiating a low-level law from scenario parameters, with errors that name the parameter."""

from __future__ import annotations

import inspect
from typing import Any, Mapping

from fessim.controllers.contract import LowLevelController


def law_parameter_names(law: type) -> list[str]:
    """Parameters a law takes from a scenario: its constructor's keywords but control_period_s."""
    parameters = inspect.signature(law).parameters
    return [p for p in parameters if p not in ("self", "control_period_s")
            and parameters[p].kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)]


def build_law(law: type, parameters: Mapping[str, Any], control_period_s: float) -> LowLevelController:
    """Instantiate a law with its parameters; ValueError names an unknown or bad parameter."""
    known = law_parameter_names(law)
    unknown = sorted(set(parameters) - set(known))
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r} for {law.__name__}; known: {', '.join(known)}")
    extra = {"control_period_s": control_period_s} if "control_period_s" in inspect.signature(law).parameters else {}
    try:
        return law(**parameters, **extra)
    except (TypeError, ValueError) as error:
        raise ValueError(str(error)) from None
    except Exception as error:  # a user's constructor may fail in any way: one line, no traceback
        raise ValueError(f"{law.__name__}() raised {type(error).__name__}: {error}") from None
