"""Linearization of a plant and a controller about an equilibrium (or a trajectory point), as
python-control systems.

The plant of [`acs.sim`][acs.sim] is ``q̈ = f(q, q̇, τ)`` (ABA with the motors' armature, viscous and
smoothed Coulomb friction, an external wrench). About a point ``(q*, q̇*, τ*)`` its deviation
``x = (q̃, q̇̃) = (q − q*, q̇ − q̇*)`` obeys:

    ẋ = A_p x + B_p τ̃,   A_p = [[0, I], [∂f/∂q, ∂f/∂q̇]],   B_p = [[0], [∂f/∂τ]] = [[0], [B(q*)⁻¹]]

with ∂f/∂q, ∂f/∂q̇ and B⁻¹ from Pinocchio's analytical derivatives (``computeABADerivatives``; the
friction's derivative added by hand; a plant with an external wrench or an environment is
differentiated by central differences of [`acs.sim.Plant.acceleration`][acs.sim.Plant.acceleration], the contact's
state entering through ``(q, q̇)``). A controller ``τ = κ(t, q, q̇, r)`` is linearized the same way,
``τ̃ = K_q q̃ + K_v q̇̃ + K_r r̃`` with ``r`` the reference position (``q_d`` of a joint
[`Reference`][acs.control.base.Reference], the task rows of ``x_d`` of a
[`PoseReference`][acs.control.base.PoseReference]): analytically for the joint-space laws (PD, PD + g,
independent joint control, inverse dynamics, from ``computeRNEADerivatives`` and
``computeGeneralizedGravityDerivatives``) and for the task-space laws at rest at their set point;
by central differences of the controller callable otherwise ([`controller_jacobians`][acs.linear.controller_jacobians]).

The closed loops:

* continuous: ``ẋ = (A_p + B_p K_x) x + B_p K_r r̃ + B_p w`` (``w`` a torque disturbance);
* discrete, as [`acs.sim.simulate`][acs.sim.simulate] runs it — the controller samples ``x_k`` every ``dt`` and
  its torque is held (zero-order hold): the plant is discretized with ``c2d(·, dt, "zoh")``,
  ``x_{k+1} = Φ x_k + Γ τ_k``, and the loop is closed in discrete time,
  ``x_{k+1} = (Φ + Γ K_x) x_k + Γ K_r r̃_k + Γ w_k``.

Every system is a `control.StateSpace` with named states (``dq1…``, ``dv1…``), inputs
(``tau1…`` / ``r1…``, ``w1…``) and outputs (``q1…``, and the task rows ``x, y, z, phi, …`` for a
task-space law). [`modes`][acs.linear.modes] gives ωn, ζ and the 2 % settling time of each pole;
[`is_stable`][acs.linear.is_stable] and [`stability_boundary`][acs.linear.stability_boundary] are what a parameter
sweep calls.

A set of loops for print: a [`Case`][acs.linear.Case] per loop ([`Case.linearize`][acs.linear.Case.linearize]) in an
[`Analysis`][acs.linear.Analysis],
whose [`text`][acs.linear.Analysis.text] gives each loop's [`pole_table`][acs.linear.pole_table] (poles, ωn, ζ,
settling, verdicts),
[`metrics`][acs.linear.Analysis.metrics] the same numbers as a dict and [`fit_checks`][acs.linear.Analysis.fit_checks]
the prediction
against the simulation ([`fit_check`][acs.linear.fit_check], printed by [`check_text`][acs.linear.check_text]);
[`boundary_check`][acs.linear.boundary_check] sets
the predicted stability boundary of a gain ([`predicted_boundary`][acs.linear.predicted_boundary]) against the
simulated one.
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .control.base import PoseReference, Reference, State, law_jacobians
from .errors import AcsError, InputValueError
from .tables import Column, Table

__all__ = [
    "LinearizationError", "Linearization", "Mode", "plant_jacobians", "plant_jacobians_fd", "holding_torque",
    "open_loop", "controller_jacobians", "controller_jacobians_fd", "linearize", "modes", "settling_time",
    "is_stable", "stability_boundary", "joint_loops", "JointLoop", "SETTLING_BAND",
    "Case", "Analysis", "pole_table", "tf_text", "predicted_boundary", "boundary_check", "check_text",
]

#: the settling band of [`settling_time`][acs.linear.settling_time] and [`modes`][acs.linear.modes] (2 %)
SETTLING_BAND = 0.02
#: relative step of the central differences (scaled by max(1, |x|))
FD_STEP = 1e-6


class LinearizationError(AcsError, ValueError):
    """A system that cannot be linearized as asked (internal controller state, nq ≠ nv, …)."""


def _control():
    import control  # imported lazily: only the linear analysis needs python-control

    return control


def _sym(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pinocchio fills the upper triangle of B(q): the full symmetric matrix."""
    return np.triu(M) + np.triu(M, 1).T


def _check_point(plant: Any, q: ArrayLike, v: ArrayLike | None) -> tuple[NDArray, NDArray]:
    if plant.model.nq != plant.model.nv:
        raise LinearizationError(f"{plant.robot.name}: nq = {plant.model.nq} ≠ nv = {plant.model.nv} (a continuous or "
                                 "free-flyer joint); acs.linear handles arms with one coordinate per joint")
    q = plant.robot.check_q(q, "q")
    v = np.zeros(plant.nv) if v is None else plant.robot.check_v(v, "v")
    return np.array(q, dtype=float), np.array(v, dtype=float)


# ----------------------------------------------------------------------------------- plant


def holding_torque(plant: Any, q: ArrayLike, v: ArrayLike | None = None, *, t: float = 0.0) -> NDArray[np.float64]:
    """The torque τ* with ``f(q, q̇, τ*) = 0`` (gravity, friction, the wrench held) [N m].

    ``f`` is affine in τ, ``f(τ) = f(0) + B⁻¹ τ``, so ``τ* = −B(q) f(q, q̇, 0)``.
    """
    q, v = _check_point(plant, q, v)
    a0 = plant.acceleration(t, q, v, np.zeros(plant.nv))
    M = _sym(pin.crba(plant.model, plant.data, q))
    return -M @ a0


def plant_jacobians(plant: Any, q: ArrayLike, v: ArrayLike | None = None, tau: ArrayLike | None = None, *,
                    t: float = 0.0) -> tuple[NDArray, NDArray, NDArray]:
    """``(∂f/∂q, ∂f/∂q̇, ∂f/∂τ)`` (each n×n) of the plant's ``q̈ = f(q, q̇, τ)``.

    Analytical (``pin.computeABADerivatives`` on the plant's model, armature included; the
    friction's ``∂τ_f/∂q̇ = diag(b + c/ε sech²(q̇/ε))`` added) unless the plant has an external
    wrench or an environment: then central differences of ``plant.acceleration``
    ([`plant_jacobians_fd`][acs.linear.plant_jacobians_fd]).

    Parameters
    ----------
    plant : acs.sim.Plant
    q, v : (n,)
        Configuration [rad, m] and velocity [rad/s, m/s] (default zero).
    tau : (n,), optional
        Applied torque [N m] (default the holding torque at (q, v)).
    """
    q, v = _check_point(plant, q, v)
    tau = holding_torque(plant, q, v, t=t) if tau is None else np.asarray(tau, dtype=float)
    if plant.has_wrench:
        return plant_jacobians_fd(plant, q, v, tau, t=t)
    tau_eff = tau - plant.friction(v) if (plant.has_friction or plant.has_coulomb) else tau
    dq, dv, Minv = pin.computeABADerivatives(plant.model, plant.data, q, v, tau_eff)
    dq, dv, Minv = np.array(dq), np.array(dv), _sym(np.array(Minv))
    dfric = plant.friction_derivative(v)  # the plant's one friction model, differentiated
    if np.any(dfric):
        dv = dv - Minv * dfric[None, :]
    return dq, dv, Minv


