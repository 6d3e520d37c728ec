"""What the hand-written models (:mod:`acs.lagrange`, :mod:`acs.newton_euler`) are built from.

Both take a :class:`~acs.robot.Robot` or a URDF path; this is the one place that turns either into
the URDF path, the locked joints, the joint order and the gravity vector, and reads the URDF with
yourdfpy into a tree of links (:func:`urdf_tree`). It imports neither Pinocchio nor either model,
so the two stay independent of Pinocchio and of each other: they share how a URDF is read, never
how the dynamics are computed.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import URDFError, as_vector

#: gravity of a model built from a bare URDF path [m/s²] (a Robot brings its own)
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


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
    :class:`~acs.errors.URDFError` naming the file."""
    import yourdfpy

    if not path.is_file():
        raise URDFError(f"{path}: no such URDF file")
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False, load_collision_meshes=False)
    except Exception as exc:  # yourdfpy raises assorted XML/value errors
        raise URDFError(f"{path}: yourdfpy cannot read it ({exc})") from None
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
        if ine is not None and ine.mass is not None and float(ine.mass) != 0.0:
            T = np.eye(4) if ine.origin is None else np.asarray(ine.origin, dtype=float)
            mass, com, R_in = float(ine.mass), T[:3, 3].copy(), T[:3, :3].copy()
            inertia = np.zeros((3, 3)) if ine.inertia is None else np.asarray(ine.inertia, dtype=float)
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
