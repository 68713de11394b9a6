"""What is specific to each exercise: its model, its sensors, its machine's actuators, its measures
and its defaults.

The loop (fessim.sim.loop) is the same for every exercise; it calls the hooks of an `Exercise`
(fessim.exercises.base), found by name with `exercise_for` (fessim.exercises.registry): fessim's
own cycling and rowing, a package's `fessim.exercises` entry point, or a user's 'file.py:Class'.
`check_exercise(cls)` (fessim.exercises.conformance) says what keeps a class from serving as one.
"""

from fessim.exercises.base import Exercise, bundled_model_path
from fessim.exercises.conformance import ExerciseCheckError, check_exercise
from fessim.exercises.registry import exercise_for, exercise_names

__all__ = ["Exercise", "ExerciseCheckError", "bundled_model_path", "check_exercise", "exercise_for", "exercise_names"]
