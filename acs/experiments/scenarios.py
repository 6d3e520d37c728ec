"""Scenario data of the experiments: set points, start poses, gains and plants per arm, kept out of
the experiment functions (which read them by robot name, with a generic fallback for any URDF).

The reports do not print every set point they used; where they do not, the value here is acs's
choice and says so. Sections: joint space (hw6–hw8, seed 001 §4.1–4.2, seed 002 (a)–(e)), task space
(hw9–hw10, seed 001 §4.3, seed 002 (b)–(c)), interaction (hw11–hw14).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from ..errors import InputValueError
from ..robot import Robot
from ..sim import MotorModel, Plant
from . import published

# ============================================================================== shared


def pose_of(robot: Robot, q: Sequence[float]) -> NDArray[np.float64]:
    """``x = (p, ZYZ)`` (6,) of the end effector at q (no warnings)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return kin.pose_vector(robot, q)


def apparent_inertia(robot: Robot, q: NDArray, rows: Sequence[int]) -> NDArray[np.float64]:
    """Diagonal of the task-space inertia Λ at q (kg, kg m²), floored at 1e-3 of its largest entry."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        lam = np.abs(np.diag(dyn.operational_space(robot, q, kind="analytical", rows=list(rows)).Lambda))
    return np.maximum(lam, 1e-3 * float(np.max(lam)))


def seed002() -> dict[str, Any]:
    """Seed 002's printed numbers (``published.json``)."""
    return published().get("002_irb1600", {})


# ============================================================================== joint space

#: set points of hw6 / rpr_joint (the reports do not print theirs); --q overrides
HW6_TARGETS = {
    "rrr": (0.5, 0.8, -0.6),
    "rpr": (0.6, 0.1, 0.8),
    "irb1600": (0.5, 0.4, -0.3, 0.6, 0.5, 0.4),
    "link1": (0.5,),
}

#: hw6's low design frequency per arm [rad/s] (the RPR's light wrist needs more to hold g(q_d))
HW6_WN = {"rrr": 4.0, "rpr": 8.0, "irb1600": 4.0}
HW6_WN_OTHER = 4.0


def pd_gains(robot: Robot, q_d: NDArray[np.float64], wn: float, armature: NDArray[np.float64] | None = None
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Kp = ωn² B_ii(q_d)``, ``Kd = 2 ωn B_ii(q_d)``: each joint critically damped at ωn when
    linearised at the target and decoupled (B_ii includes the armature when given)."""
    J = np.diag(dyn.mass_matrix(robot, q_d)).copy()
    if armature is not None:
        J = J + armature
    return wn**2 * J, 2.0 * wn * J


def arm_plant(robot: Robot) -> tuple[Plant, NDArray[np.float64] | None]:
    """The plant of the joint-space homeworks and the armature the controllers use.

    An arm with motor data (the shipped IRB1600) runs with its rotors: the reflected inertia
    ``r² J_m`` on B's diagonal, motor friction zero (b_m = 0, seed 002's guideline); the
    controllers' models include the same armature. Other arms: the rigid body (+ URDF damping).
    """
    if robot.motors is None:
        return Plant(robot), None
    motors = MotorModel.from_robot(robot, alpha=0.0)
    return Plant(robot, motors=motors), motors.reflected_inertia


def irb_plant(robot: Robot) -> tuple[Plant, MotorModel]:
    """Seed 002's guideline 1: motor and link friction zero; the rotors' reflected inertia stays."""
    motors = MotorModel.from_robot(robot, alpha=0.0)
    return Plant(robot, motors=motors, joint_friction=False), motors


# ============================================================================== task space

#: seed 002's initial and final end-effector poses (x, y, z [m], ZYZ [rad]) and its task-space gains
IRB_SEED_START = (0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
IRB_SEED_GOAL = (-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
SEED002_WN, SEED002_ZETA = 4 * math.pi, 5.0


def irb_seed_start(robot: Robot) -> NDArray[np.float64]:
    """The IRB1600 configuration of seed 002's initial end-effector pose (closed-form IK, nearest zero)."""
    from ..ik import ik, ik_numeric

    T = np.eye(4)
    T[:3, :3] = kin.rotation_from_zyz(IRB_SEED_START[3:])
    T[:3, 3] = IRB_SEED_START[:3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        res = ik(robot, T)
    if not res:
        res = ik_numeric(robot, T, np.zeros(robot.nq))
    if not res or res.best is None:
        raise InputValueError(f"seed 002's initial pose is not reachable by {robot.name}: {res.reason}")
    return res.best


@dataclass
class Scenario:
    """Start, target and gains of a task-space run on one arm."""

    q0: NDArray[np.float64]
    q_target: NDArray[np.float64]
    task: str
    kp: NDArray[np.float64]          # PD gains [N/m, N m/rad]
    kd: NDArray[np.float64]
    t_final: float
    dt: float = 1e-3
    wn: float = 10.0                  # inverse dynamics
    zeta: float = 1.0
    offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))  # hw10 initial task error
    note: str = ""
    motors: bool = False              # plant with the arm's motors (armature r²J_m, no friction)

    def plant(self, robot: Robot, environment: Any = None) -> Plant:
        """The plant: rigid body (+ the motors' reflected inertia when the arm has motors), no friction."""
        motors = MotorModel.from_robot(robot, alpha=0.0) if self.motors else None
        return Plant(robot, motors=motors, joint_friction=False, environment=environment)

    def armature(self, robot: Robot) -> NDArray[np.float64] | None:
        return MotorModel.from_robot(robot, alpha=0.0).reflected_inertia if self.motors else None


