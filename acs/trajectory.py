"""References for the controllers: callables ``t -> Reference`` (joint space) or ``t -> PoseReference``.

Every generator returns a [`Trajectory`][acs.trajectory.Trajectory] (joint space) or a
[`PoseTrajectory`][acs.trajectory.PoseTrajectory] (task
space). Both are callables for [`acs.sim.simulate`][acs.sim.simulate] (``ref = traj(t)``) and have a vectorised
``sample(t)`` that returns the three arrays ``(N, n)`` at once (for plots and tests).

Joint space
    [`constant`][acs.trajectory.constant], [`step`][acs.trajectory.step], [`cubic`][acs.trajectory.cubic],
    [`quintic`][acs.trajectory.quintic] (rest to rest, or with given
    boundary velocities and accelerations; [`quintic_coefficients`][acs.trajectory.quintic_coefficients] gives the table
    ``a0 … a5`` of seed 002), [`trapezoidal`][acs.trajectory.trapezoidal] (trapezoidal velocity),
    [`sinusoid`][acs.trajectory.sinusoid]
    (``A sin(ωt + φ) + offset``) and [`square_wave_acceleration`][acs.trajectory.square_wave_acceleration] (a periodic
    ``±A``
    acceleration integrated exactly into ``q_d``, ``q̇_d``; seed 000 homework 8).
Task space
    [`pose_setpoint`][acs.trajectory.pose_setpoint] (a constant pose, optionally with a desired force) and
    [`line`][acs.trajectory.line]
    (a straight line between two positions or poses with quintic timing).

Planned motions (``cubic``, ``quintic``, ``trapezoidal``, ``line`` is left out: it has no joint
velocities) take ``robot=`` or ``v_max=``: when the peak joint speed exceeds a joint's velocity
limit a [`VelocityLimitWarning`][acs.trajectory.VelocityLimitWarning] names the joint and gives the minimum feasible
duration
(the peak speed of a time-scaled rest-to-rest motion is proportional to ``1/T``); with ``robot=``
a [`PathLimitWarning`][acs.trajectory.PathLimitWarning] names each joint whose planned path leaves its range.

Before its start time a planned motion holds its initial value, after its end its final value.
Units: rad, rad/s, rad/s² for revolute joints, m, m/s, m/s² for prismatic ones; time in s.
"""
from __future__ import annotations

import math
import warnings
from typing import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .control.base import PoseReference, Reference
from .errors import (
    MAX_JOINTS,
    MAX_MAGNITUDE,
    DimensionError,
    InputValueError,
    as_finite_scalar,
    as_int,
    as_positive,
    as_real_array,
    as_rotation,
    as_vector,
    finite_result,
)
from .kinematics import _zyz_from_rotation
from .robot import path_in_limits

__all__ = [
    "Trajectory", "PoseTrajectory", "VelocityLimitWarning", "PathLimitWarning",
    "constant", "step", "cubic", "quintic", "quintic_coefficients", "trapezoidal", "sinusoid",
    "square_wave_acceleration", "pose_setpoint", "line", "sample",
]

#: peak |q̇| of a rest-to-rest motion of amplitude Δ over a duration T is ``PEAK * |Δ| / T``
PEAK_SPEED_CUBIC = 1.5
PEAK_SPEED_QUINTIC = 15.0 / 8.0


#: samples of a planned path over its duration at which the joint ranges are checked
PATH_SAMPLES = 2001
#: a planned path counts as outside a joint's range beyond this distance [rad or m], as Robot.within_limits
PATH_TOL = 1e-6


class PathLimitWarning(UserWarning):
    """A planned path leaves a joint's range; ``joint`` is its 0-based index."""

    joint: int = -1


class VelocityLimitWarning(UserWarning):
    """A planned trajectory exceeds a joint's velocity limit (the message gives the minimum duration)."""


Arrays3 = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


# ----------------------------------------------------------------------------- helpers


def _vec(x: ArrayLike, name: str, n: int | None = None) -> NDArray[np.float64]:
    """A finite 1-D float vector (a scalar becomes length 1, or length ``n`` when given)."""
    arr = as_real_array(x, name, "a number or a vector")
    if arr.ndim == 0:
        arr = np.full(1 if n is None else n, float(arr))
    if arr.ndim != 1:
        raise DimensionError(f"{name}: expected a vector, got shape {arr.shape}")
    if arr.size == 0:
        raise DimensionError(f"{name}: expected at least one joint, got an empty vector")
    return as_vector(arr, arr.size if n is None else n, name)


def _positive(x: float, name: str) -> float:
    return as_positive(x, name)


def _finite(x: float, name: str) -> float:
    return as_finite_scalar(x, name)


def _size(x: ArrayLike, name: str) -> int:
    return int(as_real_array(x, name, "a number or a vector").size)


def _times(t: ArrayLike) -> NDArray[np.float64]:
    arr = np.atleast_1d(as_real_array(t, "t", "a time or a 1-D array of times [s]"))
    if arr.ndim != 1:
        raise DimensionError(f"t: expected a scalar or a 1-D array of times, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > MAX_MAGNITUDE):
        raise InputValueError(f"t: times must be finite and at most {MAX_MAGNITUDE:g} s in magnitude")
    return arr


def _finite_or_raise(what: str, values: Sequence[ArrayLike], **inputs: ArrayLike) -> None:
    """Refuse a reference whose coefficients or bounds overflow (finite but huge inputs)."""
    with np.errstate(all="ignore"):
        flat = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values])
    finite_result(flat, what, **inputs)


