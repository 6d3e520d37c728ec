"""Operational-space (task-space) control: errors, PD ± gravity, inverse dynamics, nonlinear decoupling.

The task kinematics these laws stand on — the pose vector ``x = (p, φ)`` (ZYZ), the task rows, the
wrapped error ``x̃ = x_d − x``, [`TaskKinematics`][acs.task_space.TaskKinematics] — live in
[`acs.task_space`][acs.task_space]
(below this module and [`acs.ik`][acs.ik]) and are re-exported here. A controller receives a
[`PoseReference`][acs.control.base.PoseReference] whose ``x`` has either 6 entries (the task rows are taken)
or exactly the task's entries.

Control laws (Siciliano et al., *Robotics*, §8.6; the reports' homeworks 9–10, seed 001 §4.3,
seed 002 task space):

* [`OperationalSpacePD`][acs.control.task.OperationalSpacePD] — ``τ = g(q) + J_Aᵀ (K_P x̃ + K_D (ẋ_d − J_A q̇))`` (gravity
  compensation optional); for a set point ``ẋ_d = 0`` this is ``τ = g + J_Aᵀ(K_P x̃ − K_D J_A q̇)``.
* [`OperationalSpaceInverseDynamics`][acs.control.task.OperationalSpaceInverseDynamics] — ``y = J_A⁻¹ (ẍ_d + K_D x̃̇ +
K_P x̃ − J̇_A q̇)``,
  ``τ = B(q) y + n(q, q̇)``: the error obeys ``x̃̈ + K_D x̃̇ + K_P x̃ = 0``.
* [`NonlinearDecoupling`][acs.control.task.NonlinearDecoupling] — ``F = Λ a_x + μ + η``, ``τ = J_Aᵀ F`` (seed 002
(a)), the same
  torque as the inverse dynamics law when J_A is square
  ([`task_inverse_dynamics_torque`][acs.control.task.task_inverse_dynamics_torque]
  vs [`decoupling_torque`][acs.control.task.decoupling_torque]).

Singular cases never produce NaN: a rank-deficient J_A is inverted with damped least squares
and a ZYZ singularity (sin ϑ ≈ 0) with a damped T(φ)⁻¹, each with one warning per controller.
"""
from __future__ import annotations

import warnings
from typing import Callable, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from ..errors import (
    DimensionError,
    InputValueError,
    SingularityError,
    UnreachableError,
    as_finite_scalar,
    as_int,
    as_matrix,
    as_positive,
    as_real_array,
    as_vector,
    finite_result,
)
from ..ik import task_ik
from ..robot import Robot
from ..task_space import (  # noqa: F401  (re-exported: acs.control.task.task_rows, .pose_error, ... as before)
    ROW_NAMES,
    TASKS,
    TaskKinematics,
    TaskState,
    _pose_error,
    _rows,
    pose_error,
    target_on_rows,
    task_rows,
)
from .base import Jacobians, PoseReference, Reference, State, gravity_dq, symmetric

#: σ_min/σ_max of J_A below which the task Jacobian is treated as singular
RANK_TOL = 1e-6


# ------------------------------------------------------------------------------ gains and references


def gain_matrix(k: ArrayLike, m: int, name: str) -> NDArray[np.float64]:
    """A gain as an (m, m) matrix (scalar → k I, vector → diag), symmetric part positive semidefinite."""
    m = as_int(m, "m", minimum=0, maximum=6)
    K = as_matrix(k, (m, m), name)
    sym = 0.5 * (K + K.T)
    lo = float(np.min(np.linalg.eigvalsh(sym))) if m else 0.0
    if lo < -1e-12 * max(1.0, float(np.max(np.abs(sym)))):
        raise InputValueError(f"{name}: gains must be ≥ 0 (positive semidefinite); smallest eigenvalue {lo:g}")
    return K


