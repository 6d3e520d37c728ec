"""Scenario data of the experiments: set points, start poses, gains and plants per arm, kept out of
the experiment functions (which read them by robot name, with a generic fallback for any URDF).

The reports do not print every set point they used; where they do not, the value here is acs's
choice and says so. Sections: joint space (hw6–hw8, seed 001 §4.1–4.2, seed 002 (a)–(e)), task space
(hw9–hw10, seed 001 §4.3, seed 002 (b)–(c)), interaction (hw11–hw14).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from ..control import joint as jc
from ..control import task as tc
from ..control.base import Reference
from ..errors import AcsError, InputValueError, as_positive
from ..ik import ik, ik_numeric, task_ik
from ..loop import Param, Setup, SweepSpec
from ..robot import Robot
from ..sim import MotorModel, Plant
from ..tables import fmt_vector
from ..trajectory import PiecewiseJointPath, PiecewiseTaskPath
from . import published

# ============================================================================== shared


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


def _mass_scales(rows: list[dict[str, Any]]) -> NDArray[np.float64] | None:
    """The (B, n) body-mass factors of the controllers' models, None when every rollout is nominal."""
    if all(r["mass_scale"] is None for r in rows):
        return None
    n = next(len(r["mass_scale"]) for r in rows if r["mass_scale"] is not None)
    return np.array([np.ones(n) if r["mass_scale"] is None else r["mass_scale"] for r in rows], dtype=float)


def _model(robot: Robot, mass_scale: Any) -> Robot:
    """The controller's model: the robot, or a copy with its body masses scaled."""
    from ..control.joint import perturbed_robot

    return robot if mass_scale is None else perturbed_robot(robot, mass_scale=mass_scale)


#: hw6's laws: name, label, where ĝ is evaluated (None: no compensation)
HW6_LAWS = {"pd_gravity": ("PD + g(q)", "q"), "pd": ("PD without g", None), "pd_gravity_qd": ("PD + g(q_d)", "q_d")}


def hw6_loops(robot: Robot, *, q_d: Any = None, wn: float | None = None, quick: bool = False,
              noise: float = 0.01) -> dict[str, Any]:
    """hw6's closed loops (seed 000 §6), declared once: the homework, ``acs linear hw6`` and ``acs sweep hw6``
    read them.

    A step at t = 1 s from the home pose to ``q_d`` (default `HW6_TARGETS`) on
    [`arm_plant`][acs.experiments.scenarios.arm_plant]
    (the IRB1600 with its rotors r²J_m), PD gains ``Kp = ωn² J``, ``Kd = 2 ζ ωn J`` with
    ``J = B_ii(q_d) (+ r²J_m)`` (``wn`` default `HW6_WN`), 20 s at dt = 1 ms (quick: 10 s at 2 ms).
    Parameters: ``wn`` [rad/s], ``zeta``, ``kp``/``kd`` (gains given directly, overriding the design) and
    ``mass_scale`` (the controller's body masses × s_j, for ĝ). Loops ``pd_gravity``, ``pd``,
    ``pd_gravity_qd`` and ``pd_gravity_noise`` (PD + g(q) with a noisy reference, σ = ``noise``).
    """
    from .. import trajectory as tr
    from ..control import batch as cb
    from ..control import joint as jc
    from ..loop import Loop
    from ..sim import SimConfig

    n, q0 = robot.nv, robot.home()
    q_d = robot.check_q(q_d if q_d is not None else HW6_TARGETS.get(robot.name, robot.random_q(
        np.random.default_rng(6), margin=0.3)), "q_d")
    wn = wn if wn is not None else HW6_WN.get(robot.name, HW6_WN_OTHER)
    plant, arm = arm_plant(robot)
    J = jc.decoupled_pd_gains(robot, q_d, 1.0, armature=arm)[0]  # B_ii(q_d) (+ r² J_m)
    params = {"wn": wn, "zeta": 1.0, "kp": None, "kd": None, "mass_scale": None}
    units = {"wn": "rad/s", "zeta": "", "kp": "N m/rad", "kd": "N m s/rad", "mass_scale": ""}
    timing = SimConfig(10.0 if quick else 20.0, 2e-3 if quick else 1e-3)
    t_step = 1.0
    ref = tr.step(q0, q_d, t_step)

    def gains(p: dict[str, Any]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if p["kp"] is not None or p["kd"] is not None:
            kp0, kd0 = jc.decoupled_pd_gains(robot, q_d, p["wn"], armature=arm)
            return (kp0 if p["kp"] is None else np.asarray(p["kp"], dtype=float),
                    kd0 if p["kd"] is None else np.asarray(p["kd"], dtype=float))
        w = as_positive(p["wn"], "wn")
        return w**2 * J, 2.0 * as_positive(p["zeta"], "zeta", allow_zero=True) * w * J

    def law(at: str | None) -> Callable[[dict[str, Any]], Any]:
        def build(p: dict[str, Any]) -> Any:
            kp, kd = gains(p)
            return jc.PD(robot, kp, kd) if at is None else jc.PDGravity(_model(robot, p["mass_scale"]), kp, kd, at=at)
        return build

    def batch_law(at: str | None) -> Callable[[list[dict[str, Any]]], Any]:
        def build(rows: list[dict[str, Any]]) -> Any:
            if any(r["kp"] is not None or r["kd"] is not None for r in rows):
                return cb.BatchLoop([law(at)(r) for r in rows])
            wn_ = np.array([as_positive(r["wn"], "wn") for r in rows])[:, None]  # refused as the single law does
            zeta = np.array([as_positive(r["zeta"], "zeta", allow_zero=True) for r in rows])[:, None]
            kp, kd = wn_**2 * J[None, :], 2.0 * zeta * wn_ * J[None, :]
            if at is None:
                return cb.BatchPD(robot, kp, kd)
            return cb.BatchPDGravity(robot, kp, kd, at=at, mass_scale=_mass_scales(rows))
        return build

    def pd_rest(p: dict[str, Any]) -> NDArray[np.float64]:  # at rest where Kp e = g(q_d − e)
        return q_d - jc.pd_steady_state_error(robot, gains(p)[0], q_d)

    note = (f"step at t = {t_step:g} s from home to q_d; Kp = ωn² J, Kd = 2 ζ ωn J, J = B_ii(q_d)"
            + (" + r²J_m (the plant's rotors)" if arm is not None else ""))
    loops = {key: Loop(key, label, robot, plant, law(at), params, ref, q0, timing,
                       set_point=Reference.at_rest(q_d), equilibrium=pd_rest if at is None else None,
                       batch_law=batch_law(at), units=units, note=note)
             for key, (label, at) in HW6_LAWS.items()}
    loops["pd_gravity_noise"] = dataclasses.replace(
        loops["pd_gravity"], name="pd_gravity_noise", label="PD + g(q), noisy reference",
        reference=jc.NoisyReference(ref, noise, n, seed=6, period=0.01), batch_law=None)
    return loops


#: hw7's loops: name, label, (s_B, s_n, extra factor on ĝ), horizon [s] (quick)
HW7_LAWS = {"nominal": ("inverse dynamics, exact model", (1.0, 1.0, 1.0), (4.0, 2.0)),
            "wrong_matrices": ("inverse dynamics, B × 0.1, n × 0.2", (0.1, 0.2, 1.0), (30.0, 6.0)),
            "gravity_0.95": ("inverse dynamics, 0.95 g", (1.0, 1.0, 0.95), (4.0, 2.0))}


def hw7_loops(robot: Robot, *, q_d: Any = None, wn: float = 10.0, zeta: float = 1.0,
              quick: bool = False) -> dict[str, Any]:
    """hw7's closed loops (seed 000 §7, seed 002 (e)), declared once: the homework, ``acs linear hw7`` and
    ``acs sweep hw7`` read them.

    A set point from the home pose to ``q_d`` (default `HW6_TARGETS`, else home + 0.3) held from
    t = 0 on [`arm_plant`][acs.experiments.scenarios.arm_plant] (the IRB1600 with its rotors, which the controllers
    model too); joint-space
    inverse dynamics ``Kp = ωn²``, ``Kd = 2 ζ ωn`` with the URDF's viscous friction compensated.
    Parameters: ``wn`` [rad/s], ``zeta``, ``b_scale`` (B̂ = s_B B), ``n_scale`` (Ĉ, ĝ, F̂ × s_n),
    ``gravity_scale`` (a further factor on ĝ) and ``mass_scale`` (the controller's body masses).
    Equilibrium: ``Kp e = ((1 − s_g)/s_B) B⁻¹ g`` at q_d − e.
    """
    from ..control import batch as cb
    from ..control import joint as jc
    from ..loop import Loop
    from ..sim import SimConfig
    from ..trajectory import constant

    n, q0 = robot.nv, robot.home()
    q_d = robot.check_q(q_d if q_d is not None else HW6_TARGETS.get(robot.name, q0 + 0.3), "q_d")
    plant, arm = arm_plant(robot)
    F = np.asarray(robot.damping, dtype=float)
    dt = 2e-3 if quick else 1e-3
    units = {"wn": "rad/s", "zeta": "", "b_scale": "", "n_scale": "", "gravity_scale": "", "mass_scale": ""}

    def law(p: dict[str, Any]) -> Any:
        kp, kd = jc.critically_damped_gains(np.full(n, p["wn"]), p["zeta"])
        return jc.InverseDynamics(_model(robot, p["mass_scale"]), kp, kd, mass_matrix_scale=p["b_scale"],
                                  coriolis_scale=p["n_scale"], gravity_scale=p["n_scale"] * p["gravity_scale"],
                                  viscous=p["n_scale"] * F, armature=arm)

    def batch_law(rows: list[dict[str, Any]]) -> Any:
        wn_ = np.array([r["wn"] for r in rows])[:, None]
        zeta_ = np.array([r["zeta"] for r in rows])[:, None]
        sB = np.array([r["b_scale"] for r in rows])
        sN = np.array([r["n_scale"] for r in rows])
        sg = sN * np.array([r["gravity_scale"] for r in rows])
        return cb.BatchInverseDynamics(robot, wn_**2, 2.0 * zeta_ * wn_, mass_matrix_scale=sB, coriolis_scale=sN,
                                       gravity_scale=sg, viscous=sN[:, None] * F[None, :], armature=arm,
                                       mass_scale=_mass_scales(rows))

    def rest(p: dict[str, Any]) -> NDArray[np.float64]:
        sg = p["n_scale"] * p["gravity_scale"]
        if sg == 1.0:
            return q_d
        kp = jc.critically_damped_gains(np.full(n, p["wn"]), p["zeta"])[0]
        return q_d - jc.inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=sg,
                                                        mass_matrix_scale=p["b_scale"], armature=arm)

    note = "set point from home; Kp = ωn², Kd = 2 ζ ωn" + (" ; B̂ with the rotors' r²J_m" if arm is not None else "")
    loops = {}
    for key, (label, (b, ns, g), (t_full, t_quick)) in HW7_LAWS.items():
        params = {"wn": wn, "zeta": zeta, "b_scale": b, "n_scale": ns, "gravity_scale": g, "mass_scale": None}
        loops[key] = Loop(key, label, robot, plant, law, params, constant(q_d), q0,
                          SimConfig(t_quick if quick else t_full, dt), set_point=Reference.at_rest(q_d),
                          equilibrium=rest, batch_law=batch_law, units=units, note=note)
    return loops