def plant_jacobians_fd(plant: Any, q: ArrayLike, v: ArrayLike | None = None, tau: ArrayLike | None = None, *,
                       t: float = 0.0, h: float = FD_STEP) -> tuple[NDArray, NDArray, NDArray]:
    """The same Jacobians as [`plant_jacobians`][acs.linear.plant_jacobians] by central differences of
    ``plant.acceleration``."""
    q, v = _check_point(plant, q, v)
    tau = holding_torque(plant, q, v, t=t) if tau is None else np.asarray(tau, dtype=float)
    n = plant.nv
    f = lambda qq, vv, tt: np.array(plant.acceleration(t, qq, vv, tt))  # noqa: E731
    out = []
    for which in range(3):
        J = np.empty((n, n))
        for j in range(n):
            base = (q, v, tau)[which]
            step = h * max(1.0, abs(base[j])) if which < 2 else h * max(1.0, float(np.max(np.abs(tau))))
            d = np.zeros(n)
            d[j] = step
            args_p = [q, v, tau]
            args_m = [q, v, tau]
            args_p[which] = base + d
            args_m[which] = base - d
            J[:, j] = (f(*args_p) - f(*args_m)) / (2 * step)
        out.append(J)
    return out[0], out[1], out[2]


def _names(prefix: str, k: int) -> list[str]:
    return [f"{prefix}{i + 1}" for i in range(k)]


def open_loop(plant: Any, q: ArrayLike, v: ArrayLike | None = None, tau: ArrayLike | None = None, *,
              t: float = 0.0, dt: float | None = None):
    """The plant linearized at ``(q, q̇, τ)`` (τ default: the holding torque), as a ``StateSpace``.

    States ``dq1…dqn, dv1…dvn`` (deviations [rad, m, rad/s, m/s]), inputs ``tau1…`` (torque
    deviation [N m]), outputs ``q1…`` (position deviation). With ``dt`` the ZOH discretization
    at that period [s] (what a sampled controller of period dt sees).
    """
    ct = _control()
    dq, dv, Minv = plant_jacobians(plant, q, v, tau, t=t)
    n = plant.nv
    A = np.block([[np.zeros((n, n)), np.eye(n)], [dq, dv]])
    B = np.vstack([np.zeros((n, n)), Minv])
    C = np.hstack([np.eye(n), np.zeros((n, n))])
    sys = ct.ss(A, B, C, np.zeros((n, n)), states=_names("dq", n) + _names("dv", n), inputs=_names("tau", n),
                outputs=_names("q", n), name=_sys_name(f"{plant.robot.name} plant"))
    if dt is not None:
        sys = ct.c2d(sys, _check_dt(dt), "zoh")
    return sys


def _check_dt(dt: Any) -> float:
    if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
        raise InputValueError(f"dt: must be a positive number [s], got {' '.join(repr(dt).split())[:60]}")
    return float(dt)


# ------------------------------------------------------------------------------ controllers


def _ref_position(ref: Reference | PoseReference, controller: Any) -> tuple[NDArray, Callable[[NDArray], Any]]:
    """The reference's position part ``r`` and a function rebuilding the reference with another r."""
    if isinstance(ref, Reference):
        r = np.asarray(ref.q, dtype=float)
        return r, lambda rr: Reference(rr, ref.v, ref.a)
    if isinstance(ref, PoseReference):
        x = np.asarray(ref.x, dtype=float).reshape(-1)
        rows = list(getattr(controller, "rows", range(x.size)))
        if x.size == 6 and len(rows) < 6:
            def rebuild(rr: NDArray) -> PoseReference:
                xx = x.copy()
                xx[rows] = rr
                return PoseReference(xx, ref.xd, ref.xdd, ref.force)
            return x[rows], rebuild
        return x, lambda rr: PoseReference(rr, ref.xd, ref.xdd, ref.force)
    raise InputValueError(f"reference: expected a Reference or a PoseReference, got {type(ref).__name__}")


def _stateful(controller: Any) -> str | None:
    """The law's own reason it cannot be linearized with a frozen state (its ``internal_state``), or None."""
    why = getattr(controller, "internal_state", None)
    return str(why) if why else None


def controller_jacobians_fd(controller: Any, q: ArrayLike, v: ArrayLike, ref: Reference | PoseReference, *,
                            t: float = 0.0, wrench: ArrayLike | Callable[[NDArray, NDArray], NDArray] | None = None,
                            h: float = FD_STEP) -> tuple[NDArray, NDArray, NDArray]:
    """``(∂τ/∂q, ∂τ/∂q̇, ∂τ/∂r)`` of ``controller(t, State(q, q̇, wrench), ref)`` by central differences.

    ``r`` is the reference position (see the module). ``wrench`` is the measured wrench: a
    constant (6,), or a function ``(q, q̇) -> (6,)`` (the plant's environment) so that a law that
    feeds the measured wrench back (impedance, force control) is differentiated through it. The
    controller is ``reset()`` before every call (a ZYZ branch or a filter starts afresh); a law
    with an internal state that its calls change (adaptive control) is refused with
    [`LinearizationError`][acs.linear.LinearizationError].
    """
    why = _stateful(controller)
    if why:
        raise LinearizationError(f"{type(controller).__name__} cannot be linearized by its callable: {why}")
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    if callable(wrench):
        wfun = wrench
    else:
        w0 = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)
        wfun = lambda _q, _v: w0  # noqa: E731
    r0, rebuild = _ref_position(ref, controller)

    def tau(qq: NDArray, vv: NDArray, rr: NDArray) -> NDArray:
        controller.reset()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return np.array(controller(t, State(qq, vv, np.asarray(wfun(qq, vv), dtype=float)), rebuild(rr)),
                            dtype=float)

    out = []
    for which, base in enumerate((q, v, r0)):
        cols = []
        for j in range(base.size):
            step = h * max(1.0, abs(base[j]))
            d = np.zeros(base.size)
            d[j] = step
            args_p, args_m = [q, v, r0], [q, v, r0]
            args_p[which] = base + d
            args_m[which] = base - d
            cols.append((tau(*args_p) - tau(*args_m)) / (2 * step))
        out.append(np.column_stack(cols))
    controller.reset()
    return out[0], out[1], out[2]


def controller_jacobians(controller: Any, q: ArrayLike, v: ArrayLike, ref: Reference | PoseReference, *,
                         t: float = 0.0, method: str = "auto") -> tuple[NDArray, NDArray, NDArray, str]:
    """``(K_q, K_v, K_r, how)``: ``∂τ/∂q``, ``∂τ/∂q̇``, ``∂τ/∂r`` of a control law at a point.

    Parameters
    ----------
    method : {"auto", "analytic", "fd"}
        ``auto``: the law's analytic derivative where acs has one (joint-space laws; task-space
        laws at rest at their set point), central differences of the callable otherwise;
        ``analytic`` raises [`LinearizationError`][acs.linear.LinearizationError] where there is none.

    Returns
    -------
    K_q, K_v : (n, n) [N m/rad, N m s/rad]
    K_r : (n, m) [N m per unit of the reference position]
    how : "analytic" or "central differences"
    """
    if method not in ("auto", "analytic", "fd"):
        raise InputValueError(f"method: expected 'auto', 'analytic' or 'fd', got {method!r}")
    why = _stateful(controller)
    if why:
        raise LinearizationError(f"{type(controller).__name__} cannot be linearized with a frozen state: {why}")
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    res = None
    if method != "fd":
        res = law_jacobians(controller, q, v, ref)  # the law's own derivative, where it writes one
        if res is None and method == "analytic":
            raise LinearizationError(f"{type(controller).__name__}: no analytic derivative at this point (acs has "
                                     "them for the joint-space laws and for the task-space laws at rest at their set "
                                     "point); use method='fd'")
    if res is not None:
        return res[0], res[1], res[2], "analytic"
    Kq, Kv, Kr = controller_jacobians_fd(controller, q, v, ref, t=t)
    return Kq, Kv, Kr, "central differences"


