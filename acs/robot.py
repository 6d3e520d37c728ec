"""``Robot``: a Pinocchio model with its end-effector frame, limits and provenance.

``load(name_or_path)`` is the one entry point: a shipped arm (``rrr``, ``rpr``,
``irb1600``, ``link1``), an arm of example-robot-data (``ur5``, ``panda``) or the path of
any URDF of a serial chain.
"""
from __future__ import annotations

import contextlib
import copy
import importlib.util
import math
import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .errors import (
    InputValueError,
    PhysicalConsistencyWarning,
    URDFError,
    as_bool,
    as_finite_scalar,
    as_positive,
    as_vector,
    unknown_name,
)
from .model_source import MAX_URDF_BYTES as MAX_URDF_BYTES  # the cap load applies, documented here too
from .model_source import read_urdf_bytes
from .robots import DEFINITIONS, URDF_DIR, canonical_name
from .robots.dh import ArmDefinition, Motor


@dataclass(frozen=True)
class ExampleArm:
    """An arm of example-robot-data: where its URDF lies and how to reduce it."""

    relpath: str
    ee_frame: str
    locked_joints: tuple[str, ...] = ()
    named_poses: dict[str, tuple[float, ...]] = field(default_factory=dict)


EXAMPLE_ARMS: dict[str, ExampleArm] = {
    "ur5": ExampleArm("ur_description/urdf/ur5_robot.urdf", "tool0",
                      named_poses={"home": (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)}),
    "panda": ExampleArm("panda_description/urdf/panda.urdf", "panda_hand",
                        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
                        named_poses={"home": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)}),
}


def known_robots() -> list[str]:
    """Names ``load`` accepts besides a URDF path."""
    return sorted([*DEFINITIONS, *EXAMPLE_ARMS])


@dataclass
class Robot:
    """A serial arm ready for kinematics, dynamics and simulation.

    Attributes
    ----------
    name : str
    model : pinocchio.Model
        The kinematic tree; ``model.gravity`` is the gravity acceleration in the world.
    urdf_path : pathlib.Path
        The URDF the model was built from (the Lagrangian and the viewer read it too).
    ee_frame : str
        Name of the end-effector frame; ``ee_frame_id`` its Pinocchio index.
    definition : ArmDefinition or None
        The DH definition for the shipped arms, ``None`` for a plain URDF.
    package_dirs : list of str
        Where ``package://`` mesh URIs resolve.
    locked : dict
        Joints of the URDF locked at a value to make this model (e.g. the Panda's fingers).

    Examples
    --------
    >>> import numpy as np, acs
    >>> robot = acs.load("rpr")
    >>> robot.joint_types
    ['revolute', 'prismatic', 'revolute']
    >>> robot.nq == robot.nv == robot.model.nq
    True
    >>> robot.pose("home")
    array([0., 0., 0.])
    >>> bool(np.all(robot.within_limits(robot.home())))
    True
    """

    name: str
    model: pin.Model
    urdf_path: Path
    ee_frame: str
    definition: ArmDefinition | None = None
    package_dirs: list[str] = field(default_factory=list)
    locked: dict[str, float] = field(default_factory=dict)
    named_poses: dict[str, tuple[float, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.model.existFrame(self.ee_frame):
            raise URDFError(f"{self.urdf_path}: no frame named {self.ee_frame!r}")
        self.ee_frame_id = self.model.getFrameId(self.ee_frame)

    # -- sizes and limits ------------------------------------------------------------
    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.names)[1:]

    @property
    def joint_types(self) -> list[str]:
        """``"revolute"`` or ``"prismatic"`` per joint (continuous joints count as revolute)."""
        out = []
        for j in self.model.joints[1:]:
            short = j.shortname()
            out.append("prismatic" if "Prismatic" in short or short.startswith("JointModelP") else "revolute")
        return out

    @property
    def lower(self) -> NDArray[np.float64]:
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper(self) -> NDArray[np.float64]:
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def velocity_limit(self) -> NDArray[np.float64]:
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def damping(self) -> NDArray[np.float64]:
        """Viscous joint friction from the URDF ``<dynamics damping>`` [N m s/rad or N s/m]."""
        return np.array(self.model.damping, dtype=float)

    @property
    def motors(self) -> tuple[Motor, ...] | None:
        return self.definition.motors if self.definition is not None else None

    @property
    def gravity(self) -> NDArray[np.float64]:
        return np.array(self.model.gravity.linear, dtype=float)

    # -- helpers ---------------------------------------------------------------------
    def new_data(self) -> pin.Data:
        """A fresh Pinocchio ``Data``: each user (plant, controller, viewer) owns one."""
        return self.model.createData()

    def check_q(self, q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
        """``q`` as a finite ``(nq,)`` vector, or a clear error."""
        return as_vector(q, self.nq, name)

    def check_v(self, v: ArrayLike, name: str = "v") -> NDArray[np.float64]:
        return as_vector(v, self.nv, name)

    @property
    def wraps(self) -> NDArray[np.bool_]:
        """Per joint, True where ``q`` and ``q + 2πk`` are one configuration: a revolute joint with finite
        limits (its range is judged modulo 2π); False for a prismatic joint and for an unlimited one."""
        return wrapping_joints(self.joint_types, self.lower, self.upper)

    def within_limits(self, q: ArrayLike, *, tol: float = 1e-6) -> NDArray[np.bool_]:
        """Per joint, True if ``q`` lies inside its limits within ``tol`` [rad or m]; a revolute joint is inside
        when some ``q + 2πk`` is (the IRB1600's J3 spans −245° … +65°: 2.1561 rad is −4.1271 rad there)."""
        q = self.check_q(q)
        tol = as_positive(tol, "tol", allow_zero=True)
        return self.limit_excess(q) <= tol

    def limit_excess(self, q: ArrayLike) -> NDArray[np.float64]:
        """How far each joint of ``q`` lies beyond its limits [rad or m]: ``max(0, lower − q, q − upper)`` of
        [`in_limits`][acs.robot.Robot.in_limits] ``(q)``, 0 on a joint inside its range (a nonzero entry names a
        violated limit and
        by how much; a revolute joint's is the distance of the nearest ``q + 2πk``)."""
        q = self.check_q(q)
        return _excess(nearest_turn(q, self.lower, self.upper, self.wraps), self.lower, self.upper)

    def in_limits(self, q: ArrayLike) -> NDArray[np.float64]:
        """``q`` with each revolute joint turned by the ``2πk`` that brings it inside its limits (of those, the
        one nearest ``q``), or nearest them when none does; prismatic and unlimited joints unchanged."""
        q = self.check_q(q)
        return nearest_turn(q, self.lower, self.upper, self.wraps)

    def warn_limits(self, q: ArrayLike, name: str = "q") -> bool:
        """Warn (``UserWarning``) naming each joint of ``q`` outside its limits; True if all inside."""
        q = self.check_q(q, name)
        bad = np.flatnonzero(~self.within_limits(q))
        for i in bad:
            warnings.warn(
                f"{self.name}: {name}[{i}] = {q[i]:.4f} is outside joint {i + 1}'s limits "
                f"[{self.lower[i]:.4f}, {self.upper[i]:.4f}]",
                stacklevel=2,
            )
        return bad.size == 0

    def neutral(self) -> NDArray[np.float64]:
        return np.array(pin.neutral(self.model), dtype=float)

    def pose(self, name: str) -> NDArray[np.float64]:
        """A named configuration (``home``, ...)."""
        if not isinstance(name, str) or name not in self.named_poses:
            raise unknown_name(f"pose of {self.name}", str(name), self.named_poses)
        return np.array(self.named_poses[name], dtype=float)

    def home(self) -> NDArray[np.float64]:
        """The ``home`` named pose, or the neutral configuration when the arm has none."""
        return self.pose("home") if "home" in self.named_poses else self.neutral()

    def random_q(self, rng: np.random.Generator, margin: float = 0.0) -> NDArray[np.float64]:
        """A uniformly random configuration inside the limits (infinite limits: ±π)."""
        margin = as_positive(margin, "margin", allow_zero=True)
        if margin >= 0.5:
            raise InputValueError(f"margin: the fraction of each range kept clear must be < 0.5, got {margin:g}")
        lo = np.where(np.isfinite(self.lower) & (self.lower > -1e10), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper) & (self.upper < 1e10), self.upper, np.pi)
        span = hi - lo
        return lo + margin * span + rng.random(self.nq) * span * (1 - 2 * margin)

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, ee={self.ee_frame!r}, urdf={str(self.urdf_path)!r})"

    def __str__(self) -> str:
        """A readable summary, like Robotics Toolbox's: DH table, joints with limits and masses, named poses."""
        return describe(self)


