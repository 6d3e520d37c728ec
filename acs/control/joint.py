"""Joint-space control laws (seed 000 homeworks 6–7, seed 001 §4.1–4.2, seed 002's first two sections).

Every law follows the one interface of [`acs.control.base`][acs.control.base]: ``tau = law(t, state, ref)``,
with ``ref`` a joint [`Reference`][acs.control.base.Reference] ``(q_d, q̇_d, q̈_d)`` and the error
``e = q_d − q``. Each controller holds its own ``Robot`` (possibly a perturbed copy made by
[`perturbed_robot`][acs.control.joint.perturbed_robot]) and its own Pinocchio ``Data``.

Laws
----
[`PD`][acs.control.joint.PD]
    ``τ = Kp e + Kd ė``. At rest, the steady error solves ``Kp e = g(q_d − e)``
    ([`pd_steady_state_error`][acs.control.joint.pd_steady_state_error]).
[`PDGravity`][acs.control.joint.PDGravity]
    ``τ = Kp e + Kd ė + ĝ(·)`` with ĝ at the measured ``q`` (``at="q"``), at the reference
    ``q_d(t)`` (``at="q_d"``: the report's "constant g(q_d)" for a set point) or at a fixed
    configuration (an array). Set point: the error tends to zero in each case.
[`IndependentJoint`][acs.control.joint.IndependentJoint]
    Seed 002's decentralised PD on the motor model ``τ = K u``, ``u = Kp e + Kv ė`` with
    ``Kp = ωn² J_eff / K`` and ``Kv = (2 ζ ωn J_eff − B_eff) / K`` (see the class).
[`InverseDynamics`][acs.control.joint.InverseDynamics]
    ``τ = s_B B̂(q) y + s_C Ĉ(q, q̇) q̇ + s_g ĝ(q) + F̂ q̇``, ``y = q̈_d + Kd ė + Kp e``.
    Nominal: ``ë + Kd ė + Kp e = 0``, n decoupled double integrators.

Helpers: [`NoisyReference`][acs.control.joint.NoisyReference] (seeded noise on a reference),
[`perturbed_robot`][acs.control.joint.perturbed_robot], and
the closed-form steady states used by the tests and the homework tables.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .. import dynamics as dyn
from ..errors import (
    MAX_JOINTS,
    MAX_MAGNITUDE,
    DimensionError,
    InputValueError,
    as_bool,
    as_finite_scalar,
    as_int,
    as_positive,
    as_real_array,
    as_vector,
    finite_result,
    short_repr,
)
from ..robot import Robot
from .base import Jacobians, PoseReference, Reference, State, diag_mass_dq, gravity_dq, symmetric

__all__ = [
    "check_gain", "PD", "PDGravity", "IndependentJoint", "InverseDynamics", "NoisyReference",
    "perturbed_robot", "solve_steady_state", "pd_steady_state_error", "inverse_dynamics_gravity_offset",
    "critically_damped_gains", "decoupled_pd_gains", "second_order_error",
]


# ---------------------------------------------------------------------------- validation


def check_gain(value: ArrayLike, n: int, name: str, *, positive: bool = False) -> NDArray[np.float64]:
    """A diagonal gain as an ``(n,)`` vector: a scalar is broadcast, a vector must have ``n`` entries.

    Raises
    ------
    DimensionError
        A vector (or matrix) of the wrong size. A square matrix is accepted only if diagonal.
    InputValueError
        A negative (or, with ``positive``, zero) or non-finite entry.
    """
    n = as_int(n, "n", minimum=0, maximum=MAX_JOINTS)
    arr = as_real_array(value, name, f"a number or {n} numbers")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.ndim == 2:
        if arr.shape != (n, n):
            raise DimensionError(f"{name}: expected a scalar, shape ({n},) or ({n}, {n}), got {arr.shape}")
        if np.any(arr - np.diag(np.diag(arr))):
            raise InputValueError(f"{name}: only diagonal gain matrices are supported")
        arr = np.diag(arr).copy()
    elif arr.shape != (n,):
        raise DimensionError(f"{name}: expected a scalar or shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or (arr.size and float(np.max(np.abs(arr))) > MAX_MAGNITUDE):
        raise InputValueError(f"{name}: gains must be finite and at most {MAX_MAGNITUDE:g}, got {arr.tolist()}")
    if np.any(arr < 0) or (positive and np.any(arr <= 0)):
        kind = "positive" if positive else "non-negative"
        raise InputValueError(f"{name}: gains must be {kind}, got {arr.tolist()}")
    return arr


#: largest model scale factor (s_B, s_C, s_g, mass scale) accepted
MAX_SCALE = 1e6
#: the least B̂ = s_B B for which a set-point offset of inverse dynamics is computed (it grows as 1/s_B)
MIN_MODEL_SCALE = 1e-9


def _check_scale(value: float, name: str) -> float:
    return as_positive(value, name, allow_zero=True, max_abs=MAX_SCALE)


def _joint_ref(ref: Reference | PoseReference, n: int, law: str) -> Reference:
    """The joint reference of a law, its shape checked against the arm (a Reference checks its own values)."""
    if not isinstance(ref, Reference):
        raise InputValueError(f"{law} is a joint-space law: it needs a joint Reference, got {type(ref).__name__}")
    if ref.q.shape != (n,) or ref.v.shape != (n,) or ref.a.shape != (n,):
        raise DimensionError(f"Reference.q/v/a: {law} on {n} joints needs ({n},) vectors, got "
                             f"{ref.q.shape}, {ref.v.shape}, {ref.a.shape}")
    return ref


def critically_damped_gains(wn: float | ArrayLike, zeta: float = 1.0) -> tuple[Any, Any]:
    """``(Kp, Kd) = (ωn², 2 ζ ωn)`` for the double integrator ``ë + Kd ė + Kp e = 0``."""
    wn_arr = as_real_array(wn, "wn", "a number or a vector")
    if not np.all(np.isfinite(wn_arr)) or np.any(wn_arr <= 0) or np.any(wn_arr > MAX_MAGNITUDE):
        raise InputValueError(f"wn: must be positive, finite and at most {MAX_MAGNITUDE:g}, got {short_repr(wn)}")
    zeta = as_finite_scalar(zeta, "zeta")
    if zeta < 0:
        raise InputValueError(f"zeta: must be non-negative and finite, got {zeta!r}")
    return wn_arr**2, 2.0 * zeta * wn_arr


def decoupled_pd_gains(robot: Robot, q_d: ArrayLike, wn: float, armature: ArrayLike | None = None
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joint PD gains from the arm's own inertia: ``Kp = ωn² B_ii(q_d)``, ``Kd = 2 ωn B_ii(q_d)``.

    Linearised at the set point ``q_d`` with gravity compensated, the loop is
    ``B(q_d) ë + Kd ė + Kp e = 0``; neglecting the off-diagonal inertias, each joint is then
    ``B_ii s² + 2 ωn B_ii s + ωn² B_ii``, critically damped with both poles at ``−ωn``. With a
    diagonal B (one joint, or decoupled axes) the whole loop is.

    Parameters
    ----------
    robot : Robot
    q_d : (nq,) array_like
        Set point the gains are designed at [rad | m].
    wn : float
        Natural frequency of every joint [rad/s] (positive).
    armature : (nv,) array_like, optional
        Reflected rotor inertia added to B's diagonal (``r² J_m``, [`acs.sim.MotorModel`][acs.sim.MotorModel])
        [kg m² | kg].

    Returns
    -------
    kp, kd : (nv,) ndarray
        [N m/rad | N/m] and [N m s/rad | N s/m].
    """
    wn = as_positive(wn, "wn", max_abs=MAX_MAGNITUDE)
    J = np.diag(dyn.mass_matrix(robot, q_d)).copy()
    if armature is not None:
        arm = as_vector(armature, robot.nv, "armature")
        if np.any(arm < 0):
            raise InputValueError(f"armature: rotor inertias must be ≥ 0, got {arm.tolist()}")
        J = J + arm
    return wn**2 * J, 2.0 * wn * J