# ------------------------------------------------------------------------------ closed loop


@dataclass
class Linearization:
    """Plant + controller linearized at one point, with its python-control systems.

    Attributes
    ----------
    q, v, tau : the point (configuration, velocity, the torque the controller gives there)
    residual : q̈ at the point [rad/s²] (zero at an equilibrium; nonzero along a trajectory)
    A_q, A_v, B_tau : the plant's ∂f/∂q, ∂f/∂q̇, ∂f/∂τ
    K_q, K_v, K_r : the controller's ∂τ/∂q, ∂τ/∂q̇, ∂τ/∂r
    plant : StateSpace, the open loop (inputs tau, outputs q)
    closed : StateSpace, the continuous closed loop (inputs r… then w…, outputs q… [and the task rows])
    discrete : StateSpace or None, the sampled loop at ``dt`` (ZOH plant, controller sampled)
    plant_method, controller_method : how each was differentiated
    """

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    tau: NDArray[np.float64]
    residual: NDArray[np.float64]
    A_q: NDArray[np.float64]
    A_v: NDArray[np.float64]
    B_tau: NDArray[np.float64]
    K_q: NDArray[np.float64]
    K_v: NDArray[np.float64]
    K_r: NDArray[np.float64]
    plant: Any
    closed: Any
    discrete: Any
    dt: float | None
    plant_method: str
    controller_method: str
    label: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.q.size

    @property
    def A(self) -> NDArray[np.float64]:
        """The continuous closed loop's state matrix (2n × 2n)."""
        return np.asarray(self.closed.A)

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Continuous closed-loop poles [1/s], sorted by real part then imaginary part."""
        return _sorted(np.linalg.eigvals(self.A))

    @property
    def discrete_poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of the sampled loop (empty without dt)."""
        if self.discrete is None:
            return np.zeros(0, dtype=complex)
        return _sorted(np.linalg.eigvals(np.asarray(self.discrete.A)))

    @property
    def spectral_radius(self) -> float:
        """max |λ| of the sampled loop (< 1: stable), nan without dt."""
        p = self.discrete_poles
        return float(np.max(np.abs(p))) if p.size else float("nan")


def _sys_name(label: str) -> str:
    """A python-control system name ('.' is reserved there)."""
    return label.replace(".", "_")


def _sorted(p: NDArray) -> NDArray[np.complex128]:
    p = np.asarray(p, dtype=complex)
    return p[np.lexsort((np.round(p.imag, 9), np.round(p.real, 9)))]


def linearize(plant: Any, controller: Any, *, q: ArrayLike, v: ArrayLike | None = None,
              reference: Any, t: float = 0.0, dt: float | None = None, method: str = "auto",
              label: str = "") -> Linearization:
    """Linearize the closed loop ``plant`` + ``controller`` at ``(t, q, q̇)`` with ``reference(t)``.

    At an equilibrium (the loop at rest: ``residual`` ≈ 0) the result is the small-signal model of
    the loop; at a point of a trajectory it is the frozen-time model of the deviation from it.

    Parameters
    ----------
    plant : acs.sim.Plant
    controller : a control law (`acs.control`)
    q, v : (n,)
        The point [rad, m; rad/s, m/s] (``v`` default zero).
    reference : Reference, PoseReference or callable t -> reference
    t : float
        Time [s] at which the reference is read.
    dt : float, optional
        Control period [s]: also build the discrete loop (ZOH plant, sampled controller).
    method : {"auto", "analytic", "fd"}
        The controller's derivative ([`controller_jacobians`][acs.linear.controller_jacobians]).

    Returns
    -------
    Linearization

    Examples
    --------
    PD with gravity compensation at the measured q, linearized at its set point: the continuous
    closed loop is ``B ë + Kd ė + Kp e = 0``, so its poles are the eigenvalues of
    ``[[0, I], [−B⁻¹Kp, −B⁻¹Kd]]``.

    >>> import numpy as np, acs
    >>> from acs.control import PDGravity, Reference
    >>> from acs.dynamics import mass_matrix
    >>> from acs.linear import linearize
    >>> from acs.sim import Plant
    >>> robot = acs.load("rrr")
    >>> q_d = np.array([0.0, 0.5, -0.5])
    >>> lin = linearize(Plant(robot), PDGravity(robot, 400.0, 200.0), q=q_d,
    ...                 reference=Reference(q_d, np.zeros(3), np.zeros(3)))
    >>> bool(np.allclose(lin.residual, 0.0, atol=1e-9))
    True
    >>> Binv = np.linalg.inv(mass_matrix(robot, q_d))
    >>> A = np.block([[np.zeros((3, 3)), np.eye(3)], [-400.0 * Binv, -200.0 * Binv]])
    >>> bool(np.allclose(np.sort_complex(lin.poles), np.sort_complex(np.linalg.eigvals(A))))
    True
    """
    ct = _control()
    q, v = _check_point(plant, q, v)
    ref = reference(t) if callable(reference) and not isinstance(reference, (Reference, PoseReference)) else reference
    n = plant.nv
    wrench = plant.wrench(t, q, v) if plant.has_wrench else np.zeros(6)
    controller.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        tau = np.array(controller(t, State(q, v, wrench), ref), dtype=float)
    controller.reset()
    residual = np.array(plant.acceleration(t, q, v, tau))
    Aq, Av, Bt = plant_jacobians(plant, q, v, tau, t=t)
    plant_method = "central differences" if plant.has_wrench else "analytic"
    if plant.has_wrench:  # the measured wrench depends on (q, q̇) through the environment: differentiate through it
        if method == "analytic":
            raise LinearizationError("the plant has an environment or an external wrench: the controller's "
                                     "derivative goes through the measured wrench, by central differences "
                                     "(method='fd')")
        Kq, Kv, Kr = controller_jacobians_fd(controller, q, v, ref, t=t, wrench=lambda qq, vv: plant.wrench(t, qq, vv))
        how = "central differences (through the measured wrench)"
    else:
        Kq, Kv, Kr, how = controller_jacobians(controller, q, v, ref, t=t, method=method)
    m = Kr.shape[1]
    Z, I = np.zeros((n, n)), np.eye(n)
    Ap = np.block([[Z, I], [Aq, Av]])
    Bp = np.vstack([Z, Bt])
    Kx = np.hstack([Kq, Kv])
    states = _names("dq", n) + _names("dv", n)
    Cq = np.hstack([I, Z])
    task = isinstance(ref, PoseReference)
    out_names = _names("q", n)
    C = Cq
    if task:
        from .control import task as tc

        tk = tc.TaskKinematics(controller.robot, controller.rows, controller.frame, owner="acs.linear")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            JA = tk(q, np.zeros(n)).J_A
        C = np.vstack([Cq, np.hstack([JA, np.zeros((m, n))])])
        out_names = out_names + [tc.ROW_NAMES[r] for r in controller.rows]
    in_names = _names("r", m) + _names("w", n)
    D = np.zeros((C.shape[0], m + n))
    name = _sys_name(label or f"{type(controller).__name__} on {plant.robot.name}")
    plant_sys = ct.ss(Ap, Bp, Cq, np.zeros((n, n)), states=states, inputs=_names("tau", n), outputs=_names("q", n),
                      name=_sys_name(f"{plant.robot.name} plant"))
    closed = ct.ss(Ap + Bp @ Kx, np.hstack([Bp @ Kr, Bp]), C, D, states=states, inputs=in_names, outputs=out_names,
                   name=name)
    discrete = None
    if dt is not None:
        dt = _check_dt(dt)
        pd = ct.c2d(ct.ss(Ap, Bp, Cq, np.zeros((n, n))), dt, "zoh")
        Phi, Gam = np.asarray(pd.A), np.asarray(pd.B)
        discrete = ct.ss(Phi + Gam @ Kx, np.hstack([Gam @ Kr, Gam]), C, D, dt, states=states, inputs=in_names,
                         outputs=out_names, name=_sys_name(f"{name} sampled at dt {dt:g} s"))
    return Linearization(q, v, tau, residual, Aq, Av, Bt, Kq, Kv, Kr, plant_sys, closed, discrete, dt,
                         plant_method, how, label=name)


