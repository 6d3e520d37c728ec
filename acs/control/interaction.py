"""Interaction control: compliance, impedance, force control with inner position loop, parallel force/position.

Wrench convention (``docs/notation.md``): ``h = [f; m]`` is the wrench exerted *by the
environment on the end effector* (world axes, moment about the ee origin), as measured in
``State.wrench``; the joint torque it produces is ``τ_ext = Jᵀ h`` (J geometric), so the arm obeys
``B q̈ + n = τ + Jᵀ h``. Siciliano's ``h_e`` (the end effector on the environment) is ``−h``.
A desired force (``PoseReference.force``) uses the same convention as ``h``: a floor that must
push the end effector up with 50 N is ``force = (0, 0, 50, 0, 0, 0)``.

Laws (Siciliano et al., *Robotics*, ch. 9; the report's homeworks 11–14), position tasks of
dimension m on the rows ``rows`` of the pose vector (default: position):

* [`ComplianceControl`][acs.control.interaction.ComplianceControl] — the operational-space PD with gravity compensation,
  ``τ = g + J_Aᵀ(K_P x̃ − K_D J_A q̇)``; at rest in contact ``K_P x̃ + h_A = 0``, i.e. along the
  surface normal ``x = (K_P + K_e)⁻¹ (K_P x_d + K_e x_r)``
  ([`compliance_equilibrium`][acs.control.interaction.compliance_equilibrium]).
* [`ImpedanceControl`][acs.control.interaction.ImpedanceControl] — ``τ = B y + n − Jᵀ h``,
  ``y = J_A⁻¹ M_d⁻¹ (M_d ẍ_d + K_D x̃̇ + K_P x̃ + h_A − M_d J̇_A q̇)``: the end effector behaves as
  ``M_d x̃̈ + K_D x̃̇ + K_P x̃ = −h_A`` (a mass–damper–spring pulled to x_d and pushed by h).
* [`ParallelForcePosition`][acs.control.interaction.ParallelForcePosition] — ``τ = B y + n − Jᵀ h``,
  ``y = J_A⁻¹ M_d⁻¹ (M_d ẍ_d + K_D (ẋ_d − ẋ) + K_P (x̃ + x_F) − M_d J̇_A q̇)``,
  ``x_F = C_F(f_d − f) = −(K_F e_h + K_I ∫ e_h dt)`` with ``e_h = h_d − h`` on the force rows: the
  PI wins along the constrained direction (``h → h_d``), the position loop in the free ones.
* [`ForceControlInnerPosition`][acs.control.interaction.ForceControlInnerPosition] — the same loops with the position
reference made entirely
  by the force controller, ``x_ref = x₀ + x_F`` (x₀ the start position; seed 000 §13).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import kinematics as kin
from ..environment import PlanarSurface
from ..errors import (
    DimensionError,
    InputValueError,
    SimulationError,
    SingularityError,
    as_finite_scalar,
    as_index_list,
    as_real_array,
    as_vector,
    finite_result,
)
from ..response import second_order_response
from ..robot import Robot
from ..task_space import TaskState, _pose_error, _rows, task_rows
from .base import PoseReference, Reference, State
from .joint import check_gain
from .task import OperationalSpaceInverseDynamics, OperationalSpacePD, gain_matrix, reference_rows

#: the least eigenvalue of a desired mass M_d [kg]: the law divides K_P and K_D by M_d
MIN_DESIRED_MASS = 1e-12


def task_wrench(h: ArrayLike, ts: TaskState, rows: Sequence[int]) -> NDArray[np.float64]:
    """``h_A`` on the task rows: ``[f; T(φ)ᵀ m]`` (so that ``J_Aᵀ h_A = Jᵀ h``)."""
    return _task_wrench(as_vector(h, 6, "wrench"), ts, _rows(rows))


def _task_wrench(h: NDArray[np.float64], ts: TaskState, rows: Sequence[int]) -> NDArray[np.float64]:
    hA = h.copy()
    if any(r >= 3 for r in rows):
        hA[3:] = kin.zyz_rate_matrix(ts.x[3:]).T @ h[3:]
    return hA[list(rows)]


def compliance_equilibrium(kp: ArrayLike, ke: ArrayLike, x_d: ArrayLike, x_r: ArrayLike) -> NDArray[np.float64]:
    """``x = (K_P + K_e)⁻¹ (K_P x_d + K_e x_r)``: where the task spring and the environment balance.

    ``kp`` and ``ke`` are (m, m) matrices, (m,) diagonals or scalars; for a planar surface with
    normal n, ``K_e = k_e n nᵀ`` (its entries along the free directions are zero, and there
    ``x = x_d``). Valid while in contact.
    """
    x_d = as_real_array(x_d, "x_d", "a position or a pose vector").reshape(-1)
    if not 1 <= x_d.size <= 6:
        raise DimensionError(f"x_d: expected 1 to 6 task entries, got {x_d.size}")
    m = x_d.size
    x_d = as_vector(x_d, m, "x_d")
    Kp = gain_matrix(kp, m, "kp")
    Ke = gain_matrix(ke, m, "ke")
    x_r = as_vector(x_r, m, "x_r")
    try:
        return finite_result(np.linalg.solve(Kp + Ke, Kp @ x_d + Ke @ x_r), "the equilibrium", kp=Kp, ke=Ke)
    except np.linalg.LinAlgError:
        raise SingularityError("kp, ke: K_P + K_e is singular: no unique equilibrium") from None


def surface_equilibrium(surface: PlanarSurface, kp: ArrayLike, x_d: ArrayLike) -> NDArray[np.float64]:
    """Rest pose of a task-space spring pulling to ``x_d`` against a planar surface.

    The prediction for compliance control and impedance control at rest in contact
    (``K_P x̃ + h_A = 0``): when the desired position lies inside the material, the position is
    [`compliance_equilibrium`][acs.control.interaction.compliance_equilibrium] with ``K_e = k_e n nᵀ`` and ``x_r`` the
    point of the surface
    under ``x_d`` (so ``x = x_d`` along the surface and, along the normal,
    ``z = (k_p z_d + k_e z_r) / (k_p + k_e)``); otherwise the end effector stops at ``x_d`` (no
    contact). The frictionless surface exerts no moment: angle rows stay at ``x_d``.

    Parameters
    ----------
    surface : PlanarSurface
        The surface (its stiffness k_e [N/m], rest height z_r [m] and normal n).
    kp : (m,) array_like
        Diagonal of the task stiffness K_P [N/m on the position rows].
    x_d : (m,) array_like
        Desired task vector, the position first (m ≥ 3) [m, rad].

    Returns
    -------
    (m,) ndarray
        The predicted rest of the task vector.
    """
    x_d = as_real_array(x_d, "x_d", "a task vector whose first three entries are the position").reshape(-1)
    if not 3 <= x_d.size <= 6:
        raise DimensionError(f"x_d: expected 3 to 6 task entries (the position first), got {x_d.size}")
    kp = as_vector(kp, x_d.size, "kp")
    pred = np.array(x_d, dtype=float)
    if surface.penetration(x_d[:3]) > 0:
        n = surface.normal
        x_r = np.array([x_d[0], x_d[1], surface.rest])
        pred[:3] = compliance_equilibrium(np.diag(kp[:3]), surface.stiffness * np.outer(n, n), x_d[:3], x_r)
    return pred


def _wrench6(h: ArrayLike, name: str) -> NDArray[np.float64]:
    """A desired wrench of 6 entries ``[f; m]``, or a force of 3 (zero moment)."""
    arr = as_real_array(h, name, "a wrench (6,) or a force (3,)").reshape(-1)
    if arr.size == 3:
        arr = np.concatenate([arr, np.zeros(3)])
    return as_vector(arr, 6, name)


class ComplianceControl(OperationalSpacePD):
    """Compliance control (seed 000 §11): the operational-space PD with gravity compensation.

    No force measurement: the contact is felt through the position error. In contact at rest
    ``K_P x̃ = −h_A`` and the end effector settles at
    [`compliance_equilibrium`][acs.control.interaction.compliance_equilibrium].
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, task: str | Sequence[int] | None = "position",
                 frame: str | int | None = None) -> None:
        super().__init__(robot, kp, kd, gravity_compensation=True, task=task, frame=frame)
        self.name = "compliance control"
        self.kin.owner = self.name