def reference_rows(ref: PoseReference, rows: Sequence[int]) -> tuple[NDArray, NDArray, NDArray]:
    """``(x_d, ẋ_d, ẍ_d)`` of the task rows from a [`PoseReference`][acs.control.base.PoseReference] of 6 entries or
    of the task's."""
    if not isinstance(ref, PoseReference):
        raise InputValueError(f"a task-space controller needs a PoseReference, got {type(ref).__name__} "
                              "(use a joint-space controller for joint references)")
    rows = tuple(rows)
    out = []
    for name in ("x", "xd", "xdd"):
        arr = getattr(ref, name)
        if arr.size == 6:
            arr = arr[list(rows)]
        elif arr.size != len(rows):
            raise DimensionError(f"PoseReference.{name}: expected 6 entries or the task's {len(rows)}, got {arr.size}")
        out.append(arr)
    return out[0], out[1], out[2]


# ------------------------------------------------------------------------------ task kinematics


def solve_task(J_A: NDArray[np.float64], rhs: NDArray[np.float64], *, damping: float = 1e-2,
               warn: Callable[[str, str], None] | None = None) -> NDArray[np.float64]:
    """``J_A⁻¹ rhs`` (square), ``J_A⁺ rhs`` (redundant); damped least squares when rank-deficient.

    The damping is ``λ = damping · σ_max`` and is used only when ``σ_min < RANK_TOL σ_max`` (or
    J_A has more rows than columns); ``warn(key, message)`` is told once per cause.
    """
    J_A = _jacobian_arg(J_A)
    rhs = as_vector(rhs, J_A.shape[0], "rhs")
    damping = as_positive(damping, "damping")
    return finite_result(_solve_task(J_A, rhs, damping=damping, warn=warn), "J_A⁻¹ rhs", J_A=J_A, rhs=rhs)


def _solve_task(J_A: NDArray[np.float64], rhs: NDArray[np.float64], *, damping: float = 1e-2,
                warn: Callable[[str, str], None] | None = None) -> NDArray[np.float64]:
    """``J_A⁻¹ rhs`` (square), ``J_A⁺ rhs`` (redundant); damped least squares when rank-deficient.

    The damping is ``λ = damping · σ_max`` and is used only when ``σ_min < RANK_TOL σ_max`` (or
    J_A has more rows than columns); ``warn(key, message)`` is told once per cause.
    """
    m, n = J_A.shape
    s = np.linalg.svd(J_A, compute_uv=False)  # J_A from TaskKinematics: finite (checked in the public wrapper)
    smax = float(s[0]) if s.size else 0.0
    smin = float(s[min(m, n) - 1]) if s.size else 0.0
    if smax == 0.0:
        if warn:
            warn("zeroJ", "the task Jacobian is zero: no joint moves the task coordinates; no task torque applied")
        return np.zeros(n)
    if m <= n and smin > RANK_TOL * smax:
        if m == n:
            return np.asarray(np.linalg.solve(J_A, rhs), dtype=np.float64)
        return np.asarray(J_A.T @ np.linalg.solve(J_A @ J_A.T, rhs), dtype=np.float64)
    lam = damping * smax
    if warn:
        warn("rank", f"task Jacobian rank-deficient (σ_min/σ_max = {smin / smax:.1e}): used the damped inverse "
                     f"J_Aᵀ(J_A J_Aᵀ + λ²I)⁻¹ with λ = {lam:.3g}")
    return J_A.T @ np.linalg.solve(J_A @ J_A.T + lam**2 * np.eye(m), rhs)


# ------------------------------------------------------------------------------ controllers


class _TaskController:
    #: the task-space gains K_P, K_D (m×m), set by each law
    kp: NDArray[np.float64]
    kd: NDArray[np.float64]

    def __init__(self, robot: Robot, task: str | Sequence[int] | None, frame: str | int | None, name: str) -> None:
        self.robot = robot
        self.rows = task_rows(robot, task)
        self.m = len(self.rows)
        self.frame = frame
        self.name = name
        self.kin = TaskKinematics(robot, self.rows, frame, owner=name)
        self._data = robot.new_data()
        self.last: TaskState | None = None
        self.last_error: NDArray[np.float64] | None = None

    def reset(self) -> None:
        self.kin.reset()
        self.last = None
        self.last_error = None

    def _warn(self, key: str, message: str) -> None:
        self.kin.warn_once(key, message)

    def _rest_jacobian(self, q: NDArray, v: NDArray, ref: Reference | PoseReference) -> NDArray[np.float64] | None:
        """J_A at a point where the law rests at its set point (q̇ = 0, x̃ = 0, ẋ_d = ẍ_d = 0, J_A regular,
        no ZYZ singularity), where the task laws' jacobians are written; None elsewhere."""
        if not isinstance(ref, PoseReference):
            return None
        x_d, xd_d, xdd_d = reference_rows(ref, self.rows)
        if np.any(v) or np.any(xd_d) or np.any(xdd_d):
            return None
        tk = TaskKinematics(self.robot, self.rows, self.frame, owner="acs.linear")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            ts = tk(q, v)
        if ts.zyz_singular:
            return None
        e = _pose_error(x_d, ts.x[list(self.rows)], self.rows)
        if np.max(np.abs(e)) > 1e-9:
            return None
        s = np.linalg.svd(ts.J_A, compute_uv=False)
        if s[-1] <= RANK_TOL * s[0]:
            return None
        return ts.J_A


