"""The 3-DoF RPR arm of seed 001 (*Course assignments*).

DH table (report §2.1):

    a      α      d            θ
    0      π/2    0.15         0   (fixed)
    0.4    0      0            q1
    0      −π/2   0.3 + q2     0
    0.16   0      0            q3

End effector: frame 3 rotated by π/2 about its y axis (the report's alignment with the
toolbox). Masses 1 kg; inertias about the CoMs from its Table 1 (link 3's missing zz
entry is 0.0128, which Table 2 corroborates). Centres of mass: link 1 at (−0.2, 0, 0),
link 2 at the origin of frame 2, link 3 at (−0.08, 0, 0): these reproduce U (12) =
9.81 sin q1 + 0.7848 cos q3 sin q1 + 4.4145 and g (16) exactly (checked in the tests).
"""
from __future__ import annotations

import math

import numpy as np

from .dh import ArmDefinition, DHRow, Inertial, JointLimits


def _diag(a: float, b: float, c: float) -> tuple[tuple[float, float, float], ...]:
    """The diagonal inertia tensor diag(a, b, c) [kg m²] as rows."""
    return ((a, 0.0, 0.0), (0.0, b, 0.0), (0.0, 0.0, c))


_RY = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])

DEFINITION = ArmDefinition(
    name="rpr",
    description="3-DoF RPR arm of seed 001; Table 1 inertias, CoMs reproducing its U (12) and g (16)",
    rows=(
        DHRow(0.0, math.pi / 2, 0.15, 0.0, "fixed"),
        DHRow(0.4, 0.0, 0.0, 0.0, "revolute"),
        DHRow(0.0, -math.pi / 2, 0.3, 0.0, "prismatic"),
        DHRow(0.16, 0.0, 0.0, 0.0, "revolute"),
    ),
    links=(
        None,
        Inertial(1.0, (-0.2, 0.0, 0.0), _diag(0.0002, 0.08, 0.08)),
        Inertial(1.0, (0.0, 0.0, 0.0), _diag(0.0076, 0.015, 0.0076)),
        Inertial(1.0, (-0.08, 0.0, 0.0), _diag(0.0002, 0.0128, 0.0128)),
    ),
    limits=(
        JointLimits(-math.pi, math.pi, 3.0, 200.0),
        JointLimits(-0.25, 0.25, 0.5, 200.0),
        JointLimits(-math.pi, math.pi, 3.0, 200.0),
    ),
    ee=tuple(tuple(r) for r in _RY),
    named_poses={"home": (0.0, 0.0, 0.0)},
    visual_radius=0.02,
)
