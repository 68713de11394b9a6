"""A user's code named 'package.module:name' or 'path/file.py:name': controllers, costs, rewards.

Importing a user's module may fail in any way, even by calling sys.exit: every failure is one
ValueError line, so the caller reports it as bad input naming its field. A file is executed once per
process for each content it has (cached by its SHA-256, so an edited file is read anew), and a
module is looked for in the working directory after sys.path, without adding it to sys.path.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import math
import importlib.machinery
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import Callable

_FILE_MODULES: dict[tuple[Path, str], ModuleType] = {}


def _file_module(file_name: str) -> ModuleType:
    """The module of a .py file, executed the first time its path and content are seen."""
    path = Path(file_name).resolve()
    if not path.is_file():
        raise ImportError(f"no file {file_name}")
    key = (path, hashlib.sha256(path.read_bytes()).hexdigest())
    if key not in _FILE_MODULES:
        spec = importlib.util.spec_from_file_location(f"fessim_user_{path.stem}_{key[1][:12]}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # dataclasses and pickling look a class's module up here
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[spec.name]
            raise
        _FILE_MODULES[key] = module
    return _FILE_MODULES[key]


def _named_module(module_name: str) -> ModuleType:
    """An importable module, or one whose top package sits in the working directory (as `python -m` finds it)."""
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        top = module_name.partition(".")[0]
        spec = importlib.machinery.PathFinder.find_spec(top, [os.getcwd()]) if error.name == top else None
        if spec is None:
            raise
        module = importlib.util.module_from_spec(spec)
        sys.modules[top] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[top]
            raise
        return importlib.import_module(module_name)


def load_user_object(name: str) -> object:
    """The object `name` points at; ValueError (one line) when the module cannot be imported or lacks it."""
    module_name, _, attribute = name.rpartition(":")
    try:
        module = _file_module(module_name) if module_name.endswith(".py") else _named_module(module_name)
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


def check_signature(function: Callable, name: str, what: str, sample: object, **keywords) -> None:
    """ValueError (one line) unless `function(sample, **keywords)` matches its signature: the check made
    when a user's function is loaded, before any call (a function without a signature passes)."""
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):  # a builtin without one: its first call says
        return
    try:
        signature.bind(sample, **keywords)
    except TypeError as error:
        given = ", ".join(["one argument", *(f"{k}=" for k in keywords)])
        raise ValueError(f"{what} {name!r} cannot be called with {given}: {error}") from None


def checked_number(value: object, name: str, what: str, on: str) -> float:
    """The user's function's result as a finite float; ValueError naming the function otherwise."""
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{what} {name!r} returned {type(value).__name__} {str(value)[:80]!r} on {on}; "
                         "it must return a number") from None
    if not math.isfinite(number):
        raise ValueError(f"{what} {name!r} returned {number} on {on}; it must return a finite number")
    return number


def first_call(function: Callable, name: str, what: str, sample: object, on: str) -> float:
    """`function(sample)`, the first call on a sample when it is loaded: its result a finite float, any error it
    raises a ValueError naming it."""
    try:
        value = function(sample)
    except SystemExit as stop:  # reported, not obeyed
        raise ValueError(f"{what} {name!r} called sys.exit({stop.code!r}) on {on}") from None
    except Exception as error:  # noqa: BLE001 - a user's function may fail in any way
        raise ValueError(f"{what} {name!r} failed on {on}: {type(error).__name__}: {error}") from None
    return checked_number(value, name, what, on)