def _polynomial_bounds(c: NDArray[np.float64], T: float) -> list[NDArray[np.float64]]:
    """Upper bounds of |q|, |q̇|, |q̈| over [0, T] from the coefficients (each term bounded by |c_k| T^k)."""
    with np.errstate(all="ignore"):
        k = np.arange(c.shape[1], dtype=float)
        p = T ** k
        d1 = np.abs(c[:, 1:]) * k[1:] * (T ** (k[1:] - 1))
        d2 = np.abs(c[:, 2:]) * k[2:] * (k[2:] - 1) * (T ** (k[2:] - 2))
        return [np.abs(c) @ p, d1.sum(axis=1), d2.sum(axis=1)]


def _velocity_limits(robot, v_max: ArrayLike | None, n: int) -> NDArray[np.float64] | None:
    if v_max is not None:
        lim = _vec(v_max, "v_max", n)
        if np.any(lim <= 0):
            raise InputValueError(f"v_max: limits must be > 0, got {lim.tolist()}")
        return lim
    if robot is None:
        return None
    if robot.nv != n:
        raise DimensionError(f"trajectory has {n} joints but robot {robot.name!r} has {robot.nv}")
    lim = np.asarray(robot.velocity_limit, dtype=float)
    return np.where(lim > 0, lim, np.inf)


def _check_path(kind: str, traj: "Trajectory", robot) -> None:
    """Warn ([`PathLimitWarning`][acs.trajectory.PathLimitWarning], one per joint) where the planned path leaves the
    robot's joint
    ranges, sampled at `PATH_SAMPLES` points of ``[t0, t0 + duration]``. A revolute joint's path
    is judged in the one turn ``2πk`` that puts its start inside the range
    ([`acs.robot.path_in_limits`][acs.robot.path_in_limits]): a joint with a limited range cannot wrap, so a path from
    0 to 2.1561 rad on the IRB1600's J3 (−245° … +65°) crosses +65°, although 2.1561 − 2π is inside."""
    if robot.nq != traj.n:
        raise DimensionError(f"trajectory has {traj.n} joints but robot {robot.name!r} has {robot.nq}")
    t = traj.t0 + np.linspace(0.0, traj.duration, PATH_SAMPLES)
    Q = path_in_limits(traj.sample(t)[0], robot.lower, robot.upper, robot.wraps)
    lo, hi = robot.lower, robot.upper
    for i in range(Q.shape[1]):
        below, above = lo[i] - Q[:, i], Q[:, i] - hi[i]
        out = np.flatnonzero((below > PATH_TOL) | (above > PATH_TOL))
        if not out.size:
            continue
        k = int(out[0])
        which = "lower" if below[k] > PATH_TOL else "upper"
        u = "m" if robot.joint_types[i] == "prismatic" else "rad"
        msg = (f"{kind} over T = {traj.duration:g} s leaves joint {i + 1}'s range [{lo[i]:.4f}, {hi[i]:.4f}] {u} "
               f"through the {which} limit at t = {t[k]:.4g} s and goes up to "
               f"{float(max(below.max(), above.max())):.4f} {u} beyond it")
        warning = PathLimitWarning(msg)
        warning.joint = i
        warnings.warn(warning, stacklevel=4)


def _check_speed(kind: str, peak: NDArray[np.float64], duration: float, robot, v_max, *,
                 path: "Trajectory | None" = None) -> float | None:
    """Warn when ``peak`` (n,) exceeds the limits and (with a ``robot``) where ``path`` leaves the joint
    ranges; return the minimum feasible duration (or None)."""
    lim = _velocity_limits(robot, v_max, peak.size)
    if robot is not None and path is not None:
        _check_path(kind, path, robot)
    if lim is None:
        return None
    ratio = peak / lim
    t_min = duration * float(np.max(ratio)) if ratio.size else 0.0
    bad = np.flatnonzero(ratio > 1.0 + 1e-12)
    if bad.size:
        joints = ", ".join(f"J{i + 1} ({peak[i]:.3f} > {lim[i]:.3f})" for i in bad)
        warnings.warn(
            f"{kind} over T = {duration:g} s exceeds the velocity limit of {joints} [rad/s or m/s]; "
            f"the minimum feasible duration is {t_min:.4f} s",
            VelocityLimitWarning, stacklevel=3)
    return t_min


# ----------------------------------------------------------------------------- joint space


class Trajectory:
    """A joint-space reference ``t -> Reference(q_d, q̇_d, q̈_d)``.

    Subclasses implement [`sample`][acs.trajectory.Trajectory.sample]. Attributes: ``n`` (number of joints), ``t0`` and
    ``duration`` (the planned interval ``[t0, t0 + duration]``; ``inf`` for periodic ones),
    ``t_min`` (minimum duration that respects the velocity limits, when they were given).
    """

    n: int
    t0: float = 0.0
    duration: float = math.inf
    t_min: float | None = None
    kind: str = "trajectory"

    def sample(self, t: ArrayLike) -> Arrays3:
        """``(q, v, a)``, each ``(N, n)``, at the times ``t`` (scalar or ``(N,)``) [s]."""
        raise NotImplementedError

    def __call__(self, t: float) -> Reference:
        q, v, a = self.sample(t)
        return Reference.unchecked(q[0], v[0], a[0])

    @property
    def t_final(self) -> float:
        return self.t0 + self.duration

    def __repr__(self) -> str:
        return f"{type(self).__name__}(kind={self.kind!r}, n={self.n}, t0={self.t0:g}, duration={self.duration:g})"


