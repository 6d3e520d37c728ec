"""Inverse kinematics: closed forms returning *all* solutions, and damped least squares.

``ik(robot, target)`` solves in closed form for the three arms of the reports and returns every
solution inside the joint limits:

* **rrr** (seed 000, position only): two shoulder branches (``θ1`` and ``θ1 + π``, the radial
  reach ``r = l2 + l3 c2 + l4 c23`` taking the sign ``±√(x² + y²)``) times two elbow branches
  (``θ3 = ±acos``): up to 4 solutions.
* **rpr** (seed 001, position only): ``w = 0.4 + 0.16 cos q3 > 0`` always, so
  ``q1 = atan2(z − 0.15, x)`` is unique (the report's ``arctan((z − 0.15)/x)`` is wrong for
  ``x < 0``); ``cos q3 = (√(x² + (z − 0.15)²) − 0.4)/0.16`` (no division by ``sin q1``, which
  the report's (10) needs); ``q3 = ±acos``; ``q2 = 0.16 sin q3 − 0.3 − y``: up to 2 solutions.
* **irb1600** (seed 002, full pose, spherical wrist): 2 shoulder × 2 elbow × 2 wrist = up to
  8 solutions, then filtered by the joint limits; joints whose range exceeds 2π (J4 ±200°,
  J6 ±400°) take the 2π multiple nearest ``q_ref`` (or the principal value), or every multiple
  inside the limits with ``all_turns=True``.

The derivations are in ``docs/kinematics.md``. Every candidate is checked by forward
kinematics through Pinocchio (an independent path from the DH algebra used to derive it) and
kept only if its residual is below ``tol``.

``ik_numeric(robot, target, q0)`` is damped least squares (Levenberg–Marquardt with an
adaptive damping, joint limits by clamping and an active set) for any URDF, position-only or
full pose, with seeded random restarts.

Neither function returns NaN: an unreachable target gives an empty [`IKResult`][acs.ik.IKResult] with a
``reason`` (and a ``UserWarning``); solutions dropped for joint limits give a warning.
"""
from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .checks import exceeds, worst
from .errors import (
    DimensionError,
    InputValueError,
    UnreachableError,
    as_bool,
    as_int,
    as_positive,
    as_real_array,
    as_rotation,
    as_vector,
    unknown_name,
)
from .kinematics import _wrap_angle, frame_id
from .robot import Robot
from .robots.dh import ArmDefinition
from .task_space import ROW_NAMES, TaskKinematics, _pose_error, target_on_rows, task_rows

#: residual below which a closed-form candidate is accepted [m and rad]
CLOSED_FORM_TOL = 1e-9
#: two solutions closer than this (max-norm, rad or m) are the same
DUPLICATE_TOL = 1e-7
#: below this, a sine or a distance is treated as zero (singular branch) [rad or m]
SINGULAR_TOL = 1e-9

TWO_PI = 2.0 * math.pi
#: most iterations per start and random restarts [`ik_numeric`][acs.ik.ik_numeric] accepts (beyond: minutes of run time)
MAX_ITERATIONS = 100_000
MAX_RESTARTS = 10_000


@dataclass
class IKResult:
    """Solutions of an inverse kinematics problem.

    Attributes
    ----------
    solutions : ndarray, shape (k, nq)
        Joint configurations [rad, m], inside the joint limits, sorted by distance to ``q_ref``
        (Euclidean, in joint space). ``k = 0`` when there is none.
    residuals : ndarray, shape (k,)
        ``max(position_error, rotation_error)`` of each solution: FK residual [m, rad].
    position_errors, rotation_errors : ndarray, shape (k,)
        ``‖p(q) − p*‖`` [m] and the angle of ``R*ᵀ R(q)`` [rad] (``nan``-free; the rotation error
        is 0 for position-only targets).
    reason : str
        Why ``solutions`` is empty (``"unreachable: …"``, ``"outside joint limits: …"``,
        ``"did not converge: …"``); empty string otherwise.
    method : str
        ``"closed-form rrr"``, ``"closed-form irb1600"``, ``"numeric"``, …
    mode : str
        ``"pose"`` (position and orientation) or ``"position"``.
    n_candidates : int
        Number of distinct solutions before the joint-limit filter (closed form; for the
        numeric solver the number of converged starts).
    rejected : ndarray, shape (m, nq)
        Candidates that satisfy the kinematics but violate the joint limits.
    notes : list of str
        Singular cases (a free joint, a wrist singularity), orientation ignored, …
    iterations : int
        Iterations used (numeric solver only).
    """

    solutions: NDArray[np.float64]
    residuals: NDArray[np.float64]
    position_errors: NDArray[np.float64]
    rotation_errors: NDArray[np.float64]
    reason: str = ""
    method: str = ""
    mode: str = "pose"
    n_candidates: int = 0
    rejected: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    notes: list[str] = field(default_factory=list)
    iterations: int = 0

    def __len__(self) -> int:
        return int(self.solutions.shape[0])

    def __bool__(self) -> bool:
        return len(self) > 0

    @property
    def best(self) -> NDArray[np.float64] | None:
        """The solution nearest ``q_ref`` (``None`` if there is none)."""
        return self.solutions[0].copy() if len(self) else None

    @property
    def max_residual(self) -> float:
        """Largest FK residual among the solutions (0 when empty) [m, rad]."""
        return float(self.residuals.max()) if len(self) else 0.0

    def as_dict(self) -> dict[str, Any]:
        """The result as JSON-ready data: ``method``, ``mode``, ``solutions``, ``residuals``,
        ``n_candidates``, ``rejected``, ``reason``, ``notes`` and ``max_residual`` (arrays as lists)."""
        return {"method": self.method, "mode": self.mode, "solutions": self.solutions.tolist(),
                "residuals": self.residuals.tolist(), "n_candidates": self.n_candidates,
                "rejected": self.rejected.tolist(), "reason": self.reason, "notes": list(self.notes),
                "max_residual": self.max_residual}

    def __repr__(self) -> str:
        head = f"IKResult({self.method or 'ik'}, {self.mode}: {len(self)} solution{'s' if len(self) != 1 else ''}"
        if not len(self):
            return head + (f"; {self.reason}" if self.reason else "") + ")"
        best = ", ".join(f"{x:.4g}" for x in self.solutions[0])
        rejected = int(self.rejected.shape[0]) if self.rejected.ndim == 2 else 0
        return (head + (f" (+{rejected} outside the limits)" if rejected else "")
                + f", best q = ({best}), max residual {self.max_residual:.1e})")