class OperationalSpacePD(_TaskController):
    """Operational-space PD, optionally with gravity compensation (seed 000 §9, seed 001 §4.3, seed 002 (b)).

    ``τ = g(q) + J_Aᵀ (K_P x̃ + K_D (ẋ_d − J_A q̇))``; ``ẋ_d`` is zero for a set point, giving the
    textbook ``τ = g + J_Aᵀ(K_P x̃ − K_D J_A q̇)``. With g and a full-rank J_A the end effector
    comes to rest at ``x_d``; without g it rests where ``J_Aᵀ K_P x̃ = g(q)``
    ([`pd_equilibrium_without_gravity`][acs.control.task.pd_equilibrium_without_gravity]).

    Parameters
    ----------
    robot : Robot
        The model the controller uses (may differ from the plant's).
    kp : float, (m,) or (m, m)
        K_P [N/m for position rows, N m/rad for angle rows].
    kd : float, (m,) or (m, m)
        K_D [N s/m, N m s/rad].
    gravity_compensation : bool
        Add g(q).
    task : str or rows, optional
        See [`task_rows`][acs.task_space.task_rows].

    Examples
    --------
    At rest the torque is ``g(q) + Jᵀ K_P x̃``: here 0.1 m of position error along y.

    >>> import numpy as np, acs
    >>> from acs.control import OperationalSpacePD, PoseReference, State
    >>> from acs.dynamics import gravity
    >>> from acs.kinematics import fk, jacobian
    >>> robot = acs.load("rrr")
    >>> q, x_err = np.array([0.0, 0.5, -0.5]), np.array([0.0, 0.1, 0.0])
    >>> x_d = fk(robot, q)[:3, 3] + x_err
    >>> law = OperationalSpacePD(robot, kp=500.0, kd=50.0, task="position")
    >>> tau = law(0.0, State(q, np.zeros(3)), PoseReference(x_d, np.zeros(3), np.zeros(3)))
    >>> bool(np.allclose(tau, gravity(robot, q) + jacobian(robot, q)[:3].T @ (500.0 * x_err)))
    True
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, gravity_compensation: bool = True,
                 task: str | Sequence[int] | None = None, frame: str | int | None = None) -> None:
        super().__init__(robot, task, frame, "operational-space PD" + (" + g" if gravity_compensation else ""))
        self.kp = gain_matrix(kp, self.m, "kp")
        self.kd = gain_matrix(kd, self.m, "kd")
        self.gravity_compensation = bool(gravity_compensation)

    def task_force(self, ts: TaskState, x_d: NDArray, xd_d: NDArray) -> NDArray[np.float64]:
        e = _pose_error(x_d, ts.x[list(self.rows)], self.rows)
        self.last_error = e
        return self.kp @ e + self.kd @ (xd_d - ts.xdot)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: PoseReference) -> NDArray[np.float64]:
        x_d, xd_d, _ = reference_rows(ref, self.rows)
        ts = self.kin(state.q, state.v)
        self.last = ts
        tau = ts.J_A.T @ self.task_force(ts, x_d, xd_d)
        if self.gravity_compensation:
            tau = tau + dyn.gravity(self.robot, state.q, data=self._data)
        return tau

    def jacobians(self, q: NDArray, v: NDArray, ref: Reference | PoseReference) -> Jacobians | None:
        """At rest at the set point: ``∂τ/∂q = −J_Aᵀ K_P J_A + ∂g/∂q`` (with g), ``∂τ/∂q̇ = −J_Aᵀ K_D J_A``,
        ``∂τ/∂x_d = J_Aᵀ K_P``; None elsewhere."""
        JA = self._rest_jacobian(q, v, ref)
        if JA is None:
            return None
        model, data = self.robot.model, self.robot.new_data()
        n = JA.shape[1]
        G = gravity_dq(model, data, q) if self.gravity_compensation else np.zeros((n, n))
        return -JA.T @ self.kp @ JA + G, -JA.T @ self.kd @ JA, JA.T @ self.kp


class OperationalSpaceInverseDynamics(_TaskController):
    """Operational-space inverse dynamics (seed 000 §10; seed 002 task space, eq. (1)–(2)).

    ``y = J_A⁻¹ (ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃ − J̇_A q̇)``, ``τ = B(q) y + n(q, q̇)``; the task error
    then obeys ``x̃̈ + K_D x̃̇ + K_P x̃ = 0``. A redundant arm uses ``J_A⁺`` and damps its
    null-space motion: ``y += −k_N (I − J_A⁺ J_A) q̇``.

    Parameters
    ----------
    kp, kd : float, (m,) or (m, m)
        K_P [1/s²], K_D [1/s] (accelerations per unit error).
    armature : (n,), optional
        Reflected rotor inertias r² J_m added to B's diagonal (match a plant with motors).
    joint_damping : (n,), optional
        Viscous joint friction compensated in n [N m s/rad] (the plant's robot.damping plus r² b_m).
    null_damping : float
        k_N [1/s] for redundant arms.

    Examples
    --------
    On an exact model the end effector's acceleration is the commanded ``ẍ_d + K_D x̃̇ + K_P x̃``:
    from rest with 0.1 m of error along y and K_P = 100 /s², 10 m/s² along y.

    >>> import numpy as np, acs
    >>> from acs.control import OperationalSpaceInverseDynamics, PoseReference, State
    >>> from acs.dynamics import forward_dynamics
    >>> from acs.kinematics import fk, jacobian
    >>> robot = acs.load("rrr")
    >>> q, v = np.array([0.0, 0.5, -0.5]), np.zeros(3)
    >>> x_d = fk(robot, q)[:3, 3] + [0.0, 0.1, 0.0]
    >>> law = OperationalSpaceInverseDynamics(robot, kp=100.0, kd=20.0, task="position")
    >>> tau = law(0.0, State(q, v), PoseReference(x_d, np.zeros(3), np.zeros(3)))
    >>> np.round(jacobian(robot, q)[:3] @ forward_dynamics(robot, q, v, tau), 9) + 0.0
    array([ 0., 10.,  0.])
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, task: str | Sequence[int] | None = None,
                 frame: str | int | None = None, armature: ArrayLike | None = None,
                 joint_damping: ArrayLike | None = None, null_damping: float = 1.0,
                 name: str = "operational-space inverse dynamics") -> None:
        super().__init__(robot, task, frame, name)
        self.kp = gain_matrix(kp, self.m, "kp")
        self.kd = gain_matrix(kd, self.m, "kd")
        n = robot.nv
        self.armature = np.zeros(n) if armature is None else as_vector(armature, n, "armature")
        self.joint_damping = np.zeros(n) if joint_damping is None else as_vector(joint_damping, n, "joint_damping")
        if np.any(self.armature < 0) or np.any(self.joint_damping < 0):
            raise InputValueError("armature and joint_damping must be ≥ 0")
        self.null_damping = as_positive(null_damping, "null_damping", allow_zero=True)

    def task_acceleration(self, ts: TaskState, state: State,  # noqa: ARG002 (the protocol's signature)
                          ref: PoseReference) -> NDArray[np.float64]:
        """The commanded task acceleration ``a_x = ẍ_d + K_D (ẋ_d − ẋ) + K_P x̃``."""
        x_d, xd_d, xdd_d = reference_rows(ref, self.rows)
        e = _pose_error(x_d, ts.x[list(self.rows)], self.rows)
        self.last_error = e
        return xdd_d + self.kd @ (xd_d - ts.xdot) + self.kp @ e

    def joint_acceleration(self, ts: TaskState, a_x: NDArray, v: NDArray) -> NDArray[np.float64]:
        y = _solve_task(ts.J_A, a_x - ts.jdot_v, warn=self._warn)
        if self.m < self.robot.nv and self.null_damping > 0:
            N = np.eye(self.robot.nv) - solve_task_matrix(ts.J_A) @ ts.J_A
            y = y - self.null_damping * (N @ v)
        return y

    def joint_torque(self, q: NDArray, v: NDArray, y: NDArray) -> NDArray[np.float64]:
        B = dyn.mass_matrix(self.robot, q, data=self._data) + np.diag(self.armature)
        n = dyn.nonlinear_effects(self.robot, q, v, data=self._data) + self.joint_damping * v
        return B @ y + n

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: PoseReference) -> NDArray[np.float64]:
        ts = self.kin(state.q, state.v)
        self.last = ts
        a_x = self.task_acceleration(ts, state, ref)
        y = self.joint_acceleration(ts, a_x, np.asarray(state.v, dtype=float))
        return self.joint_torque(np.asarray(state.q, dtype=float), np.asarray(state.v, dtype=float), y)

    def jacobians(self, q: NDArray, v: NDArray, ref: Reference | PoseReference) -> Jacobians | None:
        """At rest at the set point ``τ = B y + n`` with y = 0: ``∂τ/∂q = −B J_A⁻¹ K_P J_A + ∂g/∂q``,
        ``∂τ/∂q̇ = −B J_A⁻¹ K_D J_A`` (+ the compensated viscous friction), ``∂τ/∂x_d = B J_A⁻¹ K_P``;
        a redundant arm takes J_A⁺ and its null-space damping ``−k_N B (I − J_A⁺ J_A)``. None elsewhere."""
        JA = self._rest_jacobian(q, v, ref)
        if JA is None:
            return None
        model, data = self.robot.model, self.robot.new_data()
        m, n = JA.shape
        B = symmetric(pin.crba(model, data, q)) + np.diag(self.armature)
        Jinv = np.linalg.solve(JA, np.eye(n)) if m == n else JA.T @ np.linalg.inv(JA @ JA.T)
        Kv = -B @ Jinv @ self.kd @ JA
        if m < n and self.null_damping > 0:
            Kv = Kv - self.null_damping * B @ (np.eye(n) - Jinv @ JA)
        Kv = Kv + np.diag(self.joint_damping)
        return -B @ Jinv @ self.kp @ JA + gravity_dq(model, data, q), Kv, B @ Jinv @ self.kp