class ImpedanceControl(OperationalSpaceInverseDynamics):
    """Impedance control in the operational space (seed 000 §12), with the measured wrench.

    ``τ = B y + n − Jᵀ h``, ``y = J_A⁻¹ M_d⁻¹ (M_d ẍ_d + K_D x̃̇ + K_P x̃ + h_A − M_d J̇_A q̇)``,
    giving ``M_d x̃̈ + K_D x̃̇ + K_P x̃ = −h_A``: in free space a second-order response with
    ω_n² = K_P/M_d; in contact at rest ``K_P x̃ = −h_A``, the same equilibrium as compliance
    control.

    Parameters
    ----------
    md : float, (m,) or (m, m)
        Desired (apparent) mass M_d [kg, kg m²], positive definite.
    kd, kp : float, (m,) or (m, m)
        Desired damping K_D [N s/m] and stiffness K_P [N/m].
    use_wrench : bool
        Use the measured wrench (default); without it the law reduces to inverse dynamics with
        gains M_d⁻¹K_D, M_d⁻¹K_P and the contact force is not decoupled.
    """

    def __init__(self, robot: Robot, md: ArrayLike, kd: ArrayLike, kp: ArrayLike, *,
                 task: str | Sequence[int] | None = "position", frame: str | int | None = None,
                 armature: ArrayLike | None = None, joint_damping: ArrayLike | None = None,
                 use_wrench: bool = True, name: str = "impedance control") -> None:
        rows_m = len(task_rows(robot, task))
        Md = gain_matrix(md, rows_m, "md")
        if np.min(np.linalg.eigvalsh(0.5 * (Md + Md.T))) < MIN_DESIRED_MASS:
            raise InputValueError(f"md: the desired mass M_d must be positive definite, its eigenvalues at least "
                                  f"{MIN_DESIRED_MASS:g} kg (K_P and K_D are divided by it)")
        self.md = Md
        self.md_inv = np.linalg.inv(Md)
        super().__init__(robot, self.md_inv @ gain_matrix(kp, rows_m, "kp"),
                         self.md_inv @ gain_matrix(kd, rows_m, "kd"), task=task, frame=frame, armature=armature,
                         joint_damping=joint_damping, name=name)
        self.kp_task = gain_matrix(kp, rows_m, "kp")
        self.kd_task = gain_matrix(kd, rows_m, "kd")
        self.use_wrench = bool(use_wrench)

    def _wrench(self, state: State) -> NDArray[np.float64]:
        return as_vector(state.wrench, 6, "state.wrench") if self.use_wrench else np.zeros(6)

    def jacobians(self, q: NDArray, v: NDArray,  # noqa: ARG002 (the protocol's signature)
                  ref: Reference | PoseReference) -> None:  # noqa: ARG002 (the protocol's signature)
        """None: the measured wrench enters the law, so acs.linear differentiates the callable through it."""
        return None

    def task_acceleration(self, ts: TaskState, state: State, ref: PoseReference) -> NDArray[np.float64]:
        a = super().task_acceleration(ts, state, ref)  # ẍ_d + M_d⁻¹(K_D x̃̇ + K_P x̃)
        return a + self.md_inv @ _task_wrench(self._wrench(state), ts, self.rows)

    def __call__(self, t: float, state: State, ref: PoseReference) -> NDArray[np.float64]:
        tau = super().__call__(t, state, ref)
        ts = self.last
        if ts is None:  # super().__call__ sets it
            raise SimulationError(f"{type(self).__name__}: no task state after the control law ran")
        return tau - ts.J.T @ self._wrench(state)


