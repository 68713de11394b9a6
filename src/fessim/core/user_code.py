"""A user's code named 'package.module:name' or 'path/file.py:name': controllers, costs, rewards.

Importing a user's module may fail in any way, even by calling sys.exit: every failure is one
ValueError line, so the caller reports it as bad input naming its field.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Callable


def load_user_object(name: str) -> object:
    """The object `name` points at; ValueError (one line) when the module cannot be imported or lacks it."""
    module_name, _, attribute = name.rpartition(":")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name).resolve()
            spec = importlib.util.spec_from_file_location(f"fessim_user_{path.stem}", path)
            if spec is None or not path.exists():
                raise ImportError(f"no file {module_name}")
            module = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = module
            spec.loader.exec_module(module)
        else:
            if "" not in sys.path:
                sys.path.insert(0, "")  # the working directory, as `python -m` would
            module = importlib.import_module(module_name)
    except SystemExit as stop:  # reported, not obeyed
        raise ValueError(f"cannot import {module_name!r}: it called sys.exit({stop.code!r})") from None
    except Exception as error:  # noqa: BLE001 - a user's module may fail in any way
        raise ValueError(f"cannot import {module_name!r}: {error}") from None
    if not hasattr(module, attribute):
        raise ValueError(f"{module_name!r} has no {attribute!r}")
    return getattr(module, attribute)


def load_user_function(name: str, what: str) -> Callable:
    """The function `name` points at (`what` names it in errors: 'fitness function', 'reward function')."""
    try:
        function = load_user_object(name)
    except ValueError as error:
        raise ValueError(f"cannot load {what} {name!r}: {error}") from None
    if not callable(function):
        raise ValueError(f"{name!r} is not a function")
    return function
