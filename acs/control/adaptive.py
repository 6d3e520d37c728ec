"""Adaptive control (Slotine–Li) for the 1-DoF link of seed 000 homework 8 and for n-DoF arms.

With ``e = q_d − q``, the reference velocity and acceleration and the sliding variable are:

    q̇_r = q̇_d + Λ e,   q̈_r = q̈_d + Λ ė,   s = q̇_r − q̇ = ė + Λ e

and the law is:

    τ = W(q, q̇, q̇_r, q̈_r) θ̂ + K_D s,      dθ̂/dt = Γ Wᵀ s

where ``W θ = B(q) q̈_r + C(q, q̇) q̇_r + F q̇_r + g(q)`` is linear in the parameters θ. The closed
loop is ``B ṡ + (C + F + K_D) s = −W θ̃`` (θ̃ = θ̂ − θ), and ``V = ½ sᵀ B s + ½ θ̃ᵀ Γ⁻¹ θ̃`` has
``V̇ = −sᵀ (F + K_D) s ≤ 0`` (Ḃ − 2C skew-symmetric): s → 0, hence e → 0, for any θ̂₀. θ̂ → θ only
under persistent excitation ([`excitation`][acs.control.adaptive.excitation]).

Regressors
----------
[`Link1Regressor`][acs.control.adaptive.Link1Regressor]
    ``I q̈ + F q̇ + G sin q = τ``: ``W = [q̈_r, q̇_r, sin q]``, θ = (I, F, G).
[`ArmRegressor`][acs.control.adaptive.ArmRegressor]
    Any Pinocchio model: θ = the 10 dynamic parameters of each joint body (Pinocchio order
    ``m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz``, body frame) plus, optionally,
    one viscous coefficient per joint. Pinocchio's joint torque regressor ``Y(q, v, a)`` is that
    of ``B a + C(q, v) v + g``; the Christoffel term ``c(v, w) = C(q, v) w`` is a symmetric bilinear
    form, so by polarization ``C(q, q̇) q̇_r = ¼ [c(q̇ + q̇_r, ·) − c(q̇ − q̇_r, ·)]`` and:

        W = Y(q, 0, q̈_r) + ¼ [Y(q, q̇ + q̇_r, 0) − Y(q, q̇ − q̇_r, 0)]

    (the gravity columns cancel in the difference and come once from the first call).
"""
from __future__ import annotations

import math
from typing import Callable, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    MAX_MAGNITUDE,
    DimensionError,
    InputValueError,
    as_finite_scalar,
    as_int,
    as_positive,
    as_vector,
    finite_result,
)
from ..robot import Robot
from .base import PoseReference, Reference, State
from .joint import check_gain

__all__ = ["Regressor", "Link1Regressor", "ArmRegressor", "SlotineLi", "excitation", "Excitation"]


class Regressor(Protocol):
    """``W(q, v, v_r, a_r)`` (n × p) with ``W θ = B a_r + C(q, v) v_r + F v_r + g``; θ's entries have
    ``names`` and ``units`` (for tables and plots)."""

    n: int
    names: list[str]
    units: list[str]

    def __call__(self, q: NDArray[np.float64], v: NDArray[np.float64], v_r: NDArray[np.float64],
                 a_r: NDArray[np.float64]) -> NDArray[np.float64]: ...