# ---------------------------------------------------------------------------- PD laws


class PD:
    """Joint PD without gravity compensation: ``τ = Kp (q_d − q) + Kd (q̇_d − q̇)``.

    Parameters
    ----------
    robot : Robot
        Only its size is used.
    kp : float or (n,)
        Proportional gains [N m/rad or N/m].
    kd : float or (n,)
        Derivative gains [N m s/rad or N s/m].

    Examples
    --------
    >>> import numpy as np, acs
    >>> from acs.control import PD, Reference, State
    >>> robot = acs.load("rrr")
    >>> law = PD(robot, kp=[100.0, 200.0, 300.0], kd=10.0)  # τ = Kp (q_d − q) + Kd (q̇_d − q̇)
    >>> ref = Reference(np.array([0.1, 0.2, 0.3]), np.zeros(3), np.zeros(3))
    >>> law(0.0, State(np.zeros(3), np.array([0.0, 1.0, 0.0])), ref)
    array([10., 30., 90.])
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike) -> None:
        self.robot = robot
        self.n = robot.nv
        self.kp = check_gain(kp, self.n, "kp")
        self.kd = check_gain(kd, self.n, "kd")

    def reset(self) -> None:
        """No internal state."""

    def feedback(self, state: State, ref: Reference) -> NDArray[np.float64]:
        return self.kp * (ref.q - state.q) + self.kd * (ref.v - state.v)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: Reference | PoseReference) -> NDArray[np.float64]:
        return self.feedback(state, _joint_ref(ref, self.n, type(self).__name__))

    def jacobians(self, q: NDArray[np.float64], v: NDArray[np.float64],  # noqa: ARG002 (the protocol's signature)
                  ref: Reference | PoseReference) -> Jacobians | None:
        """``(∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q_d) = (−Kp, −Kd, Kp)`` (diagonal); None for a task reference."""
        if not isinstance(ref, Reference):
            return None
        return -np.diag(self.kp), -np.diag(self.kd), np.diag(self.kp)


class PDGravity(PD):
    """PD with gravity compensation ``τ = Kp e + Kd ė + s_g ĝ(q*)``.

    Parameters
    ----------
    robot : Robot
        The controller's model (its masses and ``model.gravity`` give ĝ; a perturbed copy gives a
        wrong compensation).
    kp, kd : float or (n,)
    at : {"q", "q_d"} or array_like (n,)
        Where ĝ is evaluated: the measured ``q`` (seed 000 §6.2), the reference ``q_d(t)`` (§6.4:
        constant once a set point is reached), or a fixed configuration (a constant torque).
    gravity_scale : float
        s_g, e.g. 0.95 for a 5 % underestimate.

    Examples
    --------
    At the set point and at rest the torque is the gravity torque alone.

    >>> import numpy as np, acs
    >>> from acs.control import PDGravity, Reference, State
    >>> from acs.dynamics import gravity
    >>> robot = acs.load("rrr")
    >>> q_d = np.array([0.0, 0.5, -0.5])
    >>> law = PDGravity(robot, 400.0, 200.0)
    >>> tau = law(0.0, State(q_d, np.zeros(3)), Reference(q_d, np.zeros(3), np.zeros(3)))
    >>> bool(np.allclose(tau, gravity(robot, q_d)))
    True
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, at: str | ArrayLike = "q",
                 gravity_scale: float = 1.0) -> None:
        super().__init__(robot, kp, kd)
        self.model = robot.model
        self.data = robot.new_data()
        self.gravity_scale = _check_scale(gravity_scale, "gravity_scale")
        self._g_fixed: NDArray[np.float64] | None = None
        if isinstance(at, str):
            if at not in ("q", "q_d"):
                raise InputValueError(f"at: expected 'q', 'q_d' or a configuration, got {at!r}")
            self.at = at
        else:
            q_fixed = robot.check_q(at, "at")
            self.at = "fixed"
            self._g_fixed = self.gravity_scale * np.array(
                pin.computeGeneralizedGravity(self.model, self.data, q_fixed))
        self._shape = (self.n,)
        #: __call__ inlines feedback() and gravity_term() unless a subclass overrides one of them
        self._lean = type(self).feedback is PD.feedback and type(self).gravity_term is PDGravity.gravity_term

    def gravity_term(self, state: State, ref: Reference) -> NDArray[np.float64]:
        """The compensation torque ``s_g ĝ(q*)`` [N m]."""
        if self._g_fixed is not None:
            return self._g_fixed
        q = state.q if self.at == "q" else ref.q
        return self.gravity_scale * pin.computeGeneralizedGravity(self.model, self.data, q)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: Reference | PoseReference) -> NDArray[np.float64]:
        if not (ref.__class__ is Reference and ref.q.shape == ref.v.shape == ref.a.shape == self._shape):
            ref = _joint_ref(ref, self.n, type(self).__name__)  # the exact checks, and their errors
        if not self._lean:
            return self.feedback(state, ref) + self.gravity_term(state, ref)
        # feedback() + gravity_term() written out: the same operations in the same order, called every period
        q = state.q
        fb = self.kp * (ref.q - q) + self.kd * (ref.v - state.v)
        g = self._g_fixed
        if g is not None:
            return fb + g
        g = pin.computeGeneralizedGravity(self.model, self.data, q if self.at == "q" else ref.q)
        s_g = self.gravity_scale
        return fb + (g if s_g == 1.0 else s_g * g)  # 1.0 · g is g, bit for bit

    def jacobians(self, q: NDArray[np.float64], v: NDArray[np.float64],
                  ref: Reference | PoseReference) -> Jacobians | None:
        """PD's plus ``s_g ∂ĝ/∂q`` at ``q`` (in ∂τ/∂q) or at ``q_d`` (in ∂τ/∂q_d); a fixed ĝ adds nothing."""
        out = super().jacobians(q, v, ref)
        if out is None or self._g_fixed is not None or not isinstance(ref, Reference):
            return out
        Kq, Kv, Kr = out
        s = self.gravity_scale
        if self.at == "q":
            Kq = Kq + s * gravity_dq(self.model, self.data, q)
        else:
            Kr = Kr + s * gravity_dq(self.model, self.data, np.asarray(ref.q, dtype=float))
        return Kq, Kv, Kr


