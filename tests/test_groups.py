"""Muscle group names parse into a side and a kind, and print back as they were written."""

import pytest

from fessim.controllers.groups import MuscleGroup, group_kind, group_side


@pytest.mark.parametrize("name, side, kind", [("RQ", "R", "Q"), ("LH", "L", "H"), ("RG", "R", "G"),
                                              ("Q", None, "Q"), ("H", None, "H")])
def test_a_name_parses_into_side_and_kind_and_round_trips(name, side, kind):
    group = MuscleGroup.parse(name)
    assert (group.side, group.kind, str(group)) == (side, kind, name)
    assert (group_side(name), group_kind(name)) == (side, kind)


def test_the_other_side_is_the_same_kind_on_the_other_leg():
    assert str(MuscleGroup.parse("RQ").other_side()) == "LQ"
    assert str(MuscleGroup.parse("LG").other_side()) == "RG"
    assert MuscleGroup.parse("LH").on("R") == MuscleGroup("R", "H")
    with pytest.raises(ValueError, match="muscle group Q has no side"):
        MuscleGroup.parse("Q").other_side()
