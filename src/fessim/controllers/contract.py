"""The small contract between the loop and every controller (gymnasium-like reset/step).

A low-level controller turns the tracking error into one signed command u; a finite-state
controller (FSC) decides which muscle groups receive it. Both are plain Python objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Protocol

CONTROL_PERIOD_S = 0.02
"""The control period (s): the thesis's 50 Hz loop, and every controller's and scenario's default."""


@dataclass(frozen=True)
class Observation:
    """What the sensors report at one control step, in the thesis's crank convention.

    crank_angle_rad: 0 = right pedal up, growing with forward pedalling, in [0, 2 pi).
    crank_velocity_rad_s: positive when pedalling forward.
    """

    time_s: float
    crank_angle_rad: float
    crank_velocity_rad_s: float


@dataclass(frozen=True)
class RowingObservation:
    """What the ergometer's sensors report at one control step.

    seat_position_m / handle_position_m: along the ergometer rail (thesis convention: seat at
    +0.29 m in Catch, -0.07 m in Handle Pull); velocities are their time derivatives;
    motion_angle_rad: eq 6.1-6.2, 0 at Catch, pi at Handle Pull, in [0, 2 pi).
    """

    time_s: float
    seat_position_m: float
    seat_velocity_m_s: float
    handle_position_m: float
    handle_velocity_m_s: float
    motion_angle_rad: float


class LowLevelController(Protocol):
    """Computes the signed stimulation command u from the reference and the observation.

    Constructor keyword arguments are its parameters (scenario `controller.parameters`); it may
    take `control_period_s`, and may declare `TUNABLE = {name: (low, high)}` for tuning and a
    `signals() -> dict[str, float]` method whose values the trace records each step.
    """

    def reset(self, observation: Observation) -> None: ...

    def step(self, t_s: float, observation: Observation, reference_rad_s: float) -> float: ...


class FiniteStateController(Protocol):
    """Routes a command to muscle groups (e.g. 'RQ', 'LH') as stimulations in [0, 1].

    `state` names the FSC's current state (for the trace) after each step.
    """

    groups: tuple[str, ...]
    state: str

    def reset(self, observation: Observation) -> None: ...

    def step(self, observation: Observation, command: float) -> Mapping[str, float]: ...
