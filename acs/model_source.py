"""What the hand-written models (:mod:`acs.lagrange`, :mod:`acs.newton_euler`) are built from.

Both take a :class:`~acs.robot.Robot` or a URDF path; this is the one place that turns either into
the URDF path, the locked joints, the joint order and the gravity vector, and reads the URDF with
yourdfpy. It imports neither
Pinocchio nor either model, so the two stay independent of Pinocchio and of each other.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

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
