"""Arm definitions in standard Denavit–Hartenberg form and the DH → URDF writer.

A row ``i`` of a standard DH table gives the pose of frame ``i`` in frame ``i-1``:

    H_i^{i-1} = Rz(theta) Tz(d) Tx(a) Rx(alpha)

For a revolute row ``theta = q + theta`` (the table's ``theta`` is the offset), for a
prismatic row ``d = q + d``; a fixed row has no joint variable.

The writer makes one URDF link per DH frame, named ``link0`` (the base, DH frame 0)
to ``link{n}``, whose body frame *is* the DH frame, so that the inertial data of a
link are written exactly as the definition gives them (in DH frame ``i``). Each
actuated row ``i`` becomes a joint ``joint{i}`` about (or along) ``z_{i-1}`` whose
origin is ``Rz(theta) Tz(d)`` (the offsets), a massless link ``link{i}_motion`` and a
fixed joint ``Tx(a) Rx(alpha)`` to ``link{i}``. Visuals are primitives: a cylinder per
link between consecutive frame origins and a cylinder per joint along its axis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputValueError

JointType = Literal["revolute", "prismatic", "fixed"]


@dataclass(frozen=True)
class DHRow:
    """One row of a standard DH table.

    Parameters
    ----------
    a, alpha, d, theta : float
        Link length [m], twist [rad], offset [m], angle [rad]. For a revolute row
        ``theta`` is added to the joint variable; for a prismatic row ``d`` is.
    joint : {"revolute", "prismatic", "fixed"}
    """

    a: float
    alpha: float
    d: float
    theta: float
    joint: JointType = "revolute"

    def transform(self, q: float = 0.0) -> NDArray[np.float64]:
        """``H_i^{i-1}`` for joint variable ``q`` (ignored for a fixed row)."""
        theta = self.theta + (q if self.joint == "revolute" else 0.0)
        d = self.d + (q if self.joint == "prismatic" else 0.0)
        return dh_matrix(self.a, self.alpha, d, theta)


def dh_matrix(a: float, alpha: float, d: float, theta: float) -> NDArray[np.float64]:
    """Standard DH homogeneous transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _point(p: Sequence[float], name: str = "com") -> tuple[float, float, float]:
    """A point given as three numbers [m] as a tuple of floats."""
    vals = tuple(float(c) for c in p)
    if len(vals) != 3:
        raise InputValueError(f"{name}: expected 3 coordinates [m], got {len(vals)}")
    return (vals[0], vals[1], vals[2])


@dataclass(frozen=True)
class Inertial:
    """Mass properties of a link, expressed in its DH frame.

    Parameters
    ----------
    mass : float
        [kg].
    com : (3,) floats
        Centre of mass in the link's DH frame [m].
    inertia : (3, 3) floats
        Inertia tensor about the centre of mass, axes of the DH frame [kg m^2].
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 3

    @staticmethod
    def rod(mass: float, length: float, com: Sequence[float], axis: int = 0) -> "Inertial":
        """Slender rod of ``length`` along ``axis`` of the DH frame, centred at ``com``."""
        i = mass * length**2 / 12.0
        diag = [i, i, i]
        diag[axis] = 0.0
        return Inertial(mass, _point(com), tuple(tuple(r) for r in np.diag(diag)))

    @staticmethod
    def box(mass: float, size: Sequence[float], com: Sequence[float]) -> "Inertial":
        """Solid box with edge lengths ``size`` along the DH frame's axes."""
        x, y, z = size
        diag = mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
        return Inertial(mass, _point(com), tuple(tuple(r) for r in np.diag(diag)))

    @staticmethod
    def cylinder(mass: float, radius: float, length: float, com: Sequence[float], axis: int = 2) -> "Inertial":
        """Solid cylinder of ``radius`` and ``length`` along ``axis`` of the DH frame."""
        ia = 0.5 * mass * radius**2
        it = mass * (3 * radius**2 + length**2) / 12.0
        diag = [it, it, it]
        diag[axis] = ia
        return Inertial(mass, _point(com), tuple(tuple(r) for r in np.diag(diag)))

    @property
    def inertia_matrix(self) -> NDArray[np.float64]:
        return np.array(self.inertia, dtype=float)