def solve_task_matrix(J_A: NDArray[np.float64]) -> NDArray[np.float64]:
    """``J_A⁺`` (n, m), the right pseudo-inverse (damped when rank-deficient), without warnings."""
    J_A = _jacobian_arg(J_A)
    m = J_A.shape[0]
    return np.column_stack([_solve_task(J_A, e) for e in np.eye(m)])


def _jacobian_arg(J_A: ArrayLike) -> NDArray[np.float64]:
    """A task Jacobian argument: a finite real (m, n) matrix, 1 ≤ m ≤ 6, entries bounded."""
    J = as_real_array(J_A, "J_A", "an (m, n) matrix")
    if J.ndim != 2 or not 1 <= J.shape[0] <= 6 or J.shape[1] < 1:
        raise DimensionError(f"J_A: expected an (m, n) matrix with 1 ≤ m ≤ 6, got shape {J.shape}")
    return as_matrix(J, J.shape, "J_A")


class NonlinearDecoupling(OperationalSpaceInverseDynamics):
    """Task-space nonlinear decoupling (seed 002 (a), "slide 27"): ``F = Λ a_x + μ + η``, ``τ = J_Aᵀ F``.

    Λ, μ, η from [`acs.dynamics.operational_space`][acs.dynamics.operational_space] (analytical Jacobian, the task
    rows);
    ``a_x`` as in [`OperationalSpaceInverseDynamics`][acs.control.task.OperationalSpaceInverseDynamics]. Equal to it
    when J_A is square.
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, task: str | Sequence[int] | None = None,
                 frame: str | int | None = None) -> None:
        super().__init__(robot, kp, kd, task=task, frame=frame, name="task-space nonlinear decoupling")

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: PoseReference) -> NDArray[np.float64]:
        ts = self.kin(state.q, state.v)
        self.last = ts
        a_x = self.task_acceleration(ts, state, ref)
        return decoupling_torque(self.robot, state.q, state.v, a_x, rows=self.rows, frame=self.frame)

    def jacobians(self, q: NDArray, v: NDArray, ref: Reference | PoseReference) -> Jacobians | None:
        """Inverse dynamics' where J_A is square (the two laws are equal there); None for a redundant task."""
        return super().jacobians(q, v, ref) if self.m == self.robot.nv else None


