"""Controllers: one interface (:mod:`acs.control.base`), joint-space, adaptive, task-space and interaction laws."""
from .base import Controller, PoseReference, Reference, State

__all__ = ["Controller", "State", "Reference", "PoseReference"]