def _fmt(x: float, unit: str = "") -> str:
    if not math.isfinite(x) or abs(x) > 1e10:
        return "∞" if x > 0 else "−∞"
    text = f"{x:.4g}".replace("-", "−")
    return "0" if text == "−0" else text + unit


def _angle(x: float) -> str:
    """An angle as a multiple of π where it is one (π/2, −π), else in rad."""
    for den in (1, 2, 3, 4, 6):
        k = x * den / math.pi
        if abs(k - round(k)) < 1e-9 and round(k) != 0:
            num = int(round(k))
            frac = ("" if abs(num) == 1 else str(abs(num))) + "π" + ("" if den == 1 else f"/{den}")
            return ("−" if num < 0 else "") + frac
    return _fmt(x)


def _plus(var: str, text: str, value: float) -> str:
    """``q2 + offset`` written as ``q2−π/2`` or ``q2+0.3`` (just ``q2`` for a zero offset)."""
    if value == 0:
        return var
    return var + (text if text.startswith("−") else "+" + text)


# ----------------------------------------------------------------------------- joint ranges

#: a limit at or beyond this magnitude is "no limit" (URDF continuous joints, Pinocchio's ±1.8e308)
UNLIMITED = 1e10
TWO_PI = 2.0 * math.pi


def wrapping_joints(joint_types: Sequence[str], lower: ArrayLike, upper: ArrayLike) -> NDArray[np.bool_]:
    """True per revolute joint with finite limits (below `UNLIMITED`): the joints whose range is
    judged modulo 2π. A revolute joint with a limited range cannot wrap, but the angles ``q`` and
    ``q + 2πk`` are one pose of it, so a pose is inside when one of them is."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    revolute = np.array([t == "revolute" for t in joint_types], dtype=bool)
    return revolute & (np.abs(lo) < UNLIMITED) & (np.abs(hi) < UNLIMITED)


def _excess(q: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """``max(0, lower − q, q − upper)`` element-wise, no wrapping."""
    return np.maximum(0.0, np.maximum(lower - q, q - upper))


def nearest_turn(q: ArrayLike, lower: ArrayLike, upper: ArrayLike, wraps: ArrayLike) -> NDArray[np.float64]:
    """``q`` (shape (..., n)) with each wrapping joint (``wraps``, (n,)) turned by the ``2πk`` that puts it
    inside ``[lower, upper]`` — the smallest |k| when several do (a range wider than 2π) — or, when none
    does, the ``k`` that leaves it least far outside (the smaller |k| on a tie). Other joints unchanged."""
    q = np.asarray(q, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    w = np.asarray(wraps, dtype=bool)
    lo_w, hi_w = np.where(w, lo, 0.0), np.where(w, hi, 0.0)
    with np.errstate(invalid="ignore"):
        kmin = np.ceil((lo_w - q) / TWO_PI)    # the smallest k with q + 2πk ≥ lower
        kmax = np.floor((hi_w - q) / TWO_PI)   # the largest k with q + 2πk ≤ upper
    inside = kmin <= kmax
    k_in = np.clip(0.0, kmin, np.maximum(kmin, kmax))
    # none inside: q + 2π kmax lies below the range and q + 2π kmin above it; the nearer of the two
    below = lo_w - (q + TWO_PI * kmax)
    above = q + TWO_PI * kmin - hi_w
    k_out = np.where((below < above) | ((below == above) & (np.abs(kmax) <= np.abs(kmin))), kmax, kmin)
    k = np.where(inside, k_in, k_out)
    return np.where(w & np.isfinite(q), q + TWO_PI * k, q)


def path_in_limits(Q: ArrayLike, lower: ArrayLike, upper: ArrayLike, wraps: ArrayLike) -> NDArray[np.float64]:
    """A continuous path ``Q`` (N, n) turned, joint by joint, by the one ``2πk`` that
    [`nearest_turn`][acs.robot.nearest_turn]
    gives its first sample: a revolute joint with a limited range cannot wrap, so the whole path lies in
    one turn, and the path leaves the range wherever the turned ``Q`` is outside ``[lower, upper]``."""
    Q = np.asarray(Q, dtype=float)
    if not Q.shape[0]:
        return Q
    return Q + (nearest_turn(Q[0], lower, upper, wraps) - Q[0])


def describe(robot: Robot) -> str:
    """The text of ``print(robot)``: DH table (shipped arms), joints, limits, link masses, named poses."""
    lines = [f"{robot.name}: {robot.nq}-DoF serial arm, end effector {robot.ee_frame!r}, URDF {robot.urdf_path}"]
    if robot.definition is not None:
        lines.append("standard DH (H = Rz(θ) Tz(d) Tx(a) Rx(α); q adds to θ (revolute) or d (prismatic)):")
        lines.append(f"  {'row':>3}  {'joint':<9} {'a [m]':>8} {'α':>6} {'d [m]':>8} {'θ':>8}")
        k = 0
        for i, row in enumerate(robot.definition.rows, 1):
            if row.joint == "fixed":
                kind = "fixed"
                d, theta = _fmt(row.d), _angle(row.theta)
            else:
                k += 1
                kind = row.joint
                d = _plus(f"q{k}", _fmt(row.d), row.d) if row.joint == "prismatic" else _fmt(row.d)
                theta = _plus(f"q{k}", _angle(row.theta), row.theta) if row.joint == "revolute" else _angle(row.theta)
            lines.append(f"  {i:>3}  {kind:<9} {_fmt(row.a):>8} {_angle(row.alpha):>6} {d:>8} {theta:>8}")
    masses = [inertia.mass for inertia in robot.model.inertias][1:]
    lines.append(f"  {'joint':<14} {'type':<9} {'lower':>11} {'upper':>11} {'v max':>12} {'link mass [kg]':>15}")
    for j, (name, kind) in enumerate(zip(robot.joint_names, robot.joint_types)):
        unit = " m" if kind == "prismatic" else " rad"
        speed = " m/s" if kind == "prismatic" else " rad/s"
        lines.append(f"  {name:<14} {kind:<9} {_fmt(robot.lower[j], unit):>11} {_fmt(robot.upper[j], unit):>11} "
                     f"{_fmt(robot.velocity_limit[j], speed):>12} {_fmt(masses[j]):>15}")
    fixed = sum(i.mass for i in robot.model.inertias[:1])
    total = sum(masses) + fixed
    gravity = ", ".join(_fmt(float(g)) for g in robot.gravity)
    lines.append(f"  total mass {_fmt(total)} kg (bodies fixed to the base included); gravity ({gravity}) m/s²"
                 + ("; a motor on every joint (gear ratio, rotor inertia)" if robot.motors else ""))
    if robot.locked:
        lines.append("  locked joints: " + ", ".join(f"{k} = {v:g}" for k, v in robot.locked.items()))
    if robot.named_poses:
        lines.append("named poses:")
        for name, q in robot.named_poses.items():
            lines.append(f"  {name:<18} (" + ", ".join(_fmt(v) for v in q) + ")")
    return "\n".join(lines)


# ------------------------------------------------------------------------------ loading


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of example-robot-data (the cmeel install prefix)."""
    candidates = []
    spec = importlib.util.find_spec("cmeel")  # not imported: importing cmeel leaves a temporary folder behind
    if spec is not None and spec.origin:
        candidates.append(Path(spec.origin).resolve().parent)
    for p in sys.path:
        candidates.append(Path(p) / "cmeel.prefix")
    for base in candidates:
        for sub in ("share/example-robot-data/robots", "cmeel.prefix/share/example-robot-data/robots"):
            d = base / sub
            if d.is_dir():
                return d
    raise URDFError("example-robot-data is not installed (pip install example-robot-data): "
                    "its robots folder was not found under cmeel.prefix/share/example-robot-data/robots")