class _Constant(Trajectory):
    def __init__(self, q: NDArray[np.float64]) -> None:
        self.q = q
        self.n = q.size
        self.kind = "constant"
        self._ref = Reference.unchecked(q.copy(), np.zeros(self.n), np.zeros(self.n))

    def sample(self, t: ArrayLike) -> Arrays3:
        N = _times(t).size
        z = np.zeros((N, self.n))
        return np.tile(self.q, (N, 1)), z, z.copy()

    def __call__(self, t: float) -> Reference:  # noqa: ARG002 (the protocol's signature)
        return self._ref


def constant(q: ArrayLike) -> Trajectory:
    """A constant set point ``q_d`` (zero velocity and acceleration)."""
    return _Constant(_vec(q, "q"))


class _Step(Trajectory):
    def __init__(self, q0: NDArray[np.float64], q1: NDArray[np.float64], t_step: float) -> None:
        self.q0, self.q1, self.t0 = q0, q1, t_step
        self.n = q0.size
        self.duration = 0.0
        self.kind = "step"

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)
        q = np.where((t >= self.t0)[:, None], self.q1, self.q0)
        z = np.zeros_like(q)
        return q, z, z.copy()


def step(q0: ArrayLike, q1: ArrayLike, t_step: float = 0.0) -> Trajectory:
    """``q_d = q0`` for ``t < t_step``, ``q1`` from ``t_step`` on (velocity and acceleration zero).

    Parameters
    ----------
    q0, q1 : (n,) array_like
        Values before and after the step.
    t_step : float
        Time of the step [s] (the value at ``t_step`` is ``q1``).

    Returns
    -------
    Trajectory
        ``traj(t)`` is the [`Reference`][acs.control.base.Reference] ``(q0, 0, 0)`` before ``t_step`` and
        ``(q1, 0, 0)`` from it on.

    Examples
    --------
    >>> from acs.trajectory import step
    >>> traj = step([0.0, 0.0], [0.1, 0.2], t_step=0.5)
    >>> traj(0.4).q, traj(0.5).q
    (array([0., 0.]), array([0.1, 0.2]))
    """
    q0 = _vec(q0, "q0")
    q1 = _vec(q1, "q1", q0.size)
    return _Step(q0, q1, _finite(t_step, "t_step"))


def _reference(q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]) -> Reference:
    """``Reference.unchecked(q, v, a)`` in a third of its time: the fields written straight into the
    frozen record's ``__dict__`` (a polynomial's output is finite by construction)."""
    ref = _new_object(Reference)
    fields = ref.__dict__
    fields["q"] = q
    fields["v"] = v
    fields["a"] = a
    return ref


_new_object = object.__new__


class _Polynomial(Trajectory):
    """``q(t0 + s) = Σ_k c[:, k] s^k`` for ``0 ≤ s ≤ T``; held constant outside."""

    def __init__(self, coeffs: NDArray[np.float64], T: float, t0: float, kind: str) -> None:
        self.coeffs = coeffs
        self.n = coeffs.shape[0]
        self.duration, self.t0, self.kind = T, t0, kind
        k = np.arange(coeffs.shape[1])
        self._d1 = coeffs[:, 1:] * k[1:]  # derivative coefficients
        self._d2 = self._d1[:, 1:] * k[1:-1]
        # zero-padded to the full width: q, q̇, q̈ are three dot products with one power vector
        self._deg = coeffs.shape[1] - 1
        self._d1_full = np.zeros_like(coeffs)
        self._d1_full[:, :-1] = self._d1
        self._d2_full = np.zeros_like(coeffs)
        self._d2_full[:, :-2] = self._d2
        self._start = self._eval_at(0.0)
        self._end = self._eval_at(T)

    @staticmethod
    def _horner(c: NDArray[np.float64], s: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros((s.size, c.shape[0]))
        for j in range(c.shape[1] - 1, -1, -1):
            out = out * s[:, None] + c[:, j]
        return out

    def _eval_at(self, s: float) -> Arrays3:
        s_arr = np.array([s])
        return (self._horner(self.coeffs, s_arr)[0], self._horner(self._d1, s_arr)[0],
                self._horner(self._d2, s_arr)[0])

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)
        s = np.clip(t - self.t0, 0.0, self.duration)
        q = self._horner(self.coeffs, s)
        v = self._horner(self._d1, s)
        a = self._horner(self._d2, s)
        before, after = t < self.t0, t > self.t0 + self.duration
        # outside the interval the motion is held (rest-to-rest motions are at rest there)
        if before.any():
            q[before], v[before], a[before] = self._start[0], 0.0, 0.0
        if after.any():
            q[after], v[after], a[after] = self._end[0], 0.0, 0.0
        return q, v, a

    def __call__(self, t: float) -> Reference:
        # the simulator's hot path (~2 µs): one small matrix-vector product per quantity, not Horner (the
        # three products stay separate: one stacked product sums in another order, other last bits)
        s = t - self.t0
        if not -MAX_MAGNITUDE <= s <= MAX_MAGNITUDE:  # also NaN
            _times(t)
        if s < 0.0:
            return Reference.unchecked(self._start[0].copy(), np.zeros(self.n), np.zeros(self.n))
        if s > self.duration:
            return Reference.unchecked(self._end[0].copy(), np.zeros(self.n), np.zeros(self.n))
        if self._deg == 5:  # s^k by repeated products, as the loop below
            s2 = s * s
            s3 = s2 * s
            s4 = s3 * s
            p = np.array((1.0, s, s2, s3, s4, s4 * s))
        else:
            powers = [1.0]
            for _ in range(self._deg):
                powers.append(powers[-1] * s)
            p = np.array(powers)
        return _reference(self.coeffs.dot(p), self._d1_full.dot(p), self._d2_full.dot(p))