# ------------------------------------------------------------------------------ analysis


@dataclass(frozen=True)
class Mode:
    """One closed-loop pole: ``pole`` [1/s], ``wn`` = |pole| [rad/s], ``zeta`` = −Re/|pole|,
    ``settling`` = ln(1/0.02)/(−Re) [s] (inf when not decaying)."""

    pole: complex
    wn: float
    zeta: float
    settling: float


def modes(poles: ArrayLike) -> list[Mode]:
    """ωn, ζ and the 2 % settling time ``−ln 0.02 / σ`` of each pole (σ = −Re p)."""
    out = []
    for p in np.asarray(poles, dtype=complex):
        wn = float(abs(p))
        zeta = float(-p.real / wn) if wn > 0 else (1.0 if p.real == 0 else math.copysign(1.0, -p.real))
        sigma = -p.real
        ts = math.log(1 / SETTLING_BAND) / sigma if sigma > 1e-12 else math.inf
        out.append(Mode(complex(p), wn, zeta, ts))
    return out


def settling_time(lin: Linearization, *, band: float = SETTLING_BAND, t_max: float = 60.0,
                  outputs: str = "auto") -> float:
    """Predicted 2 % settling time [s] of the sampled loop (the continuous one without dt).

    For each unit initial displacement (of one joint, or — for a task-space law — of one task
    row, ``q̃(0) = J_A⁺ e_k``) with zero velocity, the last time at which any of the measured
    outputs (the joints, or the task rows) exceeds ``band``; the worst over the displacements.
    ``inf`` when the loop is not asymptotically stable or has not settled by ``t_max``.
    """
    for arg, value in (("band", band), ("t_max", t_max)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(value) and value > 0):
            raise InputValueError(f"{arg}: must be a finite number > 0, got {' '.join(repr(value).split())[:60]}")
    n = lin.n
    task = lin.closed.noutputs > n
    sys = lin.discrete if lin.discrete is not None else lin.closed
    A = np.asarray(sys.A)
    C = np.asarray(sys.C)[n:] if (task and outputs == "auto") else np.asarray(sys.C)[:n]
    if lin.discrete is not None and lin.dt is not None:
        if lin.spectral_radius > 1 + 1e-9:
            return math.inf
        dt = float(lin.dt)
        steps = int(min(t_max / dt, 2_000_000))
        Phi = A
    else:
        if np.max(lin.poles.real) > 1e-9:
            return math.inf
        dt = min(t_max / 20000, 0.05 / max(1.0, float(np.max(np.abs(lin.poles)))))
        from scipy.linalg import expm

        Phi = expm(A * dt)
        steps = int(t_max / dt)
    if task and outputs == "auto":
        Jq = C[:, :n]
        X0q = np.linalg.pinv(Jq)
    else:
        X0q = np.eye(n)
    X = np.vstack([X0q, np.zeros((n, X0q.shape[1]))])
    last = 0
    # iterate in blocks: the envelope of a decaying linear response
    k = 0
    while k < steps:
        Y = np.abs(C @ X)
        if np.max(Y) > band:
            last = k
        X = Phi @ X
        k += 1
        if k - last > 10 and np.max(np.abs(X)) < 1e-3 * band:
            break
    if last >= steps - 1:
        return math.inf
    return (last + 1) * dt


def is_stable(lin: Linearization, *, discrete: bool = True, margin: float = 0.0) -> bool:
    """Asymptotic stability of the linear model: max |λ| < 1 − margin (sampled loop, when there is
    one and ``discrete``) or max Re λ < −margin (continuous). A pole at 0 (1) to rounding —
    ``|λ| ≤ 1e-9`` of the largest, or ``| |λ| − 1 | ≤ 1e-12`` — counts as not decaying."""
    if discrete and lin.discrete is not None:
        return lin.spectral_radius < 1.0 - max(margin, 1e-12)
    p = lin.poles
    return float(np.max(p.real)) < -max(margin, 1e-9 * max(1.0, float(np.max(np.abs(p)))))