#: seed 001 §4.1–4.2's loops: name, label, the controller model's mass factor, and the law
SEED001_LAWS = {"pd_gravity": ("PD + g(q)", 1.0, "pd"), "pd_gravity_wrong": ("PD + g′(q), masses × 0.8", 0.8, "pd"),
                "pd_gravity_qd": ("PD + g(q_d)", 1.0, "pd_qd"),
                "pd_gravity_tracking": ("PD + g(q), tracking", 1.0, "pd"),
                "inverse_dynamics": ("inverse dynamics, tracking", 1.0, "id"),
                "inverse_dynamics_off": ("inverse dynamics, masses × 1.5, tracking", 1.5, "id")}


def seed001_joint_loops(robot: Robot, *, q_d: Any = None, wn: float = 10.0, quick: bool = False) -> dict[str, Any]:
    """Seed 001 §4.1–4.2's joint-space loops on the RPR, declared once (the study, ``acs linear`` and
    ``acs sweep`` read them): a step at 0.5 s from home to ``q_d`` (default the hw6 set point, else
    home + 0.2) under PD + g(q) (gains ``Kp = ωn² B_ii(q_d)``, ``Kd = 2 ωn B_ii(q_d)``), under PD + g′
    with the model's masses × 0.8 and under PD + g(q_d); the sinusoid q0 + (0.3, 0.1, 0.4) sin((1, 1.5, 2) t)
    tracked by PD + g and by inverse dynamics (``Kp = ωn²``, ``Kd = 2 ωn``), exact and with masses × 1.5.
    Parameters ``wn`` [rad/s] and ``mass_scale`` (the controller model's body masses); 6 s at 1 ms
    (quick 3 s at 2 ms); rigid plant."""
    from .. import trajectory as tr
    from ..loop import Loop
    from ..sim import SimConfig

    n, q0 = robot.nv, robot.home()
    if n != 3:
        raise InputValueError(f"seed 001's study is for the 3-DoF RPR arm; {robot.name} has {n} joints")
    q_d = robot.check_q(q_d if q_d is not None else HW6_TARGETS.get(robot.name, q0 + 0.2), "q_d")
    plant = Plant(robot)
    step = tr.step(q0, q_d, 0.5)
    track = tr.sinusoid([0.3, 0.1, 0.4], [1.0, 1.5, 2.0], offset=q0)  # the study is for a 3-joint arm
    timing = SimConfig(3.0, 2e-3) if quick else SimConfig(6.0, 1e-3)
    units = {"wn": "rad/s", "mass_scale": ""}

    def model(s: float) -> Robot:
        return robot if s == 1.0 else jc.perturbed_robot(robot, mass_scale=s, name=f"{robot.name} (masses × {s:g})")

    def law(kind: str) -> Callable[[dict[str, Any]], Any]:
        def build(p: dict[str, Any]) -> Any:
            m = model(p["mass_scale"])
            if kind == "id":
                return jc.InverseDynamics(m, *jc.critically_damped_gains(np.full(n, as_positive(p["wn"], "wn"))))
            kp, kd = jc.decoupled_pd_gains(robot, q_d, as_positive(p["wn"], "wn"))
            return jc.PDGravity(m, kp, kd, at="q_d" if kind == "pd_qd" else "q")
        return build

    def wrong_rest(p: dict[str, Any]) -> NDArray[np.float64]:  # Kp e = (1 − s) g(q_d − e)
        kp = jc.decoupled_pd_gains(robot, q_d, p["wn"])[0]
        return q_d - jc.pd_steady_state_error(robot, kp, q_d, residual_gravity=1.0 - p["mass_scale"])

    loops = {}
    for key, (label, s, kind) in SEED001_LAWS.items():
        tracking = key.endswith("tracking") or kind == "id"
        loops[key] = Loop(key, label, robot, plant, law(kind), {"wn": wn, "mass_scale": s}, track if tracking else step,
                          q0, timing, set_point=None if tracking else Reference.at_rest(q_d),
                          equilibrium=wrong_rest if s != 1.0 and not tracking else None, units=units)
    return loops