# ------------------------------------------------------------------------------- targets


@dataclass(frozen=True)
class _Target:
    p: NDArray[np.float64]
    R: NDArray[np.float64] | None  # None: position only


def _parse_target(target: ArrayLike) -> _Target:
    """A 4×4 homogeneous pose or a 3-vector position (world frame, m)."""
    arr = as_real_array(target, "target", "a 4×4 pose or a 3-vector position")
    if arr.shape == (4, 4):
        if not np.all(np.isfinite(arr)):
            raise InputValueError("target: the pose has non-finite entries")
        as_vector(arr[:3, 3], 3, "target position")
        R = as_rotation(arr[:3, :3], "target rotation", tol=None)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or abs(np.linalg.det(R) - 1.0) > 1e-6:
            raise InputValueError("target: the 3×3 block of the pose is not a rotation matrix")
        if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0], atol=1e-12):
            raise InputValueError("target: the last row of a homogeneous pose must be [0, 0, 0, 1]")
        # re-orthonormalise (a target typed with 4 digits is not exactly orthogonal)
        u, _, vt = np.linalg.svd(R)
        return _Target(arr[:3, 3].copy(), u @ vt)
    if arr.size == 3 and arr.ndim <= 2:
        return _Target(as_vector(arr, 3, "target"), None)
    raise DimensionError(f"target: expected a 4×4 pose or a 3-vector position, got shape {arr.shape}")


def _rotation_angle(R: NDArray[np.float64]) -> float:
    """Angle [rad] of a rotation matrix, accurate near 0 and π."""
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = 0.5 * (np.trace(R) - 1.0)
    return float(math.atan2(s, c))


def _errors(robot: Robot, q: NDArray[np.float64], tgt: _Target, data: pin.Data,
            fid: int) -> tuple[float, float]:
    pin.forwardKinematics(robot.model, data, q)
    M = pin.updateFramePlacement(robot.model, data, fid)
    ep = float(np.linalg.norm(np.asarray(M.translation) - tgt.p))
    er = 0.0 if tgt.R is None else _rotation_angle(tgt.R.T @ np.asarray(M.rotation))
    return ep, er


# ------------------------------------------------------------------------------- closed forms


def _require(cond: bool, robot: Robot, what: str) -> None:
    if not cond:
        raise InputValueError(f"{robot.name}: no closed-form IK: the DH table does not have the expected "
                              f"structure ({what}); use ik_numeric")


def _clip_unit(c: float) -> float | None:
    """``c`` clipped to [−1, 1] if it is within rounding of it, else None (no real angle)."""
    if c > 1.0 + 1e-12 or c < -1.0 - 1e-12:
        return None
    return max(-1.0, min(1.0, c))


def _definition(robot: Robot) -> ArmDefinition:
    """The DH definition behind a closed form (only shipped DH arms have one)."""
    if robot.definition is None:
        raise unknown_name("arm with a closed-form IK", robot.name, _CLOSED_FORMS)
    return robot.definition


def _ee_offset(robot: Robot) -> NDArray[np.float64]:
    return np.array(_definition(robot).ee, dtype=float)