def _endpoints(q0: ArrayLike, qf: ArrayLike, T: float) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    q0 = _vec(q0, "q0")
    qf = _vec(qf, "qf")
    if qf.size != q0.size:
        raise DimensionError(f"qf: expected shape ({q0.size},) like q0, got {qf.shape}")
    return q0, qf, _positive(T, "T")


def cubic(q0: ArrayLike, qf: ArrayLike, T: float, *, t0: float = 0.0, robot=None,
          v_max: ArrayLike | None = None) -> Trajectory:
    """Rest-to-rest cubic ``q(s) = q0 + Δ (3 (s/T)² − 2 (s/T)³)``, ``s = t − t0 ∈ [0, T]``.

    Its acceleration jumps at both ends (``±6Δ/T²``). Peak speed ``1.5 |Δ| / T``.

    Parameters
    ----------
    q0, qf : (n,) array_like
        Start and goal [rad or m].
    T : float
        Duration [s], > 0.
    t0 : float
        Start time [s].
    robot : Robot, optional
        Check the peak speeds against ``robot.velocity_limit`` and the planned path against the
        joint ranges (a [`PathLimitWarning`][acs.trajectory.PathLimitWarning] per joint the path leaves).
    v_max : (n,) array_like, optional
        Velocity limits to check instead of the robot's.
    """
    q0, qf, T = _endpoints(q0, qf, T)
    d = qf - q0
    with np.errstate(all="ignore"):
        c = np.column_stack([q0, np.zeros_like(q0), 3.0 * d / T**2, -2.0 * d / T**3])
    _finite_or_raise("the cubic", [c, *_polynomial_bounds(c, T)], q0=q0, qf=qf, T=T)
    traj = _Polynomial(c, T, _finite(t0, "t0"), "cubic")
    traj.t_min = _check_speed("cubic", PEAK_SPEED_CUBIC * np.abs(d) / T, T, robot, v_max, path=traj)
    return traj


def quintic_coefficients(q0: ArrayLike, qf: ArrayLike, T: float, *, v0: ArrayLike = 0.0, vf: ArrayLike = 0.0,
                         a0: ArrayLike = 0.0, af: ArrayLike = 0.0) -> NDArray[np.float64]:
    """Coefficients ``a0 … a5`` (n×6) of ``q(t) = Σ a_k t^k`` meeting position, velocity and
    acceleration at ``t = 0`` and ``t = T``.

    Rest to rest (the default) gives ``a3 = 10Δ/T³``, ``a4 = −15Δ/T⁴``, ``a5 = 6Δ/T⁵`` with
    ``Δ = qf − q0``: seed 002's table (its ``T = 1`` s).

    Parameters
    ----------
    q0, qf : (n,) array_like
        Positions at ``t = 0`` and ``t = T`` [rad or m].
    T : float
        Duration [s], > 0.
    v0, vf, a0, af : scalar or (n,) array_like
        Boundary velocities [rad/s] and accelerations [rad/s²] (default 0).
    """
    q0, qf, T = _endpoints(q0, qf, T)
    n = q0.size
    v0, vf = _vec(v0, "v0", n), _vec(vf, "vf", n)
    a0, af = _vec(a0, "a0", n), _vec(af, "af", n)
    # the three conditions at T on the unknowns a3, a4, a5
    # in the normalised time s/T (a well-conditioned 3×3 system whatever T is), then scaled back
    M = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
    with np.errstate(all="ignore"):
        rhs = np.vstack([qf - q0 - v0 * T - 0.5 * a0 * T**2, (vf - v0 - a0 * T) * T, (af - a0) * T**2])
        high = np.linalg.solve(M, rhs) / np.array([T**3, T**4, T**5])[:, None]  # (3, n)
        c = np.column_stack([q0, v0, 0.5 * a0, high.T])
    _finite_or_raise("the quintic", [c, *_polynomial_bounds(c, T)], q0=q0, qf=qf, T=T, v0=v0, vf=vf, a0=a0, af=af)
    return c


