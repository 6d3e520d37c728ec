"""Batched joint-space laws: B rollouts at once on Pinocchio's parallel RNEA.

A batched controller is called once per control period by [`acs.batch.simulate_batch`][acs.batch.simulate_batch] as:

    tau = law(t, q, v, ref)        # q, v: (n, B) Fortran-ordered; ref: BatchReference; tau: (n, B)

Columns are rollouts (Pinocchio's ``rneaInParallel`` layout). Each law is the batched twin of the
single-run law of [`acs.control.joint`][acs.control.joint] and computes, column by column, the same arithmetic in
the same order, so a batched rollout equals the single run (tests/test_batch.py). Per-rollout
parameters are arrays with one row per rollout:

- gains ``kp``, ``kd`` (and ``wn``): a scalar or ``(n,)`` is shared by every rollout; ``(B, n)`` or
  ``(B, 1)`` gives each rollout its own;
- model scales (``gravity_scale``, ``mass_matrix_scale``, ``coriolis_scale``, ``zeta``): a scalar or ``(B,)``;
- ``mass_scale`` ``(B, n)``: a factor per body (the body moved by joint i, as
  [`acs.control.joint.perturbed_robot`][acs.control.joint.perturbed_robot]) and per rollout — the *controller's* model
  is wrong, the
  plant is the true arm (the way hw7 makes its "wrong matrices"). A `pinocchio.ModelPool`
  holds one model for all threads, so per-rollout masses cannot live in one pool; RNEA being linear
  in the inertial parameters, ``τ̂ = Σ_j s_j RNEA_j(q, q̇, q̈) + armature q̈`` with RNEA_j the arm with
  only body j's inertia (one pool per body, n extra parallel calls). A rollout whose scales are all
  1 takes the plain model's path, so its result never depends on the other rollouts of its chunk.

Laws: [`BatchPD`][acs.control.batch.BatchPD], [`BatchPDGravity`][acs.control.batch.BatchPDGravity] (ĝ at q, at q_d or
at a fixed configuration),
[`BatchIndependentJoint`][acs.control.batch.BatchIndependentJoint],
[`BatchInverseDynamics`][acs.control.batch.BatchInverseDynamics]; [`BatchLoop`][acs.control.batch.BatchLoop] runs any
single-run controller (task-space, interaction, adaptive laws) once per rollout behind the same
interface (a Python loop: correct, not fast).
"""
from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import DimensionError, InputValueError, as_real_array
from ..robot import Robot
from .base import Reference, State
from .joint import IndependentJoint, check_gain, inertia_mode

__all__ = ["BatchReference", "BatchPD", "BatchPDGravity", "BatchIndependentJoint", "BatchInverseDynamics",
           "BatchLoop", "batch_gain", "batch_scale"]


@dataclass(frozen=True)
class BatchReference:
    """Joint references of B rollouts: ``q``, ``v``, ``a`` each (n, B), or (n, 1) when shared."""

    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]

    def column(self, b: int) -> Reference:
        """Rollout b's [`Reference`][acs.control.base.Reference]."""
        j = 0 if self.q.shape[1] == 1 else b
        return Reference(self.q[:, j].copy(), self.v[:, j].copy(), self.a[:, j].copy())


# ---------------------------------------------------------------------------- parameter arrays


def batch_gain(value: ArrayLike, n: int, name: str, *, positive: bool = False) -> NDArray[np.float64]:
    """A gain as an ``(n, B)`` (per rollout) or ``(n, 1)`` (shared) array.

    A scalar or ``(n,)`` is shared (checked by [`acs.control.joint.check_gain`][acs.control.joint.check_gain]); ``(B,
    n)`` or
    ``(B, 1)`` gives one row per rollout.
    """
    arr = as_real_array(value, name, "numbers")  # a complex gain is refused, not run as its real part
    if arr.ndim <= 1:
        return check_gain(arr, n, name, positive=positive)[:, None].copy()
    if arr.ndim != 2 or arr.shape[1] not in (1, n):
        raise DimensionError(f"{name}: expected a scalar, ({n},), (B, {n}) or (B, 1), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{name}: gains must be finite")
    if np.any(arr < 0) or (positive and np.any(arr <= 0)):
        raise InputValueError(f"{name}: gains must be {'positive' if positive else 'non-negative'}")
    return np.asfortranarray(np.broadcast_to(arr, (arr.shape[0], n)).T)


