"""A controller preset made of a low-level law and a finite-state controller class, each with its values.

Rowing's presets are such pairs, and so is any exercise plugin's: the scenario's
`controller.parameters` go to whichever of the two takes them by name. Free of OpenSim.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from fessim.controllers.contract import CONTROL_PERIOD_S
from fessim.controllers.laws import build_law, law_parameter_names


@dataclass(frozen=True)
class LawAndFSC:
    """A controller as a preset: law and FSC classes and their constructor values.

    law: the low-level law class (fessim.controllers.contract.LowLevelController); parameters: its
    values; fsc: the finite-state controller class (contract.FiniteStateController); fsc_parameters:
    its values. Each class may declare TUNABLE = {parameter: (low, high)} for `fessim tune`.
    """

    description: str
    law: type
    parameters: Mapping[str, Any]
    fsc: type
    fsc_parameters: Mapping[str, Any]


def build_law_and_fsc(name: str, preset: LawAndFSC, parameters: Mapping[str, Any],
                      control_period_s: float = CONTROL_PERIOD_S) -> tuple[Any, Any]:
    """The (law, FSC) pair of a preset from resolved parameters (the law's, already over the preset's,
    and FSC overrides: fessim.controllers.factory.resolve_controller), each going to the one that
    takes it; the FSC's other values are the preset's.

    A law with a `follow(fsc)` method (e.g. one that reads the FSC's state) is made to follow the
    FSC. ValueError names an unknown parameter or a bad value.
    """
    law_names, fsc_names = law_parameter_names(preset.law), law_parameter_names(preset.fsc)
    unknown = sorted(set(parameters) - set(law_names) - set(fsc_names))
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r} for {name}; known: "
                         f"{', '.join(law_names + fsc_names)}")
    law = build_law(preset.law, {k: v for k, v in parameters.items() if k in law_names}, control_period_s)
    try:
        fsc = preset.fsc(**{**preset.fsc_parameters, **{k: v for k, v in parameters.items() if k in fsc_names}})
    except (TypeError, ValueError) as error:
        raise ValueError(str(error)) from None
    if hasattr(law, "follow"):
        law.follow(fsc)
    return law, fsc