def quintic(q0: ArrayLike, qf: ArrayLike, T: float, *, t0: float = 0.0, v0: ArrayLike = 0.0, vf: ArrayLike = 0.0,
            a0: ArrayLike = 0.0, af: ArrayLike = 0.0, robot=None, v_max: ArrayLike | None = None) -> Trajectory:
    """Quintic polynomial from ``q0`` at ``t0`` to ``qf`` at ``t0 + T`` (rest to rest by default).

    Continuous acceleration; peak speed ``15 |Δ| / (8 T)`` for rest to rest, so the minimum
    feasible duration is ``T_min = 1.875 max_i |Δ_i| / v_max,i``. Seed 002 plans its 1 s motion
    with ``|Δ_1| = 2.98`` rad: J1 would need 5.58 rad/s against the IRB1600's 3.14 rad/s
    (T_min ≈ 1.78 s), and [`VelocityLimitWarning`][acs.trajectory.VelocityLimitWarning] says so when ``robot`` is given.

    Parameters
    ----------
    q0, qf : (n,) array_like
        Start and goal [rad or m].
    T : float
        Duration [s], > 0.
    t0 : float
        Start time [s].
    v0, vf, a0, af : scalar or (n,) array_like
        Boundary velocities and accelerations (default 0: rest to rest). Outside the interval
        the reference is held at ``q0`` / ``qf`` with zero velocity.
    robot : Robot, optional
        Check against its velocity limits (sampled peak speed) and its path against the joint ranges
        (see [`cubic`][acs.trajectory.cubic]).
    v_max : (n,) array_like, optional
        Velocity limits to check instead of the robot's.

    Returns
    -------
    Trajectory
        ``traj(t)`` is the [`Reference`][acs.control.base.Reference] ``(q, q̇, q̈)`` at time t [s]; held at
        the end points outside ``[t0, t0 + T]``.

    Examples
    --------
    Rest to rest: at mid-time the position is halfway and the speed is its peak 15/8 · Δq / T.

    >>> from acs.trajectory import quintic
    >>> traj = quintic([0.0, 0.0], [1.0, -2.0], 2.0)
    >>> ref = traj(1.0)
    >>> ref.q, ref.v
    (array([ 0.5, -1. ]), array([ 0.9375, -1.875 ]))
    >>> traj(2.0).q, traj(2.0).v
    (array([ 1., -2.]), array([0., 0.]))
    """
    c = quintic_coefficients(q0, qf, T, v0=v0, vf=vf, a0=a0, af=af)
    T = _positive(T, "T")
    traj = _Polynomial(c, T, _finite(t0, "t0"), "quintic")
    # peak speed, sampled (2001 points include the midpoint, where a rest-to-rest quintic peaks)
    s = np.linspace(0.0, T, 2001)
    peak = np.max(np.abs(_Polynomial._horner(traj._d1, s)), axis=0)
    traj.t_min = _check_speed("quintic", peak, T, robot, v_max, path=traj)
    return traj


class _Trapezoidal(Trajectory):
    def __init__(self, q0: NDArray[np.float64], qf: NDArray[np.float64], T: float, tb: float, t0: float) -> None:
        self.q0, self.qf, self.duration, self.tb, self.t0 = q0, qf, T, tb, t0
        self.n = q0.size
        self.kind = "trapezoidal"
        self.v_cruise = (qf - q0) / (T - tb)
        self.accel = self.v_cruise / tb

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)
        s = np.clip(t - self.t0, 0.0, self.duration)[:, None]
        T, tb, vc, ac = self.duration, self.tb, self.v_cruise, self.accel
        acc_phase = s < tb
        dec_phase = s > T - tb
        q = np.where(acc_phase, self.q0 + 0.5 * ac * s**2,
                     np.where(dec_phase, self.qf - 0.5 * ac * (T - s) ** 2, self.q0 + vc * (s - 0.5 * tb)))
        v = np.where(acc_phase, ac * s, np.where(dec_phase, ac * (T - s), vc))
        a = np.where(acc_phase, ac, np.where(dec_phase, -ac, 0.0)) * np.ones_like(q)
        outside = ((t < self.t0) | (t > self.t0 + T))[:, None]
        v = np.where(outside, 0.0, v)
        a = np.where(outside, 0.0, a)
        return q, v, a

    def __call__(self, t: float) -> Reference:
        s = t - self.t0
        if not -MAX_MAGNITUDE <= s <= MAX_MAGNITUDE:  # also NaN
            _times(t)
        T, tb, vc, ac = self.duration, self.tb, self.v_cruise, self.accel
        if s <= 0.0:
            return Reference.unchecked(self.q0.copy(), np.zeros(self.n), np.zeros(self.n))
        if s >= T:
            return Reference.unchecked(self.qf.copy(), np.zeros(self.n), np.zeros(self.n))
        if s < tb:
            return Reference.unchecked(self.q0 + (0.5 * s * s) * ac, s * ac, ac.copy())
        if s > T - tb:
            r = T - s
            return Reference.unchecked(self.qf - (0.5 * r * r) * ac, r * ac, -ac)
        return Reference.unchecked(self.q0 + (s - 0.5 * tb) * vc, vc.copy(), np.zeros(self.n))


def trapezoidal(q0: ArrayLike, qf: ArrayLike, T: float, *, blend: float = 1.0 / 3.0, t0: float = 0.0, robot=None,
                v_max: ArrayLike | None = None) -> Trajectory:
    """Trapezoidal velocity profile, all joints synchronised over ``T``.

    Each joint accelerates at a constant rate for ``t_b = blend · T``, cruises at
    ``v_c = Δ / (T − t_b)`` and decelerates for ``t_b``. Peak speed ``|Δ| / (T (1 − blend))``.

    Parameters
    ----------
    q0, qf : (n,) array_like
        Start and goal [rad or m].
    T : float
        Duration [s], > 0.
    blend : float
        Fraction of ``T`` spent accelerating (and decelerating), in ``(0, 0.5]``; 0.5 is the
        triangular (bang-bang) profile.
    t0 : float
        Start time [s].
    robot, v_max
        Velocity limits and joint ranges to check (see [`cubic`][acs.trajectory.cubic]).
    """
    q0, qf, T = _endpoints(q0, qf, T)
    blend = _finite(blend, "blend")
    if not 0.0 < blend <= 0.5:
        raise InputValueError(f"blend: the acceleration fraction must be in (0, 0.5], got {blend}")
    with np.errstate(all="ignore"):
        vc = (qf - q0) / (T - blend * T)
        _finite_or_raise("the trapezoidal profile", [vc, vc / (blend * T), vc * T], q0=q0, qf=qf, T=T, blend=blend)
    traj = _Trapezoidal(q0, qf, T, blend * T, _finite(t0, "t0"))
    traj.t_min = _check_speed("trapezoidal", np.abs(traj.v_cruise), T, robot, v_max, path=traj)
    return traj