def _shipped_urdf(definition: ArmDefinition) -> Path:
    """The committed URDF of a shipped arm: package data in ``acs/urdf/``, installed with the wheel."""
    path = URDF_DIR / f"{definition.name}.urdf"
    if not path.is_file():
        raise URDFError(f"{path}: the shipped URDF of {definition.name!r} is missing from the installation "
                        "(reinstall acs; `python -m acs.robots` regenerates it in a source tree)")
    return path


#: most moving (revolute, continuous, prismatic) joints of a model ``load`` builds
MAX_JOINTS = 64
#: most ``<joint>`` (fixed ones included) and ``<link>`` elements of a URDF ``load`` reads
MAX_ELEMENTS = 256
#: relative tolerance of the inertia checks (positive semi-definite, triangle inequality), × the largest
#: principal moment: room for the rounding of inertias printed with 5 significant digits
INERTIA_RTOL = 1e-4
#: largest mass of one link [kg] and principal moment of its inertia [kg m²] ``load`` accepts: far above
#: any arm's link (1000 t), far below what overflows the dynamics (m r² v² of a 1e300 kg link is inf)
MAX_LINK_MASS = 1e6
MAX_LINK_INERTIA = 1e6
#: largest coordinate of an origin [m] ``load`` accepts (1000 km)
MAX_LENGTH = 1e6