def batch_scale(value: ArrayLike, name: str, *, positive: bool = False) -> NDArray[np.float64]:
    """A model scale as a ``(B,)`` (per rollout) or ``(1,)`` (shared) array, finite and non-negative."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1:
        raise DimensionError(f"{name}: expected a scalar or shape (B,), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or (positive and np.any(arr <= 0)):
        raise InputValueError(f"{name}: must be finite and {'positive' if positive else 'non-negative'}, "
                              f"got {arr.tolist() if arr.size <= 8 else '…'}")
    return arr


def _sizes(*arrays: NDArray[np.float64], axis: int = -1) -> int | None:
    """The common number of rollouts of per-rollout arrays (None if all are shared)."""
    sizes = {a.shape[axis] for a in arrays if a is not None and a.shape[axis] != 1}
    if len(sizes) > 1:
        raise DimensionError(f"per-rollout parameters disagree on the number of rollouts: {sorted(sizes)}")
    return sizes.pop() if sizes else None


def _pool(model: pin.Model, threads: int) -> pin.ModelPool:
    return pin.ModelPool(model, max(1, int(threads)))


class _Rnea:
    """RNEA of the controller's model over (n, B) columns, with optional per-rollout body mass scales.

    ``mass_scale`` (B, n): rollout b's model has body j's inertia × ``mass_scale[b, j]``; a rollout
    with all scales 1 is computed on the plain model (bit for bit the single-run controller's).
    """

    _zeros: NDArray[np.float64] | None = None

    def __init__(self, model: pin.Model, mass_scale: ArrayLike | None, threads: int) -> None:
        self.model = model
        self.n = model.nv
        self.threads = max(1, int(threads))
        self.pool = _pool(model, self.threads)
        self.scales: NDArray[np.float64] | None = None
        if mass_scale is not None:
            s = np.asarray(mass_scale, dtype=float)
            if s.ndim == 1:
                s = s[None, :]
            if s.ndim != 2 or s.shape[1] != self.n:
                raise DimensionError(f"mass_scale: expected shape (B, {self.n}), got {s.shape}")
            if not np.all(np.isfinite(s)) or np.any(s < 0):
                raise InputValueError("mass_scale: must be finite and non-negative")
            self.scales = s.T.copy()  # (n, B)
            self.plain = np.all(s == 1.0, axis=1)  # (B,)
            self.armature = np.array(model.armature)
            self.body_pools = []
            for j in range(self.n):  # model with only body j's inertia (the body moved by joint j)
                m = model.copy()
                m.armature = np.zeros(self.n)
                for jj in range(1, m.njoints):
                    if m.joints[jj].idx_v != j:
                        m.inertias[jj] = pin.Inertia.Zero()
                self.body_pools.append(_pool(m, self.threads))

    def set_threads(self, threads: int) -> None:
        threads = max(1, int(threads))
        if threads > self.pool.size():
            self.pool.resize(threads)
            for p in getattr(self, "body_pools", []):
                p.resize(threads)
        self.threads = threads

    @staticmethod
    def _fortran(x: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.float64]:
        if x.shape != shape:
            x = np.broadcast_to(x, shape)
        return x if x.flags.f_contiguous else np.asfortranarray(x)

    def zeros(self, B: int) -> NDArray[np.float64]:
        """A cached (n, B) zero array (read only by Pinocchio)."""
        z = getattr(self, "_zeros", None)
        if z is None or z.shape[1] != B:
            z = self._zeros = np.zeros((self.n, B), order="F")
        return z

    def __call__(self, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
        B = q.shape[1]
        shape = (self.n, B)
        q = q if q.flags.f_contiguous else np.asfortranarray(q)
        v = self._fortran(v, shape)
        a = self._fortran(a, shape)
        out = np.empty(shape, order="F")
        if self.scales is None:
            pin.rneaInParallel(self.threads, self.pool, q, v, a, out)
            return out
        plain = np.broadcast_to(self.plain, (B,))
        if plain.any():
            pin.rneaInParallel(self.threads, self.pool, q, v, a, out)
        if not plain.all():
            scales = np.broadcast_to(self.scales, (self.n, B))
            acc = self.armature[:, None] * a
            part = np.empty((self.n, B), order="F")
            for j, pool in enumerate(self.body_pools):
                pin.rneaInParallel(self.threads, pool, q, v, a, part)
                acc = acc + scales[j] * part
            out = np.where(plain, out, acc)
        return np.asfortranarray(out)

    def gravity(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        z = self.zeros(q.shape[1])
        return self(q, z, z)


class _Batched:
    """Common parts: size checks and the thread count simulate_batch asks for."""

    size: int | None = None
    n: int = 0

    def reset(self) -> None:
        """No internal state."""

    def set_threads(self, threads: int) -> None:
        for r in self._rneas():
            r.set_threads(threads)

    def _rneas(self) -> list[_Rnea]:
        return []

    def take(self, rows: slice) -> "_Batched":
        """The same law for rollouts ``rows`` only (per-rollout arrays sliced, shared ones kept):
        what simulate_batch uses to run a large batch in cache-sized blocks."""
        new = copy.copy(self)
        size = self.size
        count = None if size is None else len(range(size)[rows])

        def cut(val: Any) -> Any:
            if (size is not None and isinstance(val, np.ndarray) and val.ndim >= 1 and val.shape[-1] == size
                    and size > 1):
                return val[..., rows]
            if isinstance(val, tuple):
                return tuple(cut(x) for x in val)
            return val

        for key, val in vars(self).items():
            if isinstance(val, _Rnea):
                r = copy.copy(val)
                if size is not None and r.scales is not None and r.scales.shape[1] == size:
                    r.scales = r.scales[:, rows]
                    r.plain = r.plain[rows]
                r._zeros = None
                setattr(new, key, r)
            else:
                setattr(new, key, cut(val))
        new.size = count
        return new

    def _check(self, q: NDArray[np.float64]) -> None:
        if q.shape[0] != self.n or (self.size is not None and q.shape[1] != self.size):
            raise DimensionError(f"{type(self).__name__}: built for {self.size} rollouts of {self.n} joints, "
                                 f"got states of shape {q.shape}")


# ---------------------------------------------------------------------------- the laws


class BatchPD(_Batched):
    """``τ = Kp (q_d − q) + Kd (q̇_d − q̇)`` per rollout ([`acs.control.joint.PD`][acs.control.joint.PD]).

    Parameters
    ----------
    robot : Robot
        Only its size is used.
    kp, kd : scalar, (n,), (B, n) or (B, 1)
        Gains [N m/rad], [N m s/rad]; per rollout with a row each.
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike) -> None:
        self.robot = robot
        self.n = robot.nv
        self.kp = batch_gain(kp, self.n, "kp")
        self.kd = batch_gain(kd, self.n, "kd")
        self.size = _sizes(self.kp, self.kd)

    def feedback(self, q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        return self.kp * (ref.q - q) + self.kd * (ref.v - v)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        self._check(q)
        return self.feedback(q, v, ref)


class BatchPDGravity(BatchPD):
    """``τ = Kp e + Kd ė + s_g ĝ(q*)`` per rollout ([`acs.control.joint.PDGravity`][acs.control.joint.PDGravity]).

    Parameters
    ----------
    robot : Robot
        The controller's model.
    kp, kd : scalar, (n,), (B, n) or (B, 1)
    at : {"q", "q_d"} or (n,)
        Where ĝ is evaluated: measured q, the reference q_d(t), or a fixed configuration.
    gravity_scale : scalar or (B,)
        s_g per rollout.
    mass_scale : (B, n), optional
        Per-rollout body mass factors of the controller's model (see the module).
    threads : int
        Threads of the parallel RNEA (simulate_batch sets its own).
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, at: str | ArrayLike = "q",
                 gravity_scale: ArrayLike = 1.0, mass_scale: ArrayLike | None = None, threads: int = 1) -> None:
        super().__init__(robot, kp, kd)
        self.gravity_scale = batch_scale(gravity_scale, "gravity_scale")
        self.rnea = _Rnea(robot.model, mass_scale, threads)
        sizes = [self.size, None if self.gravity_scale.size == 1 else self.gravity_scale.size,
                 None if self.rnea.scales is None or self.rnea.scales.shape[1] == 1 else self.rnea.scales.shape[1]]
        found = {s for s in sizes if s is not None}
        if len(found) > 1:
            raise DimensionError(f"BatchPDGravity: per-rollout parameters disagree on the number of rollouts: "
                                 f"{sorted(found)}")
        self.size = found.pop() if found else None
        self._g_fixed: NDArray[np.float64] | None = None
        if isinstance(at, str):
            if at not in ("q", "q_d"):
                raise InputValueError(f"at: expected 'q', 'q_d' or a configuration, got {at!r}")
            self.at = at
        else:
            self.at = "fixed"
            q_fixed = robot.check_q(at, "at")
            B = self.size or 1
            g = self.rnea.gravity(np.asfortranarray(np.repeat(q_fixed[:, None], B, axis=1)))
            self._g_fixed = self.gravity_scale * g

    def _rneas(self) -> list[_Rnea]:
        return [self.rnea]

    def gravity_term(self, q: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        """``s_g ĝ(q*)`` (n, B) [N m]."""
        if self._g_fixed is not None:
            return self._g_fixed
        qs = q if self.at == "q" else np.broadcast_to(ref.q, q.shape)
        return self.gravity_scale * self.rnea.gravity(qs)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        self._check(q)
        return self.feedback(q, v, ref) + self.gravity_term(q, ref)


class BatchIndependentJoint(_Batched):
    """Seed 002's independent joint control per rollout
    ([`acs.control.joint.IndependentJoint`][acs.control.joint.IndependentJoint]).

    ``τ = K u``, ``u = Kp e + Kv ė``, ``Kp = ωn² J_eff / K``, ``Kv = (2 ζ ωn J_eff − B_eff) / K``,
    ``J_eff = r² J_m + d_ii(q*)``. The diagonal d_ii of the controller's B(q) comes from n parallel
    RNEA calls, ``B e_i = RNEA(q, 0, e_i) − g(q)`` (the single run uses CRBA: equal to rounding).

    Parameters
    ----------
    robot : Robot
    wn : scalar, (n,), (B, n) or (B, 1)
        ωn [rad/s] per rollout.
    zeta : scalar or (B,)
    rotor_inertia, gear_ratio, motor_constant, viscous : (n,), optional
        As the single-run law (defaults from ``robot.motors``).
    inertia_at : {"q", "q_d"} or (n,)
    """

    def __init__(self, robot: Robot, *, wn: ArrayLike = 10 * math.pi, zeta: ArrayLike = 1.0,
                 rotor_inertia: ArrayLike | None = None, gear_ratio: ArrayLike | None = None,
                 motor_constant: ArrayLike | None = None, viscous: ArrayLike | None = None,
                 inertia_at: str | ArrayLike = "q", threads: int = 1) -> None:
        single = IndependentJoint(robot, rotor_inertia=rotor_inertia, gear_ratio=gear_ratio,
                                  motor_constant=motor_constant, viscous=viscous)  # validates the motor data
        self.robot = robot
        n = self.n = robot.nv
        self.wn = batch_gain(wn, n, "wn", positive=True)
        self.zeta = batch_scale(zeta, "zeta")
        self.size = _sizes(self.wn, self.zeta[None, :])
        self.reflected_inertia = single.reflected_inertia[:, None]
        self.motor_constant = single.motor_constant[:, None]
        self.viscous = single.viscous[:, None]
        self.armature = np.array(robot.model.armature)[:, None]
        self.rnea = _Rnea(robot.model, None, threads)
        self._fixed: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.inertia_at, qf = inertia_mode(robot, inertia_at)
        if qf is not None:
            self._fixed = self.gains(np.asfortranarray(np.repeat(qf[:, None], self.size or 1, axis=1)))

    def _rneas(self) -> list[_Rnea]:
        return [self.rnea]

    def mass_matrix_diagonal(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """``diag B(q)`` (n, B) of the controller's model (armature included, as ``pin.crba``)."""
        n, B = q.shape
        z = np.zeros((n, B), order="F")
        g = self.rnea(q, z, z)
        out = np.empty((n, B))
        e = np.zeros((n, B), order="F")
        for i in range(n):
            e[:] = 0.0
            e[i] = 1.0
            out[i] = self.rnea(q, z, e)[i] - g[i]
        return out

    def effective_inertia(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """``J_eff = r² J_m + d_ii(q)`` (n, B) [kg m²]."""
        return self.reflected_inertia + self.mass_matrix_diagonal(q) - self.armature

    def gains(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        J = self.effective_inertia(q)
        kp = self.wn**2 * J / self.motor_constant
        kv = (2.0 * self.zeta * self.wn * J - self.viscous) / self.motor_constant
        if np.any(kv < 0):
            raise InputValueError("BatchIndependentJoint: B_eff exceeds 2 ζ ωn J_eff (Kv would be negative)")
        return kp, kv

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        self._check(q)
        if self._fixed is not None:
            kp, kv = self._fixed
        else:
            kp, kv = self.gains(q if self.inertia_at == "q" else np.asfortranarray(np.broadcast_to(ref.q, q.shape)))
        u = kp * (ref.q - q) + kv * (ref.v - v)
        return self.motor_constant * u


class BatchInverseDynamics(_Batched):
    """Joint-space inverse dynamics per rollout
    ([`acs.control.joint.InverseDynamics`][acs.control.joint.InverseDynamics]).

    ``τ = s_B B̂ y + s_C Ĉ q̇ + s_g ĝ + F̂ q̇``, ``y = q̈_d + Kd ė + Kp e``; a rollout with
    s_B = s_C = s_g = 1 takes one RNEA ``RNEA(q, q̇, y)``, the others three
    (``ĝ = RNEA(q, 0, 0)``, ``B̂ y = RNEA(q, 0, y) − ĝ``, ``Ĉ q̇ = RNEA(q, q̇, 0) − ĝ``).

    Parameters
    ----------
    robot : Robot
        The controller's model.
    kp, kd : scalar, (n,), (B, n) or (B, 1)
    mass_matrix_scale, coriolis_scale, gravity_scale : scalar or (B,)
    armature : (n,), optional
        Reflected rotor inertia added to B̂ [kg m²].
    viscous : (n,), (B, n) or (B, 1), optional
        F̂ [N m s/rad] (per rollout allowed: hw7 scales it with n).
    mass_scale : (B, n), optional
        Per-rollout body mass factors of the controller's model.
    """

    def __init__(self, robot: Robot, kp: ArrayLike, kd: ArrayLike, *, mass_matrix_scale: ArrayLike = 1.0,
                 coriolis_scale: ArrayLike = 1.0, gravity_scale: ArrayLike = 1.0, armature: ArrayLike | None = None,
                 viscous: ArrayLike | None = None, mass_scale: ArrayLike | None = None, threads: int = 1) -> None:
        self.robot = robot
        n = self.n = robot.nv
        self.kp = batch_gain(kp, n, "kp")
        self.kd = batch_gain(kd, n, "kd")
        self.s_B = batch_scale(mass_matrix_scale, "mass_matrix_scale")
        self.s_C = batch_scale(coriolis_scale, "coriolis_scale")
        self.s_g = batch_scale(gravity_scale, "gravity_scale")
        self.viscous = batch_gain(0.0 if viscous is None else viscous, n, "viscous")
        model = robot.model.copy()
        if armature is not None:
            model.armature = np.array(model.armature) + check_gain(armature, n, "armature")
        self.model = model
        self.rnea = _Rnea(model, mass_scale, threads)
        ms = None if self.rnea.scales is None else self.rnea.scales
        self.size = _sizes(self.kp, self.kd, self.s_B[None, :], self.s_C[None, :], self.s_g[None, :], self.viscous,
                           *([ms] if ms is not None else []))
        self._nominal = (self.s_B == 1.0) & (self.s_C == 1.0) & (self.s_g == 1.0)
        self._has_viscous = bool(self.viscous.any())

    def _rneas(self) -> list[_Rnea]:
        return [self.rnea]

    def outer_loop(self, q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        """``y = q̈_d + Kd ė + Kp e`` (n, B) [rad/s²]."""
        return ref.a + self.kd * (ref.v - v) + self.kp * (ref.q - q)

    def __call__(self, t: float,  # noqa: ARG002 (the protocol's signature)
                 q: NDArray[np.float64], v: NDArray[np.float64], ref: BatchReference) -> NDArray[np.float64]:
        self._check(q)
        y = np.asfortranarray(np.broadcast_to(self.outer_loop(q, v, ref), q.shape))
        nominal = np.broadcast_to(self._nominal, (q.shape[1],))
        if nominal.all():
            tau = self.rnea(q, v, y)
        else:
            tau_nominal = self.rnea(q, v, y) if nominal.any() else None
            z = np.zeros(q.shape, order="F")
            g = self.rnea(q, z, z)
            By = self.rnea(q, z, y) - g
            Cv = self.rnea(q, v, z) - g
            scaled = self.s_B * By + self.s_C * Cv + self.s_g * g
            tau = scaled if tau_nominal is None else np.where(nominal, tau_nominal, scaled)
        if self._has_viscous:
            tau = tau + self.viscous * v
        return tau


class BatchLoop(_Batched):
    """Any single-run controllers (one per rollout) behind the batched interface: a Python loop.

    For the laws without a batched twin (task-space, interaction, adaptive). Each controller keeps
    its own state; ``reset()`` resets all.
    """

    def __init__(self, controllers: Sequence[Any]) -> None:
        self.controllers = list(controllers)
        if not self.controllers:
            raise InputValueError("BatchLoop: needs at least one controller")
        first = self.controllers[0]
        robot = getattr(first, "robot", None)
        self.n = robot.nv if robot is not None else 0
        self.size = len(self.controllers)

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()

    def _check(self, q: NDArray[np.float64]) -> None:
        if q.shape[1] != self.size:
            raise DimensionError(f"BatchLoop: built for {self.size} rollouts, got states of shape {q.shape}")

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Any) -> NDArray[np.float64]:
        self._check(q)
        n, B = q.shape
        out = np.empty((n, B), order="F")
        refs = ref if isinstance(ref, list) else None
        for b, c in enumerate(self.controllers):
            r = refs[b] if refs is not None else ref.column(b)
            out[:, b] = c(t, State(q[:, b].copy(), v[:, b].copy()), r)
        return out


def default_threads() -> int:
    """The cores here (``os.sched_getaffinity`` where available)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