# ---------------------------------------------------------------------------- independent joint


def inertia_mode(robot: Robot, inertia_at: str | ArrayLike) -> tuple[str, NDArray[np.float64] | None]:
    """Where an independent-joint law evaluates d_ii: ``("q", None)``, ``("q_d", None)`` or
    ``("fixed", q)`` for a configuration (checked against the robot)."""
    if isinstance(inertia_at, str):
        if inertia_at not in ("q", "q_d"):
            raise InputValueError(f"inertia_at: expected 'q', 'q_d' or a configuration, got {inertia_at!r}")
        return inertia_at, None
    return "fixed", robot.check_q(inertia_at, "inertia_at")


class IndependentJoint:
    """Independent joint control on the motor model of seed 002 (a).

    Model of joint i, joint side (angles and torques at the joint, after the gear):

        J_eff,i q̈_i + B_eff,i q̇_i = K_i u_i − d_i,     τ_i = K_i u_i

    with ``J_eff,i = r_i² J_m,i + d_ii(q*)`` — the rotor inertia **reflected** through the gear
    (the seed's "J_m + d_ii" is this sum written on the joint side; on the motor side it reads
    J_m + d_ii / r²) — ``B_eff,i = r_i² b_m,i + F_i`` (zero in seed 002: friction off), ``K_i`` the
    motor constant (seed 002: ``K = 10 √J_m / R``, R = 1 Ω) and ``d_i`` everything else: the
    coupling ``Σ_{j≠i} d_ij q̈_j + (C q̇)_i`` and gravity ``g_i``. The PD ``u = Kp e + Kv ė`` with:

        Kp_i = ωn² J_eff,i / K_i,     Kv_i = (2 ζ ωn J_eff,i − B_eff,i) / K_i

    turns the loop's characteristic polynomial ``J_eff s² + (B_eff + K Kv) s + K Kp`` into
    ``J_eff (s² + 2 ζ ωn s + ωn²)`` (a double pole at −ωn for ζ = 1).
    ``d_ii`` is the diagonal of the controller's B(q) evaluated at ``q* = q`` every control period
    (``inertia_at="q"``, as seed 002: "Kp and Kv get updated each iteration"), at ``q_d(t)``
    (``"q_d"``), or once at a fixed configuration (an array).

    Steady state (``q̇ = q̈ = 0``): the coupling vanishes and ``K_i Kp_i(q_ss) e_i = g_i(q_ss)``
    with ``q_ss = q_d − e``, i.e. ``e_i = g_i(q_ss) / (ωn² J_eff,i(q_ss))`` — a nonlinear fixed
    point solved by [`steady_state_error`][acs.control.joint.IndependentJoint.steady_state_error]; to first order
    ``e_i ≈ g_i(q_d) / (K_i Kp_i(q_d))``.

    Parameters
    ----------
    robot : Robot
        Gives d_ii(q) (and, for the predictions, g(q)).
    wn : float or (n,)
        Closed-loop natural frequency [rad/s] (seed 002: 10π).
    zeta : float
        Damping ratio (seed 002: 1).
    rotor_inertia, gear_ratio, motor_constant : (n,), optional
        J_m [kg m²], r, K [N m per unit u]; default from ``robot.motors`` (K = K_t / R), or a
        direct drive (J_m = 0, r = 1, K = 1) for an arm without motor data.
    viscous : (n,), optional
        B_eff [N m s/rad] (default 0, seed 002's "friction zero").
    inertia_at : {"q", "q_d"} or array_like
        Where d_ii is evaluated (see above).
    """

    def __init__(self, robot: Robot, *, wn: float | ArrayLike = 10 * math.pi, zeta: float = 1.0,
                 rotor_inertia: ArrayLike | None = None, gear_ratio: ArrayLike | None = None,
                 motor_constant: ArrayLike | None = None, viscous: ArrayLike | None = None,
                 inertia_at: str | ArrayLike = "q") -> None:
        self.robot = robot
        n = self.n = robot.nv
        self.model = robot.model
        self.data = robot.new_data()
        self.wn = check_gain(wn, n, "wn", positive=True)
        self.zeta = float(check_gain(zeta, 1, "zeta")[0])
        motors = robot.motors
        if motors is not None:
            jm = [m.rotor_inertia for m in motors]
            gr = [m.gear_ratio for m in motors]
            kk = [m.torque_constant / m.resistance for m in motors]
        else:
            jm, gr, kk = [0.0] * n, [1.0] * n, [1.0] * n
        self.rotor_inertia = check_gain(jm if rotor_inertia is None else rotor_inertia, n, "rotor_inertia")
        self.gear_ratio = check_gain(gr if gear_ratio is None else gear_ratio, n, "gear_ratio", positive=True)
        self.motor_constant = check_gain(kk if motor_constant is None else motor_constant, n, "motor_constant",
                                         positive=True)
        self.viscous = check_gain(0.0 if viscous is None else viscous, n, "viscous")
        self.reflected_inertia = self.gear_ratio**2 * self.rotor_inertia
        self._fixed: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.inertia_at, q_fixed = inertia_mode(robot, inertia_at)
        if q_fixed is not None:
            self._fixed = self.gains(q_fixed)
        self.last_u = np.zeros(n)

    def effective_inertia(self, q: ArrayLike) -> NDArray[np.float64]:
        """``J_eff,i = r_i² J_m,i + d_ii(q)`` [kg m²] (joint side)."""
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))  # Pinocchio adds model.armature
        return self.reflected_inertia + np.diag(M) - np.asarray(self.model.armature)

    def gains(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Kp, Kv)`` at configuration ``q`` (units: u per rad and u s per rad)."""
        J = self.effective_inertia(q)
        kp = self.wn**2 * J / self.motor_constant
        kv = (2.0 * self.zeta * self.wn * J - self.viscous) / self.motor_constant
        if np.any(kv < 0):
            raise InputValueError(f"IndependentJoint: B_eff exceeds 2 ζ ωn J_eff on joints "
                                  f"{(np.flatnonzero(kv < 0) + 1).tolist()} (Kv would be negative)")
        return kp, kv

    def reset(self) -> None:
        self.last_u = np.zeros(self.n)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: Reference | PoseReference) -> NDArray[np.float64]:
        ref = _joint_ref(ref, self.n, "IndependentJoint")
        if self._fixed is not None:
            kp, kv = self._fixed
        else:
            kp, kv = self.gains(state.q if self.inertia_at == "q" else ref.q)
        u = kp * (ref.q - state.q) + kv * (ref.v - state.v)
        self.last_u = u
        return self.motor_constant * u

    @property
    def fixed_gains(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """``(Kp, Kv)`` designed once at a fixed configuration, or None (gains updated at q or q_d)."""
        return self._fixed

    def jacobians(self, q: NDArray[np.float64], v: NDArray[np.float64],
                  ref: Reference | PoseReference) -> Jacobians | None:
        """``τ = K (Kp(q*) e + Kv(q*) ė)``: ``−K Kp``, ``−K Kv``, ``K Kp`` plus, for gains updated at
        ``q* = q`` (or ``q_d``), ``∂τ/∂q* = (ωn² e + 2ζωn ė) ∂J_eff/∂q*`` with ∂J_eff/∂q* = ∂B_ii/∂q*."""
        if not isinstance(ref, Reference):
            return None
        K = self.motor_constant
        if self._fixed is not None:
            kp, kv = self._fixed
            return -np.diag(K * kp), -np.diag(K * kv), np.diag(K * kp)
        e, de = np.asarray(ref.q) - q, np.asarray(ref.v) - v
        q_star = q if self.inertia_at == "q" else np.asarray(ref.q, dtype=float)
        kp, kv = self.gains(q_star)
        # Kp = ωn² J_eff / K, Kv = 2ζωn J_eff / K − B/K: ∂J_eff/∂q* = ∂B_ii/∂q*
        dJ = diag_mass_dq(self.model, self.data, q_star)
        dtau = (self.wn**2 * e + 2 * self.zeta * self.wn * de)[:, None] * dJ  # ∂τ/∂q*
        Kq, Kv, Kr = -np.diag(K * kp), -np.diag(K * kv), np.diag(K * kp)
        if self.inertia_at == "q":
            Kq = Kq + dtau
        else:
            Kr = Kr + dtau
        return Kq, Kv, Kr

    # -- theory ------------------------------------------------------------------------
    def stiffness(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint-side stiffness ``K_i Kp_i = ωn² J_eff,i`` [N m/rad] at ``q`` (or the fixed one)."""
        kp = self._fixed[0] if self._fixed is not None else self.gains(q)[0]
        return self.motor_constant * kp

    def steady_state_error(self, q_d: ArrayLike, *, plant_robot: Robot | None = None) -> NDArray[np.float64]:
        """Exact set-point error ``e`` solving ``K Kp(q*) e = g(q_d − e)`` [rad], with ``q* = q_d − e``
        (gains updated at q), ``q_d`` (gains at the reference) or the fixed configuration.

        ``plant_robot`` gives the true g (default: the controller's robot).
        """
        robot = plant_robot or self.robot
        q_d = robot.check_q(q_d, "q_d")
        model, data = robot.model, robot.new_data()

        def residual(e: NDArray[np.float64]) -> NDArray[np.float64]:
            q = q_d - e
            k = self.stiffness(q if self.inertia_at == "q" else q_d)  # "q_d": gains at the target
            return k * e - np.array(pin.computeGeneralizedGravity(model, data, q))

        return solve_steady_state(residual, np.zeros(self.n))

    def first_order_error(self, q_d: ArrayLike, *, plant_robot: Robot | None = None) -> NDArray[np.float64]:
        """``e_i ≈ g_i(q_d) / (K_i Kp_i(q_d))`` [rad] (gravity and gains at the target)."""
        robot = plant_robot or self.robot
        q_d = robot.check_q(q_d, "q_d")
        return np.array(pin.computeGeneralizedGravity(robot.model, robot.new_data(), q_d)) / self.stiffness(q_d)