# ------------------------------------------------------------------------------ torques as functions


def task_inverse_dynamics_torque(robot: Robot, q: ArrayLike, v: ArrayLike, a_x: ArrayLike, *,
                                 rows: Sequence[int] | None = None,
                                 frame: str | int | None = None) -> NDArray[np.float64]:
    """``τ = B(q) J_A⁻¹ (a_x − J̇_A q̇) + C(q, q̇) q̇ + g(q)`` (seed 002 eq. (1)).

    Uses the analytical Jacobian and ``J̇_A q̇`` of [`acs.kinematics`][acs.kinematics] and B, n of
    [`acs.dynamics`][acs.dynamics]. Raises [`SingularityError`][acs.errors.SingularityError] if J_A (task rows) is not
    square and
    invertible.
    """
    rows = task_rows(robot, None) if rows is None else _rows(rows)
    q, v = robot.check_q(q), robot.check_v(v)
    a_x = as_vector(a_x, len(rows), "a_x")
    JA = kin.analytical_jacobian(robot, q, frame)[list(rows)]
    jdv = kin.analytical_jdot_v(robot, q, v, frame)[list(rows)]
    if JA.shape[0] != JA.shape[1]:
        raise SingularityError(f"J_A has shape {JA.shape}: the inverse-dynamics torque needs a square J_A")
    if np.linalg.cond(JA) > 1e12:
        raise SingularityError(f"J_A is singular at q = {np.round(q, 6).tolist()} (cond {np.linalg.cond(JA):.1e})")
    y = np.linalg.solve(JA, a_x - jdv)
    data = robot.new_data()
    return finite_result(dyn.mass_matrix(robot, q, data=data) @ y + dyn.nonlinear_effects(robot, q, v, data=data),
                         "the torque", a_x=a_x, v=v)