@dataclass(frozen=True)
class Motor:
    """Actuator of one joint (seed 002's independent-joint model).

    Parameters
    ----------
    rotor_inertia : float
        J_m, rotor inertia on the motor side [kg m^2].
    gear_ratio : float
        r = motor angle / joint angle.
    torque_constant : float
        K_t [N m / A].
    resistance : float
        Armature resistance R [ohm].
    damping : float
        Viscous damping on the motor side b_m [N m s / rad].
    """

    rotor_inertia: float
    gear_ratio: float
    torque_constant: float
    resistance: float = 1.0
    damping: float = 0.0

    @property
    def reflected_inertia(self) -> float:
        """r^2 J_m: the rotor inertia seen at the joint [kg m^2]."""
        return self.gear_ratio**2 * self.rotor_inertia


@dataclass(frozen=True)
class JointLimits:
    lower: float
    upper: float
    velocity: float
    effort: float = 1000.0


@dataclass(frozen=True)
class ArmDefinition:
    """Everything acs knows about an arm, in the report's own convention.

    ``rows``, ``links`` have one entry per DH row; ``links[i]`` is the link whose DH frame
    is frame ``i+1`` (``None`` for a massless one). ``base`` is the link of DH frame 0.
    ``limits`` and ``motors`` have one entry per actuated row, in order. ``ee`` is the pose
    of the end-effector frame in the last DH frame.
    """

    name: str
    rows: tuple[DHRow, ...]
    links: tuple[Inertial | None, ...]
    limits: tuple[JointLimits, ...]
    base: Inertial | None = None
    ee: tuple[tuple[float, ...], ...] = tuple(tuple(r) for r in np.eye(4))
    motors: tuple[Motor, ...] | None = None
    damping: tuple[float, ...] | None = None
    named_poses: dict[str, tuple[float, ...]] = field(default_factory=dict)
    description: str = ""
    visual_radius: float = 0.05

    def __post_init__(self) -> None:
        if len(self.links) != len(self.rows):
            raise InputValueError(f"{self.name}: {len(self.rows)} DH rows but {len(self.links)} links")
        n = self.n_joints
        if len(self.limits) != n:
            raise InputValueError(f"{self.name}: {n} joints but {len(self.limits)} limits")
        if self.motors is not None and len(self.motors) != n:
            raise InputValueError(f"{self.name}: {n} joints but {len(self.motors)} motors")
        if self.damping is not None and len(self.damping) != n:
            raise InputValueError(f"{self.name}: {n} joints but {len(self.damping)} damping values")

    @property
    def n_joints(self) -> int:
        return sum(r.joint != "fixed" for r in self.rows)

    @property
    def joint_rows(self) -> list[int]:
        """Indices of the actuated rows."""
        return [i for i, r in enumerate(self.rows) if r.joint != "fixed"]

    def dh_frames(self, q: Sequence[float]) -> list[NDArray[np.float64]]:
        """``[H_0^0, H_1^0, ..., H_n^0]``: every DH frame in the base frame (no Pinocchio)."""
        q = list(q)
        frames = [np.eye(4)]
        k = 0
        for row in self.rows:
            if row.joint == "fixed":
                h = row.transform()
            else:
                h = row.transform(q[k])
                k += 1
            frames.append(frames[-1] @ h)
        return frames

    def fk(self, q: Sequence[float]) -> NDArray[np.float64]:
        """End-effector pose in the base frame by the DH product (no Pinocchio)."""
        return self.dh_frames(q)[-1] @ np.array(self.ee)

    def table(self) -> list[tuple[str, str, float, float, float | str, float | str]]:
        """The DH table as it is written: one ``(row, joint, a, α, d, θ)`` per row, ``row`` naming
        the frames it joins (``"0-1"``, ``"1-2"``, …), lengths in m, angles in rad, and the joint
        variable ``q_k`` (k counting the actuated rows) in θ of a revolute row and in d of a
        prismatic one, with the row's offset: ``"q2 − 1.5708"``, ``"q3 + 0.3000"``, ``"q1"`` (4
        decimals); a fixed row keeps its numbers."""
        def with_offset(var: str, offset: float) -> str:
            return var if abs(offset) < 1e-12 else f"{var} {'−' if offset < 0 else '+'} {abs(offset):.4f}"

        out: list[tuple[str, str, float, float, float | str, float | str]] = []
        k = 0
        for i, r in enumerate(self.rows, start=1):
            var = "-" if r.joint == "fixed" else f"q{(k := k + 1)}"
            out.append((f"{i - 1}-{i}", r.joint, r.a, r.alpha, with_offset(var, r.d) if r.joint == "prismatic" else r.d,
                        with_offset(var, r.theta) if r.joint == "revolute" else r.theta))
        return out