class _Sinusoid(Trajectory):
    def __init__(self, A: NDArray[np.float64], w: NDArray[np.float64], offset: NDArray[np.float64],
                 phase: NDArray[np.float64]) -> None:
        self.A, self.omega, self.offset, self.phase = A, w, offset, phase
        self.n = A.size
        self.kind = "sinusoid"

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)[:, None]
        arg = self.omega * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        return (self.offset + self.A * s, self.A * self.omega * c, -self.A * self.omega**2 * s)

    def __call__(self, t: float) -> Reference:
        if not -MAX_MAGNITUDE <= t <= MAX_MAGNITUDE:  # also NaN
            _times(t)
        arg = self.omega * t + self.phase
        s = np.sin(arg)
        return Reference.unchecked(self.offset + self.A * s, self.A * self.omega * np.cos(arg),
                                   -self.A * self.omega**2 * s)


def sinusoid(amplitude: ArrayLike, omega: ArrayLike, *, offset: ArrayLike = 0.0, phase: ArrayLike = 0.0,
             n: int | None = None) -> Trajectory:
    """``q_d = offset + A sin(ω t + φ)`` per joint.

    Parameters
    ----------
    amplitude : scalar or (n,)
        ``A`` [rad or m].
    omega : scalar or (n,)
        Angular frequency ω [rad/s], > 0.
    offset, phase : scalar or (n,)
        Offset [rad or m] and phase φ [rad].
    n : int, optional
        Number of joints when every argument is a scalar (default: the longest argument).
    """
    sizes = [_size(x, name) for x, name in ((amplitude, "amplitude"), (omega, "omega"), (offset, "offset"),
                                             (phase, "phase"))]
    m = as_int(n, "n", minimum=1, maximum=MAX_JOINTS) if n is not None else max(sizes)
    A = _vec(amplitude, "amplitude", m)
    w = _vec(omega, "omega", m)
    if np.any(w <= 0):
        raise InputValueError(f"omega: must be > 0, got {w.tolist()}")
    off, ph = _vec(offset, "offset", m), _vec(phase, "phase", m)
    _finite_or_raise("the sinusoid", [A * w * w, off + np.abs(A), w * MAX_MAGNITUDE + ph], amplitude=A, omega=w,
                     offset=off)
    return _Sinusoid(A, w, off, ph)


class _SquareWave(Trajectory):
    def __init__(self, A: NDArray[np.float64], P: float, q0: NDArray[np.float64], v0: NDArray[np.float64],
                 t0: float) -> None:
        self.A, self.period, self.q0, self.v0, self.t0 = A, P, q0, v0, t0
        self.n = A.size
        self.kind = "square_wave_acceleration"
        self.drift = v0 * P + A * P**2 / 4.0  # q(t + P) − q(t)

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)
        P, A, v0 = self.period, self.A, self.v0
        s = np.maximum(t - self.t0, 0.0)
        k = np.floor(s / P)
        r = (s - k * P)[:, None]
        first = r < 0.5 * P
        h = 0.5 * P
        q_h = v0 * h + 0.5 * A * h**2  # at the switch, relative to the period's start
        v_h = v0 + A * h
        dq = np.where(first, v0 * r + 0.5 * A * r**2, q_h + v_h * (r - h) - 0.5 * A * (r - h) ** 2)
        v = np.where(first, v0 + A * r, v_h - A * (r - h))
        a = np.where(first, A, -A) * np.ones_like(dq)
        q = self.q0 + k[:, None] * self.drift + dq
        before = (t < self.t0)[:, None]
        if before.any():
            q = np.where(before, self.q0, q)
            v = np.where(before, v0, v)
            a = np.where(before, 0.0, a)
        return q, v, a


def square_wave_acceleration(amplitude: ArrayLike, period: float, *, q0: ArrayLike = 0.0,
                             v0: ArrayLike | None = None, t0: float = 0.0, n: int | None = None) -> Trajectory:
    """``q̈_d`` a periodic square wave: ``+A`` over the first half of each period, ``−A`` over the
    second; ``q̇_d`` and ``q_d`` are its exact integrals (a triangle wave and piecewise parabolas).

    Over one period the velocity returns to ``v0`` and the position advances by
    ``v0 P + A P²/4``. The default ``v0 = −A P/4`` makes that zero: ``q_d`` is then periodic,
    oscillating about ``q0`` between ``q0 − A P²/32`` and ``q0 + A P²/32`` with ``q̇_d`` between
    ``∓A P/4`` (seed 000 homework 8's reference; the report does not give its constants).

    Parameters
    ----------
    amplitude : scalar or (n,)
        ``A`` [rad/s²].
    period : float
        ``P`` [s], > 0.
    q0 : scalar or (n,)
        ``q_d(t0)`` [rad].
    v0 : scalar or (n,), optional
        ``q̇_d(t0)`` [rad/s]; default ``−A P / 4`` (periodic ``q_d``).
    t0 : float
        Start time [s]; before it ``q_d = q0``, ``q̇_d = v0``, ``q̈_d = 0``.
    n : int, optional
        Number of joints when every argument is a scalar.
    """
    P = _positive(period, "period")
    sizes = [_size(amplitude, "amplitude"), _size(q0, "q0")] + ([_size(v0, "v0")] if v0 is not None else [])
    m = as_int(n, "n", minimum=1, maximum=MAX_JOINTS) if n is not None else max(sizes)
    A = _vec(amplitude, "amplitude", m)
    v = -A * P / 4.0 if v0 is None else _vec(v0, "v0", m)
    q0v = _vec(q0, "q0", m)
    with np.errstate(all="ignore"):
        _finite_or_raise("the square wave", [v, v * P + A * P**2, np.abs(v0 if v0 is not None else v) + np.abs(A) * P,
                                             q0v + np.abs(v) * P + np.abs(A) * P**2],
                         amplitude=A, period=P, v0=v, q0=q0v)
    return _SquareWave(A, P, q0v, v, _finite(t0, "t0"))


