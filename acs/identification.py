"""Dynamic parameter identification (seed 001 §3.6): regressor, base parameters, least squares.

The rigid-body dynamics are linear in the inertial parameters:

    τ = B(q) q̈ + C(q, q̇) q̇ + g(q) = Y(q, q̇, q̈) π,

with ``π`` stacking, per moving body ``i`` (the body moved by joint ``i``), Pinocchio's ten
*dynamic parameters* in that joint's frame:

    π_i = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz),

``c`` the centre of mass and ``I`` the inertia tensor **about the joint frame's origin** (not
the CoM; ``I_O = I_C + m (|c|² 1 − c cᵀ)``). ``Y`` is Pinocchio's joint torque regressor.

Not every column of ``Y`` is independent: some parameters never affect τ (the inertia of the
first link about axes other than its joint axis, the mass of a link whose CoM cannot move
against gravity, ...), others only in fixed combinations. [`base_parameters`][acs.identification.base_parameters]
finds, from a
stack of regressors at random states, an independent set of columns by QR with column pivoting
(rank from the singular values) and the combinations:

    Y π = Y_b π_b + Y_d π_d = Y_b (π_b + K π_d) = Y_b β,     K = R₁₁⁻¹ R₁₂,

so ``β = π_b + K π_d`` are the *base parameters*: the only thing a torque measurement can
identify. [`estimate`][acs.identification.estimate] is the least-squares ``β̂`` from a stacked ``(W_b, τ)``; its error
falls as ``σ / √N`` with N samples of noise σ.

[`exciting_trajectory`][acs.identification.exciting_trajectory] is a finite Fourier series per joint (Swevers et al.),
scaled to
the joint's position and velocity limits. [`generate_data`][acs.identification.generate_data] samples it and produces
torques
by inverse dynamics (or by simulating a computed-torque loop) plus seeded Gaussian noise.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .control.joint import InverseDynamics
from .errors import (
    MAX_MAGNITUDE,
    DimensionError,
    InputValueError,
    as_index_list,
    as_int,
    as_positive,
    as_real_array,
    as_vector,
    finite_result,
)
from .robot import Robot
from .sim import Plant, simulate
from .trajectory import Trajectory

PARAM_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
PARAM_UNITS = ("kg", "kg m", "kg m", "kg m", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²")


# ----------------------------------------------------------------------------- parameters and regressor


def _generator(rng: np.random.Generator | int | None, default: int) -> np.random.Generator:
    """``rng`` as a numpy Generator (a seed ≥ 0 or None for the default seed)."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(default if rng is None else as_int(rng, "rng", minimum=0))


def parameter_names(robot: Robot) -> list[str]:
    """``["m1", "mx1", …, "Izz1", "m2", …]``: the names of the columns of the regressor."""
    return [f"{p}{i}" for i in range(1, robot.nv + 1) for p in PARAM_NAMES]


def dynamic_parameters(robot: Robot) -> NDArray[np.float64]:
    """``π`` (10 n,): the robot's inertial parameters in the joint frames (see the module doc)."""
    return np.concatenate([np.array(robot.model.inertias[i].toDynamicParameters())
                           for i in range(1, robot.model.njoints)])


def parameters_from_links(robot: Robot, masses: ArrayLike, coms: ArrayLike, inertias: ArrayLike) -> NDArray[np.float64]:
    """``π`` for other link data, given as the arm's definition does: per link, mass [kg], CoM [m]
    and inertia about the CoM [kg m²] in the link's DH frame (``link{i}``); converted to the joint
    frames that Pinocchio's regressor uses."""
    n = robot.nv
    masses = _finite_array(masses, (n,), "masses")
    coms = _finite_array(coms, (n, 3), "coms")
    inertias = _finite_array(inertias, (n, 3, 3), "inertias")
    if np.any(masses < 0):
        raise InputValueError(f"masses: must be ≥ 0 kg, got {masses.tolist()}")
    for i, I in enumerate(inertias):
        if not np.allclose(I, I.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(I).max()))):
            raise InputValueError(f"inertias[{i}]: an inertia tensor must be symmetric, got {I.tolist()}")
        if float(np.linalg.eigvalsh(I).min()) < -1e-12 * max(1.0, float(np.abs(I).max())):
            raise InputValueError(f"inertias[{i}]: an inertia tensor must be positive semi-definite, got {I.tolist()}")
    model = robot.model
    out = []
    for i in range(1, model.njoints):
        # the DH frame link{k} of the body moved by joint i, as placed in joint i's frame
        body_frames = [f for f in model.frames if f.parentJoint == i and f.type == pin.FrameType.BODY
                       and f.name.startswith("link") and not f.name.endswith("_motion")]
        if not body_frames:
            raise InputValueError(f"{robot.name}: no DH link frame attached to joint {i}")
        placement = body_frames[0].placement
        inertia = pin.Inertia(masses[i - 1], coms[i - 1], inertias[i - 1])
        out.append(np.array(placement.act(inertia).toDynamicParameters()))
    return np.concatenate(out)