_MOVING = {"revolute", "continuous", "prismatic"}
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _number(text: str | None, what: str, path: Path | str, *, default: float | None = None) -> float:
    """``text`` as a finite float, or a [`URDFError`][acs.errors.URDFError] naming ``what``."""
    if text is None:
        if default is None:
            raise URDFError(f"{path}: {what} is missing")
        return default
    try:
        value = float(text)
    except ValueError:
        raise URDFError(f"{path}: {what} = {text!r} is not a number") from None
    if not math.isfinite(value):
        raise URDFError(f"{path}: {what} = {text!r} is not finite")
    return value


def _vector(text: str | None, what: str, path: Path | str, default: str = "0 0 0") -> NDArray[np.float64]:
    parts = (default if text is None else text).split()
    if len(parts) != 3:
        raise URDFError(f"{path}: {what} = {text!r}: expected 3 numbers")
    return np.array([_number(p, what, path) for p in parts])


def _check_origin(el: ET.Element, owner: str, path: Path | str) -> None:
    origin = el.find("origin")
    if origin is not None:
        xyz = _vector(origin.get("xyz"), f"{owner}: <origin xyz>", path)
        if np.max(np.abs(xyz)) > MAX_LENGTH:
            raise URDFError(f"{path}: {owner}: <origin xyz> = {origin.get('xyz')!r} lies beyond {MAX_LENGTH:g} m")
        _vector(origin.get("rpy"), f"{owner}: <origin rpy>", path)


def _check_inertial(link: ET.Element, path: Path | str) -> list[str]:
    """Mass and inertia of one link: numbers, finite, 0 ≤ m ≤ `MAX_LINK_MASS`, inertia positive
    semi-definite (a [`URDFError`][acs.errors.URDFError] otherwise).

    Returns the physical inconsistencies acs can still compute with, each naming the link: principal
    moments that break the triangle inequality I1 + I2 ≥ I3 (no body has them), an inertia without
    mass. Textbook models have both (Corke's Puma 560: link 1 of no mass and inertia diag(0, 0.35, 0)).
    """
    inertial = link.find("inertial")
    if inertial is None:
        return []
    owner = f"link {link.get('name')!r}"
    _check_origin(inertial, f"{owner} <inertial>", path)
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise URDFError(f"{path}: {owner}: <inertial> has no <mass value=...>")
    mass = _number(mass_el.get("value"), f"{owner}: mass", path)
    if mass < 0:
        raise URDFError(f"{path}: {owner}: mass = {mass:g} kg is negative")
    if mass > MAX_LINK_MASS:
        raise URDFError(f"{path}: {owner}: mass = {mass:g} kg is beyond {MAX_LINK_MASS:g} kg, the most acs accepts "
                        "for one link")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise URDFError(f"{path}: {owner}: <inertial> has no <inertia> (a URDF inertia needs all six of "
                        f"{' '.join(_INERTIA_KEYS)})")
    missing = [k for k in _INERTIA_KEYS if inertia_el.get(k) is None]
    if missing:
        raise URDFError(f"{path}: {owner}: <inertia> lacks {', '.join(missing)} (a URDF inertia needs all six of "
                        f"{' '.join(_INERTIA_KEYS)})")
    v = {k: _number(inertia_el.get(k), f"{owner}: inertia {k}", path) for k in _INERTIA_KEYS}
    inertia = np.array([[v["ixx"], v["ixy"], v["ixz"]],   # symmetric by construction: URDF gives 6 entries
                        [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]]])
    moments = np.sort(np.linalg.eigvalsh(inertia))
    scale = float(np.max(np.abs(moments)))
    tol = INERTIA_RTOL * scale
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        raise URDFError(f"{path}: {owner}: the inertia is not positive semi-definite (principal moments "
                        f"{shown} kg m²)")
    if scale > MAX_LINK_INERTIA:
        raise URDFError(f"{path}: {owner}: the inertia's principal moments {shown} kg m² are beyond "
                        f"{MAX_LINK_INERTIA:g} kg m², the most acs accepts for one link")
    issues = []
    if moments[0] + moments[1] < moments[2] - tol:
        issues.append(f"{owner}: the inertia's principal moments {shown} kg m² violate the triangle "
                      "inequality I1 + I2 ≥ I3 (no body has them)")
    if mass == 0 and scale > 0:
        issues.append(f"{owner}: an inertia (principal moments {shown} kg m²) without mass")
    return issues


