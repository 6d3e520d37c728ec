"""The 1-DoF link under gravity of seed 000 homework 8 (adaptive control).

Its dynamics are I q̈ + F q̇ + G sin q = τ with θ = (I, F, G) = (5, 10, −19.6):
I is the inertia about the joint [kg m²], F the viscous friction [N m s/rad] and G the
gravity coefficient [N m]. q = 0 is the link pointing straight up, so the potential
energy is U = m g l_c cos q and ∂U/∂q = −m g l_c sin q = G sin q with m g l_c = 19.6.
Built as a 2 kg rod, CoM at l_c = 19.6 / (2 · 9.81) m from the joint, inertia about the
CoM chosen so that I = 5, joint damping F = 10 (a URDF ``<dynamics damping>``).
"""
from __future__ import annotations

import math

import numpy as np

from .dh import ArmDefinition, DHRow, Inertial, JointLimits

I_JOINT, F_VISCOUS, G_GRAVITY = 5.0, 10.0, -19.6
MASS = 2.0
L_COM = -G_GRAVITY / (MASS * 9.81)
LENGTH = 2.0 * L_COM
_I_COM = I_JOINT - MASS * L_COM**2

DEFINITION = ArmDefinition(
    name="link1",
    description="1-DoF link of seed 000 hw8: theta = (I, F, G) = (5, 10, -19.6), q = 0 pointing up",
    rows=(
        DHRow(0.0, math.pi / 2, 0.0, 0.0, "fixed"),
        DHRow(LENGTH, 0.0, 0.0, math.pi / 2, "revolute"),
    ),
    links=(
        None,
        Inertial(MASS, (L_COM - LENGTH, 0.0, 0.0), tuple(tuple(r) for r in np.diag([0.01, _I_COM, _I_COM]))),
    ),
    limits=(JointLimits(-4 * math.pi, 4 * math.pi, 20.0, 500.0),),
    damping=(F_VISCOUS,),
    named_poses={"up": (0.0,), "down": (math.pi,)},
    visual_radius=0.05,
)
