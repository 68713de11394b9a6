"""Named fitness functions of a trace, all written as COSTS TO MINIMISE.

Sums run over the trace's samples (0.02 s apart), as the thesis writes them, not time integrals.

- `velocity-error` (section 5.3.1.2): sum_t |reference - crank velocity|, rad/s.
- `balanced` (section 5.3.2.1): the velocity error plus, each with weight 1 by default,
  (a) for each leg and each pair of its groups (Q-H, Q-G, H-G): |sum_t a - sum_t b|, and
  (b) for each group kind: |sum_t right - sum_t left| (stimulation summed over samples), and
  (c) N - mean over sided groups of the number of samples where the group is stimulated.
  (a) and (b) compare the totals: the text asks for activation "homogeneously distributed
  between the legs and between the different muscle groups" (what Figures 5.11 and 5.14 show as
  average activations); a per-sample |a(t) - b(t)| would instead be nonzero whenever one group
  is on and the other off, which the FSC's windows (and the 180 deg delay between legs) do by
  design, so it would penalise the stimulation itself rather than its imbalance.
- `rowing-speed` (section 6.2): -(sum_t |seat velocity| (m/s) + sum |d theta / dt| (rad/s)), theta
  the motion angle unwrapped, its derivative by forward differences over the N - 1 intervals.
  The thesis maximises the sum; the cost is its negative.
- `rowing-strokes` (fessim's, not the thesis's): `rowing-speed` over complete strokes only, from
  the first to the last entry of the rowing FSC into Drive; 0 with fewer than two. The thesis's
  cost also rewards seat oscillations that never reach Handle Pull (so no arm pull, no stroke):
  the GA found such a short oscillation for ATT+OSC on this model.

`fitness_function(name, stimulation_weight=w, **options)` passes the options (the scenario's
`tuning.fitness_options`) to the cost and adds w * sum_t sum_groups stimulation; a name
'package.module:function' loads a user's function of the trace returning a cost.
"""

from __future__ import annotations

import inspect
import itertools
from functools import partial
from typing import Callable

import numpy as np
import pandas as pd

from fessim.analysis.costs import motion_speed_rad_s, seat_speed_m_s, velocity_error_rad_s
from fessim.analysis.metrics import stimulation_groups, stroke_start_times_s
from fessim.controllers.groups import SIDES, MuscleGroup
from fessim.core.user_code import check_signature, load_user_function

CostFunction = Callable[[pd.DataFrame], float]


def velocity_error(trace: pd.DataFrame) -> float:
    """sum_t |reference_velocity_rad_s - crank_velocity_rad_s| (rad/s summed over samples)."""
    return float(velocity_error_rad_s(trace["reference_velocity_rad_s"], trace["crank_velocity_rad_s"]).sum())


def stimulation_total(trace: pd.DataFrame) -> float:
    """sum_t sum_groups stimulation, every stim_ column (stimulation in [0, 1] x samples)."""
    return float(sum(trace[f"stim_{group}"].sum() for group in stimulation_groups(trace)))


def balance_terms(trace: pd.DataFrame) -> dict[str, float]:
    """The three added terms of section 5.3.2.1 (see the module docstring), in stimulation x samples."""
    groups = stimulation_groups(trace)
    totals = {group: float(trace[f"stim_{group}"].sum()) for group in groups}
    parsed = [MuscleGroup.parse(g) for g in groups]
    same_leg = sum(abs(totals[str(a)] - totals[str(b)]) for side in SIDES
                   for a, b in itertools.combinations([g for g in parsed if g.side == side], 2))
    kinds = {g.kind for g in parsed}
    right, left = SIDES
    between_legs = sum(abs(totals[str(MuscleGroup(right, kind))] - totals[str(MuscleGroup(left, kind))])
                       for kind in kinds if {str(MuscleGroup(side, kind)) for side in SIDES} <= set(totals))
    stimulated_samples = [int((trace[f"stim_{group}"] > 0).sum()) for group in groups]
    unstimulated = len(trace) - float(np.mean(stimulated_samples)) if groups else float(len(trace))
    return {"same_leg": float(same_leg), "between_legs": float(between_legs),
            "unstimulated_samples": unstimulated}


def balanced(trace: pd.DataFrame, same_leg_weight: float = 1.0, between_legs_weight: float = 1.0,
             unstimulated_weight: float = 1.0) -> float:
    """velocity_error + weighted balance_terms (section 5.3.2.1)."""
    terms = balance_terms(trace)
    return velocity_error(trace) + (same_leg_weight * terms["same_leg"]
                                    + between_legs_weight * terms["between_legs"]
                                    + unstimulated_weight * terms["unstimulated_samples"])


def rowing_speed(trace: pd.DataFrame) -> float:
    """-(sum_t |seat_velocity_m_s| + sum |d unwrap(motion_angle_rad) / dt|) (section 6.2)."""
    angle_rad = np.unwrap(trace["motion_angle_rad"].to_numpy())
    turning = motion_speed_rad_s(np.diff(angle_rad), np.diff(trace["time_s"].to_numpy()))
    return -float(seat_speed_m_s(trace["seat_velocity_m_s"]).sum() + turning.sum())


def rowing_strokes(trace: pd.DataFrame) -> float:
    """rowing_speed of the samples from the first to the last stroke start (0 if fewer than two)."""
    starts_s = stroke_start_times_s(trace)
    if len(starts_s) < 2:
        return 0.0
    time_s = trace["time_s"]
    return rowing_speed(trace[(time_s >= starts_s[0]) & (time_s < starts_s[-1])])


FITNESS_FUNCTIONS: dict[str, CostFunction] = {
    "velocity-error": velocity_error,
    "balanced": balanced,
    "rowing-speed": rowing_speed,
    "rowing-strokes": rowing_strokes,
}


def with_stimulation_cost(cost: CostFunction, stimulation_weight: float, trace: pd.DataFrame) -> float:
    """cost(trace) + stimulation_weight * stimulation_total(trace)."""
    return float(cost(trace)) + stimulation_weight * stimulation_total(trace)


def reads_energetics(name: str) -> bool:
    """Whether the fitness `name` may read a trace's energetics columns: a user's function may;
    none of FITNESS_FUNCTIONS does, so tuning with one simulates without the metabolic probes."""
    return name not in FITNESS_FUNCTIONS


def fitness_function(name: str, stimulation_weight: float = 0.0, **options: float) -> CostFunction:
    """The cost of a trace: a registered name or 'module:function', plus a stimulation cost.

    options: keyword arguments of the named function (e.g. balanced's weights).
    """
    if stimulation_weight < 0:
        raise ValueError(f"stimulation_weight must be >= 0, got {stimulation_weight}")
    if ":" in name:
        cost = load_user_function(name, "fitness function")
    elif name in FITNESS_FUNCTIONS:
        cost = FITNESS_FUNCTIONS[name]
    else:
        raise ValueError(f"unknown fitness function {name!r}; known: {', '.join(FITNESS_FUNCTIONS)} "
                         "or module:function")
    if options:
        accepted = list(inspect.signature(cost).parameters)[1:]  # the names after the trace
        unknown = sorted(set(options) - set(accepted))
        if unknown:
            raise ValueError(f"fitness {name!r} takes no option {unknown[0]!r}; "
                             f"it takes: {', '.join(accepted) or 'none'}")
        cost = partial(cost, **options)
    if ":" in name:
        check_signature(cost, name, "fitness function", None)  # the trace, the options bound above
    if stimulation_weight:
        return partial(with_stimulation_cost, cost, float(stimulation_weight))
    return cost