def sample(traj: Callable[[float], Reference], t: ArrayLike) -> Arrays3:
    """``(q, v, a)`` arrays ``(N, n)`` of any joint reference callable at the times ``t``."""
    if isinstance(traj, Trajectory):
        return traj.sample(t)
    refs = [traj(float(ti)) for ti in _times(t)]
    return (np.array([r.q for r in refs]), np.array([r.v for r in refs]), np.array([r.a for r in refs]))


# ----------------------------------------------------------------------------- task space


class PoseTrajectory:
    """A task-space reference ``t -> PoseReference(x_d, ẋ_d, ẍ_d, force)``.

    ``m`` is 3 (position [m]) or 6 (position then ZYZ angles [rad]); ``sample(t)`` returns
    ``(x, xd, xdd)`` each ``(N, m)``.
    """

    m: int
    t0: float = 0.0
    duration: float = 0.0
    kind: str = "pose"
    force: NDArray[np.float64] | None = None

    def sample(self, t: ArrayLike) -> Arrays3:
        raise NotImplementedError

    def __call__(self, t: float) -> PoseReference:
        x, xd, xdd = self.sample(t)
        return PoseReference.unchecked(x[0], xd[0], xdd[0], None if self.force is None else self.force.copy())

    @property
    def t_final(self) -> float:
        return self.t0 + self.duration

    def __repr__(self) -> str:
        return f"{type(self).__name__}(kind={self.kind!r}, m={self.m}, t0={self.t0:g}, duration={self.duration:g})"