# ---------------------------------------------------------------------------- inverse dynamics


class InverseDynamics:
    """Joint-space inverse dynamics (computed torque).

    ``τ = s_B B̂(q) y + s_C Ĉ(q, q̇) q̇ + s_g ĝ(q) + F̂ q̇`` with ``y = q̈_d + Kd ė + Kp e``;
    B̂ includes the armature ``r² J_m`` when given. With a perfect model the closed loop is
    ``ë + Kd ė + Kp e = 0`` per joint; with ``s_g ≠ 1`` and a set point it settles at
    ``Kp e = (1 − s_g) B⁻¹(q) g(q)``
    ([`inverse_dynamics_gravity_offset`][acs.control.joint.inverse_dynamics_gravity_offset]).

    Parameters
    ----------
    robot : Robot
        The controller's model (a [`perturbed_robot`][acs.control.joint.perturbed_robot] for wrong masses or gravity).
    kp, kd : float or (n,)
        Outer-loop gains [1/s², 1/s].
    mass_matrix_scale, coriolis_scale, gravity_scale : float
        s_B, s_C, s_g (seed 000 §7.4: B × 0.1, n = C q̇ + g × 0.2; seed 002 (e): g × 0.95).
    armature : (n,), optional
        Reflected rotor inertia added to B̂'s diagonal [kg m²] (the plant's ``motors``).
    viscous : (n,), optional
        Viscous friction compensated, F̂ [N m s/rad].

    Examples
    --------
    With an exact model the torque is RNEA at ``y = q̈_d + Kd ė + Kp e``.

    >>> import numpy as np, acs
    >>> from acs.control import InverseDynamics, Reference, State
    >>> from acs.dynamics import inverse_dynamics
    >>> robot = acs.load("rrr")
    >>> law = InverseDynamics(robot, kp=100.0, kd=20.0)
    >>> q, v = np.array([0.0, 0.5, -0.5]), np.array([0.1, 0.0, -0.1])
    >>> ref = Reference(np.array([0.0, 0.6, -0.5]), np.zeros(3), np.array([0.0, 1.0, 0.0]))
    >>> y = ref.a + 20.0 * (ref.v - v) + 100.0 * (ref.q - q)
    >>> bool(np.allclose(law(0.0, State(q, v), ref), inverse_dynamics(robot, q, v, y)))
    True
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, mass_matrix_scale: float = 1.0,
                 coriolis_scale: float = 1.0, gravity_scale: float = 1.0, armature: ArrayLike | None = None,
                 viscous: ArrayLike | None = None) -> None:
        self.robot = robot
        n = self.n = robot.nv
        self.kp = check_gain(kp, n, "kp")
        self.kd = check_gain(kd, n, "kd")
        self.s_B = _check_scale(mass_matrix_scale, "mass_matrix_scale")
        self.s_C = _check_scale(coriolis_scale, "coriolis_scale")
        self.s_g = _check_scale(gravity_scale, "gravity_scale")
        self.model = robot.model.copy()
        if armature is not None:
            self.model.armature = np.array(self.model.armature) + check_gain(armature, n, "armature")
        self.viscous = check_gain(0.0 if viscous is None else viscous, n, "viscous")
        self.data = self.model.createData()
        self._nominal = self.s_B == 1.0 and self.s_C == 1.0 and self.s_g == 1.0
        self._zero = np.zeros(n)
        self._has_viscous = bool(self.viscous.any())
        self._shape = (n,)
        #: __call__ inlines outer_loop() unless a subclass overrides it
        self._lean = type(self).outer_loop is InverseDynamics.outer_loop

    def reset(self) -> None:
        """No internal state."""

    def outer_loop(self, state: State, ref: Reference) -> NDArray[np.float64]:
        """``y = q̈_d + Kd ė + Kp e`` [rad/s²]."""
        return ref.a + self.kd * (ref.v - state.v) + self.kp * (ref.q - state.q)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 state: State, ref: Reference | PoseReference) -> NDArray[np.float64]:
        if not (ref.__class__ is Reference and ref.q.shape == ref.v.shape == ref.a.shape == self._shape):
            ref = _joint_ref(ref, self.n, "InverseDynamics")  # the exact checks, and their errors
        model, data, q, v = self.model, self.data, state.q, state.v
        if self._lean:  # outer_loop() written out (the same operations in the same order)
            y = ref.a + self.kd * (ref.v - v) + self.kp * (ref.q - q)
        else:
            y = self.outer_loop(state, ref)
        if self._nominal:
            tau = pin.rnea(model, data, q, v, y)  # B y + C q̇ + g, armature included
        else:  # from RNEA pieces: B y = rnea(q, 0, y) − g, C q̇ = nle(q, q̇) − g
            g = pin.computeGeneralizedGravity(model, data, q).copy()
            By = pin.rnea(model, data, q, self._zero, y) - g
            Cv = pin.nonLinearEffects(model, data, q, v) - g
            tau = self.s_B * By + self.s_C * Cv + self.s_g * g
        if self._has_viscous:
            tau = tau + self.viscous * v
        return np.asarray(tau)

    def jacobians(self, q: NDArray[np.float64], v: NDArray[np.float64],
                  ref: Reference | PoseReference) -> Jacobians | None:
        """From RNEA derivatives: ``∂(B y + g)/∂q`` at fixed y, ``∂(C q̇ + g)/∂(q, q̇)``, ∂g/∂q, B̂ Kp, B̂ Kd."""
        if not isinstance(ref, Reference):
            return None
        model, data, n = self.model, self.data, self.n
        y = self.outer_loop(State(q, v), ref)
        sB, sC, sg = self.s_B, self.s_C, self.s_g
        zero = np.zeros(n)
        dRy, _, _ = pin.computeRNEADerivatives(model, data, q, zero, y)  # ∂(B y + g)/∂q at fixed y
        dRy = np.array(dRy)
        M = symmetric(pin.crba(model, data, q))
        dN_dq, dN_dv, _ = pin.computeRNEADerivatives(model, data, q, v, zero)  # ∂(C q̇ + g)
        G = gravity_dq(model, data, q)
        kp, kd = np.diag(self.kp), np.diag(self.kd)
        Kq = sB * (dRy - G - M @ kp) + sC * (np.array(dN_dq) - G) + sg * G
        Kv = -sB * M @ kd + sC * np.array(dN_dv) + np.diag(self.viscous)
        Kr = sB * M @ kp
        return Kq, Kv, Kr


# ---------------------------------------------------------------------------- references and robots


class NoisyReference:
    """A joint reference with seeded Gaussian noise on ``q_d`` (seed 000 §6.5).

    The noise is held over windows of ``period`` seconds; the value in window ``k = ⌊t / period⌋``
    is drawn from ``numpy.random.default_rng([seed, k])``, so ``ref(t)`` is a pure function of t
    (repeatable, independent of call order). ``q̇_d`` and ``q̈_d`` are passed through.

    Parameters
    ----------
    reference : callable t -> Reference, or Reference
    sigma : float or (n,)
        Standard deviation of the noise [rad or m].
    n : int
        Number of joints.
    seed : int
    period : float
        Hold time of one noise sample [s].
    """

    def __init__(self, reference: Callable[[float], Reference] | Reference, sigma: ArrayLike, n: int, *,
                 seed: int = 0, period: float = 0.01) -> None:
        if isinstance(reference, Reference):
            constant = reference

            def fixed(_t: float) -> Reference:
                return constant

            self._ref: Callable[[float], Reference] = fixed
        elif callable(reference):
            self._ref = reference
        else:
            raise InputValueError(f"reference: expected a Reference or a callable, got {type(reference).__name__}")
        n = as_int(n, "n", minimum=1, maximum=MAX_JOINTS)
        self.sigma = check_gain(sigma, n, "sigma")
        self.period = as_positive(period, "period")
        self.seed, self.n = as_int(seed, "seed", minimum=0), n

    def noise(self, t: float) -> NDArray[np.float64]:
        k = int(math.floor(t / self.period + 1e-9))
        return self.sigma * np.random.default_rng([self.seed, k]).standard_normal(self.n)

    def __call__(self, t: float) -> Reference:
        r = self._ref(t)
        return Reference.unchecked(r.q + self.noise(t), r.v, r.a)


def perturbed_robot(robot: Robot, *, mass_scale: float | ArrayLike = 1.0, gravity_scale: float = 1.0,
                    name: str | None = None) -> Robot:
    """A copy of ``robot`` with every body's inertia (mass, first and second moments) scaled and/or
    gravity scaled — the controller's wrong model. The original is untouched.

    Parameters
    ----------
    mass_scale : float or (n,)
        Factor per joint body (the body moved by joint i, fixed children merged).
    gravity_scale : float
        Factor on ``model.gravity`` (0.95: a 5 % underestimate of g(q)).
    """
    n = robot.nv
    scales = check_gain(mass_scale, n, "mass_scale")
    gs = _check_scale(gravity_scale, "gravity_scale")
    model = robot.model.copy()
    for j in range(1, model.njoints):
        idx = model.joints[j].idx_v
        Y = model.inertias[j]
        model.inertias[j] = pin.Inertia(scales[idx] * Y.mass, Y.lever.copy(), scales[idx] * Y.inertia)
    model.gravity = pin.Motion(gs * model.gravity.linear, model.gravity.angular)
    return replace(robot, model=model, name=name or f"{robot.name}~")


# ---------------------------------------------------------------------------- closed-form predictions


def solve_steady_state(residual: Callable[[NDArray[np.float64]], NDArray[np.float64]], e0: ArrayLike, *,
                       tol: float = 1e-13, max_iter: int = 100, what: str = "steady state") -> NDArray[np.float64]:
    """Damped Newton's method on ``residual(e) = 0`` (central-difference Jacobian, backtracking on ‖r‖).

    Raises
    ------
    InputValueError
        No convergence (e.g. gains too low to hold the arm: no equilibrium reachable from ``e0``).
    """
    e = as_real_array(e0, "e0", "a vector").reshape(-1).copy()
    e = as_vector(e, e.size, "e0")
    n = e.size
    tol = as_positive(tol, "tol")
    max_iter = as_int(max_iter, "max_iter", minimum=1, maximum=100_000)
    r = residual(e)
    for _ in range(max_iter):
        if np.max(np.abs(r)) < tol * max(1.0, float(np.max(np.abs(e)))):
            return e
        J = np.empty((n, n))
        h = 1e-6
        for j in range(n):
            d = np.zeros(n)
            d[j] = h
            J[:, j] = (residual(e + d) - residual(e - d)) / (2 * h)
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
        alpha, norm0 = 1.0, float(np.linalg.norm(r))
        while alpha > 1e-6:
            e_new = e + alpha * step
            r_new = residual(e_new)
            if np.linalg.norm(r_new) < (1 - 1e-4 * alpha) * norm0:
                break
            alpha *= 0.5
        e, r = e_new, r_new
        if np.max(np.abs(alpha * step)) < 1e-15:
            break
    if np.max(np.abs(r)) < 1e-9:
        return e
    raise InputValueError(f"{what}: Newton did not converge from e0 (residual {np.max(np.abs(r)):.3g}); "
                          "the gains may be too low to hold the arm near the target")


def pd_steady_state_error(robot: Robot, kp: ArrayLike, q_d: ArrayLike, *, residual_gravity: float = 1.0,
                          plant_robot: Robot | None = None) -> NDArray[np.float64]:
    """Set-point error of a PD with uncompensated gravity: ``Kp e = ρ g(q_d − e)`` [rad].

    ``ρ = residual_gravity`` is the uncompensated fraction (1 for PD without g, 0.05 for a PD with
    0.95 ĝ(q)). ``plant_robot`` gives the true g (default ``robot``).
    """
    robot = plant_robot or robot
    kp = check_gain(kp, robot.nv, "kp", positive=True)
    q_d = robot.check_q(q_d, "q_d")
    residual_gravity = as_finite_scalar(residual_gravity, "residual_gravity", max_abs=MAX_SCALE)
    data = robot.new_data()

    def residual(e: NDArray[np.float64]) -> NDArray[np.float64]:
        return kp * e - residual_gravity * np.array(pin.computeGeneralizedGravity(robot.model, data, q_d - e))

    return solve_steady_state(residual, np.zeros(robot.nv),
                              what=f"PD steady state (kp, q_d, residual_gravity = {residual_gravity:g})")


def inverse_dynamics_gravity_offset(robot: Robot, kp: ArrayLike, q_d: ArrayLike, *, gravity_scale: float = 0.95,
                                    mass_matrix_scale: float = 1.0, exact: bool = True,
                                    armature: ArrayLike | None = None) -> NDArray[np.float64]:
    """Set-point offset of inverse dynamics with B̂ = s_B B, ĝ = s_g g (true model otherwise).

    At rest the plant gives ``s_B B Kp e + s_g g = g``, so ``Kp e = ((1 − s_g)/s_B) B(q)⁻¹ g(q)``
    with ``q = q_d − e`` (solved by Newton). With ``exact=False`` the first-order value
    ``(B(q_d) Kp)⁻¹ ((1 − s_g)/s_B) g(q_d)`` (Kp diagonal, so ``Kp⁻¹ B⁻¹ = (B Kp)⁻¹``): for
    s_B = 1, s_g = 0.95 this is the ``(B Kp)⁻¹ · 0.05 g`` of the issue. ``armature`` is the
    plant's r² J_m (it enters B).
    """
    n = robot.nv
    kp = check_gain(kp, n, "kp", positive=True)
    q_d = robot.check_q(q_d, "q_d")
    arm = np.zeros(n) if armature is None else check_gain(armature, n, "armature")
    data = robot.new_data()
    s_B = _check_scale(mass_matrix_scale, "mass_matrix_scale")
    if s_B < MIN_MODEL_SCALE:
        raise InputValueError(f"mass_matrix_scale: must be at least {MIN_MODEL_SCALE:g} for a set-point offset to "
                              f"exist (the offset grows as 1/s_B), got {s_B:g}")
    rho = (1.0 - _check_scale(gravity_scale, "gravity_scale")) / s_B

    def offset_rhs(q: NDArray[np.float64]) -> NDArray[np.float64]:
        M = pin.crba(robot.model, data, q)  # includes robot.model.armature
        M = np.triu(M) + np.triu(M, 1).T + np.diag(arm)
        return rho * np.linalg.solve(M, pin.computeGeneralizedGravity(robot.model, data, q))

    if not as_bool(exact, "exact"):
        return offset_rhs(q_d) / kp
    return solve_steady_state(lambda e: kp * e - offset_rhs(q_d - e), np.zeros(n),
                              what=f"inverse-dynamics offset (kp, q_d, gravity_scale = {1 - rho * s_B:g}, "
                                   f"mass_matrix_scale = {s_B:g})")


def second_order_error(t: ArrayLike, e0: ArrayLike, de0: ArrayLike, kp: ArrayLike,
                       kd: ArrayLike) -> NDArray[np.float64]:
    """Analytic solution ``e(t)`` (len(t), n) of ``ë + Kd ė + Kp e = 0`` per joint.

    Handles under-, critically and over-damped joints (critical when ``|Kd² − 4 Kp| ≤ 1e-12 Kd²``).
    """
    t = np.atleast_1d(as_real_array(t, "t", "a time or a 1-D array of times [s]"))
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(np.abs(t) > MAX_MAGNITUDE):
        raise InputValueError(f"t: expected finite times (a scalar or a 1-D array), got shape {t.shape}")
    t = t[:, None]
    e0 = np.atleast_1d(as_real_array(e0, "e0", "a number or a vector"))
    e0 = as_vector(e0.reshape(-1), e0.size, "e0")
    de0 = as_vector(np.broadcast_to(as_real_array(de0, "de0", "a number or a vector"), e0.shape)
                    if np.ndim(de0) == 0 else de0, e0.size, "de0")
    kp, kd = check_gain(kp, e0.size, "kp"), check_gain(kd, e0.size, "kd")
    out = np.empty((t.shape[0], e0.size))
    with np.errstate(all="ignore"):
        _second_order_columns(out, t, e0, de0, kp, kd)
    return finite_result(out, "e(t)", t=t, e0=e0, de0=de0, kp=kp, kd=kd)


def _second_order_columns(out, t, e0, de0, kp, kd) -> None:
    for i in range(e0.size):
        a, b = kd[i] / 2.0, kp[i]
        disc = a * a - b
        tt = t[:, 0]
        if abs(disc) <= 1e-12 * max(a * a, 1e-300):
            out[:, i] = (e0[i] + (de0[i] + a * e0[i]) * tt) * np.exp(-a * tt)
        elif disc > 0:
            r = math.sqrt(disc)
            s1, s2 = -a + r, -a - r
            c1 = (de0[i] - s2 * e0[i]) / (s1 - s2)
            c2 = e0[i] - c1
            out[:, i] = c1 * np.exp(s1 * tt) + c2 * np.exp(s2 * tt)
        else:
            w = math.sqrt(-disc)
            out[:, i] = np.exp(-a * tt) * (e0[i] * np.cos(w * tt) + (de0[i] + a * e0[i]) / w * np.sin(w * tt))


def zoh_double_integrator(t: ArrayLike, e0: ArrayLike, de0: ArrayLike, kp: ArrayLike, kd: ArrayLike,
                          dt: float) -> NDArray[np.float64]:
    """Exact sampled response ``e_k`` (len(t), n) of ``ë = −y_k``, ``y_k = Kp e_k + Kd ė_k`` held over each
    control period ``dt`` (a set point: what inverse dynamics leaves of the arm under a zero-order hold).

    Parameters
    ----------
    t : (N,) array_like
        Sample times [s]; only their number N is used (sample k is at k dt).
    e0, de0 : (n,) array_like
        Initial error [rad or m] and its rate [rad/s or m/s].
    kp, kd : (n,) array_like
        Outer-loop gains [1/s², 1/s].
    dt : float
        Control period [s].
    """
    N = len(np.asarray(t))
    e = np.asarray(e0, dtype=float).copy()
    de = np.asarray(de0, dtype=float).copy()
    kp, kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
    dt = as_positive(dt, "dt")
    E = np.empty((N, e.size))
    for k in range(N):
        E[k] = e
        y = kp * e + kd * de
        e = e + dt * de - 0.5 * dt * dt * y
        de = de - dt * y
    return E
