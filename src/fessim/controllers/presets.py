"""Named controller presets: a low-level law, its parameters and the FSC windows (Table 5.2)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from fessim.controllers.contract import FiniteStateController, LowLevelController
from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.pi import PIController


@dataclass(frozen=True)
class Preset:
    """A controller as the thesis tuned it: law class, law parameters, right-leg windows (deg)."""

    description: str
    law: type
    parameters: Mapping[str, Any]
    windows_deg: Mapping[str, tuple[float, float]] = field(default_factory=dict)


PRESETS: dict[str, Preset] = {
    "qh-manual": Preset(
        description="PI tuned by hand on quadriceps + hamstrings, off while its output is negative "
                    "(Table 5.2, QH-Manual)",
        law=PIController,
        parameters={"kp": 2.0, "ki": 1.0},
        windows_deg={"RQ": (250.0, 90.0), "RH": (20.0, 220.0)},
    ),
}

DEFAULT_CONTROLLER = "qh-manual"


def law_parameter_names(law: type) -> list[str]:
    """Parameters a law accepts from a scenario (its init fields but the control period)."""
    return [f.name for f in dataclasses.fields(law) if f.init and f.name != "control_period_s"]


def build_law(name: str, parameters: Mapping[str, Any], control_period_s: float) -> LowLevelController:
    """The preset's low-level controller with scenario parameter overrides applied.

    Raises ValueError naming the unknown parameter or the bad value.
    """
    preset = PRESETS[name]
    known = law_parameter_names(preset.law)
    unknown = sorted(set(parameters) - set(known))
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r} for {name}; known: {', '.join(known)}")
    return preset.law(**{**preset.parameters, **parameters}, control_period_s=control_period_s)


def build_controller(
    name: str,
    parameters: Mapping[str, Any],
    windows_deg: Mapping[str, tuple[float, float]] | None,
    control_period_s: float,
) -> tuple[LowLevelController, FiniteStateController]:
    """The (low-level controller, FSC) pair of a preset with scenario overrides applied."""
    if name not in PRESETS:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(sorted(PRESETS))}")
    law = build_law(name, parameters, control_period_s)
    fsc = CrankAngleFSC(windows_deg if windows_deg is not None else PRESETS[name].windows_deg)
    return law, fsc
