"""The one controller interface, and the small frozen records it exchanges.

A controller is called once per control period by the simulator::

    tau = controller(t, state, ref)

with ``state`` the measured :class:`State` and ``ref`` the :class:`Reference` (joint space)
or :class:`PoseReference` (task space) at time ``t``. Integral and adaptive states live in
the controller; ``reset()`` clears them. A controller holds its *own* ``Robot`` (possibly a
perturbed copy) and its own Pinocchio ``Data``; it never integrates the plant.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class State:
    """Measured state: joint positions ``q``, velocities ``v`` and the wrench at the end effector.

    ``wrench`` is ``[f; m]`` (6,) exerted *by the environment on the end effector*, world axes
    (zero in free space).
    """

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    wrench: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))


@dataclass(frozen=True)
class Reference:
    """Joint-space reference: ``q_d``, ``q̇_d``, ``q̈_d`` (each (n,))."""

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]


@dataclass(frozen=True)
class PoseReference:
    """Task-space reference ``x_d``, ``ẋ_d``, ``ẍ_d`` (each (m,)): position [m] then ZYZ angles [rad]
    when m = 6, or position only when m = 3. ``force`` is a desired wrench (interaction control)."""

    x: NDArray[np.float64]
    xd: NDArray[np.float64]
    xdd: NDArray[np.float64]
    force: NDArray[np.float64] | None = None


@runtime_checkable
class Controller(Protocol):
    """``tau = controller(t, state, ref)``; ``reset()`` clears internal state."""

    def reset(self) -> None: ...

    def __call__(self, t: float, state: State, ref: Reference | PoseReference) -> NDArray[np.float64]: ...