def _check_joint(joint: ET.Element, path: Path | str, locked: Sequence[str] = ()) -> None:
    """Type, origin, axis and limits of one joint; mimic joints are refused (unless ``locked``)."""
    name = joint.get("name")
    owner = f"joint {name!r}"
    jtype = joint.get("type")
    if jtype not in _MOVING | {"fixed"}:
        raise URDFError(f"{path}: {owner} has type {jtype!r}; acs handles serial chains "
                        "of revolute, continuous, prismatic and fixed joints")
    _check_origin(joint, owner, path)
    if jtype == "fixed":
        return
    mimic = joint.find("mimic")
    if mimic is not None and name not in locked:
        raise URDFError(f"{path}: {owner} mimics joint {mimic.get('joint')!r}: mimic joints are not supported "
                        "(acs treats every joint as independent); declare it as its own joint")
    axis_el = joint.find("axis")
    axis = _vector(axis_el.get("xyz") if axis_el is not None else None, f"{owner}: <axis xyz>", path,
                   default="1 0 0")
    if np.max(np.abs(axis)) > MAX_LENGTH:  # Pinocchio's normalization overflows to a zero axis
        raise URDFError(f"{path}: {owner}: <axis xyz> = {axis_el.get('xyz') if axis_el is not None else ''!r} has a "
                        f"component beyond {MAX_LENGTH:g}; an axis is a direction (give a unit vector)")
    if not np.linalg.norm(axis) > 1e-12:
        raise URDFError(f"{path}: {owner}: the axis is zero")
    limit = joint.find("limit")
    if limit is None:
        if jtype == "continuous":
            return
        raise URDFError(f"{path}: {owner} is {jtype} but has no <limit lower upper effort velocity>")
    for key in ("effort", "velocity"):
        if jtype == "continuous" and limit.get(key) is None:
            continue
        value = _number(limit.get(key), f"{owner}: <limit {key}>", path)
        if value < 0:
            raise URDFError(f"{path}: {owner}: <limit {key}> = {value:g} is negative")
    if jtype == "continuous":
        return
    lower = _number(limit.get("lower"), f"{owner}: <limit lower>", path, default=0.0)
    upper = _number(limit.get("upper"), f"{owner}: <limit upper>", path, default=0.0)
    if lower > upper:
        raise URDFError(f"{path}: {owner}: lower limit {lower:g} > upper limit {upper:g}")


def _parse_urdf(path: Path, locked: Sequence[str] = (), *, consistency: str = "ignore",
                defer_mimic: bool = False) -> ET.Element:
    """Read and check a URDF before Pinocchio sees it: size, XML, element counts, joints, inertias.

    ``locked`` names joints the model locks (a mimic joint is accepted there). The physical
    inconsistencies of `_check_inertial` are ignored (``consistency="ignore"``: the URDF was
    loaded already), warned about as a [`PhysicalConsistencyWarning`][acs.errors.PhysicalConsistencyWarning]
    (``"warn"``)
    or refused (``"strict"``). ``defer_mimic`` accepts every mimic joint here: the caller refuses
    those it does not lock (`_check_mimic`).
    """
    data = read_urdf_bytes(path)  # at most MAX_URDF_BYTES, within check_xml_shape's caps
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise URDFError(f"{path}: malformed XML ({exc})") from None
    if root.tag != "robot":
        raise URDFError(f"{path}: root element is <{root.tag}>, a URDF needs <robot>")
    links = root.findall("link")
    if not links:
        raise URDFError(f"{path}: the URDF has no <link>")
    joints = root.findall("joint")
    moving = sum(j.get("type") in _MOVING for j in joints)
    if moving > MAX_JOINTS:
        raise URDFError(f"{path}: {moving} moving joints; acs handles at most {MAX_JOINTS}")
    if len(joints) > MAX_ELEMENTS or len(links) > MAX_ELEMENTS + 1:
        raise URDFError(f"{path}: {len(joints)} joints and {len(links)} links; acs reads at most {MAX_ELEMENTS} "
                        "of each")
    for j in joints:
        _check_joint(j, path, [str(j.get("name"))] if defer_mimic else locked)
    issues = [issue for link in links for issue in _check_inertial(link, path)]
    if issues and consistency == "strict":
        raise URDFError(f"{path}: {issues[0]}" + (f" (and {len(issues) - 1} more)" if len(issues) > 1 else "")
                        + "; strict=True refuses physically inconsistent inertial data")
    if consistency == "warn":
        for issue in issues:
            warnings.warn(f"{path}: {issue}", PhysicalConsistencyWarning, stacklevel=3)
    return root


def _check_urdf_file(path: Path) -> ET.Element:
    """The checked XML tree of the URDF at ``path`` (see `_parse_urdf`)."""
    return _parse_urdf(path)


def mesh_uris(root: ET.Element) -> list[str]:
    """The ``filename`` of every ``<mesh>`` of the URDF's visuals and collisions, in order."""
    return [m.get("filename", "") for tag in ("visual", "collision")
            for el in root.iter(tag) for m in el.iter("mesh")]


def _inside(path: str, roots: Sequence[str]) -> bool:
    real = os.path.realpath(path)
    for r in roots:
        base = os.path.realpath(r)
        if real == base or real.startswith(base.rstrip(os.sep) + os.sep):
            return True
    return False


def resolve_mesh(uri: str, urdf_dir: str | os.PathLike[str], package_dirs: Sequence[str]) -> Path | None:
    """Where a mesh URI of a URDF points, if acs may open it; ``None`` otherwise.

    ``package://pkg/file`` resolves under each of ``package_dirs``; ``file://`` URIs and absolute
    paths stand for themselves; a relative path is relative to the URDF's folder ``urdf_dir``.
    The path, with its symbolic links and ``..`` resolved, must lie inside ``urdf_dir`` or one of
    ``package_dirs`` (any other URI scheme is refused): a URDF cannot make acs read
    ``/etc/passwd`` or ``/proc/self/environ``.
    """
    roots = [str(urdf_dir), *map(str, package_dirs)]
    if uri.startswith("package://"):
        rest = uri[len("package://"):]
        if not rest or rest.startswith("/"):
            return None
        for pd in package_dirs:
            candidate = os.path.join(str(pd), rest)
            if _inside(candidate, roots):
                return Path(os.path.realpath(candidate))
        return None
    if uri.startswith("file://"):
        uri = uri[len("file://"):]
    elif "://" in uri or not uri:
        return None
    candidate = uri if os.path.isabs(uri) else os.path.join(str(urdf_dir), uri)
    return Path(os.path.realpath(candidate)) if _inside(candidate, roots) else None


