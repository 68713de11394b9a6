"""The muscle response models by name, and how to build one for a channel."""

from __future__ import annotations

from fessim.stimulation.device import DEFAULT_CHANNEL_BY_MODEL, Channel, StimulationError
from fessim.stimulation.ding2003 import Ding2003
from fessim.stimulation.ding2007 import Ding2007
from fessim.stimulation.excitation import Excitation
from fessim.stimulation.hmed2018 import Hmed2018
from fessim.stimulation.model import ResponseModel
from fessim.stimulation.three_compartment import ThreeCompartment
from fessim.stimulation.veltink_riener import VeltinkRiener

MODELS: dict[str, type[ResponseModel]] = {
    cls.name: cls for cls in (Excitation, Ding2003, Ding2007, Hmed2018, VeltinkRiener, ThreeCompartment)}


def make_model(name: str, channel: Channel | None = None, **overrides) -> ResponseModel:
    """The model called name for a channel (default: DEFAULT_CHANNEL_BY_MODEL[name]), parameters overridden."""
    if name not in MODELS:
        raise StimulationError("model", f"unknown stimulation model {name!r}; use one of {', '.join(MODELS)}")
    return MODELS[name](channel or DEFAULT_CHANNEL_BY_MODEL[name], **overrides)
