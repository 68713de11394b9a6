"""Muscle group names: a side ('R' right, 'L' left, or none) and a kind ('Q' quadriceps,
'H' hamstrings, 'G' gluteus).

Cycling stimulates sided groups ('RQ', 'LH'); rowing both legs at once ('Q', 'H'). Parse a name
once instead of slicing it:

    MuscleGroup.parse("RQ").side == "R";  .kind == "Q";  str(.other_side()) == "LQ"
"""

from __future__ import annotations

from dataclasses import dataclass

SIDES = ("R", "L")
KINDS = ("Q", "H", "G")  # in the order the thesis lists them


@dataclass(frozen=True)
class MuscleGroup:
    """A muscle group: side 'R', 'L' or None (both legs), and its kind."""

    side: str | None
    kind: str

    @classmethod
    def parse(cls, name: str) -> "MuscleGroup":
        """'RQ' -> side 'R', kind 'Q'; 'Q' (no side letter before a kind) -> side None."""
        if len(name) > 1 and name[0] in SIDES:
            return cls(name[0], name[1:])
        return cls(None, name)

    def __str__(self) -> str:
        return (self.side or "") + self.kind

    def on(self, side: str) -> "MuscleGroup":
        """The same kind on that side."""
        return MuscleGroup(side, self.kind)

    def other_side(self) -> "MuscleGroup":
        """The same kind on the other leg: 'RQ' -> 'LQ'; ValueError for a group without a side."""
        if self.side is None:
            raise ValueError(f"muscle group {self} has no side")
        return self.on("L" if self.side == "R" else "R")


def group_kind(name: str) -> str:
    """The kind of a group's name: 'RQ' -> 'Q', 'Q' -> 'Q'."""
    return MuscleGroup.parse(name).kind


def group_side(name: str) -> str | None:
    """The side of a group's name: 'LH' -> 'L', 'H' -> None."""
    return MuscleGroup.parse(name).side
