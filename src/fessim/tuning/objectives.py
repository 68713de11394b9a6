"""Objectives and constraints of a multi-objective tuning, as written by a user, and their values
as the optimiser minimises them.

An objective is `NAME` (minimised), `min(NAME)` or `max(NAME)`; NAME is a run's metric, a
fessim.analysis.objectives measure, a user's 'module:function' of the trace, or a short name:
rmse (velocity_rmse_deg_s), charge (charge_mc), fatigue (force_capacity_loss) and knee_moment
(peak_knee_moment_n_m). A constraint is `NAME <= BOUND` or `NAME >= BOUND` (BOUND in NAME's unit);
its value told to the optimiser is <= 0 when it holds.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

SHORT_NAMES = {"rmse": "velocity_rmse_deg_s", "charge": "charge_mc", "fatigue": "force_capacity_loss",
               "knee_moment": "peak_knee_moment_n_m"}
_NAME = r"[A-Za-z_][\w.]*(?::[\w.]+)?|[\w./-]+\.py:\w+"
_OBJECTIVE = re.compile(rf"^\s*(?:(min|max)\(\s*({_NAME})\s*\)|({_NAME}))\s*$")
_CONSTRAINT = re.compile(rf"^\s*({_NAME})\s*(<=|>=)\s*([-+0-9.eE]+)\s*$")


@dataclass(frozen=True)
class Objective:
    """name: the measure (short names expanded); maximise: whether higher is better."""

    name: str
    maximise: bool = False

    @property
    def label(self) -> str:
        """As written back: 'name' or 'max(name)'."""
        return f"max({self.name})" if self.maximise else self.name

    def minimised(self, value: float) -> float:
        """The value the optimiser minimises: value, or -value when maximised."""
        return -value if self.maximise else value


@dataclass(frozen=True)
class Constraint:
    """name <= bound (at_most) or name >= bound."""

    name: str
    at_most: bool
    bound: float

    @property
    def label(self) -> str:
        """As written back: 'name <= bound'."""
        return f"{self.name} {'<=' if self.at_most else '>='} {self.bound:g}"

    def violation(self, value: float) -> float:
        """value - bound (<=) or bound - value (>=): <= 0 when the constraint holds."""
        return value - self.bound if self.at_most else self.bound - value


def parse_objective(text: str) -> Objective:
    """An Objective from 'NAME', 'min(NAME)' or 'max(NAME)'; ValueError in one line otherwise."""
    match = _OBJECTIVE.match(text)
    if not match:
        raise ValueError(f"objective {text!r}: write NAME, min(NAME) or max(NAME)")
    direction, wrapped, bare = match.groups()
    name = wrapped or bare
    return Objective(SHORT_NAMES.get(name, name), maximise=direction == "max")


def parse_constraint(text: str) -> Constraint:
    """A Constraint from 'NAME <= BOUND' or 'NAME >= BOUND'; ValueError in one line otherwise."""
    match = _CONSTRAINT.match(text)
    bound = None
    if match:
        try:
            bound = float(match.group(3))
        except ValueError:
            bound = None
    if bound is None or not math.isfinite(bound):
        raise ValueError(f"constraint {text!r}: write NAME <= NUMBER or NAME >= NUMBER, "
                         "e.g. saturated_fraction <= 0.05")
    name = match.group(1)
    return Constraint(SHORT_NAMES.get(name, name), at_most=match.group(2) == "<=", bound=bound)


def parse_objectives(texts: list[str] | tuple[str, ...]) -> list[Objective]:
    """At least two distinct objectives; ValueError otherwise."""
    objectives = [parse_objective(t) for t in texts]
    if len(objectives) < 2:
        raise ValueError(f"objectives: give at least two (got {len(objectives)}); one objective is `fessim tune`'s GA")
    names = [o.name for o in objectives]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"objectives: {repeated[0]!r} is given twice")
    return objectives