def known_package_dirs() -> list[str]:
    """The package folders acs resolves ``package://`` URIs in besides a URDF's own folder:
    example-robot-data's ``share`` folder, when it is installed."""
    try:
        return [str(example_robot_data_dir().parent.parent)]
    except URDFError:
        return []


_MESH_WARNED: set[str] = set()


def _warn_meshes(root: ET.Element, path: Path, package_dirs: Sequence[str]) -> None:
    """One warning naming the mesh URIs that point outside the allowed folders (acs never opens them)."""
    refused = [u for u in mesh_uris(root) if resolve_mesh(u, path.resolve().parent, package_dirs) is None]
    if refused:
        shown = ", ".join(repr(u) for u in dict.fromkeys(refused))
        message = (f"{path}: mesh file(s) outside the URDF's folder and acs's package folders are not opened: "
                   f"{shown}")
        if message not in _MESH_WARNED:  # once per process, however often the URDF is loaded
            _MESH_WARNED.add(message)
            warnings.warn(message, stacklevel=3)


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Capture file descriptor 2 (urdfdom's console_bridge writes there) into a list of lines.

    acs reports a URDF's problems in its own words; the parser's lines are kept for the error
    message when Pinocchio fails anyway, and dropped otherwise.
    """
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable fd 2 (embedded interpreters): capture nothing
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(ln.strip() for ln in tmp.read().decode("utf-8", "replace").splitlines() if ln.strip())


def _model_xml(root: ET.Element) -> tuple[str, list[str]]:
    """The URDF text Pinocchio builds from, and the continuous joints in it.

    A continuous joint becomes a revolute joint (one angle q [rad], not Pinocchio's (cos, sin)
    pair) whose infinite limits `_build_model` sets after the build.
    """
    continuous = []
    for j in root.findall("joint"):
        if j.get("type") == "continuous":
            continuous.append(j.get("name", ""))
            j.set("type", "revolute")
            limit = j.find("limit")
            if limit is None:
                limit = ET.SubElement(j, "limit")
            limit.set("lower", "-1e300")
            limit.set("upper", "1e300")
            limit.set("effort", limit.get("effort", "0"))
            limit.set("velocity", limit.get("velocity", "0"))
    return ET.tostring(root, encoding="unicode"), continuous


def _build_model(path: Path, root: ET.Element | None = None, locked: Sequence[str] = (), *,
                 consistency: str = "ignore") -> pin.Model:
    """Pinocchio's model of the checked URDF ``root`` (read from ``path`` when not given, with the
    ``consistency`` checks of `_parse_urdf`)."""
    root = copy.deepcopy(root) if root is not None else _parse_urdf(path, locked, consistency=consistency)
    xml, continuous = _model_xml(root)
    try:
        with _captured_stderr() as noise:
            model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        detail = "; ".join(ln for ln in noise if not ln.startswith("at line")) or str(exc)
        raise URDFError(f"{path}: Pinocchio cannot build a model ({detail})") from None
    for name in continuous:
        if model.existJointName(name):
            j = model.joints[model.getJointId(name)]
            lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
            lo[j.idx_q], hi[j.idx_q] = -np.inf, np.inf
            model.lowerPositionLimit, model.upperPositionLimit = lo, hi
    return model


def _check_mimic(root: ET.Element, path: Path | str, locked: Mapping[str, float]) -> None:
    """Refuse a mimic joint the model does not lock (the message of `_check_joint`)."""
    for j in root.findall("joint"):
        mimic = j.find("mimic")
        if mimic is not None and j.get("type") in _MOVING and j.get("name") not in locked:
            raise URDFError(f"{path}: joint {j.get('name')!r} mimics joint {mimic.get('joint')!r}: mimic joints are "
                            "not supported (acs treats every joint as independent); declare it as its own joint, or "
                            "lock it (lock={name: value})")


def _is_serial(model: pin.Model) -> bool:
    return all(model.parents[i] == i - 1 for i in range(2, model.njoints))


def _tool_frame(model: pin.Model, root: ET.Element, path: Path | str) -> str:
    """The end-effector frame of a tree that branches (a hand with fingers): the last link fixed to the
    joint where the chain from the base first splits, a link that is nobody's parent if there is one."""
    joint = 0
    while True:
        children = [i for i in range(1, model.njoints) if model.parents[i] == joint]
        if len(children) != 1:
            break
        joint = children[0]
    if joint == 0:
        raise URDFError(f"{path}: joint {model.names[children[1]]!r} branches off the base beside joint "
                        f"{model.names[children[0]]!r}; acs handles serial chains: name the end-effector frame "
                        "(ee_frame=...) to choose one")
    parent_tags = (j.find("parent") for j in root.findall("joint"))
    parents = {p.get("link") for p in parent_tags if p is not None}
    bodies = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == joint]
    leaves = [name for name in bodies if name not in parents]
    return (leaves or bodies)[-1]