def decoupling_torque(robot: Robot, q: ArrayLike, v: ArrayLike, a_x: ArrayLike, *,
                      rows: Sequence[int] | None = None, frame: str | int | None = None) -> NDArray[np.float64]:
    """``τ = J_Aᵀ (Λ a_x + μ + η)`` with Λ, μ, η of [`acs.dynamics.operational_space`][acs.dynamics.operational_space]
    (seed 002 eq. (8))."""
    rows = task_rows(robot, None) if rows is None else _rows(rows)
    a_x = as_vector(a_x, len(rows), "a_x")
    os_ = dyn.operational_space(robot, q, v, kind="analytical", rows=list(rows), frame=frame)
    return finite_result(os_.J.T @ (os_.Lambda @ a_x + os_.mu + os_.eta), "the torque", a_x=a_x, v=v)


# ------------------------------------------------------------------------------ predictions


def pd_equilibrium_without_gravity(robot: Robot, x_d: ArrayLike, kp: ArrayLike, q0: ArrayLike, *,
                                   task: str | Sequence[int] | None = None, frame: str | int | None = None,
                                   tol: float = 1e-12) -> NDArray[np.float64]:
    """Rest configuration of the operational-space PD *without* gravity compensation.

    At rest ``J_A(q)ᵀ K_P (x_d − k(q)) = g(q)`` (n equations in q), solved by Newton's method
    (``scipy.optimize.root``) from ``q0`` (use the simulation's start or its end).

    Raises
    ------
    UnreachableError
        No solution found near ``q0``.
    """
    from scipy.optimize import root

    rows = task_rows(robot, task)
    Kp = gain_matrix(kp, len(rows), "kp")
    x_d = target_on_rows(x_d, rows)
    tol = as_positive(tol, "tol", max_abs=1e-3)
    tk = TaskKinematics(robot, rows, frame, owner="pd_equilibrium_without_gravity")
    data = robot.new_data()
    zero = np.zeros(robot.nv)

    def residual(q: NDArray) -> NDArray:
        ts = tk(q, zero)
        e = _pose_error(x_d, ts.x[list(rows)], rows)
        return ts.J_A.T @ (Kp @ e) - dyn.gravity(robot, q, data=data)

    q0 = robot.check_q(q0, "q0")
    sol = root(residual, q0, method="hybr", tol=tol)
    r = residual(sol.x)
    if not np.all(np.isfinite(sol.x)) or np.linalg.norm(r) > 1e-6 * max(1.0, float(np.linalg.norm(residual(q0)))):
        raise UnreachableError(f"x_d, kp: no rest configuration of the PD without gravity compensation found near "
                               f"q0 = {np.round(q0, 4).tolist()} (residual {np.linalg.norm(r):.2e} N m)")
    return np.array(sol.x)