def _finite_array(x: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    """A real, finite, bounded array of exactly ``shape`` (or an AcsError naming ``name``)."""
    arr = as_real_array(x, name, f"an array of shape {shape}")
    if arr.shape != shape:
        raise DimensionError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)) or (arr.size and float(np.max(np.abs(arr))) > MAX_MAGNITUDE):
        raise InputValueError(f"{name}: entries must be finite and at most {MAX_MAGNITUDE:g} in magnitude")
    return arr


def regressor(robot: Robot, q: ArrayLike, v: ArrayLike, a: ArrayLike, *,
              data: pin.Data | None = None) -> NDArray[np.float64]:
    """``Y(q, q̇, q̈)`` (n × 10 n) with ``Y π = B q̈ + C q̇ + g``."""
    q, v, a = robot.check_q(q), robot.check_v(v), robot.check_v(a, "a")
    data = data if data is not None else robot.new_data()
    return finite_result(np.array(pin.computeJointTorqueRegressor(robot.model, data, q, v, a)).reshape(robot.nv, -1),
                         "Y(q, v, a)", v=v, a=a)


def stacked_regressor(robot: Robot, Q: ArrayLike, V: ArrayLike, A: ArrayLike) -> NDArray[np.float64]:
    """``W`` (N n × 10 n): the regressors of N samples stacked (sample-major rows)."""
    Q, V, A = (np.atleast_2d(as_real_array(x, name, "an (N, n) array")) for x, name in ((Q, "Q"), (V, "V"), (A, "A")))
    n = robot.nv
    if not (Q.ndim == V.ndim == A.ndim == 2 and Q.shape == V.shape == A.shape and Q.shape[1] == n):
        raise DimensionError(f"Q, V, A: expected equal shapes (N, {n}), got {Q.shape}, {V.shape}, {A.shape}")
    for arr, name in ((Q, "Q"), (V, "V"), (A, "A")):
        _finite_array(arr, arr.shape, name)
    data = robot.new_data()
    model = robot.model
    W = np.empty((Q.shape[0] * n, 10 * n))
    for k in range(Q.shape[0]):
        W[k * n:(k + 1) * n] = pin.computeJointTorqueRegressor(model, data, Q[k], V[k], A[k])
    return finite_result(W, "the stacked regressor", V=V, A=A)


# ----------------------------------------------------------------------------- base parameters