class Link1Regressor:
    """The 1-DoF link of seed 000 hw8: ``W = [[q̈_r, q̇_r, sin q]]``, θ = (I, F, G).

    ``q = 0`` is the link straight up, so gravity enters as ``G sin q`` with ``G = −m g l_c``
    (−19.6 N m in the report).
    """

    n = 1
    names = ["I", "F", "G"]
    units = ["kg m²", "N m s", "N m"]

    def __call__(self, q: NDArray[np.float64],
                 v: NDArray[np.float64],  # noqa: ARG002 (the regressor's signature; one link has no C q̇_r)
                 v_r: NDArray[np.float64], a_r: NDArray[np.float64]) -> NDArray[np.float64]:
        if not all(type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (1,)
                   and abs(x[0]) <= MAX_MAGNITUDE for x in (q, v_r, a_r)):  # NaN fails the comparison
            q, v_r, a_r = as_vector(q, 1, "q"), as_vector(v_r, 1, "v_r"), as_vector(a_r, 1, "a_r")
        return np.array([[a_r[0], v_r[0], math.sin(q[0])]])

    @staticmethod
    def parameters(robot: Robot) -> NDArray[np.float64]:
        """θ of a 1-DoF revolute robot (e.g. ``link1``): I about the joint, viscous F, G = ∂U/∂(sin q).

        I and G from Pinocchio (``B`` and ``g(π/2)``), F from the URDF damping.
        """
        if robot.nv != 1:
            raise DimensionError(f"Link1Regressor: needs a 1-DoF robot, {robot.name} has {robot.nv}")
        data = robot.new_data()
        inertia = float(pin.crba(robot.model, data, np.zeros(1))[0, 0])
        g_coef = float(pin.computeGeneralizedGravity(robot.model, data, np.array([math.pi / 2]))[0])
        return np.array([inertia, float(robot.damping[0]), g_coef])