def _lock_joints(full: pin.Model, root: ET.Element, path: Path, ee_frame: str | None, lock: Mapping[str, float]
                 ) -> tuple[pin.Model, str, dict[str, float], list[str]]:
    """``(model, end-effector frame, locked joints, locked by default)``: the joints of ``lock`` locked at
    their values and, in a tree that branches, the joints that do not move the end-effector frame (a
    gripper's fingers) at 0 (or the limit nearest to 0). A serial chain with nothing to lock is ``full``."""
    movable = [str(n) for n in list(full.names)[1:]]
    values: dict[str, float] = {}
    for name, value in lock.items():
        if not isinstance(name, str) or name not in movable:
            raise unknown_name("joint to lock", str(name), movable)
        j = full.joints[full.getJointId(name)]
        v = as_finite_scalar(value, f"lock[{name!r}]")
        lo, hi = float(full.lowerPositionLimit[j.idx_q]), float(full.upperPositionLimit[j.idx_q])
        if not lo <= v <= hi:
            raise InputValueError(f"lock[{name!r}]: {v:g} is outside the joint's limits [{lo:g}, {hi:g}]")
        values[name] = v
    serial = _is_serial(full)
    frame = ee_frame or (_guess_ee_frame(full, root) if serial else _tool_frame(full, root, path))
    off_chain: list[str] = []
    if not serial:  # a serial chain keeps the joints after an end-effector frame chosen inside it
        if not full.existFrame(frame):
            raise URDFError(f"{path}: no frame named {frame!r}")
        support = set(full.supports[full.frames[full.getFrameId(frame)].parentJoint])
        off_chain = [n for n in movable if full.getJointId(n) not in support and n not in values]
    for name in off_chain:
        j = full.joints[full.getJointId(name)]
        lo, hi = float(full.lowerPositionLimit[j.idx_q]), float(full.upperPositionLimit[j.idx_q])
        values[name] = min(max(0.0, lo), hi)
    if not values:
        return full, frame, {}, []
    q = np.array(pin.neutral(full), dtype=float)
    for name, v in values.items():
        j = full.joints[full.getJointId(name)]
        if j.nq == 1:
            q[j.idx_q] = v
    ids = sorted(full.getJointId(n) for n in values)
    model = pin.buildReducedModel(full, ids, q)
    locked = {n: values[n] for n in movable if n in values}  # in the URDF's order
    return model, frame, locked, off_chain


def _guess_ee_frame(model: pin.Model, root: ET.Element) -> str:
    """The last link of the chain: a link that is nobody's parent, deepest first."""
    parent_tags = (j.find("parent") for j in root.findall("joint"))
    parents = {p.get("link") for p in parent_tags if p is not None}
    leaves = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.name not in parents]
    if leaves:
        return leaves[-1]
    return model.frames[-1].name


def _check_size(model: pin.Model, path: Path | str) -> None:
    if model.nv > MAX_JOINTS:
        raise URDFError(f"{path}: {model.nv} degrees of freedom; acs handles at most {MAX_JOINTS}")


def _check_serial(model: pin.Model, path: Path | str) -> None:
    for i in range(2, model.njoints):
        if model.parents[i] != i - 1:
            raise URDFError(f"{path}: joint {model.names[i]!r} branches off joint {model.names[model.parents[i]]!r}; "
                            "acs handles serial chains only")
    for j in model.joints[1:]:
        if j.nq != j.nv or j.nq != 1:
            raise URDFError(f"{path}: joint {model.names[j.id]!r} ({j.shortname()}) has {j.nv} degrees of freedom "
                            f"and {j.nq} coordinates; acs handles 1-DoF revolute, continuous and prismatic joints")


def _check_inertia(model: pin.Model, path: Path | str) -> None:
    """Reject a chain whose mass matrix is singular: a joint that moves no mass (B(q) not invertible)."""
    data = model.createData()
    q = pin.neutral(model)
    M = np.array(pin.crba(model, data, q))
    M = np.triu(M) + np.triu(M, 1).T + np.diag(np.asarray(model.armature, dtype=float))
    if not np.all(np.isfinite(M)):
        raise URDFError(f"{path}: the inertial data give a non-finite mass matrix")
    scale = max(1.0, float(np.max(np.abs(M))))
    massless = [model.names[i + 1] for i in range(model.nv) if M[i, i] <= 0.0]
    if massless:
        raise URDFError(f"{path}: joint(s) {', '.join(map(repr, massless))} move no mass or inertia "
                        "(add <inertial> to the links after them): the mass matrix B(q) is singular")
    light = [i for i in range(model.nv) if M[i, i] <= 1e-12 * scale]
    if light:
        top = int(np.argmax(np.diag(M)))
        raise URDFError(f"{path}: joint(s) {', '.join(repr(model.names[i + 1]) for i in light)} move(s) almost no "
                        f"mass: B_ii = {float(M[light[0], light[0]]):.3g} against {float(M[top, top]):.3g} at joint "
                        f"{model.names[top + 1]!r}; the mass matrix B(q) is singular to rounding (check the "
                        "links' <inertial> data)")
    if float(np.min(np.linalg.eigvalsh(M))) <= 1e-12 * scale:
        raise URDFError(f"{path}: the mass matrix B(q) is singular at the neutral configuration; "
                        "check the links' <inertial> data")


