"""Forward kinematics, Jacobians (geometric and analytical ZYZ), J̇q̇.

Conventions (``docs/notation.md``): poses are 4×4 homogeneous matrices ``T_WE`` (frame E in
the world W); the geometric Jacobian ``J`` maps ``v`` to the twist ``[ṗ; ω]`` of the frame,
both expressed in the world axes (Pinocchio's ``LOCAL_WORLD_ALIGNED``, the textbook's
base-frame convention); the analytical Jacobian ``J_A`` maps ``v`` to ``[ṗ; φ̇]`` with
``φ = (φ, ϑ, ψ)`` the ZYZ Euler angles, ``J = T_A(φ) J_A``.

Inverse kinematics lives in [`acs.ik`][acs.ik], which builds on this module (never the other way round).
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .errors import (
    InputValueError,
    SingularityError,
    as_index_list,
    as_positive,
    as_real_array,
    as_rotation,
    as_vector,
    finite_result,
    short_repr,
    unknown_name,
)
from .robot import Robot

WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: below this |sin ϑ| the ZYZ representation is treated as singular: ``T(φ)`` is inverted with damping
#: ([`inverse_rate_matrix`][acs.kinematics.inverse_rate_matrix],
#: [`analytical_jacobian`][acs.kinematics.analytical_jacobian], the task-space controllers), a warning is given
#: and ``strict=True`` raises. The one ZYZ tolerance of the library; the angle extraction
#: ([`zyz_from_rotation`][acs.kinematics.zyz_from_rotation], the simulator's pose log) switches to its singular branch
#: only at
#: ``ZYZ_SINGULAR_TOL**2`` (= 1e-6), since atan2 still gives φ and ψ to ~ε / sin ϑ there, while the
#: entries of ``T(φ)⁻¹`` grow as 1 / sin ϑ.
ZYZ_SINGULAR_TOL = 1e-3
#: |sin ϑ| at or below which [`zyz_from_rotation`][acs.kinematics.zyz_from_rotation] takes its singular branch (only φ
#: ± ψ defined)
_ZYZ_BRANCH_TOL = ZYZ_SINGULAR_TOL**2
#: 2π [rad]
TWO_PI = 2.0 * math.pi


def frame_id(robot: Robot, frame: str | int | None) -> int:
    """Pinocchio index of ``frame`` (a name, an index, or ``None`` for the end effector)."""
    if frame is None:
        return robot.ee_frame_id
    if isinstance(frame, (bool, np.bool_)) or not isinstance(frame, (str, int, np.integer)):
        raise InputValueError(f"frame: expected a frame name, a frame index or None, got {short_repr(frame)}")
    if isinstance(frame, (int, np.integer)):
        if not 0 <= int(frame) < robot.model.nframes:
            raise unknown_name(f"frame index of {robot.name}", str(frame), [str(i) for i in range(robot.model.nframes)])
        return int(frame)
    if not robot.model.existFrame(frame):
        raise unknown_name(f"frame of {robot.name}", frame, [f.name for f in robot.model.frames])
    return robot.model.getFrameId(frame)


def fk(robot: Robot, q: ArrayLike, frame: str | int | None = None, *,
       data: pin.Data | None = None) -> NDArray[np.float64]:
    """Pose ``T_WF`` (4×4) of ``frame`` (default: the end effector) at ``q``.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    frame : str or int, optional
        Frame name or Pinocchio frame index (default: ``robot.ee_frame``).
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (4, 4) ndarray
        Homogeneous transform of the frame in the world: rotation ``T[:3, :3]``, origin ``T[:3, 3]`` [m].

    Examples
    --------
    The RRR arm of seed 000 stretched out (q = 0): the end effector is a2 + a3 + a4 = 1.2 + 2 + 3.7
    = 6.9 m out along the world y axis, at the height d1 = 1 m of the fixed first row.

    >>> import numpy as np, acs
    >>> from acs.kinematics import fk
    >>> robot = acs.load("rrr")
    >>> T = fk(robot, [0.0, 0.0, 0.0])
    >>> T.shape
    (4, 4)
    >>> np.round(T[:3, 3], 6) + 0.0
    array([0. , 6.9, 1. ])
    """
    q = robot.check_q(q)
    fid = frame_id(robot, frame)
    data = data if data is not None else robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    return np.array(pin.updateFramePlacement(robot.model, data, fid).homogeneous)


def dh_frames(robot: Robot, q: ArrayLike) -> list[NDArray[np.float64]]:
    """``[H_0^0, H_1^0, …, H_n^0]``: every DH frame of a shipped arm, from Pinocchio's frames."""
    if robot.definition is None:
        raise unknown_name("DH arm", robot.name, ["rrr", "rpr", "irb1600", "link1"])
    q = robot.check_q(q)
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, q)
    return [np.array(data.oMf[robot.model.getFrameId(f"link{i}")].homogeneous)
            for i in range(len(robot.definition.rows) + 1)]


