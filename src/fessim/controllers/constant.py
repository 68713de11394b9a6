"""Constant stimulation level (section 6.2.1): the rowing FSC decides which group receives it."""

from __future__ import annotations

from dataclasses import dataclass

from fessim.controllers.contract import RowingObservation


@dataclass
class ConstantLevel:
    """Returns the same level every step; the reference is not used.

    level: stimulation in [0, 1] (1 = maximal contraction); the thesis tested 0.25, 0.50, 0.75.
    """

    TUNABLE = {"level": (0.0, 1.0)}

    level: float = 0.5

    def __post_init__(self) -> None:
        if not 0.0 <= self.level <= 1.0:
            raise ValueError(f"level must be in [0, 1], got {self.level}")

    def reset(self, observation: RowingObservation) -> None:
        """Stateless: nothing to reset."""

    def step(self, t_s: float, observation: RowingObservation, reference_rad_s: float) -> float:
        return self.level
