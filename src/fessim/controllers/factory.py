"""Build a (low-level controller, FSC) pair from a preset name or a user's class.

Presets: the crank-angle FSC's (presets.py: a law under the crank-angle FSC), the rowing FSC's
(rowing_presets.py) and those an exercise plugin brings (law_and_fsc.LawAndFSC). Each exercise
declares the presets it owns (Exercise.presets) and registers them as it loads
(fessim.exercises.registry), so which exercise a preset is for is the exercises' knowledge. A user's controller is named 'package.module:ClassName' or
'path/to/file.py:ClassName'; it is a low-level law (see contract.py) and is combined with the
crank-angle FSC of the scenario's windows, QH-Manual's by default, unless the law brings its own
FSC as its `fsc` attribute.
"""

from __future__ import annotations

import hashlib
import inspect
from dataclasses import dataclass
from typing import Any, Mapping

from fessim.controllers.contract import FiniteStateController, LowLevelController
from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.law_and_fsc import LawAndFSC, build_law_and_fsc
from fessim.controllers.laws import build_law
from fessim.controllers.presets import PRESETS, QH_MANUAL_WINDOWS, Preset
from fessim.controllers.rowing_presets import ROWING_PRESETS
from fessim.core.user_code import load_user_object

# Every registered preset by name: (the name of the exercise that owns it, the preset).
_OWNED: dict[str, tuple[str, Preset | LawAndFSC]] = {}
# A user's law runs under this preset's FSC windows, so it is for the exercise that owns it.
USER_LAW_WINDOWS_OF = "qh-manual"


def is_custom(name: str) -> bool:
    """True for 'module:Class' names, which load a user's controller class."""
    return ":" in name


def load_custom_class(name: str) -> type:
    """Import the class named 'package.module:Class' or 'file.py:Class'; ValueError if impossible."""
    law = load_user_object(name)
    if not inspect.isclass(law) or not all(callable(getattr(law, m, None)) for m in ("reset", "step")):
        raise ValueError(f"{name!r} is not a class with reset() and step() methods")
    return law


def source_digest(name: str, parameters: Mapping[str, Any] | None = None) -> str:
    """Hash of a user's controller source, so editing it changes the scenario hash; with the class's
    optional `input_digest(parameters)` (e.g. a file it reads) hashed in."""
    law = load_custom_class(name)
    digest = hashlib.sha256(inspect.getsource(inspect.getmodule(law)).encode()).hexdigest()
    if callable(getattr(law, "input_digest", None)):
        digest = hashlib.sha256((digest + law.input_digest(parameters or {})).encode()).hexdigest()
    return digest


def register_presets(exercise: str, presets: Mapping[str, LawAndFSC]) -> None:
    """Make an exercise's presets known by name, as that exercise's; ValueError when one is no
    LawAndFSC (or crank-angle Preset) or its name is another exercise's preset."""
    for name, preset in presets.items():
        if not isinstance(preset, (LawAndFSC, Preset)):
            raise ValueError(f"preset {name!r} of {exercise} is a {type(preset).__name__}, not a LawAndFSC")
        owner = _OWNED.get(name, (exercise,))[0]
        if owner != exercise or is_custom(name):
            raise ValueError(f"preset {name!r} of {exercise}: the name is taken by {owner}"
                             if owner != exercise else f"preset {name!r} of {exercise}: a name without ':'")
        _OWNED[name] = (exercise, preset)


def preset_for(name: str) -> Preset | LawAndFSC:
    """The preset of that name (the crank-angle FSC's, the rowing FSC's or an exercise plugin's), or
    a preset-like record for a user's class."""
    if is_custom(name):
        return Preset(f"user controller {name}", load_custom_class(name), {}, QH_MANUAL_WINDOWS)
    if name in ROWING_PRESETS:
        return ROWING_PRESETS[name]
    if name in _OWNED:
        return _OWNED[name][1]
    if name not in PRESETS:
        plugins = set(_OWNED) - set(PRESETS) - set(ROWING_PRESETS)
        known = [n for n in sorted(PRESETS) + sorted(ROWING_PRESETS) + sorted(plugins) if not n.endswith("@thesis")]
        shown = name if len(name) <= 80 else name[:80] + "..."
        raise ValueError(f"unknown controller {shown!r}; known: {', '.join(known)} (the thesis's also as "
                         "NAME@thesis; `fessim controllers` lists them) or module:Class")
    return PRESETS[name]


def preset_exercise(name: str) -> str:
    """The name of the exercise that owns a preset; a user's law is for the owner of the windows
    it runs under (USER_LAW_WINDOWS_OF). ValueError for an unknown name or one no exercise owns
    (fessim.exercises registers its own as it is imported)."""
    preset_for(name)
    return user_law_exercise() if is_custom(name) else _owner(name)


def user_law_exercise() -> str:
    """The name of the exercise a user's law runs for: the owner of USER_LAW_WINDOWS_OF."""
    return _owner(USER_LAW_WINDOWS_OF)


def _owner(name: str) -> str:
    if name not in _OWNED:
        raise ValueError(f"no exercise owns the controller {name!r}: import fessim.exercises first")
    return _OWNED[name][0]


def has_crank_windows(name: str) -> bool:
    """True when the controller runs under the crank-angle FSC (cycling's presets and a user's law)."""
    return isinstance(preset_for(name), Preset)


@dataclass(frozen=True)
class ResolvedController:
    """A controller with the scenario's values over its preset's, merged here and nowhere else: what
    builds the (law, FSC) pair, what the scenario hash holds and what tuning starts from.

    parameters: the law's values (for a law-and-FSC preset, the law's and any FSC override);
    windows_deg, opposing_gain, opposing_groups: the crank-angle FSC's (None for a law-and-FSC preset).
    """

    name: str
    preset: Preset | LawAndFSC
    parameters: Mapping[str, Any]
    windows_deg: Mapping[str, tuple[float, float]] | None = None
    opposing_gain: float | None = None
    opposing_groups: tuple[str, ...] | None = None

    def build(self, control_period_s: float) -> tuple[LowLevelController, FiniteStateController]:
        """The (low-level controller, FSC) pair."""
        if isinstance(self.preset, LawAndFSC):
            return build_law_and_fsc(self.name, self.preset, self.parameters, control_period_s)
        law = build_law(self.preset.law, self.parameters, control_period_s)
        if is_custom(self.name) and getattr(law, "fsc", None) is not None:
            return law, law.fsc  # a user's law that routes the groups itself (e.g. a per-channel policy)
        return law, CrankAngleFSC(self.windows_deg, opposing_gain=self.opposing_gain,
                                  opposing_groups=self.opposing_groups)


def resolve_controller(name: str, parameters: Mapping[str, Any] | None = None,
                       windows_deg: Mapping[str, tuple[float, float]] | None = None,
                       opposing_gain: float | None = None,
                       opposing_groups: tuple[str, ...] | None = None) -> ResolvedController:
    """The preset `name` with these values over its own (None: the preset's)."""
    preset = preset_for(name)
    merged = {**preset.parameters, **(parameters or {})}
    if isinstance(preset, LawAndFSC):  # its FSC has no crank windows
        return ResolvedController(name, preset, merged)
    return ResolvedController(
        name, preset, merged,
        windows_deg=windows_deg if windows_deg is not None else preset.windows_deg,
        opposing_gain=preset.opposing_gain if opposing_gain is None else opposing_gain,
        opposing_groups=preset.opposing_groups if opposing_groups is None else tuple(opposing_groups))
