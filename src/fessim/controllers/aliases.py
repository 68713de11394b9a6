"""The NAME@thesis aliases: every preset keeps the thesis's values under NAME@thesis, and NAME
holds the values re-tuned on this project's model where there are any."""

from __future__ import annotations

from typing import Mapping, TypeVar

PresetT = TypeVar("PresetT")
THESIS_SUFFIX = "@thesis"


def with_thesis_aliases(thesis: Mapping[str, PresetT], retuned: Mapping[str, PresetT]) -> dict[str, PresetT]:
    """The thesis's presets, the re-tuned ones in their place, then every thesis preset as NAME@thesis."""
    return {**thesis, **retuned, **{f"{name}{THESIS_SUFFIX}": preset for name, preset in thesis.items()}}


def distinct_presets(presets: Mapping[str, PresetT]) -> dict[str, PresetT]:
    """The presets without the NAME@thesis aliases that still equal NAME."""
    return {name: preset for name, preset in presets.items()
            if not (name.endswith(THESIS_SUFFIX) and presets.get(name.removesuffix(THESIS_SUFFIX)) is preset)}
