"""ABB IRB1600-8/1.45 (seed 002), from ABB's published kinematics.

Standard DH, joint variables are ABB's axis angles (zero = the calibration pose: upper
arm vertical, forearm horizontal, wrist pointing forward); the table carries the offsets:

    i  a      α      d       θ
    1  0.150  −π/2   0.4865  q1
    2  0.700  0      0       q2 − π/2
    3  0      −π/2   0       q3
    4  0      π/2    0.600   q4
    5  0      −π/2   0       q5
    6  0      0      0.065   q6

Axis 2 height 0.4865 m, a1 = 0.150 m, upper arm 0.700 m, no elbow offset, forearm
0.600 m to the wrist centre, flange 0.065 m; the wrist is spherical. At q = 0 the wrist
centre is at (0.750, 0, 1.1865) m and the flange at (0.815, 0, 1.1865) m, with z6 along
the base x axis. Positive q2, q3, q5 tilt the arm forward / down (ABB's senses).

Masses and inertias are not published by ABB nor in the report: acs uses plausible
values summing to 250 kg (the datasheet's robot mass), listed in ``docs/robots.md``;
motor data (rotor inertia, gear ratio, K = 10 √J_m / R with R = 1 Ω as in seed 002)
likewise.
"""
from __future__ import annotations

import math

from .dh import ArmDefinition, DHRow, Inertial, JointLimits, Motor

D = math.pi / 180.0

# mass [kg] and primitive shape of each body, in its DH frame
BASE = Inertial.box(66.0, (0.45, 0.45, 0.25), (0.0, 0.0, 0.125))
LINK1 = Inertial.box(70.0, (0.40, 0.45, 0.40), (-0.10, 0.18, 0.0))  # rotating column (frame 1: y1 = −z0)
LINK2 = Inertial.box(40.0, (0.80, 0.16, 0.20), (-0.35, 0.0, 0.05))  # upper arm along x2
LINK3 = Inertial.box(35.0, (0.25, 0.22, 0.30), (0.0, 0.0, 0.05))  # elbow housing with the wrist motors
LINK4 = Inertial.cylinder(25.0, 0.07, 0.50, (0.0, -0.30, 0.0), axis=1)  # forearm tube along y4 = −(back)
LINK5 = Inertial.cylinder(12.0, 0.06, 0.14, (0.0, 0.0, 0.02), axis=2)  # wrist
LINK6 = Inertial.cylinder(2.0, 0.04, 0.02, (0.0, 0.0, -0.01), axis=2)  # flange

_MOTOR_J = (6e-4, 6e-4, 4e-4, 1.2e-4, 1.2e-4, 1.2e-4)
_GEAR = (120.0, 120.0, 100.0, 80.0, 80.0, 60.0)

DEFINITION = ArmDefinition(
    name="irb1600",
    description="ABB IRB1600-8/1.45, DH from ABB kinematics; assumed masses (250 kg total) and motors",
    rows=(
        DHRow(0.150, -math.pi / 2, 0.4865, 0.0),
        DHRow(0.700, 0.0, 0.0, -math.pi / 2),
        DHRow(0.0, -math.pi / 2, 0.0, 0.0),
        DHRow(0.0, math.pi / 2, 0.600, 0.0),
        DHRow(0.0, -math.pi / 2, 0.0, 0.0),
        DHRow(0.0, 0.0, 0.065, 0.0),
    ),
    base=BASE,
    links=(LINK1, LINK2, LINK3, LINK4, LINK5, LINK6),
    limits=(
        JointLimits(-180 * D, 180 * D, 180 * D, 1500.0),
        JointLimits(-90 * D, 120 * D, 180 * D, 1500.0),
        JointLimits(-245 * D, 65 * D, 200 * D, 1000.0),
        JointLimits(-200 * D, 200 * D, 400 * D, 200.0),
        JointLimits(-115 * D, 115 * D, 400 * D, 200.0),
        JointLimits(-400 * D, 400 * D, 460 * D, 100.0),
    ),
    motors=tuple(
        Motor(rotor_inertia=j, gear_ratio=r, torque_constant=10.0 * math.sqrt(j), resistance=1.0)
        for j, r in zip(_MOTOR_J, _GEAR)
    ),
    named_poses={
        "calibration": (0.0,) * 6,
        "seed002_ijc_start": (0.0, math.pi / 6, 0.0, math.pi / 2, math.pi / 2, math.pi / 2),
    },
    visual_radius=0.06,
)
