"""What is specific to each exercise: how to build its model and read its sensors."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from fessim.exercises import cycling


@dataclass(frozen=True)
class Exercise:
    """The OpenSim side of one exercise, as the loop and the plant need it."""

    build_model: Callable[..., object]
    group_muscles: Callable[[str], tuple[str, ...]]
    observe: Callable
    constraint_gap_m: Callable
    load_actuator: str
    passive_load_torque_n_m: Callable
    check_fits: Callable


EXERCISES = {
    "cycling": Exercise(
        build_model=lambda **options: cycling.build_tricycle(cycling.TricycleOptions(**options)),
        group_muscles=cycling.group_muscles,
        observe=cycling.observe,
        constraint_gap_m=cycling.pedal_gap_m,
        load_actuator=cycling.LOAD_ACTUATOR,
        passive_load_torque_n_m=cycling.bushing_torque_n_m,
        check_fits=cycling.check_feet_reach_pedals,
    ),
}
