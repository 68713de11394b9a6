"""What a scenario's controller can tune, and its [tuning] table checked against it where the scenario is read.

The tunable parameters are those the controller declares: its law's TUNABLE bounds (a preset tunes the
declared ones it sets; a user's law all it declares), a law-and-FSC preset's FSC's own TUNABLE, and under
the crank-angle FSC the start and end of every window and the opposing gain when the preset brakes with it.
"""

from __future__ import annotations

from typing import Any

from fessim.controllers.factory import is_custom, preset_for
from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.law_and_fsc import LawAndFSC
from fessim.tuning.space import ParameterSpace, window_bound_name


def declared_bounds(resolved: Any) -> dict[str, tuple[float, float]]:
    """{name: (low, high)} the controller declares; resolved: a ControllerSpec with every preset value written."""
    preset = preset_for(resolved.name)
    declared = getattr(preset.law, "TUNABLE", {})
    custom = is_custom(resolved.name)
    bounds = {name: b for name, b in declared.items()
              if custom or name in resolved.parameters or not resolved.parameters}
    if isinstance(preset, LawAndFSC):
        bounds.update(getattr(preset.fsc, "TUNABLE", {}))
    fsc_bounds = CrankAngleFSC.TUNABLE  # the FSC declares its own
    for group in resolved.windows_deg or {}:
        for index in (0, 1):
            bounds[window_bound_name(group, index)] = fsc_bounds["window_deg"]
    if resolved.opposing_gain:
        bounds["opposing_gain"] = fsc_bounds["opposing_gain"]
    return dict(bounds)


def tuned_space(resolved: Any, parameters: tuple[str, ...] | None,
                bounds: dict[str, tuple[float, float]]) -> ParameterSpace:
    """The declared space cut to `parameters`, with `bounds` over the declared; ValueError (one line,
    starting with the field) when a name is not tunable or nothing is."""
    declared = declared_bounds(resolved)
    if not declared:
        raise ValueError(f"tuning: the controller {resolved.name!r} declares no tunable parameter; "
                         "a [tuning] table has nothing to tune")
    for field, names in (("parameters", list(parameters or [])), ("bounds", list(bounds))):
        for name in names:
            if name not in declared:
                raise ValueError(f"tuning.{field}: {name!r} is not tunable here; tunable: {', '.join(declared)}")
    declared.update({name: tuple(pair) for name, pair in bounds.items()})
    space = ParameterSpace(declared)
    return space.subset(parameters) if parameters else space