def stability_boundary(build: Callable[[float], Linearization], lo: float, hi: float, *, tol: float = 1e-4,
                       discrete: bool = True) -> float:
    """The parameter value in ``[lo, hi]`` where the linear model changes stability, by bisection.

    ``build(p)`` returns the [`Linearization`][acs.linear.Linearization] at parameter ``p`` (e.g. ωn [rad/s], a gain, a
    scale); ``is_stable`` must differ at ``lo`` and ``hi``. Returns the boundary to a relative ``tol``.
    This is the function a sweep calls to draw the predicted boundary over a simulated map.
    """
    for arg, value in (("lo", lo), ("hi", hi), ("tol", tol)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not math.isfinite(value):
            raise InputValueError(f"{arg}: must be a finite number, got {' '.join(repr(value).split())[:60]}")
    if not 1e-15 <= tol < 1:  # below 1e-15 bisection in float64 never gets there
        raise InputValueError(f"tol: the relative tolerance must lie in [1e-15, 1), got {tol!r}")
    s_lo, s_hi = is_stable(build(lo), discrete=discrete), is_stable(build(hi), discrete=discrete)
    if s_lo == s_hi:
        raise InputValueError(f"stability_boundary: the model is {'stable' if s_lo else 'unstable'} at both ends "
                              f"{lo:g} and {hi:g}; widen the interval")
    a, b = float(lo), float(hi)
    while abs(b - a) > tol * max(abs(a), abs(b), 1e-12):
        mid = 0.5 * (a + b)
        if is_stable(build(mid), discrete=discrete) == s_lo:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


# ------------------------------------------------------------------------------ independent joint loops


@dataclass
class JointLoop:
    """Joint i of an independent-joint design: motor + link with the other joints locked.

    ``plant`` P_i(s) = 1 / (J_eff s² + B_eff s) from τ_i to q_i (J_eff = B(q)_ii of the plant's
    model, armature r² J_m included; B_eff the plant's viscous r² b_m + link damping; gravity and
    coupling are the disturbance d_i); ``controller`` C_i(s) = K (Kp + Kv s) (velocity measured);
    ``loop`` L = C P (return ratio at the plant input), ``closed`` L / (1 + L) from q_d to q.
    With dt: ``loop_d``, the sampled loop K [Kp Kv] (zI − Φ)⁻¹ Γ of the ZOH plant.
    """

    joint: int
    J_eff: float
    B_eff: float
    K: float
    kp: float
    kv: float
    plant: Any
    controller: Any
    loop: Any
    closed: Any
    loop_d: Any = None
    margins: dict[str, float] = field(default_factory=dict)
    margins_d: dict[str, float] = field(default_factory=dict)


def _gain_margin(closed_matrix: Callable[[float], NDArray], discrete: bool, k_max: float = 1e6) -> float:
    """The gain margin [dB]: the smallest loop-gain factor k > 1 that destabilizes the loop (bisection on
    its eigenvalues; inf when it is stable up to ``k_max``)."""
    def stable(k: float) -> bool:
        ev = np.linalg.eigvals(closed_matrix(k))
        return bool(np.max(np.abs(ev)) < 1.0) if discrete else bool(np.max(ev.real) < 0.0)

    if stable(k_max):
        return math.inf
    a, b = 1.0, k_max
    while b / a > 1 + 1e-9:
        mid = math.sqrt(a * b)
        a, b = (mid, b) if stable(mid) else (a, mid)
    return 20 * math.log10(a)


def _margins(L: Any, closed_matrix: Callable[[float], NDArray], discrete: bool) -> dict[str, float]:
    """Gain margin (exact, by `_gain_margin`), phase margin and crossover of python-control."""
    ct = _control()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, pm, sm, _, wgc, _ = ct.stability_margins(L)
    return {"gain_margin_db": _gain_margin(closed_matrix, discrete), "phase_margin_deg": float(pm),
            "gain_crossover": float(wgc), "stability_margin": float(sm)}


def _gain_closed_matrix(A: NDArray, b: NDArray, k: NDArray, g: float) -> NDArray:
    """``A − g b k``: the closed-loop matrix of the loop with its gain scaled by ``g``."""
    return A - g * b @ k


def joint_loops(plant: Any, controller: Any, q: ArrayLike, *, dt: float | None = None) -> list[JointLoop]:
    """The per-joint transfer functions of an [`IndependentJoint`][acs.control.joint.IndependentJoint] design
    at configuration ``q`` (its gains at q), on the plant's motor + link model.

    The plant's side — J_eff,i = B(q)_ii of the plant's Pinocchio model (the motors' r² J_m as
    armature) and B_eff,i its viscous damping — is computed independently of the controller's own
    J_eff (from ``robot.motors``), so the designed double pole at −ωn is a check of the design.
    """
    ct = _control()
    if not all(hasattr(controller, a) for a in ("gains", "fixed_gains", "motor_constant")):
        raise InputValueError(f"joint_loops: needs an independent-joint law (gains, fixed_gains, motor_constant), "
                              f"got {type(controller).__name__}")
    q, _ = _check_point(plant, q, None)
    M = _sym(pin.crba(plant.model, plant.data, q))
    b = np.array(plant.viscous, dtype=float) if plant.has_friction else np.zeros(plant.nv)
    fixed = controller.fixed_gains
    kp, kv = fixed if fixed is not None else controller.gains(q)
    out = []
    for i in range(plant.nv):
        J, B, K = float(M[i, i]), float(b[i]), float(controller.motor_constant[i])
        P = ct.tf([1.0], [J, B, 0.0], inputs=f"tau{i + 1}", outputs=f"q{i + 1}", name=f"P{i + 1}")
        C = ct.tf([K * kv[i], K * kp[i]], [1.0], name=f"C{i + 1}")
        L = ct.series(P, C)
        T = ct.feedback(L, 1)
        loop = JointLoop(i + 1, J, B, K, float(kp[i]), float(kv[i]), P, C, L, T)
        A2 = np.array([[0.0, 1.0], [0.0, -B / J]])
        b2 = np.array([[0.0], [1.0 / J]])
        k2 = K * np.array([[kp[i], kv[i]]])
        loop.margins = _margins(L, functools.partial(_gain_closed_matrix, A2, b2, k2), False)
        if dt is not None:
            dt_ = _check_dt(dt)
            Pss = ct.c2d(ct.ss([[0.0, 1.0], [0.0, -B / J]], [[0.0], [1.0 / J]], np.eye(2), np.zeros((2, 1))),
                         dt_, "zoh")
            Ld = ct.ss(Pss.A, Pss.B, K * np.array([[kp[i], kv[i]]]), [[0.0]], dt_, name=f"L{i + 1}(z)")
            loop.loop_d = Ld
            Phi, Gam = np.asarray(Pss.A), np.asarray(Pss.B)
            loop.margins_d = _margins(Ld, functools.partial(_gain_closed_matrix, Phi, Gam, k2), True)
        out.append(loop)
    return out


# ------------------------------------------------------------------------------ against the simulation


def fit_sampled_model(plant: Any, controller: Any, *, q: ArrayLike, v: ArrayLike | None = None, reference: Any,
                      dt: float, delta: float = 1e-5, steps: int = 200, substeps: int = 1) -> NDArray[np.float64]:
    """The sampled loop's state map F (2n × 2n) fitted by least squares to simulated responses.

    For each state coordinate j, [`acs.sim.simulate`][acs.sim.simulate] runs the nonlinear loop from the point
    displaced by ``+δ e_j`` and by ``−δ e_j`` for ``steps`` control periods; the symmetric
    difference ``D_j(k) = (x₊(k) − x₋(k)) / 2δ`` removes the quadratic part of the response, and
    ``F = argmin Σ_k ‖D(k+1) − F D(k)‖²`` over all j and k. Its eigenvalues are the poles the
    simulation shows, to compare with [`Linearization.discrete_poles`][acs.linear.Linearization.discrete_poles].
    """
    from .sim import simulate

    q0, v0 = _check_point(plant, q, v)
    n = plant.nv
    dt = _check_dt(dt)
    x0 = np.concatenate([q0, v0])
    X0, X1 = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        for j in range(2 * n):
            runs = []
            for sgn in (1.0, -1.0):
                x = x0.copy()
                x[j] += sgn * delta
                res = simulate(plant, controller, q0=x[:n], v0=x[n:], reference=reference, t_final=steps * dt, dt=dt,
                               substeps=substeps, log_pose=False)
                if res.status != "ok":
                    raise LinearizationError(f"fit_sampled_model: the perturbed run diverged ({res.message})")
                runs.append(np.hstack([res.q, res.v]))
            D = (runs[0] - runs[1]) / (2 * delta)
            X0.append(D[:-1])
            X1.append(D[1:])
    X0m, X1m = np.vstack(X0), np.vstack(X1)
    F = np.linalg.lstsq(X0m, X1m, rcond=None)[0].T
    return F


def match_poles(a: ArrayLike, b: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``a`` and ``b`` reordered so that ``a[i]`` and ``b[i]`` are nearest (an optimal assignment)."""
    from scipy.optimize import linear_sum_assignment

    try:
        a = np.asarray(a, dtype=complex)
        b = np.asarray(b, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise InputValueError(f"match_poles: a and b must be arrays of numbers ({exc})") from None
    for arg, value in (("a", a), ("b", b)):
        if value.ndim != 1 or not np.all(np.isfinite(value)):
            raise InputValueError(f"{arg}: expected a 1-D array of finite poles, got shape {value.shape} with "
                                  f"{int(np.sum(~np.isfinite(value)))} non-finite")
    if a.shape != b.shape:
        raise InputValueError(f"match_poles: {a.size} against {b.size} poles")
    i, j = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    return a[i], b[j]


def discrete_to_continuous(z: ArrayLike, dt: float) -> NDArray[np.complex128]:
    """``s = ln(z) / dt`` [1/s] (the principal branch)."""
    try:
        z = np.asarray(z, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise InputValueError(f"z: expected an array of numbers ({exc})") from None
    if not np.all(np.isfinite(z)) or np.any(z == 0):
        raise InputValueError(f"z: every pole must be finite and nonzero (ln 0 is −∞); {int(np.sum(z == 0))} zero, "
                              f"{int(np.sum(~np.isfinite(z)))} non-finite of {z.size}")
    return np.log(z) / _check_dt(dt)


# ------------------------------------------------------------------------------ verdicts, spreads, checks


def zero_poles(lin: Linearization) -> int:
    """How many continuous poles are zero to rounding (|λ| ≤ 1e-9 of the largest): neutral
    directions, e.g. the null space of a position task on a redundant arm."""
    p = lin.poles
    return int(np.sum(np.abs(p) < 1e-9 * max(1.0, float(np.max(np.abs(p))))))


def stability_verdict(lin: Linearization, *, discrete: bool = True) -> str:
    """``"stable"``, ``"marginal: k poles at 0"`` (every other pole in the left half plane) or
    ``"NOT stable"``: [`is_stable`][acs.linear.is_stable] of the sampled (``discrete``) or continuous model, with
    the zero poles of [`zero_poles`][acs.linear.zero_poles] named."""
    if is_stable(lin, discrete=discrete):
        return "stable"
    k = zero_poles(lin)
    rest = np.delete(lin.poles, np.argsort(np.abs(lin.poles))[:k])
    if k and (rest.size == 0 or np.max(rest.real) < 0):
        return f"marginal: {k} poles at 0"
    return "NOT stable"


def pole_spread(robot: Any, plant: Any, *, wn: float, q_design: ArrayLike, samples: int, dt: float,
                seed: int = 2) -> dict[str, Any]:
    """Closed-loop poles of independent joint control ([`IndependentJoint`][acs.control.joint.IndependentJoint],
    ζ = 1) over ``samples`` random set points (``robot.random_q``, margin 0.2 rad, ``seed``).

    ``fixed``: gains designed at ``q_design`` (J_eff fixed) on the decoupled joint model at each
    configuration, the roots of ``J_eff,i(q) s² + K_i Kv_i s + K_i Kp_i`` [1/s]; ``coupled``: gains
    updated at q (the design), the poles of the full linearization ([`linearize`][acs.linear.linearize], sampled at
    ``dt`` [s]) at each set point's sagged equilibrium ``q − e``. Set points without an equilibrium
    nearby are skipped. Returns ``samples``, ``seed``, ``wn`` [rad/s], the ranges ``fixed_re``,
    ``fixed_zeta``, ``coupled_re`` [1/s], ``coupled_im`` (the largest |Im λ|) and ``poles``
    (``{"fixed": …, "coupled": …}``, complex arrays).
    """
    from .control.joint import IndependentJoint

    rng = np.random.default_rng(seed)
    design = IndependentJoint(robot, wn=wn, inertia_at=np.asarray(q_design, dtype=float))
    ctrl = IndependentJoint(robot, wn=wn)
    assert design.fixed_gains is not None  # inertia_at given: the gains are fixed
    kp_f, kv_f = design.fixed_gains
    K = design.motor_constant
    fixed: list[complex] = []
    coupled: list[complex] = []
    count = 0
    while count < samples:
        q = robot.random_q(rng, margin=0.2)
        try:
            e = ctrl.steady_state_error(q)
        except InputValueError:
            continue
        count += 1
        J = ctrl.effective_inertia(q)
        for i in range(robot.nv):
            fixed.extend(np.roots([J[i], K[i] * kv_f[i], K[i] * kp_f[i]]))
        coupled.extend(linearize(plant, ctrl, q=q - e, reference=Reference.at_rest(q), dt=dt).poles)
    fixed_a, coupled_a = np.array(fixed, dtype=np.complex128), np.array(coupled, dtype=np.complex128)
    zf = -fixed_a.real / np.abs(fixed_a)
    return {"samples": samples, "seed": seed, "wn": wn,
            "fixed_re": [float(fixed_a.real.min()), float(fixed_a.real.max())],
            "fixed_zeta": [float(zf.min()), float(zf.max())],
            "coupled_re": [float(coupled_a.real.min()), float(coupled_a.real.max())],
            "coupled_im": float(np.max(np.abs(coupled_a.imag))),
            "poles": {"fixed": fixed_a, "coupled": coupled_a}}


def fit_check(plant: Any, controller: Any, lin: Linearization, reference: Any, *, steps: int = 150
              ) -> dict[str, float]:
    """The sampled model ``lin`` against the simulation: [`fit_sampled_model`][acs.linear.fit_sampled_model] (``steps``
    periods at ``lin.dt`` from ``lin.q``) beside ``lin.discrete``.

    Returns ``max_dz`` (the largest |Δz| of the matched sampled poles), ``max_ds`` [1/s] (of
    ``s = ln z / dt``), ``max_ds_relative`` (|Δs| / |s|, |s| floored at 1e-9 of the largest) and
    ``map_error`` (‖F − A_d‖ / ‖A_d‖).
    """
    if lin.dt is None or lin.discrete is None:
        raise InputValueError("fit_check: the linearization has no sampled model (linearize with dt)")
    dt = lin.dt
    F = fit_sampled_model(plant, controller, q=lin.q, reference=reference, dt=dt, steps=steps)
    zf, zl = match_poles(np.linalg.eigvals(F), lin.discrete_poles)
    sf, sl = discrete_to_continuous(zf, dt), discrete_to_continuous(zl, dt)
    ds = np.abs(sf - sl)
    Ad = np.asarray(lin.discrete.A)
    return {"max_dz": float(np.max(np.abs(zf - zl))), "max_ds": float(np.max(ds)),
            "max_ds_relative": float(np.max(ds / np.maximum(np.abs(sl), 1e-9 * max(1.0, np.max(np.abs(sl)))))),
            "map_error": float(np.linalg.norm(F - Ad) / np.linalg.norm(Ad))}


def simulated_boundary(plant: Any, law: Callable[[float], Any], *, equilibrium: Callable[[float], NDArray[np.float64]],
                       reference: Reference, dt: float, predicted: float) -> dict[str, Any]:
    """The simulated side of a predicted stability boundary of a parameter ``p`` (e.g. ωn [rad/s]).

    ``law(p)`` is the controller at ``p``, ``equilibrium(p)`` its rest configuration [rad] under the
    joint ``reference``, ``predicted`` the boundary of the sampled model
    ([`stability_boundary`][acs.linear.stability_boundary]).
    On the 1 % grid ``predicted (1 + 0.01 k + 0.005)``, k = −4 … 4, a loop is stable when the run of
    1500 periods of ``dt`` [s] from ``equilibrium(p) + 1e-4`` ends (its last 10 %) within 1e-5 of the
    equilibrium. The boundary itself is bisected (to 1e-5 ``predicted``) between the grid's ends on
    "the envelope grows": from ``equilibrium(p) + 1e-6``, 4000 periods, max |q − q*| over the last 10 %
    above its max over 10–20 %, or above 1e-3 anywhere, or the run diverged.

    Returns ``grid_step`` (0.01 ``predicted``), ``largest_stable`` and ``smallest_unstable`` (grid
    points, None past an end), ``difference`` (|largest_stable − predicted|, None without one),
    ``simulated`` (the bisected boundary; NaN when the grid's ends do not bracket it) and
    ``simulated_difference`` (|simulated − predicted|).
    """
    from .sim import simulate

    def response(p: float, steps: int, delta: float) -> NDArray[np.float64] | None:
        q = equilibrium(p)  # max_j |q_j − q*_j| per sample (None when the run diverged)
        res = simulate(plant, law(p), q0=q + delta, reference=reference, t_final=steps * dt, dt=dt)
        return np.max(np.abs(res.q - q), axis=1) if res.status == "ok" else None

    def decays(p: float, steps: int = 1500, delta: float = 1e-4) -> bool:
        d = response(p, steps, delta)
        return d is not None and bool(np.max(d[-(steps // 10):]) < 0.1 * delta)

    def grows(p: float, steps: int = 4000, delta: float = 1e-6) -> bool:
        d = response(p, steps, delta)
        if d is None or np.max(d) > 1e3 * delta:  # left the small-signal range: a stable loop stays near delta
            return True
        k = len(d) // 10
        return bool(np.max(d[-k:]) > np.max(d[k:2 * k]))

    grid = predicted * (1 + 0.01 * np.arange(-4, 5) + 0.005)
    last = max((i for i, p in enumerate(grid) if decays(p)), default=-1)
    a, b = float(grid[0]), float(grid[-1])
    simulated = math.nan
    if not grows(a) and grows(b):
        while b - a > 1e-5 * predicted:
            mid = 0.5 * (a + b)
            a, b = (a, mid) if grows(mid) else (mid, b)
        simulated = 0.5 * (a + b)
    return {"grid_step": 0.01 * predicted,
            "largest_stable": float(grid[last]) if last >= 0 else None,
            "smallest_unstable": float(grid[last + 1]) if last + 1 < len(grid) else None,
            "difference": float(abs(grid[last] - predicted)) if last >= 0 else None,
            "simulated": simulated, "simulated_difference": abs(simulated - predicted)}


# ------------------------------------------------------------------------------ a set of loops: tables, checks


@dataclass
class Case:
    """One closed loop linearized at its equilibrium, with the plant, controller and reference that
    built it (what [`Analysis.fit_checks`][acs.linear.Analysis.fit_checks] simulates): ``key`` names it in
    [`Analysis.metrics`][acs.linear.Analysis.metrics], ``label`` titles its table, ``note`` says where its equilibrium
    is."""

    key: str
    label: str
    plant: Any
    controller: Any
    reference: Any
    lin: Linearization
    note: str = ""

    @classmethod
    def linearize(cls, key: str, label: str, plant: Any, controller: Any, reference: Any, q: ArrayLike, dt: float,
                  note: str = "") -> "Case":
        """[`linearize`][acs.linear.Case.linearize] ``plant`` + ``controller`` at ``q`` [rad] under ``reference`` with
        the control
        period ``dt`` [s] (the system named ``label``), as a [`Case`][acs.linear.Case]."""
        L = linearize(plant, controller, q=q, reference=reference, dt=dt, label=label)
        return cls(key, label, plant, controller, reference, L, note)


def _pairs(p: NDArray[np.complex128]) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in p]


@dataclass
class Analysis:
    """The linearized closed loops of one experiment on one arm (``experiment``, ``robot`` name them
    in [`text`][acs.linear.Analysis.text]): the [`Case`][acs.linear.Case] of each loop, optionally the
    [`JointLoop`][acs.linear.JointLoop] of each joint
    of an independent-joint design ([`joint_loops`][acs.linear.joint_loops]), a
    [`pole_spread`][acs.linear.pole_spread], a predicted stability
    boundary ``{"what", "value", "dt"}`` and lines of notes printed after the tables; ``boundary_loop``,
    the [`acs.loop.Loop`][acs.loop.Loop] (its first case) whose largest stable ωn a check bisects."""

    experiment: str
    robot: str
    cases: list[Case] = field(default_factory=list)
    loops: list[JointLoop] = field(default_factory=list)
    spread: dict[str, Any] = field(default_factory=dict)
    boundary: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    boundary_loop: Any = None

    def adder(self, plant: Any, reference: Any, dt: float) -> Callable[..., None]:
        """``add(key, label, controller, q, note="")``: linearize a loop on ``plant`` under ``reference``
        at ``q`` [rad], control period ``dt`` [s], and append it to `cases`."""

        def add(key: str, label: str, controller: Any, q: NDArray[np.float64], note: str = "") -> None:
            self.cases.append(Case.linearize(key, label, plant, controller, reference, q, dt, note))

        return add

    def add_loop(self, loop: Any, note: str = "") -> Case:
        """Linearize an [`acs.loop.Loop`][acs.loop.Loop] at its equilibrium (its plant, law, set point and dt) and
        append it to `cases`."""
        case = Case.linearize(loop.name, loop.label, loop.plant, loop.controller(), loop.held_reference(),
                              loop.rest(), loop.timing.dt, note)
        self.cases.append(case)
        return case

    def metrics(self) -> dict[str, Any]:
        """The numbers of [`text`][acs.linear.Analysis.text], JSON-ready: per case ``label``, ``q``, ``residual`` (max
        |q̈|),
        ``poles`` ([Re, Im] pairs), ``wn``, ``zeta`` ([`modes`][acs.linear.modes]), ``max_real``, ``stable``,
        ``spectral_radius``, ``stable_sampled``, ``settling_predicted`` ([`settling_time`][acs.linear.settling_time])
        and the
        derivatives' methods; then ``joint_loops`` (gains, closed-loop poles, margins continuous and
        ``…_sampled``), ``pole_spread`` (without the poles) and ``stability_boundary`` when present."""
        out: dict[str, Any] = {}
        for c in self.cases:
            p = c.lin.poles
            ms = modes(p)
            out[c.key] = {
                "label": c.label, "q": c.lin.q, "residual": float(np.max(np.abs(c.lin.residual))),
                "poles": _pairs(p), "wn": [m.wn for m in ms], "zeta": [m.zeta for m in ms],
                "max_real": float(np.max(p.real)), "stable": bool(is_stable(c.lin, discrete=False)),
                "spectral_radius": c.lin.spectral_radius, "stable_sampled": bool(is_stable(c.lin)),
                "settling_predicted": settling_time(c.lin), "plant_derivative": c.lin.plant_method,
                "controller_derivative": c.lin.controller_method,
            }
        if self.loops:
            out["joint_loops"] = self._loop_records()
        if self.spread:
            out["pole_spread"] = {k: v for k, v in self.spread.items() if k != "poles"}
        if self.boundary:
            out["stability_boundary"] = self.boundary
        return out

    def _loop_records(self) -> list[dict[str, Any]]:
        """One record per joint loop: gains, closed-loop poles, margins continuous and ``…_sampled``."""
        return [{"joint": L.joint, "J_eff": L.J_eff, "K": L.K, "kp": L.kp, "kv": L.kv,
                 "closed_poles": _pairs(np.sort_complex(np.asarray(L.closed.poles(), dtype=complex))),
                 **L.margins, **{f"{k}_sampled": v for k, v in L.margins_d.items()}} for L in self.loops]

    def text(self) -> str:
        """The printout: each case's [`pole_table`][acs.linear.pole_table], the joint loops' gains and margins, the pole
        spread, the stability boundary, the notes."""
        out = [f"Linear analysis of {self.experiment} on {self.robot}: x = (q − q*, q̇), τ held over dt (ZOH); "
               "t_s mode = ln 50 / σ; the loop's settling is the sampled model's response to a unit displacement", ""]
        for c in self.cases:
            out += [pole_table(c), ""]
        if self.loops:
            recs = [{**r, "joint": f"J{r['joint']}",
                     "poles": ", ".join(_fmt_pole(complex(*z)) for z in r["closed_poles"])}
                    for r in self._loop_records()]
            title = ("Independent joint loops (joint i, other joints locked): P_i(s) = 1/(J_eff s² + B_eff s), "
                     "C_i(s) = K (Kp + Kv s), L = C P")
            out += [Table(_columns(recs, LOOP_COLUMNS), title=title,
                          note=f"  e.g. J1: L(s) = {tf_text(self.loops[0].loop)}").text(), ""]
        if self.spread:
            s = self.spread
            out += [f"Pole spread over {s['samples']} sampled configurations (seed {s['seed']}):",
                    f"  gains updated with d_ii(q) (the design), decoupled model: every pole at −ωn = {-s['wn']:.5g}",
                    f"  gains fixed at q_f, decoupled model: Re λ in [{s['fixed_re'][0]:.4g}, {s['fixed_re'][1]:.4g}], "
                    f"ζ in [{s['fixed_zeta'][0]:.3g}, {s['fixed_zeta'][1]:.3g}]",
                    f"  gains updated, full coupled linearization at each set point's equilibrium: Re λ in "
                    f"[{s['coupled_re'][0]:.4g}, {s['coupled_re'][1]:.4g}], |Im λ| ≤ {s['coupled_im']:.4g}", ""]
        if self.boundary:
            b = self.boundary
            out += [f"Sampled-loop stability boundary: {b['what']} = {b['value']:.6g} (|λ| = 1 at dt = {b['dt']:g} s; "
                    f"ωn·dt = {b['value'] * b['dt']:.5g})", ""]
        out += self.notes
        return "\n".join(out).rstrip()

    def fit_checks(self, *, steps: int = 150) -> dict[str, dict[str, float]]:
        """[`fit_check`][acs.linear.fit_check] of each case (``steps`` control periods), keyed by the case's key."""
        return {c.key: fit_check(c.plant, c.controller, c.lin, c.reference, steps=steps) for c in self.cases}


def _fmt_pole(p: complex) -> str:
    if abs(p.imag) < 1e-6 * max(1.0, abs(p)):
        return f"{p.real:.5g}"
    return f"{p.real:.5g} {'+' if p.imag >= 0 else '−'} {abs(p.imag):.5g}j"


def _columns(records: Sequence[dict[str, Any]], spec: Sequence[tuple[str, str, str, str]]) -> list[Column]:
    """Table columns ``(header, record key, unit, format)`` read from ``records`` (each number once)."""
    return [Column(h, [r.get(k, math.nan) for r in records], unit=u, fmt=f) for h, k, u, f in spec]


#: the tables' columns: header, record key, unit, format
POLE_COLUMNS = [("pole", "pole", "1/s", ""), ("ωn", "wn", "rad/s", "{:.5g}"), ("ζ", "zeta", "", "{:.4g}"),
                ("t_s mode", "ts", "s", "{:.4g}")]
LOOP_COLUMNS = [("joint", "joint", "", ""), ("J_eff", "J_eff", "kg m²", "{:.5g}"), ("K", "K", "", "{:.4g}"),
                ("Kp", "kp", "", "{:.5g}"), ("Kv", "kv", "", "{:.5g}"), ("poles of L/(1+L)", "poles", "", ""),
                ("GM", "gain_margin_db", "dB", "{:.2f}"), ("PM", "phase_margin_deg", "°", "{:.2f}"),
                ("ω_gc", "gain_crossover", "rad/s", "{:.4g}"), ("GM sampled", "gain_margin_db_sampled", "dB", "{:.2f}"),
                ("PM sampled", "phase_margin_deg_sampled", "°", "{:.2f}")]
CHECK_COLUMNS = [("loop", "loop", "", ""), ("max |Δz|", "max_dz", "", "{:.3g}"),
                 ("max |Δs|", "max_ds", "1/s", "{:.3g}"), ("max |Δs|/|s|", "max_ds_relative", "", "{:.3g}"),
                 ("‖F − A_d‖/‖A_d‖", "map_error", "", "{:.3g}")]


def pole_table(case: Case) -> str:
    """The table of one loop: a row per pole (one per conjugate pair ``a ± bj``) with its ωn, ζ and the
    mode's 2 % settling ``ln 50 / σ`` ([`modes`][acs.linear.modes]); the title gives the equilibrium, its residual
    |q̈| and the derivatives' methods; the note the continuous and sampled verdicts
    ([`stability_verdict`][acs.linear.stability_verdict]) and the loop's predicted settling
    ([`settling_time`][acs.linear.settling_time])."""
    L = case.lin
    ms = modes(L.poles)
    scale = max(1.0, max(m.wn for m in ms))
    rows = []
    for m in ms:  # one row per conjugate pair (a ± bj); a defective double pole's ±1e-7j splitting shows as real
        m = Mode(0j, 0.0, math.nan, math.inf) if m.wn < 1e-9 * scale else m
        tol = 1e-6 * max(1.0, m.wn)
        if m.pole.imag >= -tol:
            p = m.pole if m.pole.imag > tol else complex(m.pole.real, 0.0)
            rows.append({"pole": _fmt_pole(p).replace("+", "±"), "wn": m.wn, "zeta": m.zeta, "ts": m.settling})
    title = (f"{case.label}  [{case.key}]\n  equilibrium q* = {np.round(L.q, 5).tolist()}  (|q̈| there "
             f"{np.max(np.abs(L.residual)):.1e} rad/s²)" + (f"; {case.note}" if case.note else "")
             + f"\n  derivatives: plant {L.plant_method}, controller {L.controller_method}")
    t_s = settling_time(L)
    note = (f"  continuous: max Re λ = {np.max(L.poles.real):.5g} 1/s ({stability_verdict(L, discrete=False)}); "
            f"sampled (dt = {L.dt:g} s, ZOH): max |λ| = {L.spectral_radius:.8f} ({stability_verdict(L)}); "
            f"predicted 2 % settling {f'{t_s:.4g}' if math.isfinite(t_s) else '∞'} s")
    return Table(_columns(rows, POLE_COLUMNS), title=title, note=note).text()


def tf_text(sys: Any) -> str:
    """A SISO transfer function as ``(b0 s^k + … + bk) / (a0 s^m + … + am)``, coefficients to 5
    significant digits, zero terms left out."""
    def poly(c: NDArray[np.float64]) -> str:
        k = len(c) - 1
        terms = [f"{a:.5g}" + ("" if k == i else (" s" if k - i == 1 else f" s^{k - i}")) for i, a in enumerate(c) if a]
        return " + ".join(terms) or "0"

    return f"({poly(np.asarray(sys.num[0][0], dtype=float))}) / ({poly(np.asarray(sys.den[0][0], dtype=float))})"


def predicted_boundary(plant: Any, law: Callable[[float], Any], *, equilibrium: Callable[[float], ArrayLike],
                       reference: Any, dt: float, lo: float = 1.0, hi: float | None = None,
                       tol: float = 1e-7) -> float:
    """The largest stable parameter ``p`` (e.g. ωn [rad/s]) of the sampled loop ``plant`` + ``law(p)``
    at control period ``dt`` [s]: [`stability_boundary`][acs.linear.stability_boundary] of
    [`linearize`][acs.linear.linearize] at ``equilibrium(p)``
    under ``reference``, bisected in ``[lo, hi]`` (``hi`` default 4/dt) to the relative ``tol``."""
    return stability_boundary(lambda p: linearize(plant, law(p), q=equilibrium(p), reference=reference, dt=dt),
                              lo, 4.0 / dt if hi is None else hi, tol=tol)


def boundary_check(case: Case, law: Callable[[float], Any], *,
                   equilibrium: Callable[[float], NDArray[np.float64]] | None = None) -> dict[str, Any]:
    """The predicted largest stable ωn [rad/s] of ``law(ωn)`` on ``case``'s plant at its dt
    ([`predicted_boundary`][acs.linear.predicted_boundary], tol 1e-7) against the simulation
    ([`simulated_boundary`][acs.linear.simulated_boundary]).

    ``case.reference`` is the held joint set point, ``equilibrium(ωn)`` the loop's rest configuration
    (default the set point). Returns ``law`` (the case's label), ``predicted_wn``, ``dt``, ``grid_step``,
    ``largest_simulated_stable_wn``, ``smallest_simulated_unstable_wn``, ``difference``, ``simulated_wn``
    (the bisected simulated boundary) and ``simulated_difference``.
    """
    dt = case.lin.dt
    if dt is None:
        raise InputValueError("boundary_check: the case has no sampled model (linearize with dt)")
    ref = case.reference
    eq = equilibrium or (lambda _w: np.asarray(ref.q, dtype=float))
    w_star = predicted_boundary(case.plant, law, equilibrium=eq, reference=ref, dt=dt)
    sim = simulated_boundary(case.plant, law, equilibrium=eq, reference=ref, dt=dt, predicted=w_star)
    return {"law": case.label, "predicted_wn": w_star, "dt": dt, "grid_step": sim["grid_step"],
            "largest_simulated_stable_wn": sim["largest_stable"],
            "smallest_simulated_unstable_wn": sim["smallest_unstable"], "difference": sim["difference"],
            "simulated_wn": sim["simulated"], "simulated_difference": sim["simulated_difference"]}


def check_text(checks: dict[str, Any]) -> str:
    """The printout of [`Analysis.fit_checks`][acs.linear.Analysis.fit_checks] (one row per loop), plus, under the key
    ``"boundary"``, the line of a [`boundary_check`][acs.linear.boundary_check]."""
    recs = [{"loop": k, **v} for k, v in checks.items() if k != "boundary"]
    out = [Table(_columns(recs, CHECK_COLUMNS), title="Prediction vs simulation: poles fitted (least squares) to "
                 "simulated ±1e-5 responses of each state").text()]
    b = checks.get("boundary")
    if b:
        out.append(f"Divergence boundary ({b['law']}, dt = {b['dt']:g} s): predicted ωn = {b['predicted_wn']:.6g} "
                   f"rad/s; simulated on a 1 % grid: stable up to {b['largest_simulated_stable_wn']:.6g}, "
                   f"diverging from {b['smallest_simulated_unstable_wn']:.6g}; difference {b['difference']:.4g} rad/s "
                   f"(grid step {b['grid_step']:.4g}); simulated boundary by bisection {b['simulated_wn']:.7g} rad/s, "
                   f"{b['simulated_difference']:.3g} rad/s from the prediction")
    return "\n".join(out)