def _pose_vector(x: ArrayLike, name: str, previous: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """A 3-vector, a 6-vector ``(p, ZYZ)`` or a 4×4 pose, as a position or a ``(p, ZYZ)`` vector."""
    arr = as_real_array(x, name, "a position (3,), a pose vector (6,) or a 4×4 pose")
    if arr.shape == (4, 4):
        if not np.all(np.isfinite(arr)):
            raise InputValueError(f"{name}: has non-finite entries")
        as_vector(arr[:3, 3], 3, f"{name}[:3, 3]")
        phi = _zyz_from_rotation(as_rotation(arr[:3, :3], f"{name}[:3, :3]"),
                                 None if previous is None else previous[3:])
        if previous is not None:  # the branch of the angles nearest the previous ones
            phi = previous[3:] + (phi - previous[3:] + math.pi) % (2 * math.pi) - math.pi
        return np.concatenate([arr[:3, 3], phi])
    if arr.shape not in {(3,), (6,)}:
        raise DimensionError(f"{name}: expected a position (3,), a pose vector (6,) [p; ZYZ] or a 4x4 pose, "
                             f"got shape {arr.shape}")
    return as_vector(arr, arr.size, name)


class _PoseConstant(PoseTrajectory):
    def __init__(self, x: NDArray[np.float64], force: NDArray[np.float64] | None) -> None:
        self.x, self.m, self.force, self.kind = x, x.size, force, "pose_setpoint"
        self._zero = np.zeros(self.m)

    def sample(self, t: ArrayLike) -> Arrays3:
        N = _times(t).size
        z = np.zeros((N, self.m))
        return np.tile(self.x, (N, 1)), z, z.copy()

    def __call__(self, t: float) -> PoseReference:  # noqa: ARG002 (the protocol's signature)
        return PoseReference.unchecked(self.x.copy(), self._zero.copy(), self._zero.copy(),
                             None if self.force is None else self.force.copy())


def pose_setpoint(x: ArrayLike, *, force: ArrayLike | None = None) -> PoseTrajectory:
    """A constant task-space set point.

    Parameters
    ----------
    x : (3,), (6,) or (4, 4) array_like
        Position [m], position + ZYZ angles [m, rad], or a homogeneous pose ``T_WE``.
    force : (3,) or (6,) array_like, optional
        Desired wrench ``[f; m]`` exerted by the environment on the end effector [N, N m], the sign of
        ``State.wrench`` (``docs/notation.md``; interaction control).
    """
    xv = _pose_vector(x, "x")
    f = None
    if force is not None:
        f = as_real_array(force, "force", "a wrench (3,) or (6,)")
        if f.shape not in {(3,), (6,)}:
            raise DimensionError(f"force: expected shape (3,) or (6,), got {f.shape}")
        f = as_vector(f, f.size, "force")
    return _PoseConstant(xv, f)


class _PoseLine(PoseTrajectory):
    def __init__(self, x0: NDArray[np.float64], x1: NDArray[np.float64], T: float, t0: float,
                 force: NDArray[np.float64] | None) -> None:
        self.x0, self.x1, self.duration, self.t0, self.force = x0, x1, T, t0, force
        self.m = x0.size
        self.kind = "line"

    def sample(self, t: ArrayLike) -> Arrays3:
        t = _times(t)
        T = self.duration
        tau = np.clip((t - self.t0) / T, 0.0, 1.0)[:, None]
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        sd = 30.0 * tau**2 * (1.0 - tau) ** 2 / T
        sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / T**2
        d = self.x1 - self.x0
        return self.x0 + s * d, sd * d, sdd * d


def line(x0: ArrayLike, x1: ArrayLike, T: float, *, t0: float = 0.0, force: ArrayLike | None = None) -> PoseTrajectory:
    """A straight line from ``x0`` to ``x1`` with quintic timing ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵``, ``τ = (t − t0)/T``.

    The position moves along the segment (at rest at both ends); for poses the ZYZ angles are
    interpolated with the same ``s`` (a straight line in the ``(p, φ)`` coordinates that the
    analytical-Jacobian controllers use, not the rotation geodesic). A 4×4 goal's angles are
    taken on the branch nearest the start's, so the orientation does not unwind by 2π.

    Parameters
    ----------
    x0, x1 : (3,), (6,) or (4, 4) array_like
        Start and goal: positions [m], pose vectors ``[p; ZYZ]`` or homogeneous poses (both
        of the same kind).
    T : float
        Duration [s], > 0.
    t0 : float
        Start time [s].
    force : (3,) or (6,) array_like, optional
        Desired wrench carried along (interaction control).

    Examples
    --------
    At mid-time the point is halfway along the segment at the peak speed 15/8 · L / T.

    >>> from acs.trajectory import line
    >>> traj = line([1.0, 0.0, 0.5], [1.0, 0.4, 0.5], 2.0)
    >>> ref = traj(1.0)
    >>> ref.x, ref.xd
    (array([1. , 0.2, 0.5]), array([0.   , 0.375, 0.   ]))
    >>> traj(2.0).x, traj(2.0).xd
    (array([1. , 0.4, 0.5]), array([0., 0., 0.]))
    """
    T = _positive(T, "T")
    a = _pose_vector(x0, "x0")
    b = _pose_vector(x1, "x1", previous=a if a.size == 6 else None)
    if a.size != b.size:
        raise DimensionError(f"x0 and x1 differ in kind: shapes {a.shape} and {b.shape}")
    f = None if force is None else pose_setpoint(a, force=force).force
    with np.errstate(all="ignore"):
        d = np.abs(b - a)
        _finite_or_raise("the line", [d, 10.0 * d / T, 10.0 * d / T**2], x0=a, x1=b, T=T)
    return _PoseLine(a, b, T, _finite(t0, "t0"), f)


# ----------------------------------------------------------------------------- piecewise paths


def _check_pieces(n_points: int, n_times: int, name: str) -> None:
    if n_times < 1 or n_points != n_times + 1:
        raise DimensionError(f"{name}: expected one more than the {n_times} (t0, t1) pairs of times (at least 2), "
                             f"got {n_points}")


class PiecewiseJointPath:
    """A joint reference through ``waypoints`` with a rest-to-rest [`quintic`][acs.trajectory.quintic] on each segment.

    Before the first segment the reference holds the first waypoint, between segments (and after
    the last) the waypoint reached; velocity and acceleration are zero there.

    Parameters
    ----------
    waypoints : sequence of (n,) array_like
        Joint positions [rad or m], one more than ``times``.
    times : sequence of (t0, t1)
        Start and end time [s] of the motion from waypoint i to waypoint i + 1.
    """

    def __init__(self, waypoints: Sequence[ArrayLike], times: Sequence[tuple[float, float]]) -> None:
        self.waypoints = [np.asarray(w, dtype=float) for w in waypoints]
        _check_pieces(len(self.waypoints), len(times), "waypoints")
        self.segments = [(t0, t1, quintic(a, b, t1 - t0, t0=t0))
                         for (t0, t1), a, b in zip(times, self.waypoints[:-1], self.waypoints[1:], strict=True)]

    def __call__(self, t: float) -> Reference:
        z = np.zeros_like(self.waypoints[0])
        q = self.waypoints[0]
        for i, (t0, t1, seg) in enumerate(self.segments):
            if t < t0:
                break
            if t <= t1:
                return seg(t)
            q = self.waypoints[i + 1]
        return Reference(q.copy(), z, z.copy())


class PiecewiseTaskPath:
    """A task reference through ``points`` along straight [`line`][acs.trajectory.line] segments (quintic timing).

    Before the first segment the reference holds the first point; after a segment its end point,
    at rest. Every sample carries the desired wrench ``force``.

    Parameters
    ----------
    points : sequence of (m,) array_like
        Task-space points (m = 3: position [m]; 6: position and ZYZ angles [m, rad]), one more
        than ``times``.
    times : sequence of (t0, t1)
        Start and end time [s] of the line from point i to point i + 1.
    force : (6,) array_like, optional
        Desired wrench ``[f; m]`` of the environment on the end effector [N, N m].
    """

    def __init__(self, points: Sequence[ArrayLike], times: Sequence[tuple[float, float]],
                 force: ArrayLike | None = None) -> None:
        self.points = [np.asarray(p, dtype=float) for p in points]
        _check_pieces(len(self.points), len(times), "points")
        self.segments = [(t0, t1, line(a, b, t1 - t0, t0=t0))
                         for (t0, t1), a, b in zip(times, self.points[:-1], self.points[1:], strict=True)]
        self.force = None if force is None else np.asarray(force, dtype=float)

    def __call__(self, t: float) -> PoseReference:
        x = self.points[0]
        z = np.zeros_like(x)
        out = PoseReference(x.copy(), z, z.copy(), self.force)
        for t0, _t1, seg in self.segments:
            if t >= t0:
                r = seg(t)
                out = PoseReference(r.x, r.xd, r.xdd, self.force)
        return out