def _rrr_candidates(robot: Robot, tgt: _Target, q_free: NDArray[np.float64],
                    notes: list[str]) -> tuple[list[NDArray[np.float64]], str]:
    rows = _definition(robot).rows
    _require(len(rows) == 4 and rows[0].joint == "fixed" and all(r.joint == "revolute" for r in rows[1:]),
             robot, "one fixed row then three revolute rows")
    r0, r1, r2, r3 = rows
    _require(abs(r0.a) < 1e-12 and abs(r0.alpha) < 1e-12 and abs(r0.theta - math.pi / 2) < 1e-12, robot,
             "row 0-1 = (0, 0, l1, π/2)")
    _require(abs(r1.alpha - math.pi / 2) < 1e-12 and abs(r1.d) < 1e-12 and abs(r1.theta) < 1e-12, robot,
             "row 1-2 = (l2, π/2, 0, θ1)")
    _require(all(abs(r.alpha) < 1e-12 and abs(r.d) < 1e-12 and abs(r.theta) < 1e-12 for r in (r2, r3)), robot,
             "rows 2-3, 3-4 planar (l, 0, 0, θ)")
    E = _ee_offset(robot)
    _require(np.allclose(E[:3, 3], 0.0), robot, "end effector at the origin of frame 4")
    l1, l2, l3, l4 = r0.d, r1.a, r2.a, r3.a
    x, y, z = tgt.p
    rho = math.hypot(x, y)
    # x = −sin θ1 · r, y = cos θ1 · r with r = l2 + l3 c2 + l4 c23 (signed radial reach)
    if rho < SINGULAR_TOL:
        notes.append("target on the axis of joint 1: θ1 is arbitrary (infinitely many solutions); "
                     f"θ1 set to {q_free[0]:.6g} rad (q_ref)")
        shoulders = [(q_free[0], 0.0)]
    else:
        t1 = math.atan2(-x, y)
        shoulders = [(t1, rho), (t1 + math.pi, -rho)]
    h = z - l1
    out: list[NDArray[np.float64]] = []
    reach = []
    for t1, r in shoulders:
        a = r - l2
        c3 = (a * a + h * h - l3 * l3 - l4 * l4) / (2.0 * l3 * l4)
        reach.append(math.hypot(a, h))
        c3 = _clip_unit(c3)
        if c3 is None:
            continue
        for sign in (1.0, -1.0):
            t3 = sign * math.acos(c3)
            s3 = math.sin(t3)
            t2 = math.atan2(h, a) - math.atan2(l4 * s3, l3 + l4 * c3)
            out.append(np.array([t1, t2, t3]))
    if not out:
        return out, (f"unreachable: the target is {min(reach, key=lambda d: abs(d - (l3 + l4) / 2)):.6g} m from "
                     f"joint 2's axis on the nearest shoulder branch; links 3 and 4 reach only "
                     f"[{abs(l3 - l4):.6g}, {l3 + l4:.6g}] m")
    return out, ""


def _rpr_candidates(robot: Robot, tgt: _Target,
                    q_free: NDArray[np.float64],  # noqa: ARG001 (one signature for every closed form)
                    notes: list[str],  # noqa: ARG001 (one signature for every closed form)
                    ) -> tuple[list[NDArray[np.float64]], str]:
    rows = _definition(robot).rows
    _require(len(rows) == 4 and [r.joint for r in rows] == ["fixed", "revolute", "prismatic", "revolute"],
             robot, "fixed, revolute, prismatic, revolute rows")
    r0, r1, r2, r3 = rows
    _require(abs(r0.alpha - math.pi / 2) < 1e-12 and abs(r0.a) < 1e-12 and abs(r0.theta) < 1e-12, robot,
             "row 0 = (0, π/2, d0, 0)")
    _require(abs(r1.alpha) < 1e-12 and abs(r1.d) < 1e-12 and abs(r1.theta) < 1e-12, robot, "row 1 = (a1, 0, 0, q1)")
    _require(abs(r2.a) < 1e-12 and abs(r2.alpha + math.pi / 2) < 1e-12 and abs(r2.theta) < 1e-12, robot,
             "row 2 = (0, −π/2, d2 + q2, 0)")
    _require(abs(r3.alpha) < 1e-12 and abs(r3.d) < 1e-12 and abs(r3.theta) < 1e-12, robot, "row 3 = (a3, 0, 0, q3)")
    E = _ee_offset(robot)
    _require(np.allclose(E[:3, 3], 0.0), robot, "end effector at the origin of frame 3")
    d0, a1, d2, a3 = r0.d, r1.a, r2.d, r3.a
    _require(a1 > a3 > 0, robot, "a1 > a3 > 0 (so that a1 + a3 cos q3 > 0)")
    x, y, z = tgt.p
    # x = cos q1 · w, z − d0 = sin q1 · w, with w = a1 + a3 cos q3 ∈ [a1 − a3, a1 + a3] > 0
    zz = z - d0
    w = math.hypot(x, zz)
    c3 = _clip_unit((w - a1) / a3)
    if c3 is None:
        return [], (f"unreachable: the target is {w:.6g} m from joint 1's axis; the arm reaches only "
                    f"[{a1 - a3:.6g}, {a1 + a3:.6g}] m")
    q1 = math.atan2(zz, x)
    out = []
    for sign in (1.0, -1.0):
        q3 = sign * math.acos(c3)
        q2 = a3 * math.sin(q3) - d2 - y
        out.append(np.array([q1, q2, q3]))
    return out, ""


