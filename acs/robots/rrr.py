"""The 3-DoF RRR arm of seed 000 (Feola, *Advanced Control Systems Report*).

DH table (report §1.2, standard DH, first row fixed):

    Σ_i  a    α     d    θ
    0-1  0    0     l1   π/2  (fixed)
    1-2  l2   π/2   0    θ1
    2-3  l3   0     0    θ2
    3-4  l4   0     0    θ3

Lengths l1..l4 = 1, 1.2, 2, 3.7 m; masses 0.5 (the fixed column), 10, 5 and **8.2 kg**
for link 4. The report's §2.3 prints 3.7 kg for link 4, but its U(θ) = 148.8 sin(θ2+θ3)
+ 209.9 sin θ2 and its gravity table are reproduced only with m4 = 8.2 kg:
148.8 = m4 g l4/2 gives m4 = 148.8 / (9.81 · 1.85) = 8.20 kg, and 209.9 = g (m3 l3/2 +
m4 l3) = 9.81 (5 + 2 m4) gives m4 = 8.20 kg as well. With 3.7 kg, the link-4 CoM would
have to lie 148.8 / (3.7 · 9.81) = 4.10 m from joint 3, beyond the 3.7 m link.
CoMs at (−l_i/2, 0, 0) in frame i. Inertias are not given: slender rods along x
(m l²/12 about y and z, zero about the axis); the column is a rod along z.
"""
from __future__ import annotations

import math

from .dh import ArmDefinition, DHRow, Inertial, JointLimits

L1, L2, L3, L4 = 1.0, 1.2, 2.0, 3.7
M1, M2, M3, M4 = 0.5, 10.0, 5.0, 8.2

DEFINITION = ArmDefinition(
    name="rrr",
    description=("3-DoF RRR arm of seed 000; link-4 mass 8.2 kg (the report's U and gravity table), "
                 "slender-rod inertias"),
    rows=(
        DHRow(0.0, 0.0, L1, math.pi / 2, "fixed"),
        DHRow(L2, math.pi / 2, 0.0, 0.0, "revolute"),
        DHRow(L3, 0.0, 0.0, 0.0, "revolute"),
        DHRow(L4, 0.0, 0.0, 0.0, "revolute"),
    ),
    links=(
        Inertial.rod(M1, L1, (0.0, 0.0, -L1 / 2), axis=2),
        Inertial.rod(M2, L2, (-L2 / 2, 0.0, 0.0), axis=0),
        Inertial.rod(M3, L3, (-L3 / 2, 0.0, 0.0), axis=0),
        Inertial.rod(M4, L4, (-L4 / 2, 0.0, 0.0), axis=0),
    ),
    limits=tuple(JointLimits(-math.pi, math.pi, 3.0, 2000.0) for _ in range(3)),
    named_poses={
        "home": (0.0, 0.0, 0.0),
        "config2": (0.0, 0.0, math.pi / 2),
        "config3": (0.0, math.pi / 2, 0.0),
        "config4": (0.0, math.pi / 2, math.pi / 2),
        "hw13_start": (0.0, math.pi / 2, -math.pi / 2),
    },
    visual_radius=0.08,
)
