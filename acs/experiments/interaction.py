"""Interaction control with a planar elastic surface: homeworks 11–14 (seed 000).

* ``hw11`` — compliance control, k_e ≫ k_p and k_e ≪ k_p; the rest position against
  ``x = (K_P + K_e)⁻¹ (K_P x_d + K_e x_r)`` along the constrained direction. On the RRR arm the
  report's scenario: the desired position beyond the surface, reached by moving joint 3 only.
* ``hw12`` — impedance control (M_d, K_D, K_P, measured wrench), both extremes, two contacts
  with different targets; a free-space step against the chosen impedance's response; the wrench
  in Cartesian and joint space (τ_ext = Jᵀ h).
* ``hw13`` — force control with inner position loop from q₀ = (0, π/2, −π/2).
* ``hw14`` — parallel force/position control: force along the normal, motion along the surface.

Every run sizes its integration step from k_e and the arm's effective mass along the normal
(:func:`acs.environment.plan_contact_steps`) and prints the choice.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import environment as env
from ..control import interaction as ic
from ..control import task as tc
from ..control.base import PoseReference, Reference
from ..errors import InputValueError, SimulationError, UnreachableError
from ..ik import task_ik
from ..robot import Robot
from . import Arg, Comparison, Options, Output, register
from .task_control import (apparent_inertia, collect_warnings, irb_seed_start, pose_of, robot_of, second_order_response, settling_text, settling_time,
                           status_of, table, vec, write_plots)

GROUP = "interaction"


# ------------------------------------------------------------------------------ references


class PiecewiseJointPath:
    """Joint reference through ``waypoints`` at ``times`` with quintic blends (rest at each waypoint)."""

    def __init__(self, waypoints: Sequence[NDArray], times: Sequence[tuple[float, float]]) -> None:
        from ..trajectory import quintic

        self.waypoints = [np.asarray(w, dtype=float) for w in waypoints]
        self.segments = [(t0, t1, quintic(a, b, t1 - t0, t0=t0))
                         for (t0, t1), a, b in zip(times, self.waypoints[:-1], self.waypoints[1:])]

    def __call__(self, t: float) -> Reference:
        z = np.zeros_like(self.waypoints[0])
        q = self.waypoints[0]
        for i, (t0, t1, seg) in enumerate(self.segments):
            if t < t0:
                break
            if t <= t1:
                return seg(t)
            q = self.waypoints[i + 1]
        return Reference(q.copy(), z, z.copy())


class PiecewiseTaskPath:
    """Task reference through ``points`` (each of the task's size) at ``times``, straight quintic lines."""

    def __init__(self, points: Sequence[NDArray], times: Sequence[tuple[float, float]], force: NDArray | None = None) -> None:
        from ..trajectory import line

        self.points = [np.asarray(p, dtype=float) for p in points]
        self.segments = [(t0, t1, line(a, b, t1 - t0, t0=t0)) for (t0, t1), a, b in zip(times, self.points[:-1], self.points[1:])]
        self.force = None if force is None else np.asarray(force, dtype=float)

    def __call__(self, t: float) -> PoseReference:
        x = self.points[0]
        z = np.zeros_like(x)
        out = PoseReference(x.copy(), z, z.copy(), self.force)
        for t0, t1, seg in self.segments:
            if t >= t0:
                r = seg(t)
                out = PoseReference(r.x, r.xd, r.xdd, self.force)
        return out


class WithForce:
    """Adds a desired wrench ``h_d`` (environment on the ee, world axes) to a pose reference."""

    def __init__(self, reference: Callable[[float], PoseReference], force: NDArray) -> None:
        self.reference = reference
        self.force = np.asarray(force, dtype=float)

    def __call__(self, t: float) -> PoseReference:
        r = self.reference(t)
        return PoseReference(r.x, r.xd, r.xdd, self.force)


# ------------------------------------------------------------------------------ scenarios


@dataclass
class ContactScenario:
    """A contact set-up on one arm: start, surface, references and gains per case."""

    robot: Robot
    q0: NDArray[np.float64]
    task: str
    rest: float                         # z_r of the surface [m]
    note: str
    lin: dict[str, float]               # linear gains per case name
    rot: dict[str, float]               # rotational gains (pose tasks)
    motors: bool = False
    single: Callable[[float], Any] | None = None  # hw11 reference, times scaled by the argument
    double: Callable[[float], Any] | None = None  # hw12 reference, times scaled by the argument
    t_single: float = 5.0
    t_double: float = 9.0
    q_contact: NDArray[np.float64] | None = None
    ke_hi: float = 1e5
    ke_lo: float = 1e2
    kp_hi: float = 1e3                  # k_p of the k_e ≫ k_p case
    kp_lo: float = 1e4                  # k_p of the k_e ≪ k_p case
    md: float = 10.0                    # impedance mass [kg]
    md_rot: float = 1.0                 # impedance inertia [kg m²] (pose tasks)
    kp_rot: float = 300.0
    kd_rot: float = 60.0
    h_d: float = 100.0                  # desired normal force [N]
    gap: float = 0.05                   # hw13: surface below the start [m]
    slide: NDArray[np.float64] | None = None   # hw14: displacement along the surface [m]
    ke_force: float = 1e4
    m_ref: float = 20.0                 # typical apparent mass for the compliance damping [kg]

    @property
    def rows(self) -> tuple[int, ...]:
        return tc.task_rows(self.robot, self.task)

    def gains(self, lin: float, rot: float) -> NDArray[np.float64]:
        m = len(self.rows)
        return np.array([lin] * 3 + [rot] * 3)[:m] if m in (3, 6) else np.full(m, lin)

    def plant(self, surface):
        from ..sim import MotorModel, Plant

        motors = MotorModel.from_robot(self.robot, alpha=0.0) if self.motors else None
        return Plant(self.robot, motors=motors, joint_friction=False, environment=surface)

    def armature(self):
        from ..sim import MotorModel

        return MotorModel.from_robot(self.robot, alpha=0.0).reflected_inertia if self.motors else None


def contact_scenario(robot: Robot, opts: Options) -> ContactScenario:
    """The report's RRR scenario, or a straight descent onto a floor for any other arm."""
    if robot.name == "rrr":
        q0 = np.array([0.0, math.pi / 2, -math.pi / 2])
        qA = q0 + np.array([0.0, 0.0, -0.2])
        qB = q0 + np.array([0.0, -0.15, 0.0])
        sc = ContactScenario(robot, q0, "position", 2.6,
                             "RRR from q0 = (0, π/2, −π/2) (ee at z = 3 m) onto a floor at z_r = 2.6 m; hw11: joint 3 alone "
                             "moves by −0.2 rad (desired z = 2.265 m, beyond the surface); hw12: contact 1 by joint 3 "
                             "(−0.2 rad), back up, contact 2 by joint 2 (−0.15 rad, desired z = 2.424 m)",
                             {}, {}, q_contact=qA)
        sc.single = lambda k=1.0: tc.JointPathPoseReference(robot, PiecewiseJointPath([q0, qA], [(0.0, 2.0 * k)]))
        sc.double = lambda k=1.0: tc.JointPathPoseReference(robot, PiecewiseJointPath(
            [q0, qA, q0, qB], [(0.0, 1.5 * k), (3.0 * k, 4.0 * k), (4.5 * k, 6.0 * k)]))
        sc.slide = np.array([0.3, -0.4, 0.0])
        return _override(sc, opts)
    if robot.name == "irb1600":
        q0 = irb_seed_start(robot)
        task, motors = "pose", True
        depth, below = 0.1, 0.1
        kp_hi, kp_lo, md = 2e3, 2e4, 20.0
        ke_hi, ke_lo = 2e5, 2e2
    elif robot.name == "rpr":
        q0 = np.array([0.3, 0.0, 0.8])
        task, motors = "position", False
        depth, below = 0.03, 0.03
        kp_hi, kp_lo, md = 500.0, 5e3, 2.0
        ke_hi, ke_lo = 5e4, 50.0
    else:
        q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
        q0 = np.clip(q0 + 0.3, robot.lower, robot.upper)
        task = "pose" if robot.nv >= 6 else "position"
        motors = False
        depth, below = 0.05, 0.05
        kp_hi, kp_lo, md = 1e3, 1e4, 5.0
        ke_hi, ke_lo = 1e5, 1e2
    x0 = pose_of(robot, q0)
    rows = tc.task_rows(robot, task)
    rot = {}
    if robot.name not in ("irb1600", "rpr") and len(rows) > 3:  # light wrists: rotational gains from Λ
        lam_rot = float(np.mean(apparent_inertia(robot, q0, rows)[3:]))
        rot = dict(md_rot=lam_rot, kp_rot=lam_rot * 100.0, kd_rot=2 * lam_rot * 10.0)
    xs = x0[list(rows)]
    down = np.zeros(len(rows))
    down[2] = -1.0
    xA = xs + (depth + below) * down
    xB = xs + (0.5 * depth + below) * down
    if len(rows) >= 2:
        xB[1] += 0.5 * below
    rest = float(x0[2] - below)
    sc = ContactScenario(robot, q0, task, rest,
                         f"{robot.name} from q0 = {vec(q0, 4)} (ee z = {x0[2]:.4f} m) down onto a floor at z_r = {rest:.4f} m: "
                         f"hw11 target {depth:g} m beyond the surface; hw12 a second contact {0.5 * depth:g} m deep, "
                         f"{0.5 * below:g} m aside" + ("; orientation held (pose task)" if task == "pose" else ""),
                         {}, {}, motors=motors, ke_hi=ke_hi, ke_lo=ke_lo, kp_hi=kp_hi, kp_lo=kp_lo, md=md,
                         m_ref={"rpr": 2.0, "irb1600": 40.0}.get(robot.name, 10.0), **rot)
    sc.single = lambda k=1.0: PiecewiseTaskPath([xs, xA], [(0.0, 2.0 * k)])
    sc.double = lambda k=1.0: PiecewiseTaskPath([xs, xA, xs, xB], [(0.0, 1.5 * k), (3.0 * k, 4.0 * k), (4.5 * k, 6.0 * k)])
    sc.gap = {"rpr": 0.01}.get(robot.name, min(0.05, below))
    sc.slide = np.array([0.5, -0.5, 0.0]) * below
    sc.ke_force = 1e4
    sc.h_d = {"rpr": 50.0}.get(robot.name, 100.0)
    sc.q_contact = task_ik(robot, xA, q0, task=rows)
    return _override(sc, opts)


def _override(sc: ContactScenario, opts: Options) -> ContactScenario:
    if opts.q is not None:
        sc.q0 = sc.robot.check_q(opts.q, "--q")
    rest = opts.extra.get("rest")
    if rest is not None:
        sc.rest = float(rest)
    return sc


ARGS = (
    Arg(("--ke",), dict(type=float, nargs="+", default=None, metavar="KE",
                        help="environment stiffness(es) k_e [N/m] (default: one ≫ k_p and one ≪ k_p)")),
    Arg(("--rest",), dict(type=float, default=None, help="surface rest height z_r [m]")),
    Arg(("--damping",), dict(type=float, default=0.0, help="environment damping d_e [N s/m]")),
    Arg(("--substeps",), dict(type=int, default=None, help="integration substeps per control period (default: from k_e)")),
)


def _cases(sc: ContactScenario, opts: Options, *, kind: str) -> list[tuple[str, float, float]]:
    """(label, k_e, k_p) per case: the two extremes, or the user's k_e values with the first k_p."""
    user = opts.extra.get("ke")
    if user:
        for k in user:
            if not (math.isfinite(k) and k >= 0):
                raise InputValueError(f"--ke: the environment stiffness must be ≥ 0 N/m, got {k:g}")
        return [(f"ke={k:g}", float(k), sc.kp_hi) for k in user]
    return [("ke>>kp", sc.ke_hi, sc.kp_hi), ("ke<<kp", sc.ke_lo, sc.kp_lo)]


def _steps(sc: ContactScenario, surface: env.PlanarSurface, dt: float, opts: Options, out: Output) -> env.StepChoice:
    q_c = sc.q_contact if sc.q_contact is not None else sc.q0
    choice = env.plan_contact_steps(sc.robot, q_c, surface, dt)
    user = opts.extra.get("substeps")
    if user is not None:
        if user < 1:
            raise InputValueError(f"--substeps: must be ≥ 1, got {user}")
        if user > env.MAX_SUBSTEPS:
            raise InputValueError(f"--substeps: must be ≤ {env.MAX_SUBSTEPS}, got {user}")
        env.check_step(dt / user, surface, choice.mass)
        choice = env.StepChoice(dt, int(user), dt / user, choice.h_safe, choice.mass, choice.omega, choice.stiffness)
    return choice


def _dt(opts: Options) -> float:
    return 2e-3 if opts.quick else 1e-3


def _sim(sc: ContactScenario, controller, surface, reference, t_final: float, choice: env.StepChoice, name: str):
    from ..sim import simulate

    return simulate(sc.plant(surface), controller, q0=sc.q0, reference=reference, t_final=t_final, dt=choice.dt,
                    substeps=choice.substeps, name=name)


def _contact_check(res, surface: env.PlanarSurface, out: Output, label: str) -> bool:
    pen = np.array([surface.penetration(p) for p in res.x[:, :3]])
    if np.max(pen) <= 0:
        msg = (f"{label}: the end effector never reached the surface at z_r = {surface.rest:g} m (closest gap "
               f"{-np.max(pen):.4g} m); the run is free motion and the contact prediction is x = x_d")
        warnings.warn(msg, UserWarning, stacklevel=2)
        out.warnings.append(msg)
        return False
    return True


def _predicted_rest(sc: ContactScenario, surface: env.PlanarSurface, kp: NDArray, x_d: NDArray) -> NDArray:
    """Equilibrium of the task rows: ``(K_P + K_e)⁻¹(K_P x_d + K_e x_r)`` on the position, x_d elsewhere."""
    pred = np.array(x_d, dtype=float)
    if surface.penetration(x_d[:3]) > 0:
        n = surface.normal
        Ke = surface.stiffness * np.outer(n, n)
        x_r = np.array([x_d[0], x_d[1], surface.rest])
        pred[:3] = ic.compliance_equilibrium(np.diag(kp[:3]), Ke, x_d[:3], x_r)
    return pred


def _setup_text(sc: ContactScenario, choice: env.StepChoice, label: str) -> str:
    return f"[{label}] {choice.describe()}"


def _pretty(label: str) -> str:
    """A case label for a figure title: ``ke>>kp`` → ``k_e ≫ k_p``."""
    return label.replace("ke", "k_e").replace("kp", "k_p").replace(">>", " ≫ ").replace("<<", " ≪ ")


# ------------------------------------------------------------------------------ hw11


@register("hw11", "Compliance control against an elastic surface (k_e ≫ k_p and k_e ≪ k_p)",
          robots=("rrr", "rpr", "irb1600"), group=GROUP, arguments=ARGS, default_robot="rrr")
def hw11(robot_name: str, opts: Options) -> Output:
    """Seed 000 §11: τ = g + J_Aᵀ(K_P x̃ − K_D J_A q̇) pushing into the surface."""
    robot = robot_of(robot_name)
    sc = contact_scenario(robot, opts)
    rows = sc.rows
    out = Output("hw11", robot.name, "Compliance control")
    k_time = 0.5 if opts.quick else 1.0   # quick: the same path, faster
    t_final = round(sc.t_single * k_time, 6)
    dt = _dt(opts)
    lines, metrics, text = [], {"task": sc.task, "rest": sc.rest, "t_final": t_final, "cases": {}}, [sc.note]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        for label, ke, kp in _cases(sc, opts, kind="compliance"):
            surface = env.PlanarSurface(ke, sc.rest, damping=float(opts.extra.get("damping") or 0.0))
            choice = _steps(sc, surface, dt, opts, out)
            text.append(_setup_text(sc, choice, label))
            Kp = sc.gains(kp, sc.kp_rot)
            Kd = sc.gains(2.0 * math.sqrt(kp * sc.m_ref), sc.kd_rot)  # ≈ critically damped for a mass m_ref
            ctl = ic.ComplianceControl(robot, Kp, Kd, task=rows)
            res = _sim(sc, ctl, surface, sc.single(k_time), t_final, choice, label)
            out.results[label] = res
            touched = _contact_check(res, surface, out, label)
            x_d = res.x_ref[-1, list(rows)]
            pred = _predicted_rest(sc, surface, Kp, x_d)
            x_end = res.x[-1, list(rows)]
            dev = float(np.max(np.abs(x_end - pred)))
            dz = float(abs(x_end[2] - pred[2]))
            f_end = float(res.wrench[-1, 2])
            f_pred = float(surface.force(pred[:3])[2])
            lines.append((label, ke, kp, x_d[2], pred[2], x_end[2], dz, f_pred, f_end))
            metrics["cases"][label] = {"ke": ke, "kp": kp, "x_d": vec(x_d, 6), "predicted": vec(pred, 8),
                                       "x_final": vec(x_end, 8), "max_deviation": dev, "z_deviation": dz,
                                       "force_z_final": f_end, "force_z_predicted": f_pred, "contact": touched,
                                       "substeps": choice.substeps, "h": choice.h, "h_safe": choice.h_safe,
                                       "effective_mass": choice.mass, "status": res.status}
            out.comparisons.append(Comparison(f"{label}: z(t_f) − z_eq [m]", dz, 0.0,
                                              "x = (K_P + K_e)⁻¹(K_P x_d + K_e x_r)", 1e-4))
            write_plots(out, opts, res, robot, f"compliance_{label.replace('>>', '_gg_').replace('<<', '_ll_')}",
                        f"Compliance control, {_pretty(label)}", rows, wrench=True)
    collect_warnings(out, caught)
    metrics["status"] = status_of(out.results)
    out.metrics = metrics
    text += ["", table(["case", "k_e [N/m]", "k_p [N/m]", "z_d", "z_eq predicted", "z(t_f)", "|z − z_eq|",
                        "f_z pred [N]", "f_z(t_f) [N]"], lines, fmt="{:.6g}"),
             "", "Along the free directions (x, y) the frictionless surface exerts no force and x → x_d. Along z the task "
             "spring k_p (pulling to z_d) and the surface k_e (pushing to z_r) balance: with k_e ≫ k_p the end effector "
             "stops near the surface, far from z_d, with a force ≈ k_p (z_r − z_d); with k_e ≪ k_p it sinks almost to "
             "z_d with a force ≈ k_e (z_r − z_d)."]
    out.text = "\n".join(text)
    return out


# ------------------------------------------------------------------------------ hw12


@register("hw12", "Impedance control: both extremes, two contacts, wrench in Cartesian and joint space",
          robots=("rrr", "rpr", "irb1600"), group=GROUP, arguments=ARGS, default_robot="rrr")
def hw12(robot_name: str, opts: Options) -> Output:
    """Seed 000 §12: M_d x̃̈ + K_D x̃̇ + K_P x̃ = −h_A, with the measured wrench."""
    robot = robot_of(robot_name)
    sc = contact_scenario(robot, opts)
    rows = sc.rows
    m = len(rows)
    out = Output("hw12", robot.name, "Impedance control")
    dt = _dt(opts)
    k_time = 0.5 if opts.quick else 1.0   # quick: the same schedule, faster
    t_final = round(sc.t_double * k_time, 6)
    metrics: dict[str, Any] = {"task": sc.task, "rest": sc.rest, "md": sc.md, "cases": {}}
    text = [sc.note]
    lines = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        # (0) free-space step: the closed loop is the chosen impedance
        kp0 = sc.kp_hi
        zeta0 = 0.7
        kd0 = 2 * zeta0 * math.sqrt(kp0 * sc.md)
        Md = sc.gains(sc.md, sc.md_rot)
        Kp0 = sc.gains(kp0, sc.kp_rot)
        Kd0 = 2 * zeta0 * np.sqrt(Kp0 * Md)
        x0 = pose_of(robot, sc.q0)[list(rows)]
        step = np.zeros(m)
        step[:3] = [0.01, -0.01, 0.01]
        free = env.PlanarSurface(0.0, sc.rest)
        ref = PoseReference(x0 + step, np.zeros(m), np.zeros(m))
        errs = []
        t_step = 0.6 if opts.quick else 1.0
        for ddt in (dt, dt / 2):
            ctl = ic.ImpedanceControl(robot, Md, Kd0, Kp0, task=rows, armature=sc.armature())
            r = _sim(sc, ctl, None, ref, t_step, env.StepChoice(ddt, 1, ddt, math.inf, 0.0, 0.0, 0.0), "free step")
            if r.status != "ok":  # e.g. --q at a singular configuration: the two runs end at different times
                raise SimulationError(f"hw12: the free-space step from q0 = {np.round(sc.q0, 4).tolist()} failed "
                                      f"({r.message or r.status}); start away from singular configurations and "
                                      "joint limits (--q)")
            errs.append(tc.pose_error(ref.x, r.x[:, list(rows)], rows))
        e_dt, e_dt2 = errs[0], errs[1][::2]
        wn0 = math.sqrt(kp0 / sc.md)
        ana = second_order_response(step, np.zeros(m), wn0, zeta0, np.arange(e_dt.shape[0]) * dt)
        ana[:, 3:] = second_order_response(step[3:], np.zeros(m - 3), math.sqrt(sc.kp_rot / sc.md_rot), zeta0,
                                           np.arange(e_dt.shape[0]) * dt) if m > 3 else ana[:, 3:]
        dev_rich = float(np.max(np.abs(2 * e_dt2 - e_dt - ana)))
        dev_raw = float(np.max(np.abs(e_dt - ana)))
        metrics["free_step"] = {"kp": kp0, "kd": kd0, "md": sc.md, "wn": wn0, "zeta": zeta0,
                                "max_dev_dt": dev_raw, "max_dev_richardson": dev_rich}
        out.comparisons.append(Comparison("free-space step: max |x̃ − x̃_impedance| (Richardson)", dev_rich, 0.0,
                                          "M_d x̃̈ + K_D x̃̇ + K_P x̃ = 0", 1e-6))
        text.append(f"(0) free-space step of {vec(step[:3])} m: M_d = {sc.md:g} kg, K_P = {kp0:g} N/m, K_D = {kd0:.4g} N s/m "
                    f"(ω_n = {wn0:.4g} rad/s, ζ = {zeta0:g}): max |x̃ − analytic| = {dev_raw:.3g} at dt = {dt:g} s, "
                    f"{dev_rich:.3g} after Richardson extrapolation (dt, dt/2)")
        # (1) two contacts, both extremes
        for label, ke, kp in _cases(sc, opts, kind="impedance"):
            surface = env.PlanarSurface(ke, sc.rest, damping=float(opts.extra.get("damping") or 0.0))
            choice = _steps(sc, surface, dt, opts, out)
            text.append(_setup_text(sc, choice, label))
            Kp = sc.gains(kp, sc.kp_rot)
            Kd = 2 * np.sqrt(Kp * Md)  # critically damped in free space
            ctl = ic.ImpedanceControl(robot, Md, Kd, Kp, task=rows, armature=sc.armature())
            ref = sc.double(k_time)
            res = _sim(sc, ctl, surface, ref, t_final, choice, label)
            out.results[label] = res
            _contact_check(res, surface, out, label)
            case = {"ke": ke, "kp": kp, "substeps": choice.substeps, "h_safe": choice.h_safe, "status": res.status,
                    "contacts": []}
            for i, t_hold in enumerate((3.0 * k_time, t_final)):
                k = int(round(t_hold / dt))
                k = min(k, res.t.size - 1)
                x_d = res.x_ref[k, list(rows)]
                pred = _predicted_rest(sc, surface, Kp, x_d)
                x_k = res.x[k, list(rows)]
                dz = float(abs(x_k[2] - pred[2]))
                case["contacts"].append({"t": float(res.t[k]), "x_d": vec(x_d, 6), "predicted": vec(pred, 8),
                                         "x": vec(x_k, 8), "z_deviation": dz, "force_z": float(res.wrench[k, 2]),
                                         "force_z_predicted": float(surface.force(pred[:3])[2])})
                lines.append((label, i + 1, ke, kp, x_d[2], pred[2], x_k[2], dz, float(surface.force(pred[:3])[2]),
                              float(res.wrench[k, 2])))
                out.comparisons.append(Comparison(f"{label}, contact {i + 1}: |z − z_eq| [m]", dz, 0.0,
                                                  "K_P x̃ = −h at rest", 1e-4))
            metrics["cases"][label] = case
            write_plots(out, opts, res, robot, f"impedance_{label.replace('>>', '_gg_').replace('<<', '_ll_')}",
                        f"Impedance control, {_pretty(label)}", rows, wrench=True)
    collect_warnings(out, caught)
    metrics["status"] = status_of(out.results)
    out.metrics = metrics
    text += ["", table(["case", "contact", "k_e", "k_p", "z_d", "z_eq predicted", "z", "|z − z_eq|", "f_z pred [N]", "f_z [N]"],
                       lines, fmt="{:.6g}"),
             "", "The wrench plots show h (Cartesian, on the end effector) and τ_ext = Jᵀ h (joint space)."]
    out.text = "\n".join(text)
    return out


# ------------------------------------------------------------------------------ hw13, hw14


def _force_gains(sc: ContactScenario, ke: float) -> tuple[float, float]:
    """K_F, K_I of the force PI for stiffness k_e: k_e K_F = 0.2, k_e K_I = 4 /s (well below the inner loop's ω_n)."""
    return 0.2 / ke, 4.0 / ke


def _band_text(f_min: float | None, h_d: float) -> str:
    if f_min is None:
        return "—"
    lo = 0.99 * h_d
    return f"{f_min:.3f} N ({'inside' if f_min >= lo else 'outside'} the 1 % band, ≥ {lo:g} N)"


def continuous_force_loop(*, md: float, kp: float, kd: float, ke: float, de: float, rest: float, z0: float,
                          h_d: float, kf: float, ki: float, t: NDArray) -> tuple[NDArray, NDArray]:
    """hw13's closed loop along the surface normal in *continuous time* (no zero-order hold): (z, f_z) at ``t``.

    With the inner inverse-dynamics loop cancelling B, n and the measured wrench, the z row obeys
    ``M_d z̈ + K_D ż + K_P (z − z_ref) = 0`` whatever the arm, ``z_ref = z₀ − (K_F e + K_I ∫e)``,
    ``e = f_d − f``, ``f = max(0, k_e δ + d_e δ̇)`` with the penetration ``δ = z_r − z``; solved with
    ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-10). The simulator instead holds the torque over each
    control period, so its force history differs by O(dt).
    """
    from scipy.integrate import solve_ivp

    def force(z: float, zd: float) -> float:
        d = rest - z
        return max(0.0, ke * d - de * zd) if d > 0 else 0.0

    def rhs(_t: float, s: NDArray) -> list[float]:
        z, zd, integ = s
        e = h_d - force(z, zd)
        z_ref = z0 - (kf * e + ki * integ)
        return [zd, (-kd * zd + kp * (z_ref - z)) / md, e]

    t = np.asarray(t, dtype=float)
    sol = solve_ivp(rhs, (float(t[0]), float(t[-1])), [z0, 0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12,
                    max_step=1e-3)
    if not sol.success:
        raise SimulationError(f"continuous-time force loop: {sol.message}")
    z = sol.y[0]
    f = np.array([force(a, b) for a, b in zip(sol.y[0], sol.y[1])])
    return z, f


def _force_run(robot_name: str, opts: Options, *, parallel: bool) -> Output:
    robot = robot_of(robot_name)
    sc = contact_scenario(robot, opts)
    if robot.name == "rrr" and opts.q is None:
        sc.q0 = np.array([0.0, math.pi / 2, -math.pi / 2])  # seed 000 §13
    rows = sc.rows
    m = len(rows)
    name = "hw14" if parallel else "hw13"
    out = Output(name, robot.name, "Parallel force/position control" if parallel else "Force control with inner position loop")
    dt = _dt(opts)
    t_final = 4.0 if opts.quick else 6.0
    x0 = pose_of(robot, sc.q0)[list(rows)]
    rest = float(opts.extra.get("rest") if opts.extra.get("rest") is not None else x0[2] - sc.gap)
    kes = opts.extra.get("ke") or [sc.ke_force]
    ke = float(kes[0])
    surface = env.PlanarSurface(ke, rest, damping=float(opts.extra.get("damping") or 0.0))
    h_d = np.zeros(6)
    h_d[2] = sc.h_d
    z_eq = rest - sc.h_d / ke if ke > 0 else -math.inf
    x_c = x0.copy()
    x_c[2] = rest
    q_c = task_ik(robot, x_c, sc.q0, task=rows)
    sc.q_contact = q_c
    if ke > 0:  # the force equilibrium z_r − f_d/k_e must be reachable, or the force loop winds up without end
        x_eq = x_c.copy()
        x_eq[2] = z_eq
        try:
            task_ik(robot, x_eq, q_c, task=rows)
        except UnreachableError as exc:
            raise UnreachableError(f"f_d = {sc.h_d:g} N against k_e = {ke:g} N/m needs a penetration f_d/k_e = "
                                   f"{sc.h_d / ke:.3g} m: {exc}; use a stiffer surface (--ke)") from None
    choice = _steps(sc, surface, dt, opts, out)
    Md = sc.gains(sc.md, sc.md_rot)
    wn = 10.0
    Kp = Md * wn**2
    Kd = 2 * Md * wn
    kf, ki = _force_gains(sc, ke) if ke > 0 else (0.0, 0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        if parallel:
            slide = np.zeros(m)
            slide[:3] = sc.slide if sc.slide is not None else 0.0
            x_end = x_c + slide
            ref = PiecewiseTaskPath([x0, x_c, x_end], [(0.0, 1.0), (1.5, 3.5)], force=h_d)
            ctl = ic.ParallelForcePosition(robot, Md, Kd, Kp, kf, ki, force_rows=(2,), task=rows, armature=sc.armature())
        else:
            ref = PoseReference(x0, np.zeros(m), np.zeros(m), h_d)
            ctl = ic.ForceControlInnerPosition(robot, Md, Kd, Kp, kf, ki, force_rows=(2,), task=rows, armature=sc.armature())
        res = _sim(sc, ctl, surface, ref, t_final, choice, name)
        touched = _contact_check(res, surface, out, name)
    collect_warnings(out, caught)
    out.results[name] = res
    f_end = float(res.wrench[-1, 2])
    f_err = abs(f_end - sc.h_d) / sc.h_d
    free = [i for i in range(m) if rows[i] != 2]
    x_ref_end = res.x_ref[-1, list(rows)] if parallel else x0
    pos_err = tc.pose_error(x_ref_end, res.x[-1, list(rows)], rows)
    free_err = float(np.max(np.abs(pos_err[free])))
    t_f = settling_time(res.t, np.abs(res.wrench[:, 2] - sc.h_d) / sc.h_d, 0.01)
    track = None
    if parallel:
        e_all = tc.pose_error(res.x_ref[:, list(rows)], res.x[:, list(rows)], rows)
        track = float(np.max(np.abs(e_all[:, free])))
    cont: dict[str, Any] = {}
    if not parallel and ke > 0 and res.status == "ok":
        # the same law in continuous time (no hold): the 1 % settling time depends on the hold
        z_c, f_c = continuous_force_loop(md=float(Md[2]), kp=float(Kp[2]), kd=float(Kd[2]), ke=ke,
                                         de=surface.damping, rest=rest, z0=float(x0[2]), h_d=sc.h_d, kf=kf, ki=ki,
                                         t=res.t)
        cont = {"force_settling_1pct_continuous": settling_time(res.t, np.abs(f_c - sc.h_d) / sc.h_d, 0.01),
                "max_force_difference_zoh_vs_continuous": float(np.max(np.abs(res.wrench[:, 2] - f_c))),
                "dt": dt}
        touch = np.flatnonzero(f_c > 0)
        if touch.size:  # the undershoot after the force overshoot, which decides the 1 % settling time
            k_peak = touch[0] + int(np.argmax(f_c[touch[0]:]))
            k_peak_s = touch[0] + int(np.argmax(res.wrench[touch[0]:, 2]))
            cont["undershoot_min_force_zoh"] = float(np.min(res.wrench[k_peak_s:, 2]))
            cont["undershoot_min_force_continuous"] = float(np.min(f_c[k_peak:]))
    out.metrics = {"ke": ke, "rest": rest, "h_d": sc.h_d, "force_final": f_end, "force_relative_error": f_err,
                   "force_settling_1pct": t_f, **cont, "z_final": float(res.x[-1, 2]), "z_predicted": z_eq,
                   "free_direction_error_final": free_err, "free_direction_max_tracking_error": track,
                   "kf": kf, "ki": ki, "md": sc.md, "wn_inner": wn, "substeps": choice.substeps, "h_safe": choice.h_safe,
                   "contact": touched, "status": "ok" if res.status == "ok" else res.status}
    if res.status != "ok" and res.message:
        out.metrics["message"] = res.message
    out.comparisons.append(Comparison("steady-state force error |f_z − f_d|/f_d", f_err, 0.0, "PI force loop", 0.01))
    out.comparisons.append(Comparison("z(t_f) − (z_r − f_d/k_e) [m]", float(res.x[-1, 2]) - z_eq, 0.0, "f = k_e δ", None))
    write_plots(out, opts, res, robot, name, out.title, rows, wrench=True)
    lines = [("f_z [N]", sc.h_d, f_end, f_err), ("z [m]", z_eq, float(res.x[-1, 2]), abs(float(res.x[-1, 2]) - z_eq))]
    for i in free:
        lines.append((f"{tc.ROW_NAMES[rows[i]]}", x_ref_end[i], float(res.x[-1, rows[i]]), abs(pos_err[i])))
    law = ("x_ref = x_d + x_F: x_d along the surface (approach to the contact point, then a slide of "
           f"{vec(sc.slide if sc.slide is not None else [0, 0, 0])} m), x_F = −(K_F e + K_I ∫e) along z"
           if parallel else "x_ref = x₀ + x_F (the outer PI force controller makes the whole position reference)")
    out.text = "\n".join([
        sc.note if robot.name != "rrr" else "RRR from q0 = (0, π/2, −π/2) (seed 000 §13)",
        f"surface z_r = {rest:g} m ({x0[2] - rest:.3g} m below the start), k_e = {ke:g} N/m; desired contact force "
        f"f_d = {sc.h_d:g} N (the surface pushing the end effector up)",
        f"inner loop: M_d = {sc.md:g} kg, ω_n = {wn:g} rad/s (K_P = {Kp[0]:g}, K_D = {Kd[0]:g}); force PI K_F = {kf:.3g} m/N, "
        f"K_I = {ki:.3g} m/(N s) (k_e K_F = 0.2, k_e K_I = 4 /s)", law, choice.describe(), "",
        table(["quantity", "desired / predicted", "t_f", "error"], lines, fmt="{:.6g}"), "",
        (f"force within 1 % of f_d from t = {t_f:.3g} s" if math.isfinite(t_f)
         else f"force not within 1 % of f_d by t_f = {t_final:g} s")
        + (f" (with the torque held over each control period, dt = {dt:g} s)" if cont else "")
        + (f"; max tracking error along the surface {track:.3g} m" if track is not None else ""),
    ] + ([
        f"the same law in continuous time (no hold; M_d z̈ + K_D ż + K_P (z − z_ref) = 0 with the PI force loop, "
        f"solve_ivp): within 1 % from t = {settling_text(cont['force_settling_1pct_continuous'], t_final)} s; "
        f"max |f_z(ZOH) − f_z(continuous)| = {cont['max_force_difference_zoh_vs_continuous']:.3g} N.",
        "The 1 % settling time is the figure here that depends on the hold (and is ill-conditioned): after its "
        f"overshoot the force dips to {_band_text(cont.get('undershoot_min_force_zoh'), sc.h_d)} with the hold and to "
        f"{_band_text(cont.get('undershoot_min_force_continuous'), sc.h_d)} without; a dip just below the band "
        "postpones the settling time to the next crossing.",
    ] if cont else []))
    return out


@register("hw13", "Force control with inner position loop", robots=("rrr", "rpr", "irb1600"), group=GROUP,
          arguments=ARGS, default_robot="rrr")
def hw13(robot_name: str, opts: Options) -> Output:
    """Seed 000 §13: the outer PI force loop makes the inner position loop's reference."""
    return _force_run(robot_name, opts, parallel=False)


@register("hw14", "Parallel force/position control", robots=("rrr", "rpr", "irb1600"), group=GROUP,
          arguments=ARGS, default_robot="rrr")
def hw14(robot_name: str, opts: Options) -> Output:
    """Seed 000 §14: x_ref = x_d + C_F(f_d − f); force along the normal, position along the surface."""
    return _force_run(robot_name, opts, parallel=True)