def _irb_candidates(robot: Robot, tgt: _Target, q_free: NDArray[np.float64],
                    notes: list[str]) -> tuple[list[NDArray[np.float64]], str]:
    rows = _definition(robot).rows
    _require(len(rows) == 6 and all(r.joint == "revolute" for r in rows), robot, "six revolute rows")
    r = rows
    ok = (abs(r[0].alpha + math.pi / 2) < 1e-12 and abs(r[0].theta) < 1e-12
          and abs(r[1].alpha) < 1e-12 and abs(r[1].d) < 1e-12 and abs(r[1].theta + math.pi / 2) < 1e-12
          and abs(r[2].a) < 1e-12 and abs(r[2].alpha + math.pi / 2) < 1e-12 and abs(r[2].d) < 1e-12
          and abs(r[2].theta) < 1e-12
          and abs(r[3].a) < 1e-12 and abs(r[3].alpha - math.pi / 2) < 1e-12 and abs(r[3].theta) < 1e-12
          and abs(r[4].a) < 1e-12 and abs(r[4].alpha + math.pi / 2) < 1e-12 and abs(r[4].d) < 1e-12
          and abs(r[4].theta) < 1e-12
          and abs(r[5].a) < 1e-12 and abs(r[5].alpha) < 1e-12 and abs(r[5].theta) < 1e-12)
    _require(ok, robot, "ABB-style elbow arm with a spherical wrist")
    d1, a1, a2, d4, d6 = r[0].d, r[0].a, r[1].a, r[3].d, r[5].d
    if tgt.R is None:
        raise InputValueError(f"{robot.name}: a 6-DoF arm needs a 4×4 target pose for the closed-form IK "
                              "(for a position only, use ik_numeric(..., position_only=True))")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = tgt.R, tgt.p
    T6 = T @ np.linalg.inv(_ee_offset(robot))  # pose of DH frame 6
    R6, p6 = T6[:3, :3], T6[:3, 3]
    pw = p6 - d6 * R6[:, 2]  # wrist centre
    xw, yw, zw = pw
    rho = math.hypot(xw, yw)
    # radial r = a1 + a2 s2 + d4 c23, height h = d1 + a2 c2 − d4 s23 in the plane of q1
    if rho < SINGULAR_TOL:
        notes.append("wrist centre on the axis of joint 1 (shoulder singularity): q1 is arbitrary; "
                     f"q1 set to {q_free[0]:.6g} rad (q_ref)")
        shoulders = [(q_free[0], 0.0)]
    else:
        t1 = math.atan2(yw, xw)
        shoulders = [(t1, rho), (t1 + math.pi, -rho)]
    v = zw - d1
    out: list[NDArray[np.float64]] = []
    dists = []
    for q1, rr in shoulders:
        u = rr - a1
        D2 = u * u + v * v
        dists.append(math.sqrt(D2))
        # D² = a2² + d4² − 2 a2 d4 sin q3
        s3 = _clip_unit((a2 * a2 + d4 * d4 - D2) / (2.0 * a2 * d4))
        if s3 is None:
            continue
        base = math.asin(s3)
        for q3 in (base, math.pi - base):
            A = a2 - d4 * math.sin(q3)
            B = d4 * math.cos(q3)
            q2 = math.atan2(A * u - B * v, A * v + B * u)
            # wrist: R_6^3 = Rz(q4) Ry(−q5) Rz(q6)
            q123 = np.array([q1, q2, q3])
            H = np.eye(4)
            for row, qi in zip(r[:3], q123):
                H = H @ row.transform(qi)
            M = H[:3, :3].T @ R6
            s5 = math.hypot(M[0, 2], M[1, 2])
            c5 = M[2, 2]
            if s5 < SINGULAR_TOL:
                # M = Rz(q4 + q6) (c5 = 1) or Rz(q4) Ry(±π) Rz(q6) = ... (c5 = −1): only q4 ± q6 defined
                q4 = q_free[3]
                if c5 > 0:
                    q5 = 0.0
                    q6 = math.atan2(M[1, 0], M[0, 0]) - q4
                else:
                    q5 = math.pi
                    # Rz(q4) Ry(−π) Rz(q6) = [[−c(q4−q6), −s(q4−q6), 0], [−s(q4−q6), c(q4−q6), 0], [0, 0, −1]]
                    q6 = q4 - math.atan2(-M[1, 0], -M[0, 0])
                note = (f"wrist singular (q5 = {q5:.3g}): only q4 {'+' if c5 > 0 else '−'} q6 is defined; "
                        f"q4 set to {q4:.6g} rad (q_ref)")
                if note not in notes:
                    notes.append(note)
                out.append(np.array([q1, q2, q3, q4, q5, float(_wrap_angle(q6))]))
                continue
            for sgn in (1.0, -1.0):
                q5 = sgn * math.atan2(s5, c5)
                s5s = math.sin(q5)
                q4 = math.atan2(-M[1, 2] / s5s, -M[0, 2] / s5s)
                q6 = math.atan2(-M[2, 1] / s5s, M[2, 0] / s5s)
                out.append(np.array([q1, q2, q3, q4, q5, q6]))
    if not out:
        return out, (f"unreachable: the wrist centre is {min(dists, key=lambda d: abs(d - a2)):.6g} m from joint 2's "
                     f"axis on the nearest shoulder branch; the upper arm and forearm reach only "
                     f"[{abs(a2 - d4):.6g}, {a2 + d4:.6g}] m")
    return out, ""


_CLOSED_FORMS = {"rrr": (_rrr_candidates, "position"), "rpr": (_rpr_candidates, "position"),
                 "irb1600": (_irb_candidates, "pose")}


def has_closed_form(robot: Robot) -> bool:
    """True if [`ik`][acs.ik.ik] can solve ``robot`` in closed form."""
    return robot.definition is not None and robot.definition.name in _CLOSED_FORMS