def joint_frames(robot: Robot, q: ArrayLike) -> tuple[list[str], list[NDArray[np.float64]]]:
    """Names and poses ``H_i^0`` (4×4, in the base frame) of the joint frames at ``q``.

    A shipped DH arm gives its DH frames ``H_1^0 … H_n^0`` ([`dh_frames`][acs.kinematics.dh_frames] without ``H_0^0``;
    fixed rows included), named ``"H_i^0"``; any other URDF the frame of each of its joints
    (Pinocchio's ``oMi``), named ``"joint <name>"``.
    """
    if robot.definition is not None:
        return [f"H_{i}^0" for i in range(1, len(robot.definition.rows) + 1)], dh_frames(robot, q)[1:]
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, robot.check_q(q))
    names = [f"joint {robot.model.names[i]}" for i in range(1, robot.model.njoints)]
    return names, [np.array(data.oMi[i].homogeneous) for i in range(1, robot.model.njoints)]


def jacobian(robot: Robot, q: ArrayLike, frame: str | int | None = None, *,
             data: pin.Data | None = None) -> NDArray[np.float64]:
    """Geometric Jacobian (6×nv) of ``frame`` in the world axes: rows ``[ṗ; ω]``.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    frame : str or int, optional
        Frame name or Pinocchio frame index (default: ``robot.ee_frame``).
    data : pinocchio.Data, optional
        Pinocchio work space to reuse (default: a fresh one, [`Robot.new_data`][acs.robot.Robot.new_data]).

    Returns
    -------
    (6, nv) ndarray
        ``[ṗ; ω] = J q̇``: the frame origin's linear velocity [m/s] and the angular velocity [rad/s],
        both in the world axes (``LOCAL_WORLD_ALIGNED``).

    Examples
    --------
    The linear rows map q̇ to the end effector's velocity: they agree with a central difference of
    [`fk`][acs.kinematics.fk].

    >>> import numpy as np, acs
    >>> from acs.kinematics import fk, jacobian
    >>> robot = acs.load("rrr")
    >>> q, dq, h = np.array([0.0, np.pi / 4, -np.pi / 2]), np.array([0.1, -0.2, 0.3]), 1e-6
    >>> J = jacobian(robot, q)
    >>> J.shape
    (6, 3)
    >>> p_rate = (fk(robot, q + h * dq)[:3, 3] - fk(robot, q - h * dq)[:3, 3]) / (2 * h)
    >>> bool(np.allclose(J[:3] @ dq, p_rate, atol=1e-8))
    True
    """
    q = robot.check_q(q)
    fid = frame_id(robot, frame)
    data = data if data is not None else robot.new_data()
    # reshape: Pinocchio returns a 6×1 Jacobian as a flat (6,) array
    return np.array(pin.computeFrameJacobian(robot.model, data, q, fid, WORLD_ALIGNED)).reshape(6, robot.nv)


def jdot_v(robot: Robot, q: ArrayLike, v: ArrayLike, frame: str | int | None = None,
           *, data: pin.Data | None = None) -> NDArray[np.float64]:
    """``J̇(q, v) v`` (6,): the classical acceleration ``[p̈; ω̇]`` of the frame at zero joint acceleration."""
    q = robot.check_q(q)
    v = robot.check_v(v)
    fid = frame_id(robot, frame)
    data = data if data is not None else robot.new_data()
    pin.forwardKinematics(robot.model, data, q, v, np.zeros(robot.nv))
    return finite_result(np.array(pin.getFrameClassicalAcceleration(robot.model, data, fid, WORLD_ALIGNED).vector),
                         "J̇ v", v=v)