@dataclass(frozen=True)
class BaseParameters:
    """An independent set of regressor columns and how the others fold into them.

    Attributes
    ----------
    independent : (r,) int
        Columns of ``Y`` kept (``π_b``), in pivot order.
    dependent : (10 n − r,) int
        The other columns that affect τ (``π_d``).
    unidentifiable : (k,) int
        Columns that are identically zero (parameters that never affect τ), part of ``dependent``
        with a zero column of ``K``.
    K : (r, 10 n − r)
        ``β = π_b + K π_d``.
    names : list of str
        All parameter names (``m1``, ``mx1``, …).
    rank : int
    singular_values : (10 n,)
        Of the normalised random regressor stack (the rank decision).
    """

    independent: NDArray[np.int_]
    dependent: NDArray[np.int_]
    unidentifiable: NDArray[np.int_]
    K: NDArray[np.float64]
    names: list[str]
    rank: int
    singular_values: NDArray[np.float64]

    def project(self, pi: ArrayLike) -> NDArray[np.float64]:
        """``β = π_b + K π_d`` (r,) for a full parameter vector ``π`` (10 n,)."""
        pi = as_vector(pi, len(self.names), "pi")
        return pi[self.independent] + self.K @ pi[self.dependent]

    def reduce(self, W: ArrayLike) -> NDArray[np.float64]:
        """``W_b``: the independent columns of a (stacked) regressor."""
        arr = as_real_array(W, "W", "a stacked regressor (N n, 10 n)")
        if arr.ndim != 2 or arr.shape[1] != len(self.names):
            raise DimensionError(f"W: expected a stacked regressor of {len(self.names)} columns, got shape {arr.shape}")
        return _finite_array(arr, arr.shape, "W")[:, self.independent]

    def combination(self, j: int, *, digits: int = 4, tol: float = 1e-9) -> str:
        """Base parameter ``j`` as text, e.g. ``Izz1 + 0.09 m2 + Iyy2 + …``."""
        j = as_int(j, "j", minimum=0, maximum=self.rank - 1)
        digits = as_int(digits, "digits", minimum=1, maximum=17)
        tol = as_positive(tol, "tol", allow_zero=True)
        terms = [self.names[self.independent[j]]]
        for c, col in zip(self.K[j], self.dependent):
            if abs(c) > tol:
                mag = f"{abs(c):.{digits}g}"
                coef = "" if mag == "1" else f"{mag} "
                terms.append(f"{'−' if c < 0 else '+'} {coef}{self.names[col]}")
        return " ".join(terms)

    @property
    def base_names(self) -> list[str]:
        return [f"β{j + 1}" for j in range(self.rank)]


def base_parameters(robot: Robot, *, samples: int = 40, rng: np.random.Generator | None = None,
                    tol: float = 1e-9) -> BaseParameters:
    """The base parameters of ``robot`` by QR with column pivoting on random regressors.

    Parameters
    ----------
    samples : int
        Random states ``(q, q̇, q̈)`` stacked (uniform in the joint range, normal rates); the
        result does not depend on them once the stack has full base rank.
    rng : numpy Generator, optional
        Default seeded (``default_rng(0)``): the column choice is deterministic.
    tol : float
        Relative singular-value threshold for the rank.
    """
    samples = as_int(samples, "samples", minimum=1, maximum=1_000_000)
    tol = as_positive(tol, "tol")
    if tol >= 1:
        raise InputValueError(f"tol: the relative singular-value threshold must be < 1, got {tol:g}")
    rng = _generator(rng, 0)
    n = robot.nv
    Q = np.array([robot.random_q(rng) for _ in range(samples)])
    V = rng.normal(size=(samples, n))
    A = rng.normal(size=(samples, n))
    W = stacked_regressor(robot, Q, V, A)
    names = parameter_names(robot)
    col_norm = np.linalg.norm(W, axis=0)
    scale = col_norm.max()
    zero = np.flatnonzero(col_norm <= tol * scale)
    sv = np.linalg.svd(W / scale, compute_uv=False)
    rank = int(np.sum(sv > tol * sv[0]))
    import scipy.linalg

    # pivoted QR picks r independent columns; ties between identical columns go to the first
    _, R, perm = scipy.linalg.qr(W, mode="economic", pivoting=True)
    indep = np.array(perm[:rank])
    order = np.argsort(indep)  # keep the natural order of the parameters
    indep = indep[order]
    dep = np.array(sorted(set(range(W.shape[1])) - set(indep.tolist())), dtype=int)
    # K from least squares on the columns (exact up to rounding): W_d = W_b K
    K = np.asarray(np.linalg.lstsq(W[:, indep], W[:, dep], rcond=None)[0], dtype=np.float64)
    K[np.abs(K) < 1e-12 * max(1.0, np.abs(K).max())] = 0.0
    return BaseParameters(indep, dep, zero, K, names, rank, sv)


# ----------------------------------------------------------------------------- excitation and data