# ------------------------------------------------------------------------------ references


class JointPathPoseReference:
    """A task-space reference traced by a joint path: ``x_d = k(q_d)``, ``ẋ_d = J_A q̇_d``, ``ẍ_d = J_A q̈_d + J̇_A q̇_d``.

    This is how the report builds its contact scenarios (joint 3 moves, the end effector's
    desired position follows). ``joint_reference(t)`` returns a [`Reference`][acs.control.base.Reference].
    """

    def __init__(self, robot: Robot, joint_reference: Callable[[float], Reference], *,
                 frame: str | int | None = None) -> None:
        self.robot = robot
        self.joint_reference = joint_reference
        self._kin = TaskKinematics(robot, TASKS["pose"], frame, owner="joint-path pose reference")
        self._cache: dict[float, PoseReference] = {}

    def __call__(self, t: float) -> PoseReference:
        key = as_finite_scalar(t, "t")
        if key in self._cache:
            return self._cache[key]
        r = self.joint_reference(key)  # the checked time, a float
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            ts = self._kin(r.q, r.v)
        xdd = ts.J_A @ np.asarray(r.a, dtype=float) + ts.jdot_v
        out = PoseReference(ts.x.copy(), ts.xdot.copy(), xdd)
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[key] = out
        return out


def check_task_target(robot: Robot, x_d: ArrayLike, q_guess: ArrayLike, *,
                      task: str | Sequence[int] | None = None) -> NDArray[np.float64]:
    """A configuration reaching the task target ``x_d``, checked for reachability and singularity.

    Parameters
    ----------
    robot : Robot
    x_d : array_like
        The target on the task rows (m,) [m, rad (ZYZ)].
    q_guess : array_like
        Start of the IK search (nq,) [rad | m].
    task : {"position", "pose", "orientation"} or sequence of int, optional
        The task rows ([`task_rows`][acs.task_space.task_rows]).

    Returns
    -------
    ndarray
        A configuration ``q`` (nq,) with ``x(q) = x_d`` on the task rows ([`acs.ik.task_ik`][acs.ik.task_ik]).

    Raises
    ------
    UnreachableError
        No configuration reaches ``x_d``.

    Warns
    -----
    UserWarning
        ``x_d`` is at or near a singular configuration (σ_min/σ_max of J_A below 1e-3, or the ZYZ
        angles singular): the controllers use a damped inverse there and the error may not vanish.
    """
    rows = task_rows(robot, task)
    q_t = task_ik(robot, x_d, q_guess, task=list(rows))
    ts = TaskKinematics(robot, rows, owner="target check")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        st = ts(q_t, np.zeros(robot.nv))
    s = np.linalg.svd(st.J_A, compute_uv=False)
    if s[-1] < 1e-3 * s[0] or st.zyz_singular:
        shown = [round(float(v), 4) for v in np.asarray(x_d, dtype=float).reshape(-1)]
        warnings.warn(f"target {shown} is at or near a singular configuration (σ_min/σ_max = {s[-1] / s[0]:.1e}"
                      + (", ZYZ singular" if st.zyz_singular else "") + "): the controllers use a damped inverse "
                      "there and the error may not vanish", UserWarning, stacklevel=2)
    return q_t