def task_rows_index(rows: slice | Sequence[int] | None, *, default: slice) -> list[int]:
    """``rows`` (a slice or a sequence of row indices of the 6-row twist / pose vector) as a list of
    distinct indices in 0..5, or an [`InputValueError`][acs.errors.InputValueError] naming ``rows``."""
    if rows is None:
        rows = default
    if isinstance(rows, slice):
        for part in ("start", "stop", "step"):
            val = getattr(rows, part)
            if val is not None and (isinstance(val, (bool, np.bool_)) or not isinstance(val, (int, np.integer))):
                raise InputValueError(f"rows: slice {part} must be a whole number, got {val!r}")
        if rows.step == 0:
            raise InputValueError("rows: slice step cannot be zero")
        out = list(range(6))[rows]
    else:
        out = as_index_list(rows, "rows", minimum=0, maximum=5)
    if not out or len(set(out)) != len(out):
        raise InputValueError(f"rows: expected distinct row indices in 0..5 (at least one), got {short_repr(rows)}")
    return out


# ---------------------------------------------------------------------------- angles


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] wrapped to (−π, π], exactly: ``a − 2πk`` for the whole k that lands there.

    Angles already in (−π, π] come back unchanged (bit for bit); a scalar gives a 0-d array.
    """
    arr = as_real_array(a, "a", "angles")
    if not np.all(np.isfinite(arr)):
        raise InputValueError("a: angles must be finite")
    return _wrap_angle(arr)


def _wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """[`wrap_angle`][acs.kinematics.wrap_angle] without the argument checks (the controllers' hot path).

    ``fmod`` is exact and each correction by ±2π is exact (Sterbenz), so the result is the exact
    ``a − 2πk`` — the same bits as ``math.remainder(a, 2π)`` with −π sent to π.
    """
    w = np.fmod(a, TWO_PI)
    w = np.where(w > math.pi, w - TWO_PI, w)
    return np.where(w <= -math.pi, w + TWO_PI, w)


# ------------------------------------------------------------------------------ ZYZ


def zyz_from_rotation(R: ArrayLike, *, previous: ArrayLike | None = None) -> NDArray[np.float64]:
    """ZYZ Euler angles ``(φ, ϑ, ψ)`` with ``R = Rz(φ) Ry(ϑ) Rz(ψ)``, ``ϑ ∈ [0, π]``.

    At the singularity (``sin ϑ = 0``) only ``φ ± ψ`` is defined: ``ψ`` is then kept at its
    ``previous`` value (or 0) and ``φ`` takes the rest.

    Examples
    --------
    >>> import numpy as np
    >>> from acs.kinematics import rotation_from_zyz, zyz_from_rotation
    >>> zyz_from_rotation(rotation_from_zyz([0.3, 1.2, -0.7]))
    array([ 0.3,  1.2, -0.7])

    A negative ϑ comes back in [0, π], the same rotation with φ and ψ turned by π:

    >>> R = rotation_from_zyz([0.3, -1.2, -0.7])
    >>> phi = zyz_from_rotation(R)
    >>> bool(np.allclose(phi, [0.3 - np.pi, 1.2, -0.7 + np.pi])), bool(np.allclose(rotation_from_zyz(phi), R))
    (True, True)
    """
    R = as_rotation(R, "R")
    return _zyz_from_rotation(R, None if previous is None else as_vector(previous, 3, "previous"))


def _zyz_from_rotation(R: NDArray[np.float64], previous: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """[`zyz_from_rotation`][acs.kinematics.zyz_from_rotation] without the argument checks (``R`` from Pinocchio, the
    hot path)."""
    c = max(-1.0, min(1.0, R[2, 2]))
    s = math.hypot(R[0, 2], R[1, 2])
    theta = math.atan2(s, c)
    if s > _ZYZ_BRANCH_TOL:
        phi = math.atan2(R[1, 2], R[0, 2])
        psi = math.atan2(R[2, 1], -R[2, 0])
    else:
        psi = float(previous[2]) if previous is not None else 0.0
        if c > 0:  # R = Rz(φ + ψ)
            phi = math.atan2(R[1, 0], R[0, 0]) - psi
        else:  # R = Rz(φ − ψ) Ry(π)
            phi = math.atan2(-R[0, 1], -R[0, 0]) + psi
    return np.array([phi, theta, psi])


def rotation_from_zyz(phi: ArrayLike) -> NDArray[np.float64]:
    """``Rz(φ) Ry(ϑ) Rz(ψ)``."""
    a, b, c = as_vector(phi, 3, "phi")
    return _rz(a) @ _ry(b) @ _rz(c)


def rotation_from_euler(angles: ArrayLike, axes: str = "zyz") -> NDArray[np.float64]:
    """``R = R_{a1}(θ1) R_{a2}(θ2) R_{a3}(θ3)`` for ``axes = "a1a2a3"`` (intrinsic / moving axes).

    ``"zyz"`` is [`rotation_from_zyz`][acs.kinematics.rotation_from_zyz]; ``"xyz"`` is the Robotics Toolbox's classic
    roll-pitch-yaw ``rotx(r) roty(p) rotz(y)``; ``"zyx"`` is ``rotz(a) roty(b) rotx(c)`` (MATLAB's
    ``eul2tform`` default and the toolbox's later ``rpy2r`` default).
    """
    a = as_vector(angles, 3, "angles")
    axes = str(axes).lower()
    if len(axes) != 3 or any(c not in "xyz" for c in axes):
        raise InputValueError(f"axes: expected three letters of x, y, z (e.g. 'zyz'), got {axes!r}")
    rot = {"x": _rx, "y": _ry, "z": _rz}
    return rot[axes[0]](a[0]) @ rot[axes[1]](a[1]) @ rot[axes[2]](a[2])


def pose_from_position_euler(x: ArrayLike, axes: str = "zyz") -> NDArray[np.float64]:
    """4×4 pose from ``x = (px, py, pz, θ1, θ2, θ3)`` [m, rad] (see
    [`rotation_from_euler`][acs.kinematics.rotation_from_euler])."""
    x = as_vector(x, 6, "x")
    T = np.eye(4)
    T[:3, :3] = rotation_from_euler(x[3:], axes)
    T[:3, 3] = x[:3]
    return T


def _rx(t: float) -> NDArray[np.float64]:
    ct, st = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, ct, -st], [0.0, st, ct]])


def _rz(t: float) -> NDArray[np.float64]:
    ct, st = math.cos(t), math.sin(t)
    return np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> NDArray[np.float64]:
    ct, st = math.cos(t), math.sin(t)
    return np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])


def zyz_rate_matrix(phi: ArrayLike) -> NDArray[np.float64]:
    """``T(φ)`` with ``ω = T(φ) φ̇`` for ZYZ angles (singular where ``sin ϑ = 0``)."""
    a, b, _ = as_vector(phi, 3, "phi")
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    return np.array([[0.0, -sa, ca * sb], [0.0, ca, sa * sb], [1.0, 0.0, cb]])


def zyz_rate_matrix_dot(phi: ArrayLike, phi_dot: ArrayLike) -> NDArray[np.float64]:
    """``Ṫ(φ, φ̇)``, the time derivative of [`zyz_rate_matrix`][acs.kinematics.zyz_rate_matrix]."""
    a, b, _ = as_vector(phi, 3, "phi")
    da, db, _ = as_vector(phi_dot, 3, "phi_dot")
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    return np.array([
        [0.0, -ca * da, -sa * sb * da + ca * cb * db],
        [0.0, -sa * da, ca * sb * da + sa * cb * db],
        [0.0, 0.0, -sb * db],
    ])


def pose_vector(robot: Robot, q: ArrayLike, frame: str | int | None = None, *,
                previous: ArrayLike | None = None) -> NDArray[np.float64]:
    """``x = (p, φ)`` (6,): position and ZYZ angles of ``frame`` at ``q``."""
    T = fk(robot, q, frame)
    prev = None if previous is None else as_vector(previous, 6, "previous")[3:6]
    return np.concatenate([T[:3, 3], _zyz_from_rotation(T[:3, :3], prev)])


def inverse_rate_matrix(phi: ArrayLike, damping: float, *,
                        tol: float = ZYZ_SINGULAR_TOL) -> tuple[NDArray[np.float64], bool]:
    """``T(φ)⁻¹`` and whether the ZYZ representation is singular (``|sin ϑ| < tol``); there the damped
    inverse ``Tᵀ (T Tᵀ + λ² I)⁻¹`` with ``λ = damping`` is returned instead (never NaN)."""
    phi = as_vector(phi, 3, "phi")
    damping = as_positive(damping, "damping", allow_zero=True)
    tol = as_positive(tol, "tol", allow_zero=True)
    T = zyz_rate_matrix(phi)
    if not abs(math.sin(phi[1])) < tol:
        return np.asarray(np.linalg.inv(T), dtype=np.float64), False
    return np.asarray(T.T @ np.linalg.inv(T @ T.T + damping**2 * np.eye(3)), dtype=np.float64), True


def _inverse_rate_matrix(phi: NDArray[np.float64], damping: float, warn: bool) -> NDArray[np.float64]:
    Tinv, singular = inverse_rate_matrix(phi, damping, tol=ZYZ_SINGULAR_TOL)
    if singular and warn:
        warnings.warn(
            f"ZYZ representation singular (sin ϑ = {math.sin(phi[1]):.2e}): analytical Jacobian computed "
            f"with a damped inverse of T(φ) (damping {damping:g})", stacklevel=3)
    return Tinv


def analytical_jacobian(robot: Robot, q: ArrayLike, frame: str | int | None = None, *, damping: float = 1e-3,
                        warn: bool = True, strict: bool = False) -> NDArray[np.float64]:
    """Analytical Jacobian ``J_A = T_A(φ)⁻¹ J`` (6×nv) for ZYZ angles.

    Near the representation singularity (``sin ϑ ≈ 0``) ``T(φ)`` is inverted with damping and
    a warning is issued (never NaN); with ``strict=True`` a [`SingularityError`][acs.errors.SingularityError] is raised.

    Parameters
    ----------
    robot : Robot
    q : (nq,) array_like
        Joint configuration [rad for revolute, m for prismatic joints].
    frame : str or int, optional
        Frame name or Pinocchio frame index (default: ``robot.ee_frame``).
    damping : float
        Damping of the inverse of ``T(φ)`` near the ZYZ singularity.
    warn : bool
        Warn when the damped inverse is used.
    strict : bool
        Raise instead of damping at the singularity.

    Returns
    -------
    (6, nv) ndarray
        ``[ṗ; φ̇] = J_A q̇``: the frame origin's linear velocity [m/s] and the ZYZ angle rates [rad/s].

    Raises
    ------
    SingularityError
        ``strict=True`` and ``sin ϑ ≈ 0``.

    Examples
    --------
    Its position rows are the geometric Jacobian's; the angular rows are the ZYZ rates.

    >>> import numpy as np, acs
    >>> from acs.kinematics import analytical_jacobian, jacobian, pose_vector
    >>> robot = acs.load("rrr")
    >>> q, dq, h = np.array([0.0, np.pi / 4, -np.pi / 2]), np.array([0.1, -0.2, 0.3]), 1e-6
    >>> J_A = analytical_jacobian(robot, q)
    >>> bool(np.allclose(J_A[:3], jacobian(robot, q)[:3]))
    True
    >>> phi_rate = (pose_vector(robot, q + h * dq)[3:] - pose_vector(robot, q - h * dq)[3:]) / (2 * h)
    >>> bool(np.allclose(J_A[3:] @ dq, phi_rate, atol=1e-7))
    True
    """
    J = jacobian(robot, q, frame)
    T = fk(robot, q, frame)
    phi = _zyz_from_rotation(T[:3, :3], None)
    if strict and abs(math.sin(phi[1])) <= ZYZ_SINGULAR_TOL:
        raise SingularityError(f"ZYZ representation singular at q = {np.round(robot.check_q(q), 6).tolist()} "
                               f"(ϑ = {phi[1]:.3g} rad)")
    JA = J.copy()
    JA[3:] = _inverse_rate_matrix(phi, damping, warn) @ J[3:]
    return JA


def analytical_jdot_v(robot: Robot, q: ArrayLike, v: ArrayLike, frame: str | int | None = None) -> NDArray[np.float64]:
    """``J̇_A v`` (6,): from ``ẍ_A = T_A⁻¹ (a − Ṫ_A ẋ_A)`` with ``a = J̇ v`` at zero joint acceleration."""
    q = robot.check_q(q)
    v = robot.check_v(v)
    T = fk(robot, q, frame)
    phi = _zyz_from_rotation(T[:3, :3], None)
    Tinv = _inverse_rate_matrix(phi, 1e-3, warn=False)
    J = jacobian(robot, q, frame)
    phi_dot = Tinv @ (J[3:] @ v)
    acc = jdot_v(robot, q, v, frame)
    out = acc.copy()
    out[3:] = Tinv @ (acc[3:] - zyz_rate_matrix_dot(phi, phi_dot) @ phi_dot)
    return out


def manipulability(robot: Robot, q: ArrayLike, frame: str | int | None = None,
                   rows: slice | Sequence[int] = slice(0, 6)) -> float:
    """Yoshikawa's measure √det(J Jᵀ) of the chosen rows of the geometric Jacobian."""
    J = jacobian(robot, q, frame)[task_rows_index(rows, default=slice(0, 6))]
    return float(math.sqrt(max(0.0, np.linalg.det(J @ J.T))))