class FourierTrajectory(Trajectory):
    """``q_i(t) = q0_i + Σ_l (a_il / (l ω_f)) sin(l ω_f t) − (b_il / (l ω_f)) cos(l ω_f t)``.

    Periodic with period ``2π / ω_f``; ``q̇`` and ``q̈`` in closed form.
    """

    def __init__(self, q0: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], omega_f: float) -> None:
        self.q0, self.a, self.b, self.omega_f = q0, a, b, omega_f
        self.n = q0.size
        self.kind = "fourier"
        self.l = np.arange(1, a.shape[1] + 1) * omega_f  # (L,)

    def sample(self, t: ArrayLike):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        arg = t[:, None] * self.l[None, :]  # (N, L)
        s, c = np.sin(arg), np.cos(arg)
        a_l = self.a / self.l  # (n, L)
        b_l = self.b / self.l
        q = self.q0 + s @ a_l.T - c @ b_l.T
        v = c @ self.a.T + s @ self.b.T
        acc = -(s * self.l) @ self.a.T + (c * self.l) @ self.b.T
        return q, v, acc


def exciting_trajectory(robot: Robot, *, harmonics: int = 5, period: float = 10.0,
                        rng: np.random.Generator | None = None, fraction: float = 0.8,
                        center: ArrayLike | None = None) -> FourierTrajectory:
    """A random Fourier-series excitation within ``fraction`` of each joint's range and speed limit.

    Parameters
    ----------
    harmonics : int
        Number of harmonics L per joint.
    period : float
        Fundamental period [s] (``ω_f = 2π / period``).
    rng : numpy Generator, optional
        Default ``default_rng(1)``.
    fraction : float
        Scale so that ``|q − center| ≤ fraction · half-range`` and ``|q̇| ≤ fraction · v_limit``
        (bounds from the coefficients, so they hold at every t).
    center : (n,), optional
        Default the middle of each joint's range (±π for unlimited joints).
    """
    harmonics = as_int(harmonics, "harmonics", minimum=1, maximum=1000)
    period = as_positive(period, "period")
    fraction = as_positive(fraction, "fraction")
    if not 0 < fraction <= 1:
        raise InputValueError(f"fraction: must be in (0, 1], got {fraction!r}")
    rng = _generator(rng, 1)
    n = robot.nv
    lo = np.where(robot.lower > -1e10, robot.lower, -np.pi)
    hi = np.where(robot.upper < 1e10, robot.upper, np.pi)
    q0 = 0.5 * (lo + hi) if center is None else robot.check_q(center, "center")
    half = np.minimum(q0 - lo, hi - q0)
    vlim = np.where(robot.velocity_limit > 0, robot.velocity_limit, 3.0)
    w = 2 * np.pi / period
    l = np.arange(1, harmonics + 1) * w
    a = rng.normal(size=(n, harmonics))
    b = rng.normal(size=(n, harmonics))
    # bounds: |q − q0| ≤ Σ (|a| + |b|) / (l ω), |q̇| ≤ Σ |a| + |b|
    pos_bound = np.sum((np.abs(a) + np.abs(b)) / l, axis=1)
    vel_bound = np.sum(np.abs(a) + np.abs(b), axis=1)
    s = fraction * np.minimum(half / pos_bound, vlim / vel_bound)
    a *= s[:, None]
    b *= s[:, None]
    return FourierTrajectory(q0, a, b, w)


@dataclass
class IdentificationData:
    """Samples for identification: states (N, n), measured torques (N, n), the true torques."""

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    tau_true: NDArray[np.float64]
    noise_std: float
    source: str
    meta: dict = field(default_factory=dict)

    def subset(self, count: int) -> "IdentificationData":
        """The first ``count`` samples."""
        s = slice(0, as_int(count, "count", minimum=1))
        return IdentificationData(self.t[s], self.q[s], self.v[s], self.a[s], self.tau[s], self.tau_true[s],
                                  self.noise_std, self.source, dict(self.meta))

    def with_noise(self, std: float, rng: np.random.Generator) -> "IdentificationData":
        """The same samples measured with new noise: ``tau = tau_true + std · N(0, 1)``, one draw of
        ``rng`` per torque (shape (N, n)), ``std`` [N m or N] recorded as ``noise_std``."""
        std = as_positive(std, "std", allow_zero=True)
        return IdentificationData(self.t, self.q, self.v, self.a, self.tau_true + std * rng.normal(size=self.tau.shape),
                                  self.tau_true, float(std), self.source, dict(self.meta))


