"""`fessim animate`: a run replayed through its model with OpenSim and drawn into a GIF or an MP4."""

from fessim.reporting.animation.animate import Animation, AnimationError, animate

__all__ = ["Animation", "AnimationError", "animate"]