def irb_plant(robot: Robot) -> tuple[Plant, MotorModel]:
    """Seed 002's guideline 1: motor and link friction zero; the rotors' reflected inertia stays."""
    motors = MotorModel.from_robot(robot, alpha=0.0)
    return Plant(robot, motors=motors, joint_friction=False), motors


def _irb_study(robot: Robot, study: str) -> None:
    if robot.nv != 6 or robot.motors is None:
        raise InputValueError(f"{study}: seed 002's study is for the IRB1600 (with motor data), not {robot.name}")


def ijc_loops(robot: Robot, *, quick: bool = False) -> dict[str, Any]:
    """seed 002 (a)–(c)'s closed loops, declared once (the homework ``seed002_ijc``, ``acs linear`` and
    ``acs sweep`` read them): from the report's ``q_initial`` and ``qd_initial`` to ``q_final`` on
    [`irb_plant`][acs.experiments.scenarios.irb_plant] (rotors, friction zero), 3 s at 1 ms (quick 1 s).

    ``independent_joint``: [`IndependentJoint`][acs.control.joint.IndependentJoint] (ωn = 10π, ζ = 1, gains
    updated at q), at rest where ``K Kp(q) e = g(q)``; ``pd_gravity``: PD + g with
    ``Kp = ωn² J_eff(q_f)``, ``Kd = 2 ωn J_eff(q_f)`` (ζ enters only the independent joint law).
    """
    from ..control import batch as cb
    from ..control import joint as jc
    from ..loop import Loop
    from ..sim import SimConfig
    from ..trajectory import constant

    _irb_study(robot, "seed002_ijc")
    pub = seed002()["independent_joint"]
    q0, q_f, v0 = (np.array(pub[k], dtype=float) for k in ("q_initial", "q_final", "qd_initial"))
    plant, _ = irb_plant(robot)
    params = {"wn": 10 * math.pi, "zeta": 1.0}
    units = {"wn": "rad/s", "zeta": ""}
    timing = SimConfig(1.0 if quick else 3.0, 1e-3)

    def ijc(p: dict[str, Any]) -> Any:
        return jc.IndependentJoint(robot, wn=p["wn"], zeta=p["zeta"])

    def ijc_batch(rows: list[dict[str, Any]]) -> Any:
        return cb.BatchIndependentJoint(robot, wn=np.array([r["wn"] for r in rows])[:, None],
                                        zeta=np.array([r["zeta"] for r in rows]))

    def pd_gravity(p: dict[str, Any]) -> Any:
        J_f = ijc(p).effective_inertia(q_f)
        return jc.PDGravity(robot, p["wn"] ** 2 * J_f, 2 * p["wn"] * J_f)

    common: dict[str, Any] = dict(robot=robot, plant=plant, params=params, reference=constant(q_f), q0=q0,
                                  timing=timing, v0=v0, set_point=Reference.at_rest(q_f), units=units)
    return {
        "independent_joint": Loop("independent_joint", "independent joint control (gains at q)", law=ijc,
                                  equilibrium=lambda p: q_f - ijc(p).steady_state_error(q_f), batch_law=ijc_batch,
                                  note="at rest where K Kp(q) e = g(q)", **common),
        "pd_gravity": Loop("pd_gravity", "PD + g (Kp = ωn² J_eff(q_f), Kd = 2ωn J_eff(q_f))", law=pd_gravity,
                           **common)}


def jsid_loops(robot: Robot, *, q_i: Any = None, q_f: Any = None, reference: Any = None, case: str = "",
               quick: bool = False) -> dict[str, Any]:
    """seed 002 (b)–(e)'s closed loops from ``q_i`` to ``q_f`` (default the report's printed vectors)
    on [`irb_plant`][acs.experiments.scenarios.irb_plant], 3 s at 1 ms (quick 2 s), declared once (``seed002_jsid``,
    ``acs linear``,
    ``acs sweep``): ``pd_gravity`` (PD + g, Kp = ωn² (B_ii(q_f) + r²J_m), Kd = 2 ωn (…), to the set
    point), ``inverse_dynamics`` and ``inverse_dynamics_0.95g`` (Kp = ωn², Kd = 2ωn, B̂ with r²J_m,
    ĝ = s_g g, along ``reference``: default the quintic in the report's T). Keys carry ``case`` + "_".
    """
    import warnings

    from ..control import batch as cb
    from ..control import joint as jc
    from ..loop import Loop
    from ..sim import SimConfig
    from ..trajectory import constant, quintic

    _irb_study(robot, "seed002_jsid")
    n = robot.nv
    pub = seed002()["joint_space_inverse_dynamics"]
    q_i = np.array(pub["q_initial"] if q_i is None else q_i, dtype=float)
    q_f = np.array(pub["q_final"] if q_f is None else q_f, dtype=float)
    if reference is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the 1 s motion is too fast for J1: seed002_jsid says so
            reference = quintic(q_i, q_f, float(pub["T"]), robot=robot)
    plant, motors = irb_plant(robot)
    arm = motors.reflected_inertia
    timing = SimConfig(2.0 if quick else 3.0, 1e-3)
    units = {"wn": "rad/s", "gravity_scale": ""}

    def pd_gravity(p: dict[str, Any]) -> Any:
        return jc.PDGravity(robot, *jc.decoupled_pd_gains(robot, q_f, p["wn"], armature=arm))

    def inverse_dynamics(p: dict[str, Any]) -> Any:
        kp, kd = jc.critically_damped_gains(np.full(n, p["wn"]))
        return jc.InverseDynamics(robot, kp, kd, armature=arm, gravity_scale=p["gravity_scale"])

    def batch(rows: list[dict[str, Any]]) -> Any:
        wn = np.array([r["wn"] for r in rows])[:, None]
        return cb.BatchInverseDynamics(robot, wn**2, 2.0 * wn, armature=arm,
                                       gravity_scale=np.array([r["gravity_scale"] for r in rows]))

    def rest(p: dict[str, Any]) -> NDArray[np.float64]:
        if p["gravity_scale"] == 1.0:
            return q_f
        kp = jc.critically_damped_gains(np.full(n, p["wn"]))[0]
        return q_f - jc.inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=p["gravity_scale"],
                                                        armature=arm)

    pre = f"{case}_" if case else ""
    common: dict[str, Any] = dict(robot=robot, plant=plant, q0=q_i, timing=timing, set_point=Reference.at_rest(q_f),
                                  units=units)
    return {
        f"{pre}pd_gravity": Loop(f"{pre}pd_gravity", "PD + g (Kp = ωn² J_eff(q_f), Kd = 2ωn J_eff(q_f))",
                                 law=pd_gravity, params={"wn": 10 * math.pi}, reference=constant(q_f), **common),
        f"{pre}inverse_dynamics": Loop(f"{pre}inverse_dynamics", "inverse dynamics (r² J_m in B̂)", law=inverse_dynamics,
                                       params={"wn": 10 * math.pi, "gravity_scale": 1.0}, reference=reference,
                                       equilibrium=rest, batch_law=batch, **common),
        f"{pre}inverse_dynamics_0.95g": Loop(f"{pre}inverse_dynamics_0.95g", "inverse dynamics, 0.95 g",
                                             law=inverse_dynamics, params={"wn": 10 * math.pi, "gravity_scale": 0.95},
                                             reference=reference, equilibrium=rest, batch_law=batch,
                                             note="at its offset equilibrium", **common)}


