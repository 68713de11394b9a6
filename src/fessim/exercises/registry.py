"""Finding an exercise by the name a scenario gives: fessim's own, an entry point, or a user's class.

    exercise = "cycling"                       fessim's own (cycling, rowing)
    exercise = "knee-extension"                a `fessim.exercises` entry point of an installed package
    exercise = "path/to/file.py:Class"         a user's file (relative to the working directory, or
    exercise = "package.module:Class"          to the scenario file) or module (fessim.core.user_code)

Each is a subclass of fessim.exercises.Exercise, made once per process; its controller presets
become known by name as it loads (fessim.controllers.factory.register_presets).
"""

from __future__ import annotations

import hashlib
import inspect
from importlib import import_module
from importlib.metadata import entry_points
from pathlib import Path

from fessim.controllers.factory import register_presets
from fessim.core.user_code import load_user_object
from fessim.exercises.base import Exercise

DEFAULT_EXERCISE = "cycling"
ENTRY_POINT_GROUP = "fessim.exercises"
BUILT_IN = {"cycling": ("fessim.exercises.cycling_exercise", "Cycling"),
            "rowing": ("fessim.exercises.rowing_exercise", "Rowing")}
# What every exercise must set (the base class leaves them undefined).
REQUIRED = ("name", "duration_s", "accuracy", "default_controller", "reference", "groups")

_LOADED: dict[str, Exercise] = {}


def is_user_exercise(name: str) -> bool:
    """True for 'file.py:Class' and 'package.module:Class' names."""
    return ":" in name


def exercise_names() -> tuple[str, ...]:
    """fessim's own exercises, then the installed packages' entry points."""
    return (*BUILT_IN, *sorted(ep.name for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name not in BUILT_IN))


def exercise_for(name: str) -> Exercise:
    """The exercise of that name; ValueError (one line) naming the known ones, or why the class
    cannot serve."""
    key = _key(name)
    if key not in _LOADED:
        _LOADED[key] = _checked(name, _load_class(name))
    return _LOADED[key]


def source_sha256(name: str) -> str | None:
    """SHA-256 of the file that defines a user's or a package's exercise class (None for fessim's
    own, which fessim's version names), so editing it changes the scenario hash."""
    if name in BUILT_IN:
        return None
    path = inspect.getsourcefile(type(exercise_for(name)))
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def near(name: str, folder: Path) -> str:
    """A 'file.py:name' that points at no file from the working directory but at one beside
    `folder` (the scenario file's), made absolute; any other name unchanged."""
    module, _, attribute = name.rpartition(":")
    if ":" in name and module.endswith(".py") and not Path(module).is_absolute() \
            and not Path(module).exists() and (Path(folder) / module).is_file():
        return f"{(Path(folder) / module).resolve()}:{attribute}"
    return name


def _key(name: str) -> str:
    module, _, attribute = name.rpartition(":")
    return f"{Path(module).resolve()}:{attribute}" if module.endswith(".py") else name


def _load_class(name: str) -> type:
    if name in BUILT_IN:
        module, attribute = BUILT_IN[name]
        return getattr(import_module(module), attribute)
    if is_user_exercise(name):
        return load_user_object(name)
    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        shown = name if len(name) <= 80 else name[:80] + "..."
        raise ValueError(f"unknown exercise {shown!r}; known: {', '.join(exercise_names())} or file.py:Class")
    try:
        return found[0].load()
    except Exception as error:  # noqa: BLE001 - a package's module may fail in any way
        raise ValueError(f"cannot load exercise {name!r} ({found[0].value}): {type(error).__name__}: {error}") from None


def _checked(name: str, cls) -> Exercise:
    if not (inspect.isclass(cls) and issubclass(cls, Exercise)):
        raise ValueError(f"{name!r} is not a subclass of fessim.exercises.Exercise")
    missing = [attribute for attribute in REQUIRED if not hasattr(cls, attribute)]
    if missing:
        raise ValueError(f"exercise {name!r} does not set {', '.join(missing)}")
    try:
        exercise = cls()
    except Exception as error:  # noqa: BLE001 - a user's constructor may fail in any way
        raise ValueError(f"{name!r}() raised {type(error).__name__}: {error}") from None
    if exercise.name in BUILT_IN and name not in BUILT_IN:
        raise ValueError(f"exercise {name!r} calls itself {exercise.name!r}, the name of fessim's own")
    register_presets(exercise.name, exercise.presets)
    return exercise


def _load_fessims_own() -> None:
    """Load cycling and rowing, so their presets are known, with their owners, before any plugin's."""
    for name in BUILT_IN:
        exercise_for(name)


_load_fessims_own()
