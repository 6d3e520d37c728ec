"""Controllers: one interface (:mod:`acs.control.base`) and every law of the course.

- joint space (:mod:`acs.control.joint`): ``PD``, ``PDGravity``, ``IndependentJoint``,
  ``InverseDynamics``, ``NoisyReference``;
- adaptive (:mod:`acs.control.adaptive`): ``SlotineLi`` with ``Link1Regressor`` / ``ArmRegressor``;
- task space (:mod:`acs.control.task`): ``OperationalSpacePD``, ``OperationalSpaceInverseDynamics``,
  ``NonlinearDecoupling``;
- interaction (:mod:`acs.control.interaction`): ``ComplianceControl``, ``ImpedanceControl``,
  ``ForceControlInnerPosition``, ``ParallelForcePosition``.
"""
from .base import Controller, PoseReference, Reference, State

_LAZY = {
    "PD": "joint", "PDGravity": "joint", "IndependentJoint": "joint", "InverseDynamics": "joint",
    "NoisyReference": "joint", "perturbed_robot": "joint",
    "SlotineLi": "adaptive", "Link1Regressor": "adaptive", "ArmRegressor": "adaptive",
    "OperationalSpacePD": "task", "OperationalSpaceInverseDynamics": "task", "NonlinearDecoupling": "task",
    "ComplianceControl": "interaction", "ImpedanceControl": "interaction",
    "ForceControlInnerPosition": "interaction", "ParallelForcePosition": "interaction",
}

__all__ = ["Controller", "State", "Reference", "PoseReference", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'acs.control' has no attribute {name!r}")