_PARAM_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_PARAM_UNITS = ("kg", "kg m", "kg m", "kg m", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²")


class ArmRegressor:
    """Slotine–Li regressor of an n-DoF arm from Pinocchio's joint torque regressor (polarization).

    Parameters
    ----------
    robot : Robot
        Gives the kinematics; its inertias give [`parameters`][acs.control.adaptive.ArmRegressor.parameters] (the true
        θ).
    friction : bool
        Append one viscous friction column per joint (``F_i q̇_r,i``).
    """

    def __init__(self, robot: Robot, *, friction: bool = True) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.new_data()
        self.n = robot.nv
        self.friction = friction
        self.names = [f"{p}_{j}" for j in range(1, self.n + 1) for p in _PARAM_NAMES]
        self.units = list(_PARAM_UNITS) * self.n
        if friction:
            self.names += [f"F_{j}" for j in range(1, self.n + 1)]
            self.units += ["N s/m" if kind == "prismatic" else "N m s" for kind in robot.joint_types]
        self._zero = np.zeros(self.n)

    @property
    def n_params(self) -> int:
        return len(self.names)

    def parameters(self, robot: Robot | None = None) -> NDArray[np.float64]:
        """θ of ``robot`` (default: this regressor's): 10 per body, then the viscous damping."""
        robot = robot or self.robot
        pi = np.concatenate([np.array(robot.model.inertias[j].toDynamicParameters())
                             for j in range(1, robot.model.njoints)])
        if self.friction:
            pi = np.concatenate([pi, np.array(robot.damping)])
        return pi

    def rnea_regressor(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """Pinocchio's ``Y(q, v, a)``: ``Y π = B a + C(q, v) v + g`` (no friction columns)."""
        q, v, a = self.robot.check_q(q), self.robot.check_v(v), self.robot.check_v(a, "a")
        return finite_result(self._regressor(q, v, a), "Y(q, v, a)", v=v, a=a)

    def _regressor(self, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
        Y = pin.computeJointTorqueRegressor(self.model, self.data, q, v, a)
        return np.array(Y).reshape(self.n, -1)  # a 1-row Eigen matrix comes back 1-D

    def __call__(self, q: NDArray[np.float64], v: NDArray[np.float64], v_r: NDArray[np.float64],
                 a_r: NDArray[np.float64]) -> NDArray[np.float64]:
        z = self._zero
        if not (type(q) is np.ndarray and type(v) is np.ndarray and type(v_r) is np.ndarray  # noqa: E721
                and type(a_r) is np.ndarray and q.dtype == v.dtype == v_r.dtype == a_r.dtype == np.float64
                and v.shape == v_r.shape == a_r.shape == (self.n,) and q.shape == (self.robot.nq,)):
            q, v = self.robot.check_q(q), self.robot.check_v(v)
            v_r, a_r = self.robot.check_v(v_r, "v_r"), self.robot.check_v(a_r, "a_r")
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, naming the input
            W = self._regressor(q, z, a_r)
            W = W + 0.25 * (self._regressor(q, v + v_r, z) - self._regressor(q, v - v_r, z))
        if self.friction:
            W = np.hstack([W, np.diag(v_r)])
        if not np.isfinite(W).all():  # NaN or an overflow: name the inputs (cheap: one pass over W)
            for val, name in ((q, "q"), (v, "v"), (v_r, "v_r"), (a_r, "a_r")):
                as_vector(val, self.n, name)
            finite_result(W, "the regressor W(q, v, v_r, a_r)", v=v, v_r=v_r, a_r=a_r)
        return W


class SlotineLi:
    """Slotine–Li adaptive controller ``τ = W θ̂ + K_D s``, ``dθ̂/dt = Γ Wᵀ s``.

    The adaptation law is integrated by the controller with forward Euler at its call times
    (the control period of the simulator): ``θ̂_k = θ̂_{k−1} + (t_k − t_{k−1}) Γ W_{k−1}ᵀ s_{k−1}``.
    `history_t` and `history_theta` log θ̂ at every call (reset by `reset`).

    Parameters
    ----------
    regressor : Regressor
    theta0 : (p,)
        Initial estimate θ̂₀.
    kd : float or (n,)
        K_D [N m s/rad].
    lam : float or (n,)
        Λ [1/s].
    gamma : float or (p,)
        Adaptation gain Γ (diagonal) — larger is faster adaptation.
    """

    #: why acs.linear refuses the law: its estimate is a state of the loop that every call changes
    internal_state = "SlotineLi adapts θ̂ at every call (an internal state of the loop)"

    def __init__(self, regressor: Regressor, theta0: ArrayLike, *, kd: ArrayLike, lam: ArrayLike,
                 gamma: ArrayLike) -> None:
        self.regressor = regressor
        n = self.n = regressor.n
        p = len(regressor.names)
        self.theta0 = as_vector(theta0, p, "theta0")
        self.kd = check_gain(kd, n, "kd")
        self.lam = check_gain(lam, n, "lam")
        self.gamma = check_gain(gamma, p, "gamma")
        self.reset()

    def reset(self) -> None:
        self.theta_hat = self.theta0.copy()
        self._t_prev: float | None = None
        self._update = np.zeros_like(self.theta0)
        self.history_t: list[float] = []
        self.history_theta: list[NDArray[np.float64]] = []

    def __call__(self, t: float, state: State, ref: Reference | PoseReference) -> NDArray[np.float64]:
        if not isinstance(ref, Reference):
            raise InputValueError("SlotineLi is a joint-space law: it needs a joint Reference, got "
                                  f"{type(ref).__name__}")
        if ref.q.shape != (self.n,) or ref.v.shape != (self.n,) or ref.a.shape != (self.n,):
            raise DimensionError(f"Reference.q/v/a: SlotineLi on {self.n} joints needs ({self.n},) vectors, got "
                                 f"{ref.q.shape}, {ref.v.shape}, {ref.a.shape}")
        if self._t_prev is not None:
            self.theta_hat = self.theta_hat + (t - self._t_prev) * self._update
        q, v = state.q, state.v
        e = ref.q - q
        de = ref.v - v
        v_r = ref.v + self.lam * e
        a_r = ref.a + self.lam * de
        s = v_r - v
        W = self.regressor(q, v, v_r, a_r)
        tau = W @ self.theta_hat + self.kd * s
        self._update = self.gamma * (W.T @ s)
        self._t_prev = t
        self.history_t.append(t)
        self.history_theta.append(self.theta_hat.copy())
        return tau

    @property
    def theta_log(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(t (N,), θ̂ (N, p))`` logged at every call."""
        return np.array(self.history_t), np.array(self.history_theta).reshape(len(self.history_t), self.theta0.size)

    def parameter_error(self, theta: ArrayLike) -> NDArray[np.float64]:
        """``‖θ̂ − θ‖ / ‖θ‖`` (N,) at every logged call, for the true parameters ``theta``."""
        theta = as_vector(theta, self.theta0.size, "theta")
        _, TH = self.theta_log
        return np.linalg.norm(TH - theta, axis=1) / np.linalg.norm(theta)


class Excitation:
    """Persistent-excitation analysis of a reference for a regressor (see
    [`excitation`][acs.control.adaptive.excitation])."""

    def __init__(self, R: NDArray[np.float64], eigenvalues: NDArray[np.float64],
                 eigenvectors: NDArray[np.float64], rates: NDArray[np.float64]) -> None:
        self.R = R
        self.eigenvalues = eigenvalues
        self.eigenvectors = eigenvectors
        self.rates = rates

    @property
    def slowest_rate(self) -> float:
        """Slowest predicted exponential rate of ‖θ̃‖ [1/s] (averaging; 0 if not exciting)."""
        return float(self.rates.min())

    @property
    def condition(self) -> float:
        return float(self.eigenvalues.max() / max(self.eigenvalues.min(), 1e-300))

    def adaptation_gain(self, rate: float, *, floor: float = 0.0) -> NDArray[np.float64]:
        """The diagonal Γ (p,) giving each parameter the averaged rate ``rate`` [1/s] on its own.

        ``Γ_i = rate / R_ii``: the diagonal of ``Γ^½ R Γ^½`` (whose eigenvalues are the rates) is then
        ``rate``, and every rate is ``rate`` when R is diagonal. ``R_ii`` below ``floor · max_j R_jj``
        counts as that value, so that a parameter the reference hardly excites adapts at a bounded gain.
        """
        rate = as_positive(rate, "rate")
        floor = as_finite_scalar(floor, "floor")
        if not 0.0 <= floor <= 1.0:
            raise InputValueError(f"floor: a fraction of the largest R_ii in [0, 1], got {floor:g}")
        d = np.diag(self.R)
        return rate / np.maximum(d, floor * d.max())


def excitation(regressor: Regressor, reference: Callable[[float], Reference], *, t0: float, period: float,
               samples: int = 2000, kd: ArrayLike, lam: ArrayLike, gamma: ArrayLike,
               friction: ArrayLike | None = None) -> Excitation:
    """How persistently ``reference`` excites θ, and the predicted convergence rate of θ̂.

    Along perfect tracking (``q = q_d``, ``q̇_r = q̇_d``, ``q̈_r = q̈_d``) the averaged information
    matrix over one period is ``R = (1/T) ∫ Wᵀ (K_D + F)⁻¹ W dt``. When ``s`` is fast compared
    with θ̂ (quasi-static ``s ≈ −(K_D + F)⁻¹ W θ̃``) the parameter error obeys on average
    ``dθ̃/dt = −Γ R θ̃``: the rates are the eigenvalues of ``Γ^{½} R Γ^{½}``. The reference is
    persistently exciting iff ``R`` is positive definite; a tiny smallest eigenvalue means a
    direction of θ that is learnt only very slowly.

    Parameters
    ----------
    t0, period : float
        Averaging window ``[t0, t0 + period]`` [s] (one period of a periodic reference).
    friction : (n,), optional
        The plant's viscous friction F (it adds to K_D in the s dynamics).
    """
    n = regressor.n
    kd = check_gain(kd, n, "kd")
    check_gain(lam, n, "lam")
    p = len(regressor.names)
    gamma = check_gain(gamma, p, "gamma")
    F = np.zeros(n) if friction is None else check_gain(friction, n, "friction")
    if np.any(kd + F <= 0):
        raise InputValueError(f"kd: K_D + F must be positive on every joint (the s dynamics divide by it), "
                              f"got K_D = {kd.tolist()}, F = {F.tolist()}")
    period = as_positive(period, "period")
    t0 = as_finite_scalar(t0, "t0")
    samples = as_int(samples, "samples", minimum=1, maximum=10_000_000)
    ts = t0 + (np.arange(samples) + 0.5) * period / samples
    R = np.zeros((p, p))
    for t in ts:
        r = reference(t)
        W = regressor(np.asarray(r.q, float), np.asarray(r.v, float), np.asarray(r.v, float), np.asarray(r.a, float))
        R += W.T @ (W / (kd + F)[:, None])
    R /= samples
    finite_result(R, "the information matrix R", t0=t0, period=period, kd=kd, gamma=gamma)
    g_half = np.sqrt(gamma)
    S = g_half[:, None] * R * g_half[None, :]
    w_R, V_R = np.linalg.eigh(R)
    rates = np.linalg.eigvalsh(S)
    return Excitation(R, w_R, V_R, np.clip(rates, 0.0, None))