def generate_data(robot: Robot, trajectory: Trajectory, *, samples: int, duration: float, noise_std: float = 0.0,
                  rng: np.random.Generator | None = None, source: str = "inverse_dynamics",
                  dt: float = 1e-3) -> IdentificationData:
    """Torque measurements along ``trajectory``.

    Parameters
    ----------
    samples : int
        Number of samples N, equally spaced over ``[0, duration)``.
    duration : float
        [s].
    noise_std : float
        Standard deviation σ of the additive Gaussian torque noise [N m or N].
    rng : numpy Generator, optional
        For the noise (default ``default_rng(2)``).
    source : {"inverse_dynamics", "simulation"}
        ``inverse_dynamics``: τ = RNEA(q_d, q̇_d, q̈_d) on the trajectory itself.
        ``simulation``: run [`acs.sim.simulate`][acs.sim.simulate] (RK4, step ``dt``) with a computed-torque
        tracker and take the simulated ``(q, q̇, q̈, τ)`` (``τ`` held over each step, ``q̈`` the
        plant's ABA acceleration) at the sample times.
    """
    samples = as_int(samples, "samples", minimum=1, maximum=10_000_000)
    duration = as_positive(duration, "duration")
    noise_std = as_positive(noise_std, "noise_std", allow_zero=True)
    dt = as_positive(dt, "dt")
    rng = _generator(rng, 2)
    n = robot.nv
    if source == "inverse_dynamics":
        t = np.arange(samples) * (duration / samples)
        Q, V, A = trajectory.sample(t)
        data = robot.new_data()
        T = np.array([pin.rnea(robot.model, data, Q[k], V[k], A[k]) for k in range(samples)])
    elif source == "simulation":
        steps = int(round(duration / dt))
        if steps < samples:
            raise InputValueError(f"simulation: {samples} samples need at least as many steps of dt = {dt} s "
                                  f"in {duration} s")
        q0, v0, _ = trajectory.sample(0.0)
        wn = 30.0  # the computed-torque loop that tracks the excitation [rad/s]
        ctl = InverseDynamics(robot, wn * wn, 2.0 * wn)
        res = simulate(Plant(robot, joint_friction=False), ctl, q0=q0[0], v0=v0[0],
                       reference=trajectory, t_final=steps * dt, dt=dt, log_pose=False)
        if res.status != "ok":
            raise InputValueError(f"identification run diverged: {res.message}")
        idx = np.round(np.arange(samples) * (steps / samples)).astype(int)
        t, Q, V, A, T = res.t[idx], res.q[idx], res.v[idx], res.a[idx], res.tau[idx]
    else:
        raise InputValueError(f"source: expected 'inverse_dynamics' or 'simulation', got {source!r}")
    noise = noise_std * rng.normal(size=T.shape) if noise_std > 0 else np.zeros_like(T)
    return IdentificationData(np.asarray(t, dtype=np.float64), Q, V, A, T + noise, T, float(noise_std), source,
                              {"n": n, "duration": duration})


# ----------------------------------------------------------------------------- estimation


@dataclass(frozen=True)
class Estimate:
    """Least-squares base parameters ``β̂`` with their covariance ``σ̂² (W_bᵀ W_b)⁻¹``."""

    beta: NDArray[np.float64]
    std: NDArray[np.float64]
    residual_rms: float
    condition: float
    samples: int


@dataclass(frozen=True)
class _Factor:
    """Thin QR of W_b, reused for every right-hand side (noise draw) on the same samples."""

    Wb: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    Rinv: NDArray[np.float64]
    condition: float


def _factor(Wb: NDArray[np.float64]) -> _Factor:
    import scipy.linalg

    Q, R = np.linalg.qr(Wb, mode="reduced")
    sv = np.linalg.svd(R, compute_uv=False)  # the singular values of W_b, from the small R
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    if not np.isfinite(cond) or cond > 1e12:
        raise InputValueError(f"the regressor of these samples is rank deficient (condition {cond:.3g}): "
                              "the excitation does not excite every base parameter; use more samples or harmonics")
    Rinv = scipy.linalg.solve_triangular(R, np.eye(R.shape[0]))
    return _Factor(Wb, Q, R, Rinv, cond)


