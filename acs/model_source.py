"""What the hand-written models ([`acs.lagrange`][acs.lagrange], `acs.newton_euler`) are built from.

Both take a [`Robot`][acs.robot.Robot] or a URDF path; this is the one place that turns either into
the URDF path, the locked joints, the joint order and the gravity vector, and reads the URDF with
yourdfpy into a tree of links (`urdf_tree`). It imports neither Pinocchio nor either model,
so the two stay independent of Pinocchio and of each other: they share how a URDF is read, never
how the dynamics are computed.

It also holds the check every XML file acs reads passes first (`check_xml_shape`: size,
nesting, attributes, entities, in one linear pass), which [`acs.load`][acs.robot.load] and the viewer's COLLADA
reader apply too, so that no parser sees a file whose cost it cannot bound.
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping
from xml.parsers import expat

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputValueError, URDFError, as_vector

#: gravity of a model built from a bare URDF path [m/s²] (a Robot brings its own)
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)

#: largest URDF file acs reads [bytes] (10 MB): the XML parsers' time grows faster than the size
MAX_URDF_BYTES = 10_000_000
#: deepest nesting of XML elements acs reads (a URDF needs about 6 levels, a COLLADA scene a few
#: dozen): the readers after the check (ElementTree's copy and serializer, COLLADA's node walk) recurse
MAX_XML_DEPTH = 100
#: most attributes on one XML element (a URDF ``<inertia>`` has 6): urdfdom's parser takes a time
#: quadratic in the attributes of an element (100 000 of them: over two minutes)
MAX_XML_ATTRIBUTES = 64
#: most XML elements in one URDF (real ones hold a few thousand)
MAX_XML_ELEMENTS = 100_000


def check_xml_shape(data: bytes, path: Path | str, error: type[Exception] = URDFError, *,
                    max_elements: int | None = MAX_XML_ELEMENTS) -> None:
    """Refuse XML that is malformed, nested deeper than `MAX_XML_DEPTH`, has an element with
    more than `MAX_XML_ATTRIBUTES` attributes, more than ``max_elements`` elements, or declares
    entities; raise ``error`` naming ``path`` and the line.

    One streaming pass of expat (time linear in the size, nothing kept), before any other parser
    sees the file. Entities are refused because the readers disagree on them: Pinocchio's urdfdom
    leaves them unexpanded and yourdfpy's lxml expands them (or, past its amplification limit,
    falls back to a lenient parse of another document).
    """
    if not isinstance(data, (bytes, bytearray)):
        raise InputValueError(f"data: expected the bytes of {path}, got {type(data).__name__}")
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    depth = 0
    count = 0

    def start(tag: str, attrs: list[str]) -> None:
        nonlocal depth, count
        depth += 1
        count += 1
        line = parser.CurrentLineNumber
        if depth > MAX_XML_DEPTH:
            raise error(f"{path}: element <{tag}> at line {line} is nested {depth} levels deep; acs reads at most "
                        f"{MAX_XML_DEPTH}")
        if len(attrs) > 2 * MAX_XML_ATTRIBUTES:
            raise error(f"{path}: element <{tag}> at line {line} has {len(attrs) // 2} attributes; acs reads at most "
                        f"{MAX_XML_ATTRIBUTES} on one element")
        if max_elements is not None and count > max_elements:
            raise error(f"{path}: more than {max_elements} XML elements; acs reads at most {max_elements}")

    def end(tag: str) -> None:  # noqa: ARG001 (expat's callback signature)
        nonlocal depth
        depth -= 1

    def entity(name: str, is_parameter: bool, *rest: Any) -> None:  # noqa: ARG001 (expat's callback signature)
        raise error(f"{path}: the file declares the XML entity {('%' + name) if is_parameter else name!r} (line "
                    f"{parser.CurrentLineNumber}); acs reads no entities (its two URDF parsers disagree on them)")

    parser.ordered_attributes = True
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise error(f"{path}: malformed XML ({expat.ErrorString(exc.code)}: line {exc.lineno}, column "
                    f"{exc.offset})") from None


def read_urdf_bytes(path: Path) -> bytes:
    """The bytes of the URDF at ``path``: at most `MAX_URDF_BYTES`, of the shape
    `check_xml_shape` accepts; else a [`URDFError`][acs.errors.URDFError] naming the file."""
    if not path.is_file():
        raise URDFError(f"{path}: no such URDF file")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise URDFError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    if len(data) > MAX_URDF_BYTES:
        raise URDFError(f"{path}: the file is larger than {MAX_URDF_BYTES // 1_000_000} MB, the most acs reads "
                        "from a URDF")
    check_xml_shape(data, path)
    return data


class _Records(logging.Handler):
    """Keeps the log records of a library (its messages go into acs's own, never onto stderr)."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


def model_source(robot_or_urdf: Any, gravity: ArrayLike | None, who: str
                 ) -> tuple[Path, dict[str, float], list[str] | None, NDArray[np.float64]]:
    """``(urdf_path, locked, joint_order, gravity)`` of a Robot or a URDF path.

    ``locked`` are the joints the Robot fixed (e.g. the Panda's fingers) and ``joint_order`` its
    joint names (``None`` for a path: the URDF's order); ``gravity`` [m/s²] overrides the Robot's.
    """
    locked: dict[str, float] = {}
    order: list[str] | None = None
    g0: ArrayLike = DEFAULT_GRAVITY
    if isinstance(robot_or_urdf, (str, os.PathLike)):
        path = Path(robot_or_urdf)
    elif hasattr(robot_or_urdf, "urdf_path"):
        path = Path(robot_or_urdf.urdf_path)
        locked = dict(getattr(robot_or_urdf, "locked", {}) or {})
        order = list(robot_or_urdf.joint_names)
        g0 = robot_or_urdf.gravity
    else:
        raise URDFError(f"{who}: expected a Robot or a URDF path, got {type(robot_or_urdf).__name__}")
    if gravity is not None:
        g0 = gravity
    return path, locked, order, as_vector(g0, 3, "gravity")


def read_urdf_robot(path: Path) -> Any:
    """The ``yourdfpy`` robot description of the URDF at ``path`` (no meshes, no scene graph), or a
    [`URDFError`][acs.errors.URDFError] naming the file."""
    import yourdfpy

    read_urdf_bytes(path)
    log = logging.getLogger("yourdfpy")
    kept = _Records()
    log.addHandler(kept)
    propagate, log.propagate = log.propagate, False
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:  # yourdfpy raises assorted XML/value errors
        raise URDFError(f"{path}: yourdfpy cannot read it ({exc})") from None
    finally:
        log.removeHandler(kept)
        log.propagate = propagate
    errors = [r.getMessage() for r in kept.records if r.levelno >= logging.ERROR]
    if errors:  # lxml refused the file and yourdfpy fell back to a lenient parse: its robot is not the file's
        raise URDFError(f"{path}: yourdfpy cannot read it ({errors[0]})")
    return urdf.robot


@dataclass(frozen=True)
class UrdfLink:
    """One link of a URDF tree (depth-first order, root first) and the joint that carries it."""

    name: str
    joint: str  # name of the joint from the parent ("" for the root)
    parent: int  # index of the parent link, −1 for the root
    origin: NDArray[np.float64]  # joint origin in the parent link frame (4×4)
    kind: str  # "revolute", "prismatic" or "fixed" (a locked joint is "fixed")
    axis: NDArray[np.float64]  # unit joint axis in the joint (= child link) frame
    q_index: int  # column of the joint variable, −1 if fixed
    locked_kind: str  # the original type of a locked joint, "fixed" otherwise
    locked_value: float  # value of a locked joint (its motion is applied as fixed)
    mass: float  # [kg]
    com: NDArray[np.float64]  # CoM in the link frame (3,) [m]
    R_inertia: NDArray[np.float64]  # inertia axes in the link frame (3×3)
    inertia: NDArray[np.float64]  # inertia about the CoM in its own axes (3×3) [kg m²]


def urdf_tree(path: Path, locked: Mapping[str, float], order: list[str] | None, who: str
              ) -> tuple[list[UrdfLink], list[str]]:
    """The links of the URDF at ``path`` in depth-first order (the first child first) and its
    movable joints in q order (``order``, else the tree's). A continuous joint is revolute; a joint
    in ``locked`` is fixed at its value. Errors name the file and ``who`` reads it."""
    rob = read_urdf_robot(path)
    links = {lk.name: lk for lk in rob.links}
    parent_joint: dict[str, Any] = {}
    children: dict[str, list[Any]] = {}
    for j in rob.joints:
        if j.child in parent_joint:
            raise URDFError(f"{path}: link {j.child!r} has two parent joints")
        parent_joint[j.child] = j
        children.setdefault(j.parent, []).append(j)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise URDFError(f"{path}: expected one root link, found {roots}")
    out: list[UrdfLink] = []
    movable: list[str] = []
    stack: list[tuple[str, int, Any]] = [(roots[0], -1, None)]
    while stack:
        name, parent, joint = stack.pop()
        ine = links[name].inertial
        mass, com, R_in, inertia = 0.0, np.zeros(3), np.eye(3), np.zeros((3, 3))
        if ine is not None and ine.mass is not None:  # a massless link may still have an inertia (Corke's Puma)
            T = np.eye(4) if ine.origin is None else np.asarray(ine.origin, dtype=float)
            inertia = np.zeros((3, 3)) if ine.inertia is None else np.asarray(ine.inertia, dtype=float)
            if float(ine.mass) != 0.0 or np.any(inertia != 0.0):
                mass, com, R_in = float(ine.mass), T[:3, 3].copy(), T[:3, :3].copy()
            else:
                inertia = np.zeros((3, 3))
        origin, kind, axis = np.eye(4), "fixed", np.array([0.0, 0.0, 1.0])
        locked_kind, locked_value, q_index = "fixed", 0.0, -1
        if joint is not None:
            origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
            kind = "revolute" if joint.type == "continuous" else joint.type
            if kind not in {"revolute", "prismatic", "fixed"}:
                raise URDFError(f"{path}: joint {joint.name!r} has type {joint.type!r}; {who} handles "
                                "revolute, continuous, prismatic and fixed joints")
            axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, dtype=float)
            if kind != "fixed":
                norm = float(np.linalg.norm(axis))
                if norm == 0.0:
                    raise URDFError(f"{path}: joint {joint.name!r} has a zero axis")
                axis = axis / norm
            if kind != "fixed" and joint.name in locked:
                locked_kind, locked_value, kind = kind, float(locked[joint.name]), "fixed"
            if kind != "fixed":
                q_index = len(movable)
                movable.append(joint.name)
        out.append(UrdfLink(name, "" if joint is None else joint.name, parent, origin, kind, axis, q_index,
                            locked_kind, locked_value, mass, com, R_in, inertia))
        me = len(out) - 1
        for j in reversed(children.get(name, [])):  # reversed: the first child is visited first
            stack.append((j.child, me, j))
    if order is not None:
        if sorted(order) != sorted(movable):
            raise URDFError(f"{path}: the robot's joints {order} are not the URDF's movable joints {movable}")
        perm = {name: order.index(name) for name in movable}
        out = [lk if lk.q_index < 0 else UrdfLink(**{**lk.__dict__, "q_index": perm[movable[lk.q_index]]})
               for lk in out]
        movable = list(order)
    return out, movable