def task_scenario(robot: Robot) -> Scenario:
    """The report's (or a sensible) task-space scenario for ``robot`` (before any command-line override)."""
    from ..control import task as tc

    name = robot.name
    if name == "rrr":
        return Scenario(np.array([0.0, math.pi / 2, -math.pi / 2]), np.array([0.4, 0.8, -1.2]), "position",
                        np.full(3, 1000.0), np.full(3, 300.0), 5.0,
                        offset=np.array([0.05, -0.04, 0.03, 0, 0, 0]),
                        note="start q0 = (0, π/2, −π/2) (seed 000 §13's, away from singularities); "
                             "target x_d = k(0.4, 0.8, −1.2)")
    if name == "rpr":
        return Scenario(np.array([0.3, 0.0, 0.8]), np.array([0.6, 0.1, 1.2]), "position",
                        np.full(3, 400.0), np.full(3, 60.0), 5.0,
                        offset=np.array([0.01, -0.01, 0.01, 0, 0, 0]),
                        note="start q0 = (0.3, 0, 0.8), target x_d = k(0.6, 0.1, 1.2) (both away from the q3 = 0 "
                             "singularity)")
    if name == "irb1600":
        q0 = irb_seed_start(robot)
        return Scenario(q0, q0 + np.array([-0.3, -0.2, 0.2, 0.2, 0.3, 0.2]), "pose",
                        np.array([3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0]),
                        np.array([1200.0, 1200.0, 1200.0, 60.0, 60.0, 60.0]), 5.0,
                        offset=np.array([0.02, -0.02, 0.02, 0.03, -0.03, 0.03]),
                        note="start: IK of seed 002's initial pose (0.5, 1, 0.5, π/3, π/6, π/4); target x_d = "
                             "k(q0 + Δq); plant with the motors' reflected inertia r²J_m (friction zero, seed 002's "
                             "guideline)",
                        motors=True)
    # any other arm: a small move from its home/neutral configuration
    q0 = np.clip(robot.home() + 0.3, robot.lower, robot.upper)
    task = "pose" if robot.nv >= 6 else "position"
    lam = apparent_inertia(robot, q0, tc.task_rows(robot, task))
    w = 5.0  # PD gains from the arm's own apparent inertia: K_P = Λ_ii ω², K_D = 2 Λ_ii ω (ζ ≈ 1)
    return Scenario(q0, np.clip(q0 + 0.2, robot.lower, robot.upper), task, lam * w**2, 2 * lam * w, 5.0,
                    offset=np.array([0.02, -0.02, 0.02, 0.02, -0.02, 0.02]),
                    note=f"generic scenario: q0 = home + 0.3 rad; gains K_P = Λ_ii ω², K_D = 2 Λ_ii ω, "
                         f"ω = {w:g} rad/s")


# ============================================================================== interaction
# (contact set-ups of hw11–hw14: the interaction porter moves them here)


# ============================================================================== kinematics and dynamics (hw1–hw5)

#: hw1–hw5's configuration without ``--q``: generic (not singular, all IK branches present); the
#: arms' home poses are singular (RRR and RPR stretched, IRB1600 wrist at q5 = 0) [rad, m]
HW1_DEFAULT_Q: dict[str, tuple[float, ...]] = {
    "rrr": (math.pi / 6, math.pi / 3, 2 * math.pi / 3),
    "rpr": (math.pi / 6, 0.1, math.pi / 4),
    "irb1600": (math.pi / 6, math.pi / 6, -math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2),
}


def default_q(robot: Robot) -> NDArray[np.float64]:
    """hw1–hw5's configuration when ``--q`` is not given: :data:`HW1_DEFAULT_Q` for a shipped arm
    (by its definition's name, so a plain URDF that happens to be called ``rrr`` is not one), else
    :meth:`Robot.home`."""
    name = robot.definition.name if robot.definition is not None else None
    return np.array(HW1_DEFAULT_Q[name]) if name in HW1_DEFAULT_Q else robot.home()


#: seed 002's goal poses (position [m], Euler angles [rad]): its task-space section
SEED002_POSES: dict[str, tuple[float, ...]] = {"initial": IRB_SEED_START, "final": IRB_SEED_GOAL}
#: seed 002's IK results q_i, q_f of those poses [rad] (its joint-space inverse-dynamics table)
SEED002_Q: dict[str, tuple[float, ...]] = {
    key: tuple(seed002()["joint_space_inverse_dynamics"][f"q_{key}"]) for key in ("initial", "final")}
#: Euler conventions a Robotics Toolbox user may have meant for those poses, R = R_a1(θ1) R_a2(θ2) R_a3(θ3)
EULER_CONVENTIONS: dict[str, str] = {
    "zyx": "rotz·roty·rotx (RTB 10 rpy2tr default, MATLAB eul2tform)",
    "xyz": "rotx·roty·rotz (RTB 9 rpy2tr default)",
    "zyz": "rotz·roty·rotz (eul2tr, the course's ZYZ)",
}
