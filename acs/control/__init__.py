"""Controllers: one interface ([`acs.control.base`][acs.control.base]) and every law of the course.

- joint space ([`acs.control.joint`][acs.control.joint]): ``PD``, ``PDGravity``, ``IndependentJoint``,
  ``InverseDynamics``, ``NoisyReference``;
- adaptive ([`acs.control.adaptive`][acs.control.adaptive]): ``SlotineLi`` with ``Link1Regressor`` / ``ArmRegressor``;
- task space ([`acs.control.task`][acs.control.task]): ``OperationalSpacePD``, ``OperationalSpaceInverseDynamics``,
  ``NonlinearDecoupling``;
- interaction ([`acs.control.interaction`][acs.control.interaction]): ``ComplianceControl``, ``ImpedanceControl``,
  ``ForceControlInnerPosition``, ``ParallelForcePosition``.
"""
import importlib as _importlib
from importlib.util import find_spec as _find_spec

from .base import Controller, PoseReference, Reference, State

_LAZY = {
    "PD": "joint", "PDGravity": "joint", "IndependentJoint": "joint", "InverseDynamics": "joint",
    "NoisyReference": "joint", "perturbed_robot": "joint",
    "SlotineLi": "adaptive", "Link1Regressor": "adaptive", "ArmRegressor": "adaptive",
    "OperationalSpacePD": "task", "OperationalSpaceInverseDynamics": "task", "NonlinearDecoupling": "task",
    "ComplianceControl": "interaction", "ImpedanceControl": "interaction",
    "ForceControlInnerPosition": "interaction", "ParallelForcePosition": "interaction",
}

#: the submodules, imported on first use like the names above
SUBMODULES = ("base", "joint", "adaptive", "task", "interaction", "batch")

__all__ = ["Controller", "State", "Reference", "PoseReference", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(_importlib.import_module(f".{_LAZY[name]}", __name__), name)
    if name in SUBMODULES:
        try:
            return _importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module 'acs.control' has no attribute {name!r}")


def __dir__() -> list[str]:
    present = [n for n in SUBMODULES if _find_spec(f"{__name__}.{n}") is not None]
    return sorted({*globals(), *_LAZY, *present} - {"_importlib", "_find_spec"})