# ============================================================================== task space

#: seed 002's initial and final end-effector poses (x, y, z [m], ZYZ [rad]) and its task-space gains
IRB_SEED_START = (0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
IRB_SEED_GOAL = (-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
SEED002_WN, SEED002_ZETA = 4 * math.pi, 5.0


def irb_seed_start(robot: Robot) -> NDArray[np.float64]:
    """The IRB1600 configuration of seed 002's initial end-effector pose (closed-form IK, nearest zero)."""
    T = kin.pose_from_position_euler(IRB_SEED_START)
    res = ik(robot, T, warn=False)
    if not res:
        res = ik_numeric(robot, T, np.zeros(robot.nq))
    if not res or res.best is None:
        raise InputValueError(f"seed 002's initial pose is not reachable by {robot.name}: {res.reason}")
    return res.best


class _RigidPlant:
    """The plant of the task-space and contact runs (``Scenario``, ``ContactScenario``): the rigid body,
    no friction, in ``environment`` (a floor, or None); with ``motors`` the motors' reflected inertia
    r²J_m on B's diagonal, which `armature` gives the controllers."""

    motors: bool

    def plant(self, robot: Robot, environment: Any = None) -> Plant:
        motors = MotorModel.from_robot(robot, alpha=0.0) if self.motors else None
        return Plant(robot, motors=motors, joint_friction=False, environment=environment)

    def armature(self, robot: Robot) -> NDArray[np.float64] | None:
        return MotorModel.from_robot(robot, alpha=0.0).reflected_inertia if self.motors else None


def _row_gains(m: int, lin: float, rot: float) -> NDArray[np.float64]:
    """A diagonal gain per task row (m rows): ``lin`` on the position rows, ``rot`` on the angle rows."""
    return np.array([lin] * 3 + [rot] * 3)[:m] if m in (3, 6) else np.full(m, lin)


def _near_home(robot: Robot) -> NDArray[np.float64]:
    return np.clip(robot.home() + 0.3, robot.lower, robot.upper)


@dataclass
class Scenario(_RigidPlant):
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


def task_scenario(robot: Robot) -> Scenario:
    """The report's (or a sensible) task-space scenario for ``robot`` (before any command-line override)."""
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
    q0 = _near_home(robot)
    task = "pose" if robot.nv >= 6 else "position"
    lam = dyn.apparent_inertia(robot, q0, list(tc.task_rows(robot, task)))
    w = 5.0  # PD gains from the arm's own apparent inertia: K_P = Λ_ii ω², K_D = 2 Λ_ii ω (ζ ≈ 1)
    return Scenario(q0, np.clip(q0 + 0.2, robot.lower, robot.upper), task, lam * w**2, 2 * lam * w, 5.0,
                    offset=np.array([0.02, -0.02, 0.02, 0.02, -0.02, 0.02]),
                    note=f"generic scenario: q0 = home + 0.3 rad; gains K_P = Λ_ii ω², K_D = 2 Λ_ii ω, "
                         f"ω = {w:g} rad/s")


def vec(x: Any, digits: int = 5) -> list[float]:
    """``x`` as a list of floats rounded to ``digits`` decimals (how the task-space metrics store vectors)."""
    return [round(float(v), digits) for v in np.asarray(x).reshape(-1)]


def task_overrides(robot: Robot, sc: Scenario, *, q: Sequence[float] | None = None, task: str | None = None,
                   target: Sequence[float] | None = None, quick: bool = False,
                   t_final: float | None = None) -> Scenario:
    """``sc`` with the command-line overrides applied (a copy): the start ``q`` (``--q``), another
    ``task`` (the PD gains rescaled from the first position gain: orientation gains /10 and /20),
    a ``--quick`` run (t ≤ 2 s, dt = 2 ms) and the duration ``t_final`` [s]; ``target`` only notes
    the override ([`task_target`][acs.experiments.scenarios.task_target] applies it)."""
    sc = dataclasses.replace(sc)
    if q is not None:
        sc.q0 = robot.check_q(q, "--q")
        sc.note += "; start overridden by --q"
    if target is not None:
        sc.note += "; target overridden by --target"
    if task is not None and task != sc.task:
        m_new = len(tc.task_rows(robot, task))  # raises DimensionError for a task the arm cannot control
        kp, kd = float(sc.kp[0]), float(sc.kd[0])
        sc.kp, sc.kd = _row_gains(m_new, kp, kp / 10), _row_gains(m_new, kd, kd / 20)
        sc.task = task
    if quick:
        sc.t_final = min(sc.t_final, 2.0)
        sc.dt = 2e-3
    if t_final is not None:
        sc.t_final = float(t_final)
    return sc


def task_target(robot: Robot, sc: Scenario, rows: Sequence[int], target: Sequence[float] | None = None
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The task target ``x_d`` on ``rows`` and a configuration reaching it: ``target`` (``--target``:
    the task's rows or all 6 numbers, [`acs.control.task.target_on_rows`][acs.task_space.target_on_rows]) else the
    pose of the
    scenario's ``q_target``. Raises UnreachableError for an unreachable target, warns near a singular
    one ([`acs.control.task.check_task_target`][acs.control.task.check_task_target])."""
    if target is not None:
        x_d = tc.target_on_rows(target, rows, "--target")
    else:
        x_d = kin.pose_vector(robot, sc.q_target)[list(rows)]
    return x_d, tc.check_task_target(robot, x_d, sc.q_target, task=list(rows))



def task_loops(robot: Robot, *, q: Sequence[float] | None = None, task: str | None = None,
               target: Sequence[float] | None = None, quick: bool = False, t_final: float | None = None
               ) -> dict[str, Any]:
    """The task-space loops of hw9 and hw10 (seed 000 §9–10, seed 001 §4.3), declared once on
    `task_scenario` with the command-line overrides (`task_overrides`): the homeworks,
    ``acs linear`` and ``acs sweep`` read them.

    * ``pd_g``, ``pd_no_g`` (hw9): operational-space PD with and without g(q), from ``q0`` to the target
      ``x_d`` (`task_target`), gains ``K_P = kp_scale · K_P⁰``, ``K_D = kd_scale · K_D⁰`` of the
      scenario; at rest where x(q) = x_d (with g), where J_Aᵀ K_P x̃ = g(q) (without).
    * ``setpoint``, ``line`` (hw10): operational-space inverse dynamics ``K_P = ωn²``, ``K_D = 2ζωn``
      (parameters ``wn`` [rad/s], ``zeta``), from ``q0`` to ``x(q0) + x̃(0)`` held (1 s quick, else 2 s),
      and along a straight line with quintic timing to ``x_d`` in 0.6 t_f.
    """
    from ..control.base import PoseReference
    from ..loop import Loop
    from ..sim import SimConfig
    from ..trajectory import line

    sc = task_overrides(robot, task_scenario(robot), q=q, task=task, target=target, quick=quick, t_final=t_final)
    rows = tc.task_rows(robot, sc.task)
    r = list(rows)
    if target is not None:
        x_d = tc.target_on_rows(target, rows, "--target")
    else:
        x_d = kin.pose_vector(robot, sc.q_target)[r]
    plant = sc.plant(robot)
    arm = sc.armature(robot)
    pd_params = {"kp_scale": 1.0, "kd_scale": 1.0}
    pd_units = {"kp_scale": "", "kd_scale": ""}
    timing = SimConfig(sc.t_final, sc.dt)

    def pd_law(grav: bool) -> Callable[[dict[str, Any]], Any]:
        def build(p: dict[str, Any]) -> Any:
            return tc.OperationalSpacePD(robot, p["kp_scale"] * sc.kp, p["kd_scale"] * sc.kd,
                                         gravity_compensation=grav, task=rows)
        return build

    def at_target(_p: dict[str, Any]) -> NDArray[np.float64]:
        return quiet_task_ik(robot, x_d, sc.q_target, r)

    def no_g_rest(p: dict[str, Any]) -> NDArray[np.float64]:  # J_Aᵀ K_P x̃ = g(q)
        return tc.pd_equilibrium_without_gravity(robot, x_d, p["kp_scale"] * sc.kp, at_target(p), task=rows)

    ref_d = PoseReference.at_rest(x_d)
    loops = {
        "pd_g": Loop("pd_g", "operational-space PD + g", robot, plant, pd_law(True), pd_params, ref_d, sc.q0,
                     timing, equilibrium=at_target, units=pd_units, note=sc.note),
        "pd_no_g": Loop("pd_no_g", "operational-space PD without g", robot, plant, pd_law(False), pd_params, ref_d,
                        sc.q0, timing, equilibrium=no_g_rest, units=pd_units, note=sc.note),
    }
    id_params = {"wn": sc.wn, "zeta": sc.zeta}
    id_units = {"wn": "rad/s", "zeta": ""}

    def id_law(p: dict[str, Any]) -> Any:
        w = as_positive(p["wn"], "wn")
        return tc.OperationalSpaceInverseDynamics(robot, w**2, 2 * as_positive(p["zeta"], "zeta", allow_zero=True) * w,
                                                  task=rows, armature=arm)

    x0 = kin.pose_vector(robot, sc.q0)[r]
    x_sp = x0 + sc.offset[r]
    loops["setpoint"] = Loop("setpoint", "operational-space inverse dynamics (set point)", robot, plant, id_law,
                             id_params, PoseReference.at_rest(x_sp), sc.q0,
                             SimConfig(1.0 if quick else 2.0, sc.dt),
                             equilibrium=lambda _p: quiet_task_ik(robot, x_sp, sc.q0, r), units=id_units, note=sc.note)
    T_move = 0.6 * sc.t_final
    loops["line"] = Loop("line", "operational-space inverse dynamics (straight line)", robot, plant, id_law, id_params,
                         line(x0, x_d, T_move) if len(r) in (3, 6) else ref_d, sc.q0, timing, set_point=ref_d,
                         equilibrium=at_target, units=id_units, note=sc.note)
    return loops

# ============================================================================== interaction


@dataclass
class ContactScenario(_RigidPlant):
    """A contact set-up of hw11–hw14 on one arm: start, floor, references and gains.

    ``single(k)`` is hw11's reference (one contact), ``double(k)`` hw12's (contact, back up, a
    second contact); ``k`` scales their times (a --quick run takes the same path faster).
    """

    robot: Robot
    q0: NDArray[np.float64]
    task: str
    rest: float                               # z_r of the floor [m]
    note: str
    single: Callable[..., Any]
    double: Callable[..., Any]
    q_contact: NDArray[np.float64]            # a configuration in contact (it sizes the integration step)
    slide: NDArray[np.float64]                # hw14: displacement along the floor [m]
    force_note: str = ""                      # hw13/hw14's first line (empty: the note)
    motors: bool = False                      # plant with the arm's motors (armature r²J_m, no friction)
    t_single: float = 5.0
    t_double: float = 9.0
    ke_hi: float = 1e5                        # k_e of the k_e ≫ k_p case [N/m]
    ke_lo: float = 1e2                        # k_e of the k_e ≪ k_p case [N/m]
    kp_hi: float = 1e3                        # k_p of the k_e ≫ k_p case [N/m]
    kp_lo: float = 1e4                        # k_p of the k_e ≪ k_p case [N/m]
    md: float = 10.0                          # impedance mass [kg]
    md_rot: float = 1.0                       # impedance inertia [kg m²] (pose tasks)
    kp_rot: float = 300.0                     # rotational stiffness [N m/rad]
    kd_rot: float = 60.0                      # rotational damping [N m s/rad]
    h_d: float = 100.0                        # hw13/hw14: desired normal force [N]
    gap: float = 0.05                         # hw13/hw14: floor below the start [m]
    ke_force: float = 1e4                     # hw13/hw14: k_e [N/m]
    m_ref: float = 20.0                       # typical apparent mass for the compliance damping [kg]

    @property
    def rows(self) -> tuple[int, ...]:
        return tc.task_rows(self.robot, self.task)

    def gains(self, lin: float, rot: float) -> NDArray[np.float64]:
        """A diagonal gain per task row: ``lin`` on the position rows, ``rot`` on the angle rows."""
        return _row_gains(len(self.rows), lin, rot)


def rrr_contact(robot: Robot) -> ContactScenario:
    """Seed 000's RRR scenario: from q0 = (0, π/2, −π/2) joint paths push the end effector into a
    floor at z_r = 2.6 m (hw11: joint 3 alone; hw12: joint 3, back up, then joint 2)."""
    q0 = np.array([0.0, math.pi / 2, -math.pi / 2])
    qA = q0 + np.array([0.0, 0.0, -0.2])
    qB = q0 + np.array([0.0, -0.15, 0.0])
    return ContactScenario(
        robot, q0, "position", 2.6,
        "RRR from q0 = (0, π/2, −π/2) (ee at z = 3 m) onto a floor at z_r = 2.6 m; hw11: joint 3 alone moves by "
        "−0.2 rad (desired z = 2.265 m, beyond the surface); hw12: contact 1 by joint 3 (−0.2 rad), back up, "
        "contact 2 by joint 2 (−0.15 rad, desired z = 2.424 m)",
        single=lambda k=1.0: tc.JointPathPoseReference(robot, PiecewiseJointPath([q0, qA], [(0.0, 2.0 * k)])),
        double=lambda k=1.0: tc.JointPathPoseReference(robot, PiecewiseJointPath(
            [q0, qA, q0, qB], [(0.0, 1.5 * k), (3.0 * k, 4.0 * k), (4.5 * k, 6.0 * k)])),
        q_contact=qA, slide=np.array([0.3, -0.4, 0.0]), force_note="RRR from q0 = (0, π/2, −π/2) (seed 000 §13)")


@dataclass(frozen=True)
class ContactSetup:
    """The numbers of a straight descent onto a floor (hw11–hw14) for one arm; called with the
    robot it builds the [`ContactScenario`][acs.experiments.scenarios.ContactScenario]."""

    start: Callable[[Robot], NDArray[np.float64]] = _near_home
    task: str | None = None          # None: "pose" with 6 joints or more, else "position"
    motors: bool = False
    depth: float = 0.05              # hw11's target beyond the floor [m]
    below: float = 0.05              # the floor below the start [m]
    kp_hi: float = 1e3               # [N/m]
    kp_lo: float = 1e4               # [N/m]
    md: float = 5.0                  # [kg]
    ke_hi: float = 1e5               # [N/m]
    ke_lo: float = 1e2               # [N/m]
    m_ref: float = 10.0              # [kg]
    gap: float | None = None         # hw13/hw14's floor below the start (None: min(0.05 m, below)) [m]
    h_d: float = 100.0               # [N]
    rotation_from_inertia: bool = True  # pose task: rotational gains from the wrist's apparent inertia Λ

    def __call__(self, robot: Robot) -> ContactScenario:
        q0 = self.start(robot)
        task = self.task or ("pose" if robot.nv >= 6 else "position")
        depth, below = self.depth, self.below
        x0 = kin.pose_vector(robot, q0)
        rows = tc.task_rows(robot, task)
        xs = x0[list(rows)]
        down = np.zeros(len(rows))
        down[2] = -1.0
        xA = xs + (depth + below) * down
        xB = xs + (0.5 * depth + below) * down
        xB[1] += 0.5 * below
        rest = float(x0[2] - below)
        note = (f"{robot.name} from q0 = {fmt_vector(q0)} (ee z = {x0[2]:.4f} m) down onto a floor at z_r = {rest:.4f} "
                f"m: hw11 target {depth:g} m beyond the surface; hw12 a second contact {0.5 * depth:g} m deep, "
                f"{0.5 * below:g} m aside" + ("; orientation held (pose task)" if task == "pose" else ""))
        sc = ContactScenario(
            robot, q0, task, rest, note,
            single=lambda k=1.0: PiecewiseTaskPath([xs, xA], [(0.0, 2.0 * k)]),
            double=lambda k=1.0: PiecewiseTaskPath([xs, xA, xs, xB],
                                                   [(0.0, 1.5 * k), (3.0 * k, 4.0 * k), (4.5 * k, 6.0 * k)]),
            q_contact=task_ik(robot, xA, q0, task=rows), slide=np.array([0.5, -0.5, 0.0]) * below,
            motors=self.motors, ke_hi=self.ke_hi, ke_lo=self.ke_lo, kp_hi=self.kp_hi, kp_lo=self.kp_lo, md=self.md,
            m_ref=self.m_ref, gap=self.gap if self.gap is not None else min(0.05, below), h_d=self.h_d)
        if self.rotation_from_inertia and len(rows) > 3:  # light wrists: rotational gains from Λ
            lam_rot = float(np.mean(dyn.apparent_inertia(robot, q0, list(rows))[3:]))
            sc.md_rot, sc.kp_rot, sc.kd_rot = lam_rot, lam_rot * 100.0, 2 * lam_rot * 10.0
        return sc


#: the contact set-up of each arm (hw11–hw14): the report's RRR scenario, a descent for the others
CONTACT_SETUPS: dict[str, Callable[[Robot], ContactScenario]] = {
    "rrr": rrr_contact,
    "rpr": ContactSetup(start=lambda _robot: np.array([0.3, 0.0, 0.8]), task="position", depth=0.03, below=0.03,
                        kp_hi=500.0, kp_lo=5e3, md=2.0, ke_hi=5e4, ke_lo=50.0, m_ref=2.0, gap=0.01, h_d=50.0),
    "irb1600": ContactSetup(start=irb_seed_start, task="pose", motors=True, depth=0.1, below=0.1, kp_hi=2e3,
                            kp_lo=2e4, md=20.0, ke_hi=2e5, ke_lo=2e2, m_ref=40.0, rotation_from_inertia=False),
}
#: any other arm: from home + 0.3 rad straight down
OTHER_CONTACT = ContactSetup()


def contact_scenario(robot: Robot) -> ContactScenario:
    """The contact scenario of ``robot`` (before any command-line override)."""
    return CONTACT_SETUPS.get(robot.name, OTHER_CONTACT)(robot)


# ============================================================================== kinematics and dynamics (hw1–hw5)

#: hw1–hw5's configuration without ``--q``: generic (not singular, all IK branches present); the
#: arms' home poses are singular (RRR and RPR stretched, IRB1600 wrist at q5 = 0) [rad, m]
HW1_DEFAULT_Q: dict[str, tuple[float, ...]] = {
    "rrr": (math.pi / 6, math.pi / 3, 2 * math.pi / 3),
    "rpr": (math.pi / 6, 0.1, math.pi / 4),
    "irb1600": (math.pi / 6, math.pi / 6, -math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2),
}


def default_q(robot: Robot) -> NDArray[np.float64]:
    """hw1–hw5's configuration when ``--q`` is not given: `HW1_DEFAULT_Q` for a shipped arm
    (by its definition's name, so a plain URDF that happens to be called ``rrr`` is not one), else
    [`Robot.home`][acs.robot.Robot.home]."""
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


def quiet_task_ik(robot: Robot, x: NDArray[np.float64], q0: NDArray[np.float64], rows: Any) -> NDArray[np.float64]:
    """`acs.ik.task_ik` with its warnings (a singular or limit warning of the target) silenced: the
    experiment itself says them; its linear analysis only needs the configuration."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return task_ik(robot, x, q0, task=rows)


def irb_with_motors(robot: Robot) -> Robot:
    """``robot`` if it is a 6-DoF arm with motor data (seed 002's loops), else a clear error."""
    if robot.nv != 6 or robot.motors is None:
        raise InputValueError(f"seed 002's loops are for the 6-DoF IRB1600 with its motors; {robot.name} has "
                              f"{robot.nv} joints{'' if robot.motors else ' and no motor data'} (use --robot irb1600)")
    return robot


# ============================================================================== sweeps (acs sweep)
# Each SweepSpec below is given to its experiment's registration (``register(..., sweep=...)``) and
# read by acs.sweep from the registry: the builders batch the loops declared above, the theories give
# each sample's predicted numbers.


def _sample_mass_scales(rows: list[dict[str, Any]], n: int) -> NDArray[np.float64] | None:
    if not any("mass_scale_1" in r for r in rows):
        return None
    return np.array([[r.get(f"mass_scale_{j + 1}", 1.0) for j in range(n)] for r in rows], dtype=float)



# ============================================================================== sweeps (acs sweep)
# Each SweepSpec is given to its experiment's registration (register(..., sweep=...)); acs.sweep reads
# them from the registry. The builders batch the declared loops above; the theories are the samples'
# predicted numbers.


def body_gravity(robot: Any, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``G[:, j] = g_j(q)``: the gravity torque of body j alone (the body moved by joint j) [N m];
    ``g(q) = Σ_j G[:, j]`` and a controller with body masses × s_j computes ``ĝ = G s``."""
    one = np.eye(robot.nv)
    return np.column_stack([dyn.gravity(jc.perturbed_robot(robot, mass_scale=one[j]), q) for j in range(robot.nv)])


# -- hw6 -----------------------------------------------------------------------------------

#: the sweep's law names → hw6's loops (acs.experiments.scenarios.hw6_loops)
HW6_LOOP = {"pd": "pd", "pd_g": "pd_gravity", "pd_gqd": "pd_gravity_qd"}


def _loop_rows(rows: list[dict[str, Any]], names: Sequence[str], n: int) -> list[dict[str, Any]]:
    """The loop parameters of each sample: the swept ``names`` and the body-mass factors (None: nominal)."""
    scales = _sample_mass_scales(rows, n)
    return [{**{k: r[k] for k in names}, "mass_scale": None if scales is None else scales[b]}
            for b, r in enumerate(rows)]


def _timed(loop: Any, settings: dict[str, Any], default: float | None = None) -> Any:
    """The loop with the sweep's ``--t-final`` (else ``default``, else the homework's horizon)."""
    t_final = settings.get("t_final") or default
    return loop.with_timing(t_final=t_final) if t_final else loop


def _hw6_loops(robot: Any, settings: dict[str, Any]) -> dict[str, Any]:
    return hw6_loops(robot, q_d=settings.get("q"), quick=settings.get("quick", False))


def _hw6_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    law = {r["law"] for r in rows}
    if len(law) != 1:
        raise InputValueError("hw6 sweep: one law per chunk (the table is chunked by law)")
    loop = _timed(_hw6_loops(robot, settings)[HW6_LOOP[law.pop()]], settings)
    ctl = loop.batch_law([loop.parameters(**r) for r in _loop_rows(rows, ("wn", "zeta"), robot.nv)])
    # settling is measured from the step at 1 s (Setup.settle_start: at most the horizon)
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt,
                 settle_from=1.0)


def _hw6_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """PD + g(q_d): stable iff λ_min(Kp + ∂g/∂q(q_d)) > 0; PD (no g): Kp e = g(q_d − e);
    mass errors: e ≈ M⁻¹ (g − ĝ)(q_d), M = Kp (g(q)) or Kp + ∂g/∂q (g(q_d)), |e_i| ≤ δ Σ_j |(M⁻¹ G)_ij|."""
    loop = _hw6_loops(robot, settings)["pd_gravity"]
    q_d = np.asarray(loop.held_reference().q, dtype=float)
    J = loop.controller(wn=1.0, zeta=1.0).kp  # B_ii(q_d) (+ r² J_m), the loop's design
    n = robot.nv
    dG = dyn.gravity_stiffness(robot, q_d)
    Gb = body_gravity(robot, q_d) if settings.get("mass_error") else None
    out = []
    for r in rows:
        kp = r["wn"] ** 2 * J
        lam = float(np.linalg.eigvalsh(np.diag(kp) + dG).min())
        d: dict[str, float] = {"lambda_min": lam, "predicted_stable": float(lam > 0 if r["law"] == "pd_gqd" else 1.0)}
        pred = np.zeros(n)
        if r["law"] == "pd":
            try:
                pred = jc.pd_steady_state_error(robot, kp, q_d)
            except AcsError:
                pred = np.full(n, np.nan)
        elif Gb is not None:
            M = np.diag(kp) + (dG if r["law"] == "pd_gqd" else 0.0)
            s = np.array([r.get(f"mass_scale_{j + 1}", 1.0) for j in range(n)])
            W = np.linalg.solve(M, Gb)
            pred = W @ (1.0 - s)
            bound = settings["mass_error"] * np.abs(W).sum(axis=1)
            for i in range(n):
                d[f"bound_J{i + 1}"] = float(bound[i])
        for i in range(n):
            d[f"pred_e_J{i + 1}"] = float(pred[i])
        d["pred_err_max"] = float(np.max(np.abs(pred)))
        out.append(d)
    return out


# -- hw7 -----------------------------------------------------------------------------------

HW7_SWEPT = ("wn", "zeta", "b_scale", "n_scale", "gravity_scale")


def _hw7_loop(robot: Any, settings: dict[str, Any]) -> Any:
    return hw7_loops(robot, q_d=settings.get("q"), quick=settings.get("quick", False))["nominal"]


def _hw7_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    # hw7 runs its nominal loop 4 s and its wrong-matrix loop 30 s; the map over s_B, s_n runs 10 s
    # (quick 4 s), between the two (docs/sweeps.md's map and its numbers are at 10 s)
    loop = _timed(_hw7_loop(robot, settings), settings, 4.0 if settings.get("quick", False) else 10.0)
    ctl = loop.batch_law([loop.parameters(**r) for r in _loop_rows(rows, HW7_SWEPT, robot.nv)])
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt)


def _hw7_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """Set point: ``Kp e = ((1 − s_g)/s_B) B(q)⁻¹ g(q)``, q = q_d − e (Newton; NaN where no equilibrium is near)."""
    loop = _hw7_loop(robot, settings)
    q_d = np.asarray(loop.held_reference().q, dtype=float)
    arm = loop.plant.motors.reflected_inertia if loop.plant.motors is not None else None  # the loop's B̂
    n = robot.nv
    out = []
    for r in rows:
        sg = r["n_scale"] * r["gravity_scale"]
        try:
            e = jc.inverse_dynamics_gravity_offset(robot, np.full(n, r["wn"] ** 2), q_d, gravity_scale=sg,
                                                mass_matrix_scale=r["b_scale"], armature=arm)
        except AcsError:
            e = np.full(n, np.nan)
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(n)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


# -- seed 002 ---------------------------------------------------------------------------------


def _ijc_loop(robot: Any, settings: dict[str, Any]) -> Any:
    return ijc_loops(robot, quick=settings.get("quick", False))["independent_joint"]


def _ijc_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    loop = _timed(_ijc_loop(robot, settings), settings)
    ctl = loop.batch_law([loop.parameters(wn=r["wn"], zeta=r["zeta"]) for r in rows])
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt)


def _ijc_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """``K Kp(q) e = g(q)``, q = q_f − e: the steady error depends on ωn only (``e ≈ g / (ωn² J_eff)``)."""
    loop = _ijc_loop(robot, settings)
    q_f = np.asarray(loop.held_reference().q, dtype=float)
    cache: dict[float, NDArray[np.float64]] = {}
    out = []
    for r in rows:
        if r["wn"] not in cache:
            try:
                cache[r["wn"]] = jc.IndependentJoint(robot, wn=r["wn"], zeta=1.0).steady_state_error(q_f)
            except AcsError:
                cache[r["wn"]] = np.full(robot.nv, np.nan)
        e = cache[r["wn"]]
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(robot.nv)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


def _jsid_loop(robot: Any, settings: dict[str, Any]) -> Any:
    return jsid_loops(robot, quick=settings.get("quick", False))["inverse_dynamics_0.95g"]


def _jsid_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    loop = _timed(_jsid_loop(robot, settings), settings)
    ctl = loop.batch_law([loop.parameters(wn=r["wn"], gravity_scale=r["gravity_scale"]) for r in rows])
    T = float(seed002()["joint_space_inverse_dynamics"]["T"])  # the quintic's duration: settling from its end
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt,
                 settle_from=T)


def _jsid_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """``Kp e = (1 − s_g) B(q)⁻¹ g(q)`` at q = q_f − e (B with the rotors' r² J_m); first order (B Kp)⁻¹ (1 − s_g) g."""
    loop = _jsid_loop(robot, settings)
    q_f = np.asarray(loop.held_reference().q, dtype=float)
    arm = loop.plant.motors.reflected_inertia
    out = []
    for r in rows:
        kp = np.full(robot.nv, r["wn"] ** 2)
        try:
            e = jc.inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=r["gravity_scale"], armature=arm)
        except AcsError:
            e = np.full(robot.nv, np.nan)
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(robot.nv)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


def loop_sweep(name: str, title: str, robots: Sequence[str], loops: Callable[..., dict[str, Any]],
               laws: Mapping[str, str], params: Sequence[Param], *, notes: str = "", q_arg: str = "q") -> SweepSpec:
    """A sweep over declared loops' named parameters: no theory of its own, the table has the simulated
    columns only.

    ``loops(robot, quick=..., **{q_arg: --q})`` are the experiment's loops (``--q`` means what the
    homework's own ``--q`` means: a start or a set point); ``laws`` maps the sweep's ``law``
    values to their keys (one law: no ``law`` parameter); ``params`` are the swept parameters, each a
    parameter of those loops (their defaults on an arm are the loop's own). A law with a batched twin
    runs in lockstep, any other one per rollout (`acs.loop.simulate_batch`'s fallback).
    """
    from ..control.batch import BatchLoop

    keys = dict(laws)
    first = next(iter(keys.values()))
    names = tuple(p.name for p in params)
    all_params = tuple(params) if len(keys) == 1 else (
        *params, Param("law", "", next(iter(keys)), "one of " + ", ".join(f"{k} ({v})" for k, v in keys.items()),
                       choices=tuple(keys)))

    def loop_of(robot: Robot, settings: dict[str, Any], law: str | None) -> Any:
        lp = loops(robot, quick=settings.get("quick", False), **{q_arg: settings.get("q")})[keys[law] if law else first]
        return _timed(lp, settings)

    def build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
        law = {r.get("law") for r in rows}
        if len(law) != 1:
            raise InputValueError(f"{name} sweep: one law per chunk (the table is chunked by law)")
        loop = loop_of(robot, settings, law.pop() if len(keys) > 1 else None)
        prm = [loop.parameters(**{k: r[k] for k in names}) for r in rows]
        ctl = loop.batch_law(prm) if loop.batch_law is not None else BatchLoop([loop.law(p) for p in prm])
        return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt)

    def theory(_robot: Any, rows: list[dict[str, Any]], _settings: dict[str, Any]) -> list[dict[str, float]]:
        return [{} for _ in rows]

    return SweepSpec(name, title, tuple(robots), all_params, build, theory, notes=notes,
                     loop=lambda robot: loop_of(robot, {}, None))

_WN = Param("wn", "rad/s", 4.0, "natural frequency of the design: Kp = ωn² B_ii(q_d), Kd = 2 ζ ωn B_ii(q_d)",
            positive=True)
HW6_SWEEP = SweepSpec("hw6", "Joint-space PD variants (seed 000 §6)", ("rrr", "rpr", "irb1600"),
                      (_WN, Param("zeta", "", 1.0, "damping ratio ζ"),
                       Param("law", "", "pd_g", "pd (no g), pd_g (+ g(q)), pd_gqd (+ g(q_d))",
                             choices=("pd", "pd_g", "pd_gqd"))),
                      _hw6_build, _hw6_theory, mass_error=True,
                      notes="step at 1 s from home to the hw6 set point; --mass-error: ĝ from body masses × U(1 ± δ)",
                      loop=lambda robot: _hw6_loops(robot, {})["pd_gravity"])
HW7_SWEEP = SweepSpec("hw7", "Joint-space inverse dynamics with wrong B, n and g (seed 000 §7)",
                      ("rrr", "rpr", "irb1600"),
                      (Param("b_scale", "", 1.0, "s_B: B̂ = s_B B"),
                       Param("n_scale", "", 1.0, "s_n: Ĉ = s_n C, ĝ = s_n g, F̂ = s_n F (hw7's 'n × 0.2')"),
                       Param("gravity_scale", "", 1.0, "an extra factor on ĝ (0.95: seed 002 (e))"),
                       Param("wn", "rad/s", 10.0, "outer loop Kp = ωn², Kd = 2 ζ ωn", positive=True),
                       Param("zeta", "", 1.0, "damping ratio ζ")),
                      _hw7_build, _hw7_theory, mass_error=True,
                      notes="set point from home to the hw6 target; --mass-error: the controller's body masses "
                            "× U(1 ± δ)", loop=lambda robot: _hw7_loop(robot, {}))
IJC_SWEEP = SweepSpec("seed002_ijc", "IRB1600 independent joint control (seed 002 (a))", ("irb1600",),
                      (Param("wn", "rad/s", 10 * math.pi, "closed-loop ωn", positive=True),
                       Param("zeta", "", 1.0, "damping ratio ζ")),
                      _ijc_build, _ijc_theory, notes="seed 002's states; plant with the rotors, friction zero",
                      loop=lambda robot: _ijc_loop(robot, {}))
JSID_SWEEP = SweepSpec("seed002_jsid", "IRB1600 quintic + inverse dynamics with ĝ = s_g g (seed 002 (e))",
                       ("irb1600",),
                       (Param("gravity_scale", "", 0.95, "s_g: ĝ = s_g g"),
                        Param("wn", "rad/s", 10 * math.pi, "outer loop Kp = ωn², Kd = 2 ωn", positive=True)),
                       _jsid_build, _jsid_theory, notes="seed 002's quintic in 1 s, horizon 3 s",
                       loop=lambda robot: _jsid_loop(robot, {}))

HW9_SWEEP = loop_sweep("hw9", "Operational-space PD with and without g (seed 000 §9)", ("rrr", "rpr", "irb1600"),
                       task_loops, {"pd_g": "pd_g", "pd_no_g": "pd_no_g"},
                       (Param("kp_scale", "", 1.0, "factor on the scenario's K_P", positive=True),
                        Param("kd_scale", "", 1.0, "factor on the scenario's K_D")),
                       notes="from q0 to the task target x_d held; no batched twin: one rollout at a time")
HW10_SWEEP = loop_sweep("hw10", "Operational-space inverse dynamics (seed 000 §10)", ("rrr", "rpr", "irb1600"),
                        task_loops, {"setpoint": "setpoint", "line": "line"},
                        (Param("wn", "rad/s", 10.0, "K_P = ωn², K_D = 2 ζ ωn", positive=True),
                         Param("zeta", "", 1.0, "damping ratio ζ")),
                        notes="set point x(q0) + x̃(0), or the straight line to x_d; no batched twin: one rollout "
                              "at a time")
SEED001_JOINT_SWEEP = loop_sweep(
    "seed001_joint", "RPR joint-space PD + g, g′, g(q_d) and inverse dynamics (seed 001 §4.1–4.2)", ("rpr",),
    seed001_joint_loops, {k: k for k in SEED001_LAWS},
    (Param("wn", "rad/s", 10.0, "PD: Kp = ωn² B_ii(q_d), Kd = 2 ωn B_ii(q_d); inverse dynamics: Kp = ωn², Kd = 2 ωn",
           positive=True),),
    notes="the law names its model (pd_gravity_wrong: masses × 0.8, inverse_dynamics_off: × 1.5); the step at 0.5 s "
          "or the sinusoid; no batched twin: one rollout at a time", q_arg="q_d")
