"""The one controller interface, and the small frozen records it exchanges.

A controller is called once per control period by the simulator:

    tau = controller(t, state, ref)

with ``state`` the measured [`State`][acs.control.base.State] and ``ref`` the
[`Reference`][acs.control.base.Reference] (joint space)
or [`PoseReference`][acs.control.base.PoseReference] (task space) at time ``t``. Integral and adaptive states live in
the controller; ``reset()`` clears them. A controller holds its *own* ``Robot`` (possibly a
perturbed copy) and its own Pinocchio ``Data``; it never integrates the plant.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, TypeVar, runtime_checkable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import DimensionError, as_real_array, as_vector


def _vectors(obj: object, label: str, names: tuple[str, ...], *, sizes: range | None = None) -> None:
    """Check (and convert in place) the vector fields of a frozen record: real, finite, 1-D, one length."""
    n = None
    for name in names:
        val = getattr(obj, name)
        if val is None and name == "force":
            continue
        arr = as_real_array(val, f"{label}.{name}", "a vector of numbers")
        if arr.ndim != 1:
            raise DimensionError(f"{label}.{name}: expected a vector, got shape {arr.shape}")
        if n is None:
            n = arr.size
        if sizes is not None and arr.size not in sizes:
            raise DimensionError(f"{label}.{name}: expected {sizes.start} to {sizes.stop - 1} entries, got {arr.size}")
        if name != "force" and arr.size != n:
            raise DimensionError(f"{label}.{name}: expected {n} entries like {label}.{names[0]}, got {arr.size}")
        object.__setattr__(obj, name, as_vector(arr, arr.size, f"{label}.{name}"))


_T = TypeVar("_T")


def _unchecked(cls: type[_T], **fields: object) -> _T:
    obj = object.__new__(cls)
    for k, v in fields.items():
        object.__setattr__(obj, k, v)
    return obj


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

    def __post_init__(self) -> None:
        _vectors(self, "Reference", ("q", "v", "a"))

    @classmethod
    def unchecked(cls, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]) -> "Reference":
        """Build without the checks, for generators whose output is finite by construction (the hot path)."""
        return _unchecked(cls, q=q, v=v, a=a)

    @classmethod
    def at_rest(cls, q: ArrayLike) -> "Reference":
        """The set point ``q_d`` held: zero velocity and acceleration."""
        q = np.asarray(q, dtype=float)
        return cls(q, np.zeros(q.size), np.zeros(q.size))


@dataclass(frozen=True)
class PoseReference:
    """Task-space reference ``x_d``, ``ẋ_d``, ``ẍ_d`` (each (m,)): position [m] then ZYZ angles [rad]
    when m = 6, or position only when m = 3. ``force`` is a desired wrench (interaction control)."""

    x: NDArray[np.float64]
    xd: NDArray[np.float64]
    xdd: NDArray[np.float64]
    force: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        _vectors(self, "PoseReference", ("x", "xd", "xdd", "force"), sizes=range(1, 7))

    @classmethod
    def unchecked(cls, x: NDArray[np.float64], xd: NDArray[np.float64], xdd: NDArray[np.float64],
                  force: NDArray[np.float64] | None = None) -> "PoseReference":
        """Build without the checks, for generators whose output is finite by construction (the hot path)."""
        return _unchecked(cls, x=x, xd=xd, xdd=xdd, force=force)

    @classmethod
    def at_rest(cls, x: ArrayLike) -> "PoseReference":
        """The task set point ``x_d`` held: zero velocity and acceleration, no desired force."""
        x = np.asarray(x, dtype=float)
        return cls(x, np.zeros(x.size), np.zeros(x.size))


@runtime_checkable
class Controller(Protocol):
    """``tau = controller(t, state, ref)``; ``reset()`` clears internal state.

    Two optional members serve [`acs.linear`][acs.linear], which asks the law rather than its type:

    * ``jacobians(q, v, ref) -> (K_q, K_v, K_r) | None``: the law's own derivatives ``∂τ/∂q``,
      ``∂τ/∂q̇``, ``∂τ/∂r`` at a point (``r`` the reference position: ``ref.q``, or the task rows of
      ``ref.x``), where they are written; None where they are not (the linearization then takes
      central differences of the callable). See [`Linearizable`][acs.control.base.Linearizable].
    * ``internal_state``: a sentence saying why the law cannot be linearized with a frozen state (an
      adaptive law changes its estimate at every call); absent or None for a memoryless law.
    """

    def reset(self) -> None: ...

    def __call__(self, t: float, state: State, ref: Reference | PoseReference) -> NDArray[np.float64]: ...


Jacobians = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@runtime_checkable
class Linearizable(Protocol):
    """A law that writes its own derivatives (the optional method of [`Controller`][acs.control.base.Controller])."""

    def jacobians(self, q: NDArray[np.float64], v: NDArray[np.float64],
                  ref: Reference | PoseReference) -> Jacobians | None: ...


def law_jacobians(controller: object, q: NDArray[np.float64], v: NDArray[np.float64],
                  ref: Reference | PoseReference) -> Jacobians | None:
    """``controller.jacobians(q, v, ref)`` when the law has the method, else None."""
    method = getattr(controller, "jacobians", None)
    return None if method is None else method(q, v, ref)


# ----------------------------------------------------------------- derivatives the laws' jacobians share


def symmetric(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """The full symmetric matrix from its upper triangle (Pinocchio fills only that of B(q) and B⁻¹)."""
    M = np.asarray(M)
    return np.triu(M) + np.triu(M, 1).T


def gravity_dq(model: pin.Model, data: pin.Data, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``∂g/∂q`` (n×n) of the model at ``q`` (Pinocchio's analytical derivative)."""
    return np.array(pin.computeGeneralizedGravityDerivatives(model, data, q))


def diag_mass_dq(model: pin.Model, data: pin.Data, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``∂B_ii/∂q_j`` (n×n, row i) from ``computeRNEADerivatives(q, 0, e_i)`` minus ∂g/∂q."""
    n = model.nv
    G = gravity_dq(model, data, q)
    out = np.empty((n, n))
    zero = np.zeros(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        dq, _, _ = pin.computeRNEADerivatives(model, data, q, zero, e)
        out[i] = (np.array(dq) - G)[i]
    return out