def load(name_or_path: str | os.PathLike[str], *, ee_frame: str | None = None, strict: bool = False,
         lock: Mapping[str, float] | None = None) -> Robot:
    """Load a robot by name or URDF path.

    Parameters
    ----------
    name_or_path : str or path
        ``rrr``, ``rpr``, ``irb1600``, ``link1``, ``ur5``, ``panda``, or a URDF file.
    ee_frame : str, optional
        End-effector frame; defaults to ``ee`` for the shipped arms, the arm's tool frame for
        example-robot-data, and the last link of the chain for a plain URDF.
    strict : bool, default False
        Refuse ([`URDFError`][acs.errors.URDFError]) the physically inconsistent inertial data that otherwise load
        with a [`PhysicalConsistencyWarning`][acs.errors.PhysicalConsistencyWarning].
    lock : dict, optional
        ``{joint: value}`` [rad or m]: joints of a URDF file to lock at a value inside their limits
        (`pinocchio.buildReducedModel`; ``Robot.locked`` lists them). In a tree that branches
        (a hand with fingers), the joints not given that do not move the end-effector frame are
        locked at 0, or at the limit nearest to 0, with a ``UserWarning`` naming them; its default
        end-effector frame is the last link fixed where it branches (the hand).

    Raises
    ------
    UnknownNameError
        Not a known name nor an existing file (the message lists the names).
    InputValueError
        An empty name.
    URDFError
        The file is missing, larger than `MAX_URDF_BYTES` (10 MB), malformed, nested deeper
        than `MAX_XML_DEPTH` (100), with an element of more than
        `MAX_XML_ATTRIBUTES` (64) attributes or with XML entities, not a
        serial chain of at most `MAX_JOINTS` (64) 1-DoF joints, or holds impossible data: a
        mass that is not a finite number in [0, `MAX_LINK_MASS`], an inertia that is not
        finite, positive semi-definite and below `MAX_LINK_INERTIA`, an origin that is not
        finite or beyond `MAX_LENGTH`, a non-finite axis or limit, lower > upper, a mimic
        joint, a joint that moves no mass. Each message names the link or joint. Continuous joints
        load as revolute joints with infinite limits (one angle q [rad]).

    Warns
    -----
    PhysicalConsistencyWarning
        Inertial data no body has, that the dynamics still compute with: principal moments that
        break the triangle inequality, an inertia without mass (each names the link).
    UserWarning
        Mesh URIs that point outside the URDF's folder and the known package folders (never opened);
        joints locked because they do not move the end-effector frame.

    Returns
    -------
    Robot
        The model with its end-effector frame, joint limits and named poses.

    Examples
    --------
    >>> import acs
    >>> robot = acs.load("rrr")
    >>> robot.nq, robot.ee_frame, robot.joint_types
    (3, 'ee', ['revolute', 'revolute', 'revolute'])
    >>> acs.load("rrx")
    Traceback (most recent call last):
    ...
    acs.errors.UnknownNameError: ...
    """
    consistency = "strict" if as_bool(strict, "strict") else "warn"
    if ee_frame is not None and not isinstance(ee_frame, str):
        raise InputValueError(f"ee_frame: expected the name of a frame, got {type(ee_frame).__name__} {ee_frame!r:.60}")
    if lock is not None and not isinstance(lock, Mapping):
        raise InputValueError(f"lock: expected a mapping {{joint name: value}}, got {type(lock).__name__}")
    key = str(name_or_path)
    if lock and (key in DEFINITIONS or key in EXAMPLE_ARMS):
        raise InputValueError(f"lock: joints are locked in a URDF file given by its path, not in the named arm {key!r}")
    if not key.strip():
        raise InputValueError("robot: the name is empty; give a robot name "
                        f"({', '.join(known_robots())}) or the path of a URDF file")
    key = canonical_name(key, known_robots())  # names are case-insensitive: RRR is rrr
    if key in DEFINITIONS:
        definition = DEFINITIONS[key]
        path = _shipped_urdf(definition)
        model = _build_model(path, consistency=consistency)
        _check_size(model, path)
        return Robot(key, model, path, ee_frame or "ee", definition=definition,
                     named_poses=dict(definition.named_poses))
    if key in EXAMPLE_ARMS:
        arm = EXAMPLE_ARMS[key]
        robots_dir = example_robot_data_dir()
        path = robots_dir / arm.relpath
        full = _build_model(path, locked=arm.locked_joints, consistency=consistency)
        locked = {}
        if arm.locked_joints:
            ids = [full.getJointId(n) for n in arm.locked_joints]
            q_lock = pin.neutral(full)
            model = pin.buildReducedModel(full, ids, q_lock)
            locked = {n: 0.0 for n in arm.locked_joints}
        else:
            model = full
        _check_serial(model, path)
        return Robot(key, model, path, ee_frame or arm.ee_frame, package_dirs=[str(robots_dir.parent.parent)],
                     locked=locked, named_poses=dict(arm.named_poses))
    path = Path(key).expanduser()
    looks_like_path = path.suffix.lower() in {".urdf", ".xml"} or os.sep in key
    if not path.exists() and not looks_like_path:
        raise unknown_name("robot", key, known_robots() + ["<path/to/file.urdf>"])
    root = _parse_urdf(path, consistency=consistency, defer_mimic=True)
    full = _build_model(path, root)
    if full.nq == 0:
        raise URDFError(f"{path}: the URDF has no movable joint")
    _check_size(full, path)
    model, frame, locked, off_chain = _lock_joints(full, root, path, ee_frame, lock or {})
    _check_mimic(root, path, locked)
    if model.nq == 0:
        raise URDFError(f"{path}: every movable joint is locked")
    _check_serial(model, path)
    _check_inertia(model, path)
    if off_chain:
        warnings.warn(f"{path}: joint(s) {', '.join(f'{n} = {locked[n]:g}' for n in off_chain)} locked: they do not "
                      f"move the end-effector frame {frame!r} (choose with lock={{joint: value}})", stacklevel=2)
    package_dirs = [str(path.resolve().parent), *known_package_dirs()]
    _warn_meshes(root, path, package_dirs)
    return Robot(root.get("name") or path.stem, model, path.resolve(), frame, package_dirs=package_dirs,
                 locked=locked)


def configuration_list(robot: Robot, values: Sequence[float] | None) -> NDArray[np.float64]:
    """``values`` (or the robot's home / neutral pose when ``None``) as a checked ``q``."""
    if values is None:
        if "home" in robot.named_poses:
            return robot.pose("home")
        return robot.neutral()
    return robot.check_q(values)