class ParallelForcePosition(ImpedanceControl):
    """Parallel force/position control (seed 000 §14).

    ``y = J_A⁻¹ M_d⁻¹ (M_d ẍ_d + K_D (ẋ_d − ẋ) + K_P (x̃ + x_F) − M_d J̇_A q̇)``, ``τ = B y + n − Jᵀ h``,
    ``x_F = −(K_F e_h + K_I ∫ e_h dt)`` on ``force_rows`` with ``e_h = h_d − h`` (``h_d`` from
    ``PoseReference.force``, zero if absent). With the integral, at rest ``h = h_d`` along the
    force rows whatever the stiffness; the other rows track x_d.

    Parameters
    ----------
    kf : float or (k,)
        Proportional force gain K_F [m/N].
    ki : float or (k,)
        Integral force gain K_I [m/(N s)].
    force_rows : sequence of int
        Task rows under force control (default: all position rows, as in Siciliano's law; on
        a frictionless surface only the normal carries force).
    """

    def __init__(self, robot: Robot, md: ArrayLike, kd: ArrayLike, kp: ArrayLike, kf: ArrayLike, ki: ArrayLike, *,
                 force_rows: Sequence[int] | None = None, task: str | Sequence[int] | None = "position",
                 frame: str | int | None = None, armature: ArrayLike | None = None,
                 joint_damping: ArrayLike | None = None, name: str = "parallel force/position control") -> None:
        super().__init__(robot, md, kd, kp, task=task, frame=frame, armature=armature,
                         joint_damping=joint_damping, use_wrench=True, name=name)
        fr = (tuple(r for r in self.rows if r < 3) if force_rows is None
              else tuple(as_index_list(force_rows, "force_rows", minimum=0, maximum=5)))
        if not fr or any(r not in self.rows or r >= 3 for r in fr):
            raise InputValueError(f"force_rows: must be position rows of the task {list(self.rows)}, got {list(fr)}")
        self.force_rows = fr
        self._idx = [self.rows.index(r) for r in fr]
        k = len(fr)
        self.kf = check_gain(kf, k, "kf")
        self.ki = check_gain(ki, k, "ki")
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.integral = np.zeros(len(self.force_rows))
        self._t_prev: float | None = None
        self.x_F = np.zeros(self.m)

    def force_error(self, state: State, ref: PoseReference) -> NDArray[np.float64]:
        h_d = np.zeros(6) if ref.force is None else _wrench6(ref.force, "PoseReference.force")
        h = as_vector(state.wrench, 6, "state.wrench")
        return (h_d - h)[list(self.force_rows)]

    def _update_force_loop(self, t: float, state: State, ref: PoseReference) -> None:
        e = self.force_error(state, ref)
        if self._t_prev is not None:
            self.integral = self.integral + e * (t - self._t_prev)
        self._t_prev = float(t)
        xf = np.zeros(self.m)
        xf[self._idx] = -(self.kf * e + self.ki * self.integral)
        self.x_F = xf

    def task_acceleration(self, ts: TaskState, state: State,  # noqa: ARG002 (the protocol's signature)
                          ref: PoseReference) -> NDArray[np.float64]:
        x_d, xd_d, xdd_d = self.position_reference(ts, ref)
        e = _pose_error(x_d, ts.x[list(self.rows)], self.rows)
        self.last_error = e
        return xdd_d + self.md_inv @ (self.kd_task @ (xd_d - ts.xdot) + self.kp_task @ (e + self.x_F))

    def position_reference(self, ts: TaskState,  # noqa: ARG002 (the protocol's signature)
                           ref: PoseReference) -> tuple[NDArray, NDArray, NDArray]:
        return reference_rows(ref, self.rows)

    def __call__(self, t: float, state: State, ref: PoseReference) -> NDArray[np.float64]:
        self._update_force_loop(t, state, ref)
        ts = self.kin(state.q, state.v)
        self.last = ts
        a_x = self.task_acceleration(ts, state, ref)
        v = np.asarray(state.v, dtype=float)
        y = self.joint_acceleration(ts, a_x, v)
        tau = self.joint_torque(np.asarray(state.q, dtype=float), v, y)
        return tau - ts.J.T @ as_vector(state.wrench, 6, "state.wrench")


