"""The plant seam: what the loop (fessim.sim.loop) and the environments ask of an engine.

An engine turns each control period's muscle drive and machine controls into the next state of the
exercise: OpenSim itself (fessim.sim.opensim_plant.OpenSimPlant, the default and the referee) or a
faster engine built from the same model. Everything above this seam (controllers, stimulation,
environment modifications, trace, metrics, results folder) is the same for both.
"""

from __future__ import annotations

from typing import Mapping, Protocol

import numpy as np


class PlantFailure(RuntimeError):
    """The engine could not go on: assembly, integrator, NaN state or a broken constraint."""


class Plant(Protocol):
    """One exercise's forward dynamics, one control period at a time.

    model_name: the model's name (the states file's header).
    state_labels: the names of the full state's variables, in `state_values()` order.
    constraint_gap_m: worst violation of the model's closing constraints in the current state (m).
    masses: {"muscle_masses_kg": {muscle: kg}, "body_mass_kg": kg} when energetics are recorded, else {}.
    """

    model_name: str
    state_labels: list[str]
    constraint_gap_m: float
    masses: dict

    @property
    def time_s(self) -> float:
        """Time of the current state (s)."""

    def apply(self, stimulation: Mapping[str, float], actuator_controls: Mapping[str, float] | None = None) -> None:
        """Hold each group's level (0-1) on its muscles and each machine actuator's control until the next advance."""

    def apply_profile(self, times_s, levels_by_group: Mapping[str, list[float]],
                      actuator_controls: Mapping[str, float] | None = None) -> None:
        """Drive each group's muscles piecewise-linearly through levels at times_s (s) until the next advance."""

    def advance(self, t_end_s: float) -> None:
        """Integrate to t_end_s (s); raise PlantFailure when the engine cannot."""

    def observe(self):
        """What perfect sensors read now: the exercise's observation dataclass."""

    def record(self, controls: Mapping[str, float]) -> dict[str, float]:
        """The machine's signals for this step's trace row (e.g. load_torque_n_m)."""

    def activations(self) -> dict[str, float]:
        """Activation of every driven muscle now."""

    def energetics(self) -> dict[str, float]:
        """The metabolic and work rates of the current state ({} when the run records none)."""

    def state_values(self) -> np.ndarray:
        """The full state now, in `state_labels` order (SI units, radians)."""
