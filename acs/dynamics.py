"""Joint-space and operational-space dynamics: a thin facade over Pinocchio.

    B(q) q̈ + C(q, q̇) q̇ + g(q) = τ

Every function takes the ``Robot`` first and, optionally, a ``data`` to reuse (each user
keeps its own). Names follow the textbook: ``mass_matrix`` is B(q), ``coriolis_matrix`` is
C(q, q̇) built from Christoffel symbols of the first kind, ``gravity`` is g(q) = ∂U/∂q.
Joint friction (``robot.damping``) is *not* part of these terms; the simulator adds it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import kinematics as kin
from .errors import DimensionError, InputValueError, as_int, as_positive, as_vector, finite_result
from .robot import Robot


def _data(robot: Robot, data: pin.Data | None) -> pin.Data:
    return data if data is not None else robot.new_data()


def mass_matrix(robot: Robot, q: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """B(q) (nv×nv), symmetric positive definite, by CRBA.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (nv, nv) ndarray
        The joint-space inertia matrix [kg m² | kg].

    Examples
    --------
    >>> import numpy as np, acs
    >>> from acs.dynamics import kinetic_energy, mass_matrix
    >>> robot = acs.load("rrr")
    >>> q, v = np.array([0.0, np.pi / 4, -np.pi / 2]), np.array([0.1, -0.2, 0.3])
    >>> B = mass_matrix(robot, q)
    >>> np.round(B, 4) + 0.0
    array([[154.6523,   0.    ,   0.    ],
           [  0.    ,  76.886 ,  37.4193],
           [  0.    ,  37.4193,  37.4193]])
    >>> bool(np.allclose(B, B.T)) and bool(np.all(np.linalg.eigvalsh(B) > 0))
    True
    >>> bool(np.isclose(kinetic_energy(robot, q, v), 0.5 * v @ B @ v))
    True
    """
    q = robot.check_q(q)
    data = _data(robot, data)
    M = np.array(pin.crba(robot.model, data, q))
    return np.triu(M) + np.triu(M, 1).T


def coriolis_matrix(robot: Robot, q: ArrayLike, v: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """C(q, q̇) (nv×nv) with Ḃ − 2C skew-symmetric (Christoffel symbols of the first kind).

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    v : (nv,) array_like
        Joint velocity [rad/s | m/s].
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (nv, nv) ndarray
        C such that ``C(q, q̇) q̇`` is the Coriolis and centrifugal torque [N m | N].

    Examples
    --------
    C(q, q̇) q̇ + g(q) is RNEA's nonlinear term, and Ḃ − 2C is skew-symmetric.

    >>> import numpy as np, acs
    >>> from acs.dynamics import coriolis_matrix, gravity, mass_matrix, nonlinear_effects
    >>> robot = acs.load("rrr")
    >>> q, v, h = np.array([0.0, np.pi / 4, -np.pi / 2]), np.array([0.1, -0.2, 0.3]), 1e-6
    >>> C = coriolis_matrix(robot, q, v)
    >>> bool(np.allclose(C @ v + gravity(robot, q), nonlinear_effects(robot, q, v)))
    True
    >>> B_dot = (mass_matrix(robot, q + h * v) - mass_matrix(robot, q - h * v)) / (2 * h)
    >>> N = B_dot - 2 * C
    >>> bool(np.allclose(N, -N.T, atol=1e-6))
    True
    """
    q, v = robot.check_q(q), robot.check_v(v)
    return finite_result(np.array(pin.computeCoriolisMatrix(robot.model, _data(robot, data), q, v)), "C(q, v)", v=v)


def gravity(robot: Robot, q: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """g(q) (nv,): joint torques that hold the arm still against gravity.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (nv,) ndarray
        The torque [N m | N] that holds the arm still against ``robot.model.gravity``.

    Examples
    --------
    g(q) is the gradient of the potential energy (a central difference here).

    >>> import numpy as np, acs
    >>> from acs.dynamics import gravity, potential_energy
    >>> robot = acs.load("rrr")
    >>> q, h = np.array([0.0, np.pi / 4, -np.pi / 2]), 1e-6
    >>> np.round(gravity(robot, q), 4) + 0.0
    array([  0.    , 253.6758, 105.23  ])
    >>> grad = [(potential_energy(robot, q + h * e) - potential_energy(robot, q - h * e)) / (2 * h) for e in np.eye(3)]
    >>> bool(np.allclose(gravity(robot, q), grad, atol=1e-5))
    True
    """
    q = robot.check_q(q)
    return np.array(pin.computeGeneralizedGravity(robot.model, _data(robot, data), q))


def nonlinear_effects(robot: Robot, q: ArrayLike, v: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """n(q, q̇) = C(q, q̇) q̇ + g(q) (nv,)."""
    q, v = robot.check_q(q), robot.check_v(v)
    return finite_result(np.array(pin.nonLinearEffects(robot.model, _data(robot, data), q, v)), "n(q, v)", v=v)


def inverse_dynamics(robot: Robot, q: ArrayLike, v: ArrayLike, a: ArrayLike, *,
                     data: pin.Data | None = None) -> NDArray[np.float64]:
    """τ = B q̈ + C q̇ + g by the recursive Newton–Euler algorithm.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    v, a : (nv,) array_like
        Joint velocity [rad/s | m/s] and acceleration [rad/s² | m/s²].
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (nv,) ndarray
        ``τ = B(q) q̈ + C(q, q̇) q̇ + g(q)`` [N m | N].

    Examples
    --------
    >>> import numpy as np, acs
    >>> from acs.dynamics import forward_dynamics, inverse_dynamics
    >>> robot = acs.load("rrr")
    >>> q, v, a = np.array([0.0, np.pi / 4, -np.pi / 2]), np.array([0.1, -0.2, 0.3]), np.array([1.0, 0.0, -1.0])
    >>> tau = inverse_dynamics(robot, q, v, a)
    >>> bool(np.allclose(forward_dynamics(robot, q, v, tau), a))
    True
    """
    q, v, a = robot.check_q(q), robot.check_v(v), robot.check_v(a, "a")
    return finite_result(np.array(pin.rnea(robot.model, _data(robot, data), q, v, a)), "τ = RNEA(q, v, a)", v=v, a=a)


def forward_dynamics(robot: Robot, q: ArrayLike, v: ArrayLike, tau: ArrayLike, *,
                     data: pin.Data | None = None) -> NDArray[np.float64]:
    """q̈ = B⁻¹ (τ − C q̇ − g) by the articulated-body algorithm."""
    q, v, tau = robot.check_q(q), robot.check_v(v), robot.check_v(tau, "tau")
    return finite_result(np.array(pin.aba(robot.model, _data(robot, data), q, v, tau)), "q̈ = ABA(q, v, τ)",
                         v=v, tau=tau)


def kinetic_energy(robot: Robot, q: ArrayLike, v: ArrayLike, *, data: pin.Data | None = None) -> float:
    """T = ½ q̇ᵀ B(q) q̇ [J]."""
    q, v = robot.check_q(q), robot.check_v(v)
    return float(finite_result(np.array(pin.computeKineticEnergy(robot.model, _data(robot, data), q, v)),
                               "the kinetic energy", v=v))


def potential_energy(robot: Robot, q: ArrayLike, *, data: pin.Data | None = None) -> float:
    """U(q) = −Σ m_i g·p_Ci [J] over every body, those fixed to the base included (zero with every
    CoM at the world origin's height), so that it equals the hand-written Lagrangian's U.

    Pinocchio's ``computePotentialEnergy`` leaves out the bodies merged into the universe (e.g. the
    RRR's fixed column); their constant term is added here.
    """
    q = robot.check_q(q)
    fixed = robot.model.inertias[0]
    u_fixed = -fixed.mass * float(np.dot(robot.model.gravity.linear, fixed.lever))
    return float(pin.computePotentialEnergy(robot.model, _data(robot, data), q)) + u_fixed


def mass_matrix_derivatives(robot: Robot, q: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """``dB[i, j, k] = ∂B_ij / ∂q_k`` (nv×nv×nv), exact, from RNEA derivatives at q̇ = 0.

    With q̇ = 0, ∂τ/∂q = ∂(B(q) a)/∂q + ∂g/∂q; taking ``a = e_j`` isolates column j of B.
    """
    q = robot.check_q(q)
    data = _data(robot, data)
    n = robot.nv
    zero = np.zeros(n)
    dg = np.array(pin.computeGeneralizedGravityDerivatives(robot.model, data, q))
    out = np.empty((n, n, n))
    for j in range(n):
        a = np.zeros(n)
        a[j] = 1.0
        dtau_dq, _, _ = pin.computeRNEADerivatives(robot.model, data, q, zero, a)
        out[:, j, :] = np.array(dtau_dq) - dg
    return out


def christoffel(robot: Robot, q: ArrayLike, *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """Christoffel symbols of the first kind ``c[i, j, k] = ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i)``.

    ``C_ij(q, q̇) = Σ_k c[i, j, k] q̇_k``.
    """
    dB = mass_matrix_derivatives(robot, q, data=data)
    return 0.5 * (dB + dB.transpose(0, 2, 1) - dB.transpose(2, 0, 1))


@dataclass(frozen=True)
class OperationalSpace:
    """Operational-space model ``Λ ẍ + μ + η = F`` (Khatib's notation; the report's B_A, C_A ẋ, g_A).

    Attributes
    ----------
    Lambda : (m, m)
        Operational-space inertia ``(J B⁻¹ Jᵀ)⁻¹`` (damped near singularities).
    mu : (m,)
        Coriolis/centrifugal force ``Λ (J B⁻¹ C q̇ − J̇ q̇)``.
    eta : (m,)
        Gravity force ``Λ J B⁻¹ g``.
    J : (m, nv)
        The Jacobian used (analytical ZYZ or geometric, the selected rows).
    jdot_v : (m,)
        ``J̇ q̇`` of that Jacobian.
    singular : bool
        True when ``J B⁻¹ Jᵀ`` was ill conditioned and a damped inverse was used.
    """

    Lambda: NDArray[np.float64]
    mu: NDArray[np.float64]
    eta: NDArray[np.float64]
    J: NDArray[np.float64]
    jdot_v: NDArray[np.float64]
    singular: bool


def operational_space(robot: Robot, q: ArrayLike, v: ArrayLike | None = None, *, kind: str = "analytical",
                      rows: slice | list[int] | None = None, damping: float = 1e-6,
                      frame: str | int | None = None, warn: bool = True) -> OperationalSpace:
    """The operational-space model of ``frame`` at ``(q, q̇)``.

    Parameters
    ----------
    kind : {"analytical", "geometric"}
        Use the ZYZ analytical Jacobian ``J_A`` or the geometric ``J``.
    rows : slice or list of int, optional
        Task rows; default all six for a 6-DoF arm, position (0:3) for an arm with fewer joints.
    damping : float
        Relative damping λ² added to ``J B⁻¹ Jᵀ`` when its condition number exceeds 1e10.
    warn : bool
        Warn when the ZYZ angles are singular (``kind="analytical"``:
        [`acs.kinematics.analytical_jacobian`][acs.kinematics.analytical_jacobian]).
    """
    q = robot.check_q(q)
    v = np.zeros(robot.nv) if v is None else robot.check_v(v)
    if not isinstance(kind, str) or kind not in {"analytical", "geometric"}:
        raise InputValueError(f"kind: expected 'analytical' or 'geometric', got {kind!r}")
    rows = kin.task_rows_index(rows, default=slice(0, 6) if robot.nv >= 6 else slice(0, 3))
    damping = as_positive(damping, "damping")
    if kind == "analytical":
        J_full = kin.analytical_jacobian(robot, q, frame, warn=warn)
        jdv_full = kin.analytical_jdot_v(robot, q, v, frame)
    else:
        J_full = kin.jacobian(robot, q, frame)
        jdv_full = kin.jdot_v(robot, q, v, frame)
    J, jdv = J_full[rows], jdv_full[rows]
    data = robot.new_data()
    B = mass_matrix(robot, q, data=data)
    C = coriolis_matrix(robot, q, v, data=data)
    g = gravity(robot, q, data=data)
    Binv_JT = np.linalg.solve(B, J.T)
    A = J @ Binv_JT
    singular = bool(np.linalg.cond(A) > 1e10)
    if singular:
        lam2 = damping * max(1.0, float(np.trace(A)) / A.shape[0])
        Lambda = np.linalg.solve(A + lam2 * np.eye(A.shape[0]), np.eye(A.shape[0]))
    else:
        Lambda = np.linalg.inv(A)
    Lambda = 0.5 * (Lambda + Lambda.T)
    JBinv = Binv_JT.T
    mu = Lambda @ (JBinv @ (C @ v) - jdv)
    eta = Lambda @ (JBinv @ g)
    finite_result(np.concatenate([Lambda.ravel(), mu, eta]), "the operational-space model", v=v, damping=damping)
    return OperationalSpace(Lambda, mu, eta, J, jdv, singular)


def apparent_inertia(robot: Robot, q: ArrayLike, rows: slice | list[int] | None = None, *,
                     floor: float = 1e-3) -> NDArray[np.float64]:
    """The inertia the end effector shows along each task row: ``|Λ_ii|`` of
    [`operational_space`][acs.dynamics.operational_space]
    (analytical ZYZ Jacobian) at ``q`` [kg on position rows, kg m² on angle rows], each entry raised
    to at least ``floor`` times the largest (a scale for diagonal task-space gains ``K_P = Λ_ii ω²``,
    ``K_D = 2 Λ_ii ω``, which must not vanish on a row the arm barely moves). Near a ZYZ singularity
    Λ comes from the damped T(φ)⁻¹ without a warning (a gain scale needs no more).

    Parameters
    ----------
    q : (nq,) array_like
        Configuration [rad | m].
    rows : slice or list of int, optional
        Task rows (as [`operational_space`][acs.dynamics.operational_space]).
    floor : float
        Smallest entry relative to the largest, in [0, 1].
    """
    floor = as_positive(floor, "floor", allow_zero=True, max_abs=1.0)
    lam = np.abs(np.diag(operational_space(robot, q, kind="analytical", rows=rows, warn=False).Lambda))
    return np.maximum(lam, floor * float(np.max(lam)))


# ------------------------------------------------------------------ stiffness, apparent mass, wrenches


def gravity_stiffness(robot: Robot, q: ArrayLike, h: float = 1e-6) -> NDArray[np.float64]:
    """``∂g/∂q`` (n×n) at ``q`` [N m/rad, N/m] by central differences of [`gravity`][acs.dynamics.gravity] (the Hessian
    of the potential energy, symmetrised).

    Parameters
    ----------
    q : (n,) array_like
        Configuration [rad or m].
    h : float
        Difference step [rad or m].
    """
    q = robot.check_q(q)
    h = as_positive(h, "h")
    n = robot.nv
    G = np.empty((n, n))
    for j in range(n):
        d = np.zeros(n)
        d[j] = h
        G[:, j] = (gravity(robot, q + d) - gravity(robot, q - d)) / (2 * h)
    return 0.5 * (G + G.T)


def effective_mass(robot: Robot, q: ArrayLike, direction: ArrayLike = (0.0, 0.0, 1.0), *,
                   armature: ArrayLike | None = None) -> float:
    """Mass [kg] of the arm felt at the end effector along ``direction`` (world): ``1/(nᵀ J_p B⁻¹ J_pᵀ n)``.

    This is ``nᵀ Λ n`` of the position operational-space inertia when J_p is square and the
    exact apparent mass of a point force along n in general; ``inf`` where the arm cannot move
    along n. ``armature`` (n,) adds reflected rotor inertias [kg m²] to B's diagonal (omit it for a
    conservative, i.e. lighter, estimate).
    """
    q = robot.check_q(q)
    n = as_vector(direction, 3, "direction")
    norm = float(np.linalg.norm(n))
    if not norm > 1e-12:
        raise InputValueError(f"direction: must be a non-zero vector, got {n.tolist()}")
    n = n / norm
    B = mass_matrix(robot, q)
    if armature is not None:
        arm = as_vector(armature, robot.nv, "armature")
        if np.any(arm < 0):
            raise InputValueError(f"armature: rotor inertias must be ≥ 0 kg m², got {arm.tolist()}")
        B = B + np.diag(arm)
    Jp = kin.jacobian(robot, q)[:3]
    Jn = n @ Jp
    inv_m = float(Jn @ np.linalg.solve(B, Jn))
    if inv_m <= 1e-12:
        return math.inf  # the arm cannot move along n at q: it is infinitely heavy there
    return 1.0 / inv_m


def joint_wrench_torques(robot: Robot, q: ArrayLike, wrenches: ArrayLike) -> NDArray[np.float64]:
    """``τ_ext[k] = J(q_k)ᵀ h_k`` (N, n) [N m or N]: the joint torques of end-effector wrenches.

    Parameters
    ----------
    q : (N, n) array_like
        Configurations [rad or m].
    wrenches : (N, 6) array_like
        Wrenches ``h = [f; m]`` on the end effector, world axes [N, N m].
    """
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    H = np.atleast_2d(np.asarray(wrenches, dtype=float))
    if Q.shape[0] != H.shape[0] or H.shape[1] != 6:
        raise DimensionError(f"q and wrenches: expected (N, n) and (N, 6), got {Q.shape} and {H.shape}")
    return np.array([kin.jacobian(robot, Q[k]).T @ H[k] for k in range(Q.shape[0])])


def potential_energy_maximum(robot: Robot, *, starts: int = 8, seed: int = 2) -> tuple[NDArray[np.float64], float]:
    """The largest potential energy U(q) inside the joint limits and a configuration reaching it.

    A multi-start bounded quasi-Newton search (scipy's L-BFGS-B on −U with the exact gradient
    −g(q), ``gtol`` 1e-12): ``starts`` starts drawn by [`random_q`][acs.robot.Robot.random_q] from
    ``numpy.random.default_rng(seed)``; an infinite limit is searched over [−π, π]. A local method:
    more starts make missing the global maximum less likely, never impossible.

    Returns
    -------
    q : (nq,) ndarray
        The best configuration found [rad or m], inside the limits (angles are not wrapped).
    U : float
        U(q) there [J], with [`potential_energy`][acs.dynamics.potential_energy]'s zero.
    """
    from scipy.optimize import minimize

    starts = as_int(starts, "starts", minimum=1)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    best_q, best_u = None, -np.inf
    for _ in range(starts):
        res = minimize(lambda q: -potential_energy(robot, q), robot.random_q(rng),
                       jac=lambda q: -gravity(robot, q), method="L-BFGS-B", bounds=list(zip(lo, hi)),
                       options={"gtol": 1e-12, "ftol": 1e-15})
        if -res.fun > best_u:
            best_q, best_u = res.x, -res.fun
    return np.asarray(best_q), float(best_u)