class ForceControlInnerPosition(ParallelForcePosition):
    """Force control with inner position loop (seed 000 §13).

    The position reference of the inner (inverse-dynamics) loop is made by the force
    controller alone: ``x_ref = x₀ + x_F`` with x₀ the end-effector position at the first call
    after `reset`; only ``PoseReference.force`` of the reference is used.
    """

    def __init__(self, robot: Robot, md: ArrayLike, kd: ArrayLike, kp: ArrayLike, kf: ArrayLike, ki: ArrayLike, *,
                 force_rows: Sequence[int] | None = None, task: str | Sequence[int] | None = "position",
                 frame: str | int | None = None, armature: ArrayLike | None = None,
                 joint_damping: ArrayLike | None = None) -> None:
        super().__init__(robot, md, kd, kp, kf, ki, force_rows=force_rows, task=task, frame=frame,
                         armature=armature, joint_damping=joint_damping,
                         name="force control with inner position loop")

    def reset(self) -> None:
        super().reset()
        self.x0: NDArray[np.float64] | None = None

    def position_reference(self, ts: TaskState,
                           ref: PoseReference,  # noqa: ARG002 (the hook's signature)
                           ) -> tuple[NDArray, NDArray, NDArray]:
        if self.x0 is None:
            self.x0 = ts.x[list(self.rows)].copy()
        z = np.zeros(self.m)
        return self.x0, z, z

    @property
    def x_ref(self) -> NDArray[np.float64] | None:
        """The inner loop's current position reference ``x₀ + x_F``."""
        return None if self.x0 is None else self.x0 + self.x_F