def _turn_variants(robot: Robot, q: NDArray[np.float64], q_ref: NDArray[np.float64] | None,
                   all_turns: bool) -> list[NDArray[np.float64]]:
    """The 2π multiples of ``q``'s revolute joints inside the limits.

    With ``all_turns`` every combination; otherwise per joint the multiple nearest ``q_ref``
    (or the principal value in (−π, π] if inside the limits, else the one nearest 0).
    Returns an empty list if some joint has no multiple inside its limits.
    """
    lo, hi = robot.lower, robot.upper
    types = robot.joint_types
    choices = []
    for j, qj in enumerate(q):
        if types[j] != "revolute":
            choices.append([qj] if lo[j] - 1e-9 <= qj <= hi[j] + 1e-9 else [])
            continue
        base = float(_wrap_angle(qj))
        if not (math.isfinite(lo[j]) and math.isfinite(hi[j])) or hi[j] - lo[j] > 8 * TWO_PI:
            # unlimited (continuous) joint: the multiple nearest q_ref, else the principal value
            k = round((q_ref[j] - base) / TWO_PI) if q_ref is not None else 0
            choices.append([base + k * TWO_PI])
            continue
        kmin = math.ceil((lo[j] - 1e-9 - base) / TWO_PI)
        kmax = math.floor((hi[j] + 1e-9 - base) / TWO_PI)
        cands = [base + k * TWO_PI for k in range(kmin, kmax + 1)]
        if not cands:
            choices.append([])
            continue
        cands = [min(max(c, lo[j]), hi[j]) for c in cands]  # rounding at a limit
        if not all_turns:
            target = q_ref[j] if q_ref is not None else 0.0
            cands = [min(cands, key=lambda c: (abs(c - target), abs(c)))]
        choices.append(cands)
    if any(not c for c in choices):
        return []
    return [np.array(c) for c in itertools.product(*choices)]


