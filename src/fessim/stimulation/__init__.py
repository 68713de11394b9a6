"""The stimulation layer: stimulator channels, pulses on their own clock, and muscle response models.

Pure Python (no OpenSim): controller u -> Channel -> Stimulator pulses -> ResponseModel normalised force.
"""

from fessim.stimulation.device import DEFAULT_CHANNEL_BY_MODEL, Channel, StimulationError, check_pulse
from fessim.stimulation.model import ResponseModel
from fessim.stimulation.registry import MODELS, make_model
from fessim.stimulation.stimulator import Stimulator

__all__ = ["Channel", "DEFAULT_CHANNEL_BY_MODEL", "MODELS", "ResponseModel", "StimulationError", "Stimulator",
           "check_pulse", "make_model"]
