"""acs: dynamics and control of robot manipulators, built on Pinocchio.

>>> import acs
>>> robot = acs.load("rrr")
>>> acs.dynamics.gravity(robot, [0, 0, 0])   # doctest: +SKIP

The submodules (``acs.kinematics``, ``acs.ik``, ``acs.dynamics``, ``acs.sim``, ``acs.control``, ...)
are imported on first use, so ``import acs`` stays quick; they are listed by ``dir(acs)``.
"""
import importlib as _importlib
from importlib.util import find_spec as _find_spec

from . import errors
from .errors import AcsError, DimensionError
from .robot import Robot, known_robots, load

__version__ = "0.2.0"

#: submodules imported on first attribute access (PEP 562)
SUBMODULES = ("kinematics", "ik", "dynamics", "lagrange", "newton_euler", "symbolic", "trajectory", "control",
              "environment", "sim", "batch", "sweep", "linear", "loop", "identification", "plotting", "viz", "report",
              "experiments", "cli", "robots", "io", "checks", "model_source", "tables",
              "response", "task_space")

__all__ = ["load", "Robot", "known_robots", "AcsError", "DimensionError", "errors", "__version__", *SUBMODULES]


def __getattr__(name: str):
    if name in SUBMODULES:
        try:
            return _importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                raise AttributeError(f"module 'acs' has no attribute {name!r}") from None
            raise
    raise AttributeError(f"module 'acs' has no attribute {name!r}")


def __dir__() -> list[str]:
    present = [n for n in SUBMODULES if _find_spec(f"{__name__}.{n}") is not None]
    return sorted({*globals(), *present} - {"_importlib", "_find_spec", "SUBMODULES"})