def _dedupe(qs: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    out: list[NDArray[np.float64]] = []
    for q in qs:
        if not any(np.max(np.abs(q - p)) < DUPLICATE_TOL for p in out):
            out.append(q)
    return out


def _empty_result(nq: int, **kw) -> IKResult:
    z = np.zeros(0)
    return IKResult(np.zeros((0, nq)), z, z.copy(), z.copy(), rejected=np.zeros((0, nq)), **kw)


def _finish(robot: Robot, sols: list[NDArray[np.float64]], errs: list[tuple[float, float]],
            q_ref: NDArray[np.float64] | None, *, mode: str, **kw) -> IKResult:
    ref = q_ref if q_ref is not None else np.zeros(robot.nq)
    order = sorted(range(len(sols)), key=lambda i: (float(np.linalg.norm(sols[i] - ref)), tuple(sols[i])))
    S = np.array([sols[i] for i in order]).reshape(len(sols), robot.nq)
    ep = np.array([errs[i][0] for i in order])
    er = np.array([errs[i][1] for i in order])
    # position-only: the residual is the position error (the rotation error is informative)
    res = (np.maximum(ep, er) if mode == "pose" else ep.copy()) if len(sols) else np.zeros(0)
    return IKResult(S, res, ep, er, mode=mode, **kw)


def ik(robot: Robot, target: ArrayLike, *, q_ref: ArrayLike | None = None, all_turns: bool = False,
       method: Literal["auto", "closed", "numeric"] = "auto", tol: float = CLOSED_FORM_TOL,
       warn: bool = True, **numeric_kwargs) -> IKResult:
    """All inverse-kinematics solutions of the end effector for ``target``.

    Parameters
    ----------
    robot : Robot
    target : array_like
        A 4×4 pose ``T_WE`` of the end-effector frame in the world [m], or a 3-vector position
        [m]. The 3-DoF arms (rrr, rpr) are solved for the position only; a 4×4 target's
        orientation is then ignored (noted in ``notes``; ``rotation_errors`` still reports it).
    q_ref : array_like, optional
        Reference configuration: solutions are sorted by distance to it, 2π multiples chosen
        nearest to it, and a free joint at a singularity takes its value (default: zeros).
    all_turns : bool
        Return every 2π multiple inside the limits of the joints whose range exceeds 2π
        (IRB1600 J4, J6) instead of the one nearest ``q_ref``.
    method : {"auto", "closed", "numeric"}
        ``auto``: closed form for rrr / rpr / irb1600, [`ik_numeric`][acs.ik.ik_numeric] otherwise.
    tol : float
        FK residual a closed-form solution must meet [m, rad].
    warn : bool
        Issue a ``UserWarning`` for an empty result, for solutions dropped at the joint limits
        and for singular targets.
    **numeric_kwargs
        Passed to [`ik_numeric`][acs.ik.ik_numeric] when it is used.

    Returns
    -------
    IKResult

    Examples
    --------
    The RRR arm reaches a position with the elbow up or down; each solution's forward kinematics
    puts the end effector at the target.

    >>> import numpy as np, acs
    >>> from acs.ik import ik
    >>> from acs.kinematics import fk
    >>> robot = acs.load("rrr")
    >>> target = fk(robot, [0.0, np.pi / 4, -np.pi / 2])[:3, 3]
    >>> res = ik(robot, target)
    >>> res.method, res.solutions.shape
    ('closed-form rrr', (2, 3))
    >>> np.round(res.solutions, 4) + 0.0
    array([[ 0.    ,  0.7854, -1.5708],
           [ 0.    , -1.3651,  1.5708]])
    >>> all(np.allclose(fk(robot, q)[:3, 3], target) for q in res.solutions)
    True
    """
    tgt = _parse_target(target)
    qr = None if q_ref is None else robot.check_q(q_ref, "q_ref")
    if not isinstance(method, str) or method not in ("auto", "closed", "numeric"):
        raise unknown_name("IK method", str(method), ["auto", "closed", "numeric"])
    all_turns = as_bool(all_turns, "all_turns")
    warn = as_bool(warn, "warn")
    tol = as_positive(tol, "tol")
    if method == "numeric" or (method == "auto" and not has_closed_form(robot)):
        return ik_numeric(robot, target, q_ref=qr, warn=warn, **numeric_kwargs)
    definition = robot.definition
    if definition is None or not has_closed_form(robot):
        raise unknown_name("arm with a closed-form IK", robot.name, _CLOSED_FORMS)
    solver, mode = _CLOSED_FORMS[definition.name]
    notes: list[str] = []
    if mode == "position" and tgt.R is not None:
        notes.append("3-DoF arm: solved for the position only; the target orientation is not imposed")
    q_free = qr if qr is not None else np.zeros(robot.nq)
    raw, reason = solver(robot, tgt, q_free, notes)
    data = robot.new_data()
    fid = robot.ee_frame_id
    check = _Target(tgt.p, tgt.R if mode == "pose" else None)
    kept: list[NDArray[np.float64]] = []
    errs: list[tuple[float, float]] = []
    rejected: list[NDArray[np.float64]] = []
    bad_residual = 0
    geometric = []
    for q in raw:
        ep, er = _errors(robot, q, check, data, fid)
        if exceeds(worst(ep, er), tol):  # a NaN residual is no solution
            bad_residual += 1
            continue
        geometric.append(q)
    types = robot.joint_types
    geometric = _dedupe([np.array([float(_wrap_angle(v)) if t == "revolute" else v for v, t in zip(q, types)])
                         for q in geometric])
    for q in geometric:
        variants = _turn_variants(robot, q, qr, all_turns)
        if not variants:
            rejected.append(q)
            continue
        for qv in variants:
            kept.append(qv)
            errs.append(_errors(robot, qv, tgt, data, fid))
    if bad_residual:
        notes.append(f"{bad_residual} candidate(s) discarded: FK residual above {tol:g}")
    if not kept and not reason:
        if rejected:
            reason = (f"outside joint limits: all {len(rejected)} solution(s) of the kinematics violate them "
                      f"(e.g. q = {np.round(rejected[0], 4).tolist()})")
        else:
            reason = "no solution passed the FK residual check (target at the edge of the workspace?)"
    if warn:
        if reason:
            warnings.warn(f"{robot.name} IK: {reason}", stacklevel=2)
        elif rejected:
            warnings.warn(f"{robot.name} IK: {len(rejected)} of {len(geometric)} solution(s) violate the joint "
                          "limits and were dropped", stacklevel=2)
        for n in notes:
            if n.startswith(("target on", "wrist", "wrist centre")):
                warnings.warn(f"{robot.name} IK: {n}", stacklevel=2)
    return _finish(robot, kept, errs, qr, reason=reason, method=f"closed-form {definition.name}",
                   mode=mode, n_candidates=len(geometric),
                   rejected=np.array(rejected).reshape(len(rejected), robot.nq), notes=notes)


@dataclass(frozen=True)
class IKBranch:
    """One solution of the kinematics of a target, inside the joint limits or not ([`ik_branches`][acs.ik.ik_branches]).

    Attributes
    ----------
    q : ndarray, shape (nq,)
        The configuration [rad, m].
    excess : ndarray, shape (nq,)
        How far each joint lies beyond its limits ([`acs.robot.Robot.limit_excess`][acs.robot.Robot.limit_excess])
        [rad, m].
    distance : float
        ``|q − q_ref|∞`` [rad, m].
    within_limits : bool
        Every entry of ``excess`` at most the ``limit_tol`` of [`ik_branches`][acs.ik.ik_branches].
    """

    q: NDArray[np.float64]
    excess: NDArray[np.float64]
    distance: float
    within_limits: bool


@dataclass(frozen=True)
class IKBranches:
    """Every branch of a target's kinematics and the one to use ([`ik_branches`][acs.ik.ik_branches]).

    Attributes
    ----------
    branches : list of IKBranch
        The solutions of [`ik`][acs.ik.ik] and the candidates it rejected at the joint limits, in a stable order.
    chosen : int
        Index into ``branches`` of the branch inside the limits nearest ``q_ref``, else of the nearest
        branch.
    result : IKResult
        What [`ik`][acs.ik.ik] returned (its ``reason`` says why no solution is inside the limits).
    """

    branches: list[IKBranch]
    chosen: int
    result: IKResult

    @property
    def n_within_limits(self) -> int:
        return sum(b.within_limits for b in self.branches)


def ik_branches(robot: Robot, target: ArrayLike, q_ref: ArrayLike, *, order: Sequence[int] | None = None,
                limit_tol: float = 1e-9) -> IKBranches:
    """Every branch of the closed-form kinematics of ``target``, with its limit excess and its distance to
    ``q_ref``, and the choice "inside the joint limits and nearest ``q_ref``, else nearest".

    Parameters
    ----------
    robot : Robot
    target : array_like
        As for [`ik`][acs.ik.ik] (a 4×4 pose or a position).
    q_ref : array_like
        Reference configuration: the distance ``|q − q_ref|∞`` of each branch is measured to it and
        [`ik`][acs.ik.ik] takes the 2π turn of the joints whose range exceeds 2π nearest it.
    order : sequence of int, optional
        Joints whose values, rounded to 6 decimals, sort the branches (default: every joint), so that a
        branch keeps its place whatever ``q_ref`` is (e.g. ``(0, 2, 4)``: shoulder, elbow, wrist of the
        IRB1600).
    limit_tol : float
        Excess [rad, m] still counted as inside the limits.

    Returns
    -------
    IKBranches
        Without any warning: what [`ik`][acs.ik.ik] would warn about is in ``result``.

    Raises
    ------
    UnreachableError
        The kinematics of ``target`` has no solution at all (none to choose from), with [`ik`][acs.ik.ik]'s reason.
    """
    q_ref = robot.check_q(q_ref, "q_ref")
    limit_tol = as_positive(limit_tol, "limit_tol", allow_zero=True)
    res = ik(robot, target, q_ref=q_ref, warn=False)
    if not len(res) and not len(res.rejected):
        raise UnreachableError(f"{robot.name} IK: {res.reason}")
    joints = range(robot.nq) if order is None else [as_int(j, "order", minimum=0, maximum=robot.nq - 1) for j in order]
    qs = sorted((np.asarray(c, dtype=float) for c in [*res.solutions, *res.rejected]),
                key=lambda q: tuple(round(q[j], 6) for j in joints))
    branches = []
    for q in qs:
        excess = robot.limit_excess(q)
        branches.append(IKBranch(q, excess, float(np.max(np.abs(q - q_ref))), bool(np.all(excess <= limit_tol))))
    pool = [k for k, b in enumerate(branches) if b.within_limits] or list(range(len(branches)))
    return IKBranches(branches, min(pool, key=lambda k: branches[k].distance), res)


# ------------------------------------------------------------------------------- numeric


def ik_numeric(robot: Robot, target: ArrayLike, q0: ArrayLike | None = None, *, frame: str | int | None = None,
               position_only: bool | None = None, q_ref: ArrayLike | None = None, tol: float = 1e-10,
               max_iter: int = 200, damping: float = 1e-3, restarts: int = 20,
               rng: np.random.Generator | int | None = 0, warn: bool = True) -> IKResult:
    """Damped least-squares IK with joint limits, for any serial URDF.

    Iterates ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` on the world-frame error ``e = [p* − p; log(R* Rᵀ)]``
    (or its position part) with ``λ² = damping² ‖e‖ μ`` (Levenberg–Marquardt: ``μ`` is raised ×10
    until the step lowers ``‖e‖²`` and lowered ÷10 after a success, so convergence is quadratic
    near the solution and robust far from it). Joint limits: the iterate is clamped, and a joint
    at a limit whose step points outward is frozen for that iteration. If a start does not
    converge, up to ``restarts`` random starts inside the limits are tried.

    Parameters
    ----------
    robot : Robot
    target : array_like
        4×4 pose or 3-vector position of ``frame`` in the world [m].
    q0 : array_like, optional
        Initial guess (default ``q_ref`` if given, else the home / neutral configuration).
    frame : str or int, optional
        Frame to place (default: the end effector).
    position_only : bool, optional
        Default: True for a 3-vector target or an arm with fewer than 6 joints.
    q_ref : array_like, optional
        Used as the initial guess when ``q0`` is None.
    tol : float
        Convergence threshold on ``max(‖e_p‖, ‖e_R‖)`` [m, rad].
    max_iter : int
        Iterations per start.
    damping : float
        Scale of ``λ² = damping² ‖e‖ μ``; larger is more robust near singularities, slower.
    restarts : int
        Random restarts after a failed start.
    rng : Generator or int or None
        Source of the random restarts (seeded by default: results are reproducible).
    warn : bool
        Warn when no start converged.

    Returns
    -------
    IKResult
        At most one solution (``n_candidates`` is the number of starts tried).
    """
    tgt = _parse_target(target)
    if position_only is None:
        position_only = tgt.R is None or robot.nq < 6
    else:
        position_only = as_bool(position_only, "position_only")
    warn = as_bool(warn, "warn")
    tol = as_positive(tol, "tol")
    damping = as_positive(damping, "damping", allow_zero=True)
    max_iter = as_int(max_iter, "max_iter", minimum=1, maximum=MAX_ITERATIONS)
    restarts = as_int(restarts, "restarts", minimum=0, maximum=MAX_RESTARTS)
    if not (rng is None or isinstance(rng, np.random.Generator)):
        rng = as_int(rng, "rng", minimum=0)
    if not position_only and tgt.R is None:
        raise InputValueError("target: a full-pose IK needs a 4×4 target pose")
    fid = frame_id(robot, frame)
    notes: list[str] = []
    if position_only and tgt.R is not None:
        notes.append("solved for the position only; the target orientation is not imposed")
    qr = None if q_ref is None else robot.check_q(q_ref, "q_ref")
    if q0 is not None:
        start = robot.check_q(q0, "q0")
    elif qr is not None:
        start = qr
    else:
        start = robot.home()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    lo, hi = robot.lower, robot.upper
    lo_f = np.where(np.isfinite(lo) & (lo > -1e10), lo, -np.inf)
    hi_f = np.where(np.isfinite(hi) & (hi < 1e10), hi, np.inf)
    model, data = robot.model, robot.new_data()
    rows = slice(0, 3) if position_only else slice(0, 6)

    def error(q: NDArray[np.float64]) -> NDArray[np.float64]:
        pin.forwardKinematics(model, data, q)
        M = pin.updateFramePlacement(model, data, fid)
        ep = tgt.p - np.asarray(M.translation)
        if position_only:
            return ep
        return np.concatenate([ep, np.asarray(pin.log3(tgt.R @ np.asarray(M.rotation).T))])

    def measure(e: NDArray[np.float64]) -> float:
        return worst(np.linalg.norm(e[:3]), np.linalg.norm(e[3:]) if e.size > 3 else 0.0)  # inf on a NaN

    total_iter = 0
    best_q, best_err = None, math.inf
    for attempt in range(restarts + 1):
        q = np.clip(start if attempt == 0 else robot.random_q(gen), lo_f, hi_f)
        e = error(q)
        err = measure(e)
        mu = 1.0
        for _ in range(max_iter):
            if err < tol:
                break
            total_iter += 1
            J = np.array(pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
                         ).reshape(6, robot.nv)[rows]
            merit = float(e @ e)
            improved = False
            for _ls in range(12):  # Levenberg–Marquardt: raise λ until the step lowers ‖e‖²
                lam2 = damping**2 * float(np.linalg.norm(e)) * mu
                dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(J.shape[0]), e)
                # active set: freeze joints at a limit whose step points outward
                frozen = ((q <= lo_f + 1e-12) & (dq < 0)) | ((q >= hi_f - 1e-12) & (dq > 0))
                if np.any(frozen):
                    Jf = J.copy()
                    Jf[:, frozen] = 0.0
                    dq = Jf.T @ np.linalg.solve(Jf @ Jf.T + (lam2 + 1e-12) * np.eye(J.shape[0]), e)
                    dq[frozen] = 0.0
                q_new = np.clip(q + dq, lo_f, hi_f)
                e_new = error(q_new)
                if float(e_new @ e_new) < merit:
                    improved = True
                    mu = max(mu / 10.0, 1.0)
                    break
                mu *= 10.0
            if not improved:
                break
            err_new = measure(e_new)
            q, e, err = q_new, e_new, err_new
        if err < best_err:
            best_q, best_err = q.copy(), err
        if err < tol:
            break
    n_tried = attempt + 1
    if best_q is not None and best_err < tol:
        ep, er = _errors(robot, best_q, tgt, data, fid)
        res = _finish(robot, [best_q], [(ep, er)], qr, method="numeric",
                      mode="position" if position_only else "pose", n_candidates=n_tried,
                      rejected=np.zeros((0, robot.nq)), notes=notes, iterations=total_iter)
        return res
    reason = (f"did not converge: best residual {best_err:.3g} after {n_tried} start(s) "
              f"(unreachable, or outside joint limits)")
    if warn:
        warnings.warn(f"{robot.name} IK: {reason}", stacklevel=2)
    return _empty_result(robot.nq, reason=reason, method="numeric", mode="position" if position_only else "pose",
                         n_candidates=n_tried, notes=notes, iterations=total_iter)


