"""Task-space kinematics: the rows of the pose vector a task controls, the pose error, the target on
those rows and [`TaskKinematics`][acs.task_space.TaskKinematics] (x, J_A, J̇_A q̇ at one state).

Conventions (``docs/notation.md``): the pose vector of the end effector is
``x = (p, φ)`` — position [m] in the world and ZYZ Euler angles ``φ = (φ, ϑ, ψ)`` [rad] —
its rate ``ẋ = J_A(q) q̇`` with the analytical Jacobian ``J_A = T_A(φ)⁻¹ J`` (``J`` the
geometric Jacobian, LOCAL_WORLD_ALIGNED, rows ``[v; ω]``). A *task* selects rows of x:
``"position"`` (0:3, the default for arms with fewer than 6 joints), ``"pose"`` (0:6, the
default for 6-joint arms) or ``"orientation"``. The task error is

    x̃ = x_d − x        (angle differences wrapped to (−π, π])

This module sits below both the inverse kinematics ([`acs.ik.task_ik`][acs.ik.task_ik] solves ``x(q) = x_d``
on the task rows) and the task-space controllers ([`acs.control.task`][acs.control.task], which re-exports its
names), so that neither imports the other to reach them.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kinematics as kin
from .errors import (
    DimensionError,
    InputValueError,
    as_index_list,
    as_positive,
    as_real_array,
    as_vector,
    unknown_name,
)
from .robot import Robot

#: the named tasks and the rows of x each controls
TASKS: dict[str, tuple[int, ...]] = {"position": (0, 1, 2), "pose": (0, 1, 2, 3, 4, 5), "orientation": (3, 4, 5)}
#: the names of the rows of the pose vector x
ROW_NAMES = ("x", "y", "z", "phi", "theta", "psi")


# ------------------------------------------------------------------------------ tasks and errors


def task_rows(robot: Robot, task: str | Sequence[int] | None = None) -> tuple[int, ...]:
    """Rows of the pose vector ``x = (x, y, z, φ, ϑ, ψ)`` a task controls.

    Parameters
    ----------
    task : {"position", "pose", "orientation"} or sequence of int, optional
        Default: ``"pose"`` for arms with 6 or more joints, else ``"position"``.

    Raises
    ------
    DimensionError
        The task has more dimensions than the arm has joints (it cannot control them all).
    """
    if task is None:
        task = "pose" if robot.nv >= 6 else "position"
    if isinstance(task, str):
        if task not in TASKS:
            raise unknown_name("task", task, TASKS)
        rows = TASKS[task]
    else:
        rows = tuple(as_index_list(task, "task", minimum=0, maximum=5))
        if not rows or len(set(rows)) != len(rows) or any(r < 0 or r > 5 for r in rows):
            raise InputValueError(f"task: rows must be distinct indices in 0..5, got {list(rows)}")
    if len(rows) > robot.nv:
        names = ", ".join(ROW_NAMES[r] for r in rows)
        raise DimensionError(f"task {task!r} has {len(rows)} dimensions ({names}) but {robot.name} has only "
                             f"{robot.nv} joints: it cannot control them all; "
                             + ("use task='position' (3 rows)" if robot.nv >= 3
                                else f"the task-space and interaction experiments need an arm with at least 3 joints "
                                     f"(or a task of at most {robot.nv} row indices)"))
    return rows


def pose_error(x_d: ArrayLike, x: ArrayLike, rows: Sequence[int] = TASKS["pose"]) -> NDArray[np.float64]:
    """``x̃ = x_d − x`` for the task rows; the Euler-angle entries (rows 3..5) are wrapped to (−π, π].

    ``x_d`` and ``x`` have the task's entries on their last axis (``(m,)`` or ``(N, m)``, broadcast).
    """
    rows = _rows(rows)
    m = len(rows)
    arrs = []
    for val, name in ((x_d, "x_d"), (x, "x")):
        arr = as_real_array(val, name, "a pose vector or an array of them")
        if arr.ndim == 0 or arr.shape[-1] != m:
            raise DimensionError(f"{name}: expected {m} entries on the last axis (the task rows), got shape "
                                 f"{arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InputValueError(f"{name}: has non-finite entries")
        arrs.append(arr)
    return _pose_error(arrs[0], arrs[1], rows)


def _pose_error(x_d: NDArray[np.float64], x: NDArray[np.float64], rows: Sequence[int]) -> NDArray[np.float64]:
    """[`pose_error`][acs.task_space.pose_error] without the argument checks (controllers' hot path)."""
    e = x_d - x
    ang = np.array([r >= 3 for r in rows])
    if ang.any():
        e = e.copy()
        e[..., ang] = kin._wrap_angle(e[..., ang])
    return e


def _rows(rows: Sequence[int]) -> tuple[int, ...]:
    """Task rows given directly: distinct whole numbers in 0..5."""
    out = tuple(as_index_list(rows, "rows", minimum=0, maximum=5))
    if not out or len(set(out)) != len(out):
        raise InputValueError(f"rows: expected distinct row indices in 0..5, got {list(out)}")
    return out


def target_on_rows(x_d: ArrayLike, rows: Sequence[int], name: str = "x_d") -> NDArray[np.float64]:
    """The target ``x_d`` on the task ``rows`` (m,), given either as a whole pose vector (6 numbers, the
    task's rows are taken) or as the task's rows only [m, rad (ZYZ)].

    Raises
    ------
    DimensionError
        Any other number of entries; the message names the rows, as ``--target: expected 3 numbers
        (x, y, z) or 6, got 2`` for ``name="--target"``.
    InputValueError
        A non-finite entry.
    """
    rows = as_index_list(rows, "rows", minimum=0, maximum=5)
    arr = as_real_array(x_d, name, "a pose vector").reshape(-1)
    if arr.size not in (6, len(rows)):
        raise DimensionError(f"{name}: expected {len(rows)} numbers ({', '.join(ROW_NAMES[r] for r in rows)})"
                             + (" or 6" if len(rows) != 6 else "") + f", got {arr.size}")
    return as_vector(arr[rows] if arr.size == 6 else arr, len(rows), name)


# ------------------------------------------------------------------------------ task kinematics


@dataclass(frozen=True)
class TaskState:
    """Task-space quantities at one (q, q̇).

    Attributes
    ----------
    x : (6,)
        Pose vector (p [m], ZYZ φ [rad]) on a continuous branch.
    xdot : (m,)
        ``J_A q̇`` of the task rows.
    J_A : (m, n)
        Analytical Jacobian, task rows.
    jdot_v : (m,)
        ``J̇_A q̇``, task rows.
    J : (6, n)
        Geometric Jacobian ``[J_p; J_o]`` (world axes).
    T : (4, 4)
        Pose ``T_WE``.
    zyz_singular : bool
        ``|sin ϑ| <`` `acs.kinematics.ZYZ_SINGULAR_TOL` (T(φ) inverted with damping).
    """

    x: NDArray[np.float64]
    xdot: NDArray[np.float64]
    J_A: NDArray[np.float64]
    jdot_v: NDArray[np.float64]
    J: NDArray[np.float64]
    T: NDArray[np.float64]
    zyz_singular: bool


class TaskKinematics:
    """Evaluates x, J_A, J̇_A q̇ of a task with its own Pinocchio Data; keeps the ZYZ branch continuous."""

    def __init__(self, robot: Robot, rows: Sequence[int], frame: str | int | None = None, *,
                 zyz_damping: float = 1e-2, owner: str = "controller") -> None:
        self.robot = robot
        self.rows = tuple(rows)
        self.frame = frame
        self.zyz_damping = as_positive(zyz_damping, "zyz_damping")
        self.owner = owner
        self._data = robot.new_data()
        self._orient = any(r >= 3 for r in self.rows)
        self._prev: NDArray[np.float64] | None = None
        self.warned: set[str] = set()

    def reset(self) -> None:
        self._prev = None

    def warn_once(self, key: str, message: str) -> None:
        if key not in self.warned:
            self.warned.add(key)
            warnings.warn(f"{self.owner}: {message}", UserWarning, stacklevel=4)

    def __call__(self, q: ArrayLike, v: ArrayLike) -> TaskState:
        robot, data = self.robot, self._data
        q = robot.check_q(q)
        v = robot.check_v(v)
        T = kin.fk(robot, q, self.frame, data=data)
        J = kin.jacobian(robot, q, self.frame, data=data)
        acc = kin.jdot_v(robot, q, v, self.frame, data=data)
        phi = kin._zyz_from_rotation(T[:3, :3], self._prev)
        if self._prev is not None:  # continuous branch of φ and ψ
            phi = self._prev + kin._wrap_angle(phi - self._prev)
        self._prev = phi
        JA = J.copy()
        jdA = acc.copy()
        sing = abs(math.sin(phi[1])) < kin.ZYZ_SINGULAR_TOL
        if self._orient:
            Tinv, _ = kin.inverse_rate_matrix(phi, self.zyz_damping, tol=kin.ZYZ_SINGULAR_TOL)
            if sing:
                self.warn_once("zyz", f"ZYZ representation singular (sin ϑ = {math.sin(phi[1]):.1e}): T(φ) "
                               f"inverted with damping {self.zyz_damping:g}; the orientation task is ill defined here")
            JA[3:] = Tinv @ J[3:]
            phidot = JA[3:] @ v
            jdA[3:] = Tinv @ (acc[3:] - kin.zyz_rate_matrix_dot(phi, phidot) @ phidot)
        rows = list(self.rows)
        x = np.concatenate([T[:3, 3], phi])
        JAr = JA[rows]
        return TaskState(x, JAr @ v, JAr, jdA[rows], J, T, bool(sing))
