"""Gymnasium environments over the physics core: the task kernel, the single and the vector env."""

from .crane_wind import CraneWindEnv

__all__ = ["CraneWindEnv"]
