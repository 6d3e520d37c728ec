"""acs: dynamics and control of robot manipulators, built on Pinocchio.

>>> import acs
>>> robot = acs.load("rrr")
>>> acs.dynamics.gravity(robot, [0, 0, 0])   # doctest: +SKIP
"""
from __future__ import annotations

from . import errors
from .errors import AcsError, DimensionError
from .robot import Robot, known_robots, load

__version__ = "0.1.0"

__all__ = ["load", "Robot", "known_robots", "AcsError", "DimensionError", "errors", "__version__"]


def __getattr__(name: str):  # lazy submodules: acs.dynamics, acs.kinematics, ...
    import importlib

    if name in {"dynamics", "kinematics", "lagrange", "symbolic", "trajectory", "control", "sim",
                "identification", "plotting", "viz", "report", "experiments", "cli"}:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'acs' has no attribute {name!r}")