def impedance_free_response(md: ArrayLike, kp: ArrayLike, zeta: float, e0: ArrayLike, t: ArrayLike
                            ) -> NDArray[np.float64]:
    """Free-space error of [`ImpedanceControl`][acs.control.interaction.ImpedanceControl] with diagonal gains,
    released from rest at ``x̃(0) = e0``.

    Without contact the law makes each task row obey ``m_d x̃̈ + k_d x̃̇ + k_p x̃ = 0``; with the
    damping chosen as ``k_d = 2ζ √(k_p m_d)`` that is the second-order response of natural
    frequency ``ω_n = √(k_p / m_d)`` and damping ratio ζ
    ([`acs.response.second_order_response`][acs.response.second_order_response]).

    Parameters
    ----------
    md, kp : (m,) array_like
        Diagonals of the impedance mass M_d [kg, kg m²] and stiffness K_P [N/m, N m/rad].
    zeta : float
        Damping ratio ζ of every row.
    e0 : (m,) array_like
        Initial error x̃(0) [m, rad] (x̃̇(0) = 0).
    t : (N,) array_like
        Times [s].

    Returns
    -------
    (N, m) ndarray
        ``x̃(t)`` per row.
    """
    e0 = as_real_array(e0, "e0", "a task error").reshape(-1)
    md, kp = as_vector(md, e0.size, "md"), as_vector(kp, e0.size, "kp")
    zeta = as_finite_scalar(zeta, "zeta")
    if np.any(md <= 0) or np.any(kp <= 0) or zeta < 0:
        raise InputValueError(f"md, kp, zeta: expected positive M_d and K_P and ζ ≥ 0, got {md}, {kp}, {zeta:g}")
    t = as_real_array(t, "t", "times").reshape(-1)
    out = np.empty((t.size, e0.size))
    for i in range(e0.size):
        out[:, i] = second_order_response(e0[i:i + 1], np.zeros(1), math.sqrt(kp[i] / md[i]), zeta, t)[:, 0]
    return out


def continuous_force_loop(*, md: float, kp: float, kd: float, ke: float, de: float, rest: float, z0: float, h_d: float,
                          kf: float, ki: float, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The surface-normal row of [`ForceControlInnerPosition`][acs.control.interaction.ForceControlInnerPosition] in
    *continuous time* (no hold).

    With the inner inverse-dynamics loop cancelling B, n and the measured wrench, the z row obeys
    ``M_d z̈ + K_D ż + K_P (z − z_ref) = 0`` whatever the arm, with ``z_ref = z₀ − (K_F e + K_I ∫e)``,
    ``e = f_d − f`` and ``f = max(0, k_e δ − d_e ż)``, ``δ = z_r − z`` the penetration of a floor at
    ``z_r``; solved from rest at ``z₀`` with ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-10,
    max step 1 ms). [`acs.sim.simulate`][acs.sim.simulate] instead holds the torque over each control period, so
    its force history differs from this one by O(dt).

    Parameters
    ----------
    md, kp, kd : float
        Impedance mass [kg], stiffness [N/m] and damping [N s/m] of the inner loop along z.
    ke, de : float
        Surface stiffness [N/m] and damping [N s/m].
    rest : float
        Surface height z_r [m].
    z0 : float
        Start height of the end effector (at rest) [m], also the position reference's base.
    h_d : float
        Desired normal force [N] (the surface pushing the end effector up).
    kf, ki : float
        Force PI gains K_F [m/N] and K_I [m/(N s)].
    t : (N,) array_like
        Increasing times [s] at which to return the solution.

    Returns
    -------
    z, f : (N,) ndarray
        Height [m] and normal force [N] at ``t``.
    """
    from scipy.integrate import solve_ivp

    def force(z: float, zd: float) -> float:
        d = rest - z
        return max(0.0, ke * d - de * zd) if d > 0 else 0.0

    def rhs(_t: float, s: NDArray[np.float64]) -> list[float]:
        z, zd, integ = s
        e = h_d - force(z, zd)
        z_ref = z0 - (kf * e + ki * integ)
        return [zd, (-kd * zd + kp * (z_ref - z)) / md, e]

    tt = np.asarray(t, dtype=float)
    sol = solve_ivp(rhs, (float(tt[0]), float(tt[-1])), [z0, 0.0, 0.0], t_eval=tt, rtol=1e-10, atol=1e-12,
                    max_step=1e-3)
    if not sol.success:
        raise SimulationError(f"continuous-time force loop: {sol.message}")
    z = sol.y[0]
    f = np.array([force(a, b) for a, b in zip(sol.y[0], sol.y[1], strict=True)])
    return z, f