def _estimate_from(f: _Factor, y: NDArray[np.float64], samples: int) -> "Estimate":
    beta = f.Rinv @ (f.Q.T @ y)
    res = y - f.Wb @ beta
    dof = max(1, y.size - beta.size)
    sigma2 = float(res @ res) / dof
    std = np.sqrt(sigma2 * np.sum(f.Rinv**2, axis=1))  # diag of σ̂² (W_bᵀ W_b)⁻¹ = σ̂² R⁻¹ R⁻ᵀ
    return Estimate(beta, std, float(np.sqrt(np.mean(res**2))), f.condition, samples)


def estimate(robot: Robot, data: IdentificationData, base: BaseParameters) -> Estimate:
    """``β̂ = argmin ‖W_b β − τ‖²`` over the samples of ``data`` (with ``std`` from
    ``σ̂² (W_bᵀ W_b)⁻¹``, ``σ̂²`` the residual variance)."""
    W = stacked_regressor(robot, data.q, data.v, data.a)
    return _estimate_from(_factor(base.reduce(W)), data.tau.reshape(-1), data.q.shape[0])


def relative_error(beta_hat: ArrayLike, beta_true: ArrayLike) -> float:
    """``‖β̂ − β‖ / ‖β‖``."""
    t = as_real_array(beta_true, "beta_true", "a vector").reshape(-1)
    t = as_vector(t, t.size, "beta_true")
    b = as_real_array(beta_hat, "beta_hat", "a vector").reshape(-1)
    if b.size != t.size:
        raise DimensionError(f"beta_hat, beta_true: expected equal sizes, got {b.size} and {t.size}")
    b = as_vector(b, t.size, "beta_hat")
    norm = float(np.linalg.norm(t))
    if not norm > 0:
        raise InputValueError("beta_true: is zero (the relative error is undefined)")
    return float(finite_result(np.array(np.linalg.norm(b - t) / norm), "the relative error", beta_hat=b, beta_true=t))


def error_vs_samples(robot: Robot, base: BaseParameters, trajectory: Trajectory, counts: Sequence[int], *,
                     duration: float, noise_std: float, repeats: int = 5, seed: int = 3,
                     source: str = "inverse_dynamics", dt: float = 1e-3) -> dict:
    """Estimation error against the number of samples N (the report's Figures 3–4).

    For each N the samples span the same ``duration`` (noise-free torques computed once per N
    from ``source``); ``repeats`` seeded noise realisations of std ``noise_std`` are averaged.
    Returns ``counts``, ``error`` (mean relative error), ``beta`` (mean β̂ per N, shape
    (len(counts), r)), ``std`` (mean predicted standard deviations), ``beta_true`` and the
    fitted ``slope`` of log error against log N (−½ for white noise).
    """
    repeats = as_int(repeats, "repeats", minimum=1, maximum=100_000)
    seed = as_int(seed, "seed", minimum=0)
    counts = as_index_list(counts, "counts", minimum=1, maximum=10_000_000)
    duration = as_positive(duration, "duration")
    noise_std = as_positive(noise_std, "noise_std", allow_zero=True)
    if not counts:
        raise InputValueError("counts: expected at least one sample count")
    beta_true = base.project(dynamic_parameters(robot))
    errors, betas, stds = [], [], []
    for N in counts:
        clean = generate_data(robot, trajectory, samples=int(N), duration=duration, noise_std=0.0, source=source, dt=dt)
        try:
            fac = _factor(base.reduce(stacked_regressor(robot, clean.q, clean.v, clean.a)))
        except InputValueError as exc:
            raise InputValueError(f"counts, duration: N = {N} samples over {duration:g} s: {exc}") from None
        errs, bs, ss = [], [], []
        for r in range(repeats):
            noisy = clean.with_noise(noise_std, np.random.default_rng(seed + 1000 * r + int(N)))
            est = _estimate_from(fac, noisy.tau.reshape(-1), int(N))
            errs.append(relative_error(est.beta, beta_true))
            bs.append(est.beta)
            ss.append(est.std)
        errors.append(float(np.mean(errs)))
        betas.append(np.mean(bs, axis=0))
        stds.append(np.mean(ss, axis=0))
    counts_arr = np.asarray(counts, dtype=float)
    slope = float(np.polyfit(np.log(counts_arr), np.log(errors), 1)[0]) if len(counts) > 1 else float("nan")
    return {"counts": np.asarray(counts), "error": np.array(errors), "beta": np.array(betas), "std": np.array(stds),
            "beta_true": beta_true, "slope": slope}
