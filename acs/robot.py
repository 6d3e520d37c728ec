"""``Robot``: a Pinocchio model with its end-effector frame, limits and provenance.

``load(name_or_path)`` is the one entry point: a shipped arm (``rrr``, ``rpr``,
``irb1600``, ``link1``), an arm of example-robot-data (``ur5``, ``panda``) or the path of
any URDF of a serial chain.
"""
from __future__ import annotations

import os
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .errors import InputValueError, URDFError, as_positive, as_vector, unknown_name
from .robots import DEFINITIONS, URDF_DIR, write_urdf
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

    def within_limits(self, q: ArrayLike, *, tol: float = 1e-6) -> NDArray[np.bool_]:
        q = self.check_q(q)
        tol = as_positive(tol, "tol", allow_zero=True)
        return (q >= self.lower - tol) & (q <= self.upper + tol)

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


# ------------------------------------------------------------------------------ loading


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of example-robot-data (the cmeel install prefix)."""
    candidates = []
    try:
        import cmeel  # type: ignore[import-not-found]

        candidates.append(Path(cmeel.__file__).resolve().parent)
    except ImportError:
        pass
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
    path = URDF_DIR / f"{definition.name}.urdf"
    if path.is_file():
        return path
    # installed without the repository's urdf/ folder: generate into a cache
    cache = Path(tempfile.gettempdir()) / "acs-urdf"
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"{definition.name}.urdf"
    text = write_urdf(definition)
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    return path


def _check_urdf_file(path: Path) -> ET.Element:
    if not path.is_file():
        raise URDFError(f"{path}: no such URDF file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(f"{path}: malformed XML ({exc})") from None
    if root.tag != "robot":
        raise URDFError(f"{path}: root element is <{root.tag}>, a URDF needs <robot>")
    if not root.findall("link"):
        raise URDFError(f"{path}: the URDF has no <link>")
    for j in root.findall("joint"):
        jtype = j.get("type")
        if jtype not in {"revolute", "continuous", "prismatic", "fixed"}:
            raise URDFError(f"{path}: joint {j.get('name')!r} has type {jtype!r}; acs handles serial chains "
                            "of revolute, continuous, prismatic and fixed joints")
    return root


def _build_model(path: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise URDFError(f"{path}: Pinocchio cannot build a model ({exc})") from None


def _guess_ee_frame(model: pin.Model, root: ET.Element) -> str:
    """The last link of the chain: a link that is nobody's parent, deepest first."""
    parents = {j.find("parent").get("link") for j in root.findall("joint") if j.find("parent") is not None}
    leaves = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.name not in parents]
    if leaves:
        return leaves[-1]
    return model.frames[-1].name


def _check_serial(model: pin.Model, path: Path | str) -> None:
    for i in range(2, model.njoints):
        if model.parents[i] != i - 1:
            raise URDFError(f"{path}: joint {model.names[i]!r} branches off joint {model.names[model.parents[i]]!r}; "
                            "acs handles serial chains only")
    for j in model.joints[1:]:
        if j.nq != j.nv or j.nq != 1:
            raise URDFError(f"{path}: joint {j.shortname()} has nq={j.nq}, nv={j.nv}; acs handles 1-DoF joints "
                            "(continuous joints: declare them revolute with limits)")


def _check_inertia(model: pin.Model, path: Path | str) -> None:
    """Reject a chain whose mass matrix is singular: a joint that moves no mass (B(q) not invertible)."""
    data = model.createData()
    q = pin.neutral(model)
    M = np.array(pin.crba(model, data, q))
    M = np.triu(M) + np.triu(M, 1).T + np.diag(np.asarray(model.armature, dtype=float))
    if not np.all(np.isfinite(M)):
        raise URDFError(f"{path}: the inertial data give a non-finite mass matrix")
    scale = max(1.0, float(np.max(np.abs(M))))
    massless = [model.names[i + 1] for i in range(model.nv) if M[i, i] <= 1e-12 * scale]
    if massless:
        raise URDFError(f"{path}: joint(s) {', '.join(map(repr, massless))} move no mass or inertia "
                        "(add <inertial> to the links after them): the mass matrix B(q) is singular")
    if float(np.min(np.linalg.eigvalsh(M))) <= 1e-12 * scale:
        raise URDFError(f"{path}: the mass matrix B(q) is singular at the neutral configuration; "
                        "check the links' <inertial> data")


def load(name_or_path: str | os.PathLike[str], *, ee_frame: str | None = None) -> Robot:
    """Load a robot by name or URDF path.

    Parameters
    ----------
    name_or_path : str or path
        ``rrr``, ``rpr``, ``irb1600``, ``link1``, ``ur5``, ``panda``, or a URDF file.
    ee_frame : str, optional
        End-effector frame; defaults to ``ee`` for the shipped arms, the arm's tool frame for
        example-robot-data, and the last link of the chain for a plain URDF.

    Raises
    ------
    UnknownNameError
        Not a known name nor an existing file (the message lists the names).
    URDFError
        The file is missing, malformed, or not a serial chain of 1-DoF joints.
    """
    key = str(name_or_path)
    if key in DEFINITIONS:
        definition = DEFINITIONS[key]
        path = _shipped_urdf(definition)
        model = _build_model(path)
        return Robot(key, model, path, ee_frame or "ee", definition=definition,
                     named_poses=dict(definition.named_poses))
    if key in EXAMPLE_ARMS:
        arm = EXAMPLE_ARMS[key]
        robots_dir = example_robot_data_dir()
        path = robots_dir / arm.relpath
        full = _build_model(path)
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
    root = _check_urdf_file(path)
    model = _build_model(path)
    if model.nq == 0:
        raise URDFError(f"{path}: the URDF has no movable joint")
    _check_serial(model, path)
    _check_inertia(model, path)
    frame = ee_frame or _guess_ee_frame(model, root)
    return Robot(root.get("name") or path.stem, model, path.resolve(), frame,
                 package_dirs=[str(path.resolve().parent)])


def configuration_list(robot: Robot, values: Sequence[float] | None) -> NDArray[np.float64]:
    """``values`` (or the robot's home / neutral pose when ``None``) as a checked ``q``."""
    if values is None:
        if "home" in robot.named_poses:
            return robot.pose("home")
        return robot.neutral()
    return robot.check_q(values)