# --------------------------------------------------------------------------- URDF writer


def _fmt(x: float) -> str:
    x = float(x)
    if abs(x) < 1e-15:
        x = 0.0
    return repr(x)


def _vec(v: Sequence[float] | NDArray[np.float64]) -> str:
    return " ".join(_fmt(x) for x in v)


def _rpy(R: NDArray[np.float64]) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r)) of a rotation matrix."""
    sy = -R[2, 0]
    if abs(sy) < 1.0 - 1e-12:
        p = math.asin(max(-1.0, min(1.0, sy)))
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        p = math.copysign(math.pi / 2, sy)
        r = 0.0
        y = math.atan2(-R[0, 1], R[1, 1])
    return r, p, y


def _origin(T: NDArray[np.float64]) -> str:
    if not np.all(np.isfinite(T)):  # _rpy would turn a NaN into a finite gimbal-lock angle
        raise InputValueError(f"write_urdf: a frame of the definition is not finite: {np.asarray(T).tolist()}")
    return f'<origin xyz="{_vec(T[:3, 3])}" rpy="{_vec(_rpy(T[:3, :3]))}"/>'


def segment_frame(p0: ArrayLike, p1: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """The frame of a cylinder from ``p0`` to ``p1``: origin at the midpoint, z along ``p1 − p0``;
    and its length. A zero-length segment gives the identity rotation and length 0."""
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    T = np.eye(4)
    T[:3, 3] = (p0 + p1) / 2
    if length == 0.0:
        return T, 0.0
    z = d / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    return T, length


def _segment_visual(p0: NDArray[np.floating[Any]], p1: NDArray[np.floating[Any]], radius: float, colour: str) -> str:
    """A cylinder from p0 to p1 (both in the link's frame); empty if they coincide."""
    T, length = segment_frame(p0, p1)
    if length < 1e-9:
        return ""
    return (
        f'    <visual>{_origin(T)}<geometry><cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/>'
        f'</geometry><material name="{colour}"/></visual>\n'
    )


def _joint_visual(T_axis: NDArray[np.float64], kind: str, radius: float) -> str:
    """A cylinder (revolute) or box (prismatic) along the z axis of ``T_axis``."""
    if kind == "revolute":
        geom = f'<cylinder radius="{_fmt(1.3 * radius)}" length="{_fmt(3.0 * radius)}"/>'
    else:
        geom = f'<box size="{_vec([2.2 * radius] * 2 + [3.0 * radius])}"/>'
    return f'    <visual>{_origin(T_axis)}<geometry>{geom}</geometry><material name="joint"/></visual>\n'


def _inertial_xml(inertial: Inertial | None) -> str:
    if inertial is None:
        return ""
    I = inertial.inertia_matrix
    if not (np.all(np.isfinite(I)) and np.all(np.isfinite(inertial.com)) and math.isfinite(inertial.mass)):
        raise InputValueError("write_urdf: an inertial of the definition is not finite "
                              f"(mass {inertial.mass}, com {list(inertial.com)}, inertia {np.asarray(I).tolist()})")
    return (
        f'    <inertial><origin xyz="{_vec(inertial.com)}" rpy="0 0 0"/><mass value="{_fmt(inertial.mass)}"/>'
        f'<inertia ixx="{_fmt(I[0, 0])}" ixy="{_fmt(I[0, 1])}" ixz="{_fmt(I[0, 2])}" '
        f'iyy="{_fmt(I[1, 1])}" iyz="{_fmt(I[1, 2])}" izz="{_fmt(I[2, 2])}"/></inertial>\n'
    )


def write_urdf(arm: ArmDefinition) -> str:
    """Return the URDF text of ``arm`` (deterministic: same definition, same bytes)."""
    r = arm.visual_radius
    out: list[str] = [
        '<?xml version="1.0"?>\n',
        f"<!-- Generated by acs.robots.dh.write_urdf from the definition of {escape(arm.name)}. Do not edit. -->\n",
    ]
    if arm.description:
        out.append(f"<!-- {escape(arm.description)} -->\n")
    out.append(f'<robot name="{escape(arm.name)}">\n')
    out.append('  <material name="link"><color rgba="0.85 0.45 0.1 1"/></material>\n')
    out.append('  <material name="joint"><color rgba="0.2 0.2 0.25 1"/></material>\n')
    out.append('  <material name="base"><color rgba="0.4 0.4 0.45 1"/></material>\n')
    out.append('  <link name="world"/>\n')
    out.append('  <joint name="world_joint" type="fixed"><parent link="world"/><child link="link0"/>'
               '<origin xyz="0 0 0" rpy="0 0 0"/></joint>\n')
    # base link: a plate under frame 0
    base_vis = (f'    <visual><origin xyz="0 0 {_fmt(-r)}" rpy="0 0 0"/>'
                f'<geometry><box size="{_vec([6 * r, 6 * r, 2 * r])}"/>'
                '</geometry><material name="base"/></visual>\n')
    out.append('  <link name="link0">\n' + _inertial_xml(arm.base) + base_vis + "  </link>\n")
    k = 0
    for i, (row, inertial) in enumerate(zip(arm.rows, arm.links), start=1):
        parent = f"link{i - 1}"
        A = dh_matrix(row.a, row.alpha, 0.0, 0.0)  # Tx(a) Rx(alpha): after the motion
        if row.joint == "fixed":
            T = row.transform()
            out.append(f'  <joint name="fixed{i}" type="fixed"><parent link="{parent}"/><child link="link{i}"/>'
                       f"{_origin(T)}</joint>\n")
            motion_frame_in_child = np.linalg.inv(T)  # parent frame seen from link i
        else:
            lim = arm.limits[k]
            damping = arm.damping[k] if arm.damping is not None else 0.0
            k += 1
            O = dh_matrix(0.0, 0.0, row.d, row.theta)  # Rz(theta) Tz(d): offsets before the motion
            out.append(
                f'  <joint name="joint{i}" type="{row.joint}"><parent link="{parent}"/>'
                f'<child link="link{i}_motion"/>{_origin(O)}<axis xyz="0 0 1"/>'
                f'<limit lower="{_fmt(lim.lower)}" upper="{_fmt(lim.upper)}" velocity="{_fmt(lim.velocity)}" '
                f'effort="{_fmt(lim.effort)}"/><dynamics damping="{_fmt(damping)}" friction="0"/></joint>\n'
            )
            out.append(f'  <link name="link{i}_motion"/>\n')
            out.append(f'  <joint name="link{i}_fixed" type="fixed"><parent link="link{i}_motion"/>'
                       f'<child link="link{i}"/>{_origin(A)}</joint>\n')
            motion_frame_in_child = np.linalg.inv(A)
        # visuals in link i's frame: from the previous DH origin along z (d, revolute rows
        # only: a prismatic d changes with q) to the motion frame, then along x (a) to ours
        if row.joint == "fixed":
            vis = _segment_visual(motion_frame_in_child[:3, 3], np.zeros(3), r, "link")
        else:
            back = dh_matrix(0.0, 0.0, -row.d if row.joint == "revolute" else 0.0, 0.0)
            axis_frame = motion_frame_in_child @ back  # frame i-1's origin, z along the joint axis
            vis = (_segment_visual(axis_frame[:3, 3], motion_frame_in_child[:3, 3], r, "link")
                   + _segment_visual(motion_frame_in_child[:3, 3], np.zeros(3), r, "link")
                   + _joint_visual(axis_frame, row.joint, r))
        out.append(f'  <link name="link{i}">\n' + _inertial_xml(inertial) + vis + "  </link>\n")
    out.append('  <joint name="ee_fixed" type="fixed"><parent link="link%d"/><child link="ee"/>%s</joint>\n'
               % (len(arm.rows), _origin(np.array(arm.ee))))
    out.append('  <link name="ee"/>\n')
    out.append("</robot>\n")
    return "".join(out)
