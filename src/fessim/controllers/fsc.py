"""Crank-angle finite-state controller of section 5.3.1 (Figure 5.9).

Each right-leg muscle group is stimulated while the crank angle lies in its window; the left leg
uses the same windows delayed by 180 degrees. Windows may wrap through 360 degrees, e.g.
RQ [250, 90] covers 250..360 and 0..90.

The windows stay where the scenario puts them, as section 5.3.1 describes ("angle intervals in
which the muscles will be activated"). The lab's release also advances every window with the
cadence, by 30 deg x velocity / (500 deg/s) (CyclingLibrary/profile.m lines 8-20, on by
cycling_script.m line 78; its 500 deg/s cap never applies, as the speed is negated first, line
4); fessim does not: the thesis never mentions it, and its GA tuned Tables 5.2-5.3's windows
without it. Both include the window's ends (profile.m lines 54-57).
"""

from __future__ import annotations

import math
from typing import Mapping

from fessim.controllers.contract import Observation
from fessim.controllers.groups import SIDES, MuscleGroup, group_kind

LEFT_LEG_DELAY_DEG = 180.0


def in_window(angle_deg: float, start_deg: float, end_deg: float) -> bool:
    """True when angle lies in [start, end] walking forward from start, wrapping through 360."""
    span = (end_deg - start_deg) % 360.0
    if span == 0.0 and end_deg != start_deg:
        span = 360.0  # a full-turn window such as [0, 360]
    return (angle_deg - start_deg) % 360.0 <= span


def validate_window(group: str, window_deg: tuple[float, float]) -> None:
    """Raise ValueError when a window is not two angles in [0, 360] (wrapped ends up to 720 allowed)."""
    if len(window_deg) != 2:
        raise ValueError(f"window {group} must be [start, end] in degrees, got {window_deg}")
    start, end = window_deg
    if not 0.0 <= start <= 360.0 or not 0.0 <= end <= 720.0 or end - start > 360.0:
        raise ValueError(f"window {group} = {list(window_deg)} deg is outside [0, 360]")


def opposite_side(group: str) -> str:
    """The same muscle group on the other leg: 'RQ' -> 'LQ'."""
    return str(MuscleGroup.parse(group).other_side())


class CrankAngleFSC:
    """Crank-angle windows per right-leg group ('RQ', 'RH', 'RG'); left leg delayed by 180 deg.

    A positive command goes to every group whose window holds the crank angle. A negative command
    stimulates nothing, unless opposing_gain > 0 (section 5.3.2): then, for each opposing group
    kind (e.g. 'Q') whose window holds the angle on one leg, the same group of the other leg,
    which at this angle pushes against the motion, gets |command| * opposing_gain.
    After each step, `state` names the groups whose window holds the crank angle.
    """

    TUNABLE = {"window_deg": (0.0, 360.0), "opposing_gain": (0.0, 1.0)}

    def __init__(self, windows_deg: Mapping[str, tuple[float, float]], opposing_gain: float = 0.0,
                 opposing_groups: tuple[str, ...] = ("Q",)):
        for group, window in windows_deg.items():
            if group not in {"RQ", "RH", "RG"}:
                raise ValueError(f"window group must be RQ, RH or RG (right leg), got {group!r}")
            validate_window(group, window)
        if not 0.0 <= opposing_gain <= 1.0:
            raise ValueError(f"opposing_gain must be in [0, 1], got {opposing_gain}")
        unknown = set(opposing_groups) - {group_kind(g) for g in windows_deg}
        if opposing_gain > 0 and unknown:
            raise ValueError(f"opposing group {sorted(unknown)[0]!r} has no window")
        self.windows_deg = {g: (float(a), float(b)) for g, (a, b) in windows_deg.items()}
        self.opposing_gain = float(opposing_gain)
        self.opposing_groups = tuple(opposing_groups)
        kinds = [group_kind(g) for g in self.windows_deg]
        self.groups = tuple(str(MuscleGroup(side, kind)) for kind in kinds for side in SIDES)
        # per window: the right leg's group, the left's (LEFT_LEG_DELAY_DEG behind) and the window (deg)
        self._legs = [(group, str(MuscleGroup.parse(group).other_side()), window)
                      for group, window in self.windows_deg.items()]
        # each opposing group, and the group of the other leg it brakes with
        self._braked_by = {group: opposite_side(group) for group in self.groups
                           if group_kind(group) in self.opposing_groups}
        self.state = ""

    def reset(self, observation: Observation) -> None:
        """Stateless: nothing to reset."""

    def active_groups(self, crank_angle_deg: float) -> set[str]:
        """Groups whose window holds the crank angle (deg, thesis convention)."""
        active = set()
        for right, left, (start, end) in self._legs:
            if in_window(crank_angle_deg, start, end):
                active.add(right)
            if in_window(crank_angle_deg - LEFT_LEG_DELAY_DEG, start, end):
                active.add(left)
        return active

    def step(self, observation: Observation, command: float) -> dict[str, float]:
        active = self.active_groups(math.degrees(observation.crank_angle_rad))
        self.state = "+".join(g for g in self.groups if g in active) or "-"
        stimulation = dict.fromkeys(self.groups, 0.0)
        if command > 0:
            for group in active:
                stimulation[group] = min(command, 1.0)
        elif command < 0 and self.opposing_gain > 0:
            braking = min(-command * self.opposing_gain, 1.0)
            for group in active:
                if group in self._braked_by:
                    stimulation[self._braked_by[group]] = braking
        return stimulation