# ------------------------------------------------------------------------------- task space


def task_ik(robot: Robot, x_d: ArrayLike, q0: ArrayLike, *, task: str | Sequence[int] | None = None,
            frame: str | int | None = None, tol: float = 1e-10, max_iter: int = 200) -> NDArray[np.float64]:
    """A configuration with ``x(q)`` = ``x_d`` on the task rows, by damped Gauss–Newton from ``q0``.

    Used to check that a task-space target is reachable. Raises [`UnreachableError`][acs.errors.UnreachableError] with
    the closest distance reached when it is not.

    Parameters
    ----------
    x_d : array_like
        The target: 6 entries (position [m] and ZYZ angles [rad]; the task's rows are taken) or the
        task's entries.
    q0 : array_like
        Start of the iteration [rad or m].
    task : {"position", "pose", "orientation"} or sequence of int, optional
        The task rows ([`acs.task_space.task_rows`][acs.task_space.task_rows]).
    tol : float
        Stop when the norm of the task error is below it [m and rad].
    max_iter : int
        Most Gauss–Newton steps.
    """
    rows = task_rows(robot, task)
    x_d = target_on_rows(x_d, rows)
    tol = as_positive(tol, "tol", max_abs=1e-3)
    max_iter = as_int(max_iter, "max_iter", minimum=1, maximum=100_000)
    tk = TaskKinematics(robot, rows, frame, owner="task_ik")
    zero = np.zeros(robot.nv)
    q = robot.check_q(q0, "q0").copy()
    best = (math.inf, q.copy())
    for _ in range(max_iter):
        ts = tk(q, zero)
        e = _pose_error(x_d, ts.x[list(rows)], rows)
        ne = float(np.linalg.norm(e))
        if ne < best[0]:
            best = (ne, q.copy())
        if ne < tol:
            return q
        lam2 = 1e-6 + 1e-2 * min(1.0, ne) ** 2
        J = ts.J_A
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(len(rows)), e)
        step = float(np.linalg.norm(dq))
        if step > 0.5:
            dq *= 0.5 / step
        q = q + dq
    if best[0] < 1e-6:
        return best[1]
    raise UnreachableError(f"x_d: target {np.round(x_d, 4).tolist()} ({', '.join(ROW_NAMES[r] for r in rows)}) is not "
                           f"reachable by {robot.name} from q0: the closest pose found is {best[0]:.3g} away "
                           f"(at q = {np.round(best[1], 4).tolist()})")
