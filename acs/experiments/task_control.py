"""Operational-space control: homeworks 9–10 (seed 000), seed 001 §4.3, seed 002's task-space study.

* ``hw9`` — operational-space PD with and without gravity compensation; the offset without g
  is checked against the solution of ``J_Aᵀ K_P x̃ = g(q)``.
* ``hw10`` — operational-space inverse dynamics: a set point with an initial error (the error
  against the analytic second-order response) and a straight-line quintic tracking run.
* ``seed001_os_pd`` — the RPR arm's operational-space PD with gravity compensation.
* ``seed002_ts_equivalence`` — (a) task-space inverse dynamics vs nonlinear decoupling torques.
* ``seed002_ts_pd`` — (b) the IRB1600's end effector (position only) moved between the report's
  poses with its gains (ω_n = 4π, ζ = 5: K_p = 16π², K_v = 40π), α = 0.1, under both readings of
  the report's ambiguous text: task-space inverse dynamics (its eq. (1)–(2)) and task-space PD + g
  (its heading of (b)).
* ``seed002_motor_damping`` — (c) motor damping b = α J_m for several α under both readings: error at
  the time t* the inverse-dynamics loop reaches the report's 1.8 mm and at the end, settling times,
  and the verdict which reading prints the report's two identical tables (the inverse dynamics one).

The helpers at the top (scenarios, tables, plots) are shared with
:mod:`acs.experiments.interaction`.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from ..checks import fmt_difference, relative_difference, within
from ..control import task as tc
from ..control.base import PoseReference
from ..errors import InputValueError, SimulationError, SingularityError
from ..ik import task_ik
from ..robot import Robot, load
from . import Arg, Comparison, Options, Output, register

# ------------------------------------------------------------------------------ shared helpers

GROUP = "operational space"


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]], *, fmt: str = "{:.6g}") -> str:
    """A plain-text table (numbers formatted with ``fmt``)."""
    def cell(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            return fmt.format(float(v))
        if isinstance(v, (list, tuple, np.ndarray)):
            return "(" + ", ".join(fmt.format(float(x)) for x in np.asarray(v).reshape(-1)) + ")"
        return str(v)

    body = [[cell(v) for v in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in body)) if body else len(h) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    return "\n".join([line, sep] + ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in body])


def vec(x: Any, digits: int = 5) -> list[float]:
    return [round(float(v), digits) for v in np.asarray(x).reshape(-1)]


def pose_of(robot: Robot, q: Sequence[float]) -> NDArray[np.float64]:
    """``x = (p, ZYZ)`` (6,) of the end effector at q (no warnings)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return kin.pose_vector(robot, q)


def check_target(robot: Robot, x_d: NDArray, rows: Sequence[int], q_guess: NDArray, warn: list[str]) -> NDArray:
    """Reachability (raises UnreachableError) and singularity (warns) of a task target; returns an IK solution."""
    q_t = task_ik(robot, x_d, q_guess, task=list(rows))
    ts = tc.TaskKinematics(robot, rows, owner="target check")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        st = ts(q_t, np.zeros(robot.nv))
    s = np.linalg.svd(st.J_A, compute_uv=False)
    if s[-1] < 1e-3 * s[0] or st.zyz_singular:
        msg = (f"target {vec(x_d, 4)} is at or near a singular configuration (σ_min/σ_max = {s[-1] / s[0]:.1e}"
               + (", ZYZ singular" if st.zyz_singular else "") + "): the controllers use a damped inverse there "
               "and the error may not vanish")
        warnings.warn(msg, UserWarning, stacklevel=2)
        warn.append(msg)
    return q_t


def settling_time(t: NDArray, err: NDArray, band: float) -> float:
    """First time after which ``err`` stays ≤ ``band`` (inf if it never does)."""
    outside = np.flatnonzero(~(err <= band))  # a NaN error is outside the band
    if outside.size == 0:
        return 0.0
    k = outside[-1] + 1
    return float(t[k]) if k < t.size else math.inf


def settling_text(ts: float, t_final: float) -> str:
    """A settling time for a table: ``"> t_final"`` when the run never settled (``ts`` is inf)."""
    return f"> {t_final:g}" if math.isinf(ts) else f"{ts:.4g}"


def second_order_response(e0: NDArray, ed0: NDArray, wn: float, zeta: float, t: NDArray) -> NDArray:
    """Solution of ``ë + 2ζω_n ė + ω_n² e = 0`` from ``(e0, ė0)``, (N, m)."""
    t = np.asarray(t, dtype=float)[:, None]
    e0 = np.asarray(e0, dtype=float)[None, :]
    ed0 = np.asarray(ed0, dtype=float)[None, :]
    if abs(zeta - 1.0) < 1e-12:
        return (e0 + (ed0 + wn * e0) * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * math.sqrt(1 - zeta**2)
        return np.exp(-zeta * wn * t) * (e0 * np.cos(wd * t) + (ed0 + zeta * wn * e0) / wd * np.sin(wd * t))
    s = wn * math.sqrt(zeta**2 - 1)
    r1, r2 = -zeta * wn + s, -zeta * wn - s
    c1 = (ed0 - r2 * e0) / (r1 - r2)
    c2 = e0 - c1
    return c1 * np.exp(r1 * t) + c2 * np.exp(r2 * t)


def _save(fig, path: Path) -> Path:
    from .. import plotting

    return plotting.save(fig, path)


def task_figure(res, title: str, rows: Sequence[int]):
    """End-effector position, orientation (ZYZ), task error and joint torques of a run
    (:func:`acs.plotting.task_tracking` with the controlled ``rows``)."""
    from .. import plotting

    return plotting.task_tracking(res, rows=rows, title=title)


def joint_wrench(robot: Robot, Q: NDArray, W: NDArray) -> NDArray:
    """``τ_ext[k] = J(q_k)ᵀ h_k`` for every sample (the environment's wrench seen at the joints)."""
    return dyn.joint_wrench_torques(robot, Q, W)


def write_plots(out: Output, opts: Options, res, robot: Robot, tag: str, title: str, rows: Sequence[int], *,
                wrench: bool = False) -> None:
    """Task (and wrench) PNGs of one run into ``opts.out_dir``, listed in ``out.files``."""
    if not opts.plots or opts.out_dir is None:
        return
    from .. import plotting as _p

    d = Path(opts.out_dir)
    fig = task_figure(res, _p.run_title(out.name, robot.name, title), rows)
    out.files.append(_save(fig, d / f"{tag}_task.png"))
    if wrench:
        wt = _p.run_title(out.name, robot.name, f"{title}: contact wrench")
        out.files.append(_save(_p.wrench(res, robot=robot, title=wt), d / f"{tag}_wrench.png"))


def collect_warnings(out: Output, caught: list) -> None:
    """Record the warnings a run raised in ``out.warnings`` (once each) and issue them again, once."""
    seen: set[str] = set()
    for w in caught:
        msg = str(w.message)
        if msg in seen:
            continue
        seen.add(msg)
        if msg not in out.warnings:
            out.warnings.append(msg)
        warnings.warn(msg, w.category if issubclass(w.category, UserWarning) else UserWarning, stacklevel=3)


def robot_of(robot_name: str) -> Robot:
    return load(robot_name)


def extra(opts: Options, key: str, default: Any = None) -> Any:
    v = opts.extra.get(key)
    return default if v is None else v


# ------------------------------------------------------------------------------ scenarios

IRB_SEED_START = (0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
IRB_SEED_GOAL = (-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)
SEED002_WN, SEED002_ZETA = 4 * math.pi, 5.0


def irb_seed_start(robot: Robot) -> NDArray[np.float64]:
    """The IRB1600 configuration of seed 002's initial end-effector pose (closed-form IK, nearest zero)."""
    from ..ik import ik

    T = np.eye(4)
    T[:3, :3] = kin.rotation_from_zyz(IRB_SEED_START[3:])
    T[:3, 3] = IRB_SEED_START[:3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        res = ik(robot, T)
    if not res:
        res = __import__("acs.ik", fromlist=["ik_numeric"]).ik_numeric(robot, T, np.zeros(robot.nq))
    if not res:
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

    def plant(self, robot: Robot, environment=None):
        """The plant: rigid body (+ the motors' reflected inertia when the arm has motors), no friction."""
        from ..sim import MotorModel, Plant

        motors = MotorModel.from_robot(robot, alpha=0.0) if self.motors else None
        return Plant(robot, motors=motors, joint_friction=False, environment=environment)

    def armature(self, robot: Robot):
        from ..sim import MotorModel

        return MotorModel.from_robot(robot, alpha=0.0).reflected_inertia if self.motors else None


def apparent_inertia(robot: Robot, q: NDArray, rows: Sequence[int]) -> NDArray[np.float64]:
    """Diagonal of the task-space inertia Λ at q (kg, kg m²), floored at 1e-3 of its largest entry."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        lam = np.abs(np.diag(dyn.operational_space(robot, q, kind="analytical", rows=list(rows)).Lambda))
    return np.maximum(lam, 1e-3 * float(np.max(lam)))


def scenario(robot: Robot, opts: Options) -> Scenario:
    """The report's (or a sensible) task-space scenario for ``robot``."""
    name = robot.name
    if name == "rrr":
        sc = Scenario(np.array([0.0, math.pi / 2, -math.pi / 2]), np.array([0.4, 0.8, -1.2]), "position",
                      np.full(3, 1000.0), np.full(3, 300.0), 5.0,
                      offset=np.array([0.05, -0.04, 0.03, 0, 0, 0]),
                      note="start q0 = (0, π/2, −π/2) (seed 000 §13's, away from singularities); target x_d = k(0.4, 0.8, −1.2)")
    elif name == "rpr":
        sc = Scenario(np.array([0.3, 0.0, 0.8]), np.array([0.6, 0.1, 1.2]), "position",
                      np.full(3, 400.0), np.full(3, 60.0), 5.0,
                      offset=np.array([0.01, -0.01, 0.01, 0, 0, 0]),
                      note="start q0 = (0.3, 0, 0.8), target x_d = k(0.6, 0.1, 1.2) (both away from the q3 = 0 singularity)")
    elif name == "irb1600":
        q0 = irb_seed_start(robot)
        sc = Scenario(q0, q0 + np.array([-0.3, -0.2, 0.2, 0.2, 0.3, 0.2]), "pose",
                      np.array([3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0]),
                      np.array([1200.0, 1200.0, 1200.0, 60.0, 60.0, 60.0]), 5.0,
                      offset=np.array([0.02, -0.02, 0.02, 0.03, -0.03, 0.03]),
                      note="start: IK of seed 002's initial pose (0.5, 1, 0.5, π/3, π/6, π/4); target x_d = k(q0 + Δq); "
                           "plant with the motors' reflected inertia r²J_m (friction zero, seed 002's guideline)",
                      motors=True)
    else:  # any other arm: a small move from its home/neutral configuration
        q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
        q0 = np.clip(q0 + 0.3, robot.lower, robot.upper)
        task = "pose" if robot.nv >= 6 else "position"
        lam = apparent_inertia(robot, q0, tc.task_rows(robot, task))
        w = 5.0  # PD gains from the arm's own apparent inertia: K_P = Λ_ii ω², K_D = 2 Λ_ii ω (ζ ≈ 1)
        sc = Scenario(q0, np.clip(q0 + 0.2, robot.lower, robot.upper), task, lam * w**2, 2 * lam * w, 5.0,
                      offset=np.array([0.02, -0.02, 0.02, 0.02, -0.02, 0.02]),
                      note=f"generic scenario: q0 = home + 0.3 rad; gains K_P = Λ_ii ω², K_D = 2 Λ_ii ω, ω = {w:g} rad/s")
    if opts.q is not None:
        sc.q0 = robot.check_q(opts.q, "--q")
        sc.note += "; start overridden by --q"
    if extra(opts, "target") is not None:
        sc.note += "; target overridden by --target"
    task = extra(opts, "task")
    if task is not None and task != sc.task:
        m_new = len(tc.task_rows(robot, task))  # raises DimensionError for a task the arm cannot control
        base_p = float(sc.kp[0]), float(sc.kd[0])
        sc.kp = np.array([base_p[0]] * 3 + [base_p[0] / 10] * 3)[:m_new] if m_new in (3, 6) else np.full(m_new, base_p[0])
        sc.kd = np.array([base_p[1]] * 3 + [base_p[1] / 20] * 3)[:m_new] if m_new in (3, 6) else np.full(m_new, base_p[1])
        sc.task = task
    if opts.quick:
        sc.t_final = min(sc.t_final, 2.0)
        sc.dt = 2e-3
    tf = extra(opts, "t_final")
    if tf is not None:
        if not (tf > 0):
            raise InputValueError(f"--t-final: must be > 0 s, got {tf}")
        sc.t_final = float(tf)
    return sc


def target_of(robot: Robot, sc: Scenario, opts: Options, rows: Sequence[int], warn: list[str]) -> tuple[NDArray, NDArray]:
    """Task target (the task rows) and a configuration reaching it; ``--target`` overrides the scenario's."""
    user = extra(opts, "target")
    if user is not None:
        arr = np.asarray(user, dtype=float)
        if arr.size == 6:
            x_d = arr[list(rows)]
        elif arr.size == len(rows):
            x_d = arr
        else:
            raise InputValueError(f"--target: expected {len(rows)} numbers ({', '.join(tc.ROW_NAMES[r] for r in rows)})"
                                  + (" or 6" if len(rows) != 6 else "") + f", got {arr.size}")
        q_t = check_target(robot, x_d, rows, sc.q_target, warn)
        return x_d, q_t
    x_full = pose_of(robot, sc.q_target)
    x_d = x_full[list(rows)]
    q_t = check_target(robot, x_d, rows, sc.q_target, warn)
    return x_d, q_t


COMMON_ARGS = (
    Arg(("--target",), dict(type=float, nargs="+", default=None, metavar="X",
                            help="task target: x y z (position) or x y z φ ϑ ψ (pose, ZYZ) [m, rad]")),
    Arg(("--task",), dict(default=None, choices=sorted(tc.TASKS), help="task rows (default: position for 3-DoF arms, pose for 6)")),
    Arg(("--t-final",), dict(type=float, default=None, dest="t_final", help="duration [s]")),
)


def simulate_task(robot: Robot, controller, *, q0, reference, t_final: float, dt: float, plant=None,
                  substeps: int = 1, name: str = ""):
    from ..sim import Plant, simulate

    plant = plant if plant is not None else Plant(robot)
    return simulate(plant, controller, q0=q0, reference=reference, t_final=t_final, dt=dt, substeps=substeps,
                    name=name)


def status_of(results: dict[str, Any]) -> str:
    bad = [k for k, r in results.items() if getattr(r, "status", "ok") != "ok"]
    return "ok" if not bad else "diverged: " + ", ".join(f"{k} ({results[k].message})" for k in bad)


# ------------------------------------------------------------------------------ hw9


def _os_pd(robot_name: str, opts: Options, *, name: str, with_no_gravity: bool = True) -> Output:
    robot = robot_of(robot_name)
    sc = scenario(robot, opts)
    rows = tc.task_rows(robot, sc.task)
    out = Output(name, robot.name, "Operational-space PD with and without gravity compensation")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        x_d, q_t = target_of(robot, sc, opts, rows, out.warnings)
        ref = PoseReference(x_d, np.zeros(len(rows)), np.zeros(len(rows)))
        cases = [("pd_g", True)] + ([("pd_no_g", False)] if with_no_gravity else [])
        lines = []
        metrics: dict[str, Any] = {"task": sc.task, "rows": [tc.ROW_NAMES[r] for r in rows], "x_d": vec(x_d, 6),
                                   "kp": vec(sc.kp), "kd": vec(sc.kd), "q0": vec(sc.q0), "t_final": sc.t_final,
                                   "dt": sc.dt}
        for tag, grav in cases:
            ctl = tc.OperationalSpacePD(robot, sc.kp, sc.kd, gravity_compensation=grav, task=rows)
            res = simulate_task(robot, ctl, q0=sc.q0, reference=ref, t_final=sc.t_final, dt=sc.dt, name=tag,
                                plant=sc.plant(robot))
            out.results[tag] = res
            x_end = res.x[-1, list(rows)]
            e_end = tc.pose_error(x_d, x_end, rows)
            if grav:
                pred_e = np.zeros(len(rows))
                how = "0 (g compensated, J_A full rank)"
            else:
                q_eq = tc.pd_equilibrium_without_gravity(robot, x_d, sc.kp, q_t, task=rows)
                pred_e = tc.pose_error(x_d, pose_of(robot, q_eq)[list(rows)], rows)
                how = "solution of J_Aᵀ K_P x̃ = g(q)"
                metrics[f"{tag}_q_equilibrium"] = vec(q_eq, 8)
            dev = float(np.max(np.abs(e_end - pred_e)))
            metrics[tag] = {"x_final": vec(x_end, 8), "error": vec(e_end, 8), "error_norm": float(np.linalg.norm(e_end)),
                            "predicted_error": vec(pred_e, 8), "deviation_from_prediction": dev,
                            "final_speed": float(np.max(np.abs(res.v[-1]))), "status": res.status}
            lines.append((("PD + g" if grav else "PD, no g"), x_end, e_end, pred_e, dev, how))
            out.comparisons.append(Comparison(f"{tag}: max |x̃ − x̃_predicted|", dev, 0.0, how, 1e-4))
            write_plots(out, opts, res, robot, tag, "Operational-space PD" + (" + gravity compensation" if grav
                                                                              else " without gravity compensation"), rows)
    collect_warnings(out, caught)
    head = [f"{sc.note}",
            f"task: {sc.task} ({', '.join(tc.ROW_NAMES[r] for r in rows)}), K_P = {vec(sc.kp)}, K_D = {vec(sc.kd)}, "
            f"t = {sc.t_final:g} s, dt = {sc.dt:g} s",
            f"x_d = {vec(x_d, 5)}", ""]
    tab = table(["law", "x(t_f)", "x̃(t_f)", "x̃ predicted", "|x̃ − pred|", "prediction"], lines, fmt="{:.5g}")
    out.text = "\n".join(head) + tab
    metrics["status"] = status_of(out.results)
    out.metrics = metrics
    return out


@register("hw9", "Operational-space PD with and without gravity compensation", robots=("rrr", "rpr", "irb1600"),
          group=GROUP, arguments=COMMON_ARGS, default_robot="rrr")
def hw9(robot_name: str, opts: Options) -> Output:
    """Seed 000 §9: τ = g(q) + J_Aᵀ(K_P x̃ − K_D J_A q̇), then without g(q)."""
    return _os_pd(robot_name, opts, name="hw9")


@register("seed001_os_pd", "RPR: operational-space PD with gravity compensation (seed 001 §4.3)", robots=("rpr",),
          group=GROUP, arguments=COMMON_ARGS, default_robot="rpr", seed="001")
def seed001_os_pd(robot_name: str, opts: Options) -> Output:
    """Seed 001 §4.3: the RPR arm's operational-space PD with gravity compensation (and, for contrast, without)."""
    out = _os_pd(robot_name, opts, name="seed001_os_pd")
    out.title = "Operational-space PD with gravity compensation (seed 001 §4.3)"
    out.text += ("\n\nSeed 001 shows only the scheme and a plot; with g(q) compensated and J_A of full rank the end "
                 "effector reaches x_d (the error above is the simulation's residual at t_f).")
    return out


# ------------------------------------------------------------------------------ hw10


@register("hw10", "Operational-space inverse dynamics", robots=("rrr", "rpr", "irb1600"), group=GROUP,
          arguments=COMMON_ARGS, default_robot="rrr")
def hw10(robot_name: str, opts: Options) -> Output:
    """Seed 000 §10: y = J_A⁻¹(ẍ_d + K_D x̃̇ + K_P x̃ − J̇_A q̇), τ = B y + n.

    (1) a set point with an initial error x̃(0): the error against the analytic response of
    x̃̈ + K_D x̃̇ + K_P x̃ = 0 (the run at dt and at dt/2, and their Richardson extrapolation
    2 x̃(dt/2) − x̃(dt), which removes the O(dt) effect of the zero-order hold);
    (2) a straight line with quintic timing from the start to the target.
    """
    from ..trajectory import line

    robot = robot_of(robot_name)
    sc = scenario(robot, opts)
    rows = tc.task_rows(robot, sc.task)
    m = len(rows)
    out = Output("hw10", robot.name, "Operational-space inverse dynamics")
    wn, zeta = sc.wn, sc.zeta
    kp, kd = wn**2, 2 * zeta * wn
    metrics: dict[str, Any] = {"task": sc.task, "wn": wn, "zeta": zeta, "kp": kp, "kd": kd, "dt": sc.dt}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        x_d, q_t = target_of(robot, sc, opts, rows, out.warnings)
        x0 = pose_of(robot, sc.q0)[list(rows)]
        # (1) set point with an initial error
        e0 = sc.offset[list(rows)]
        x_sp = x0 + e0
        ref_sp = PoseReference(x_sp, np.zeros(m), np.zeros(m))
        t_sp = 1.0 if opts.quick else 2.0
        runs = {}
        for label, dt in (("dt", sc.dt), ("dt/2", sc.dt / 2)):
            ctl = tc.OperationalSpaceInverseDynamics(robot, kp, kd, task=rows, armature=sc.armature(robot))
            runs[label] = simulate_task(robot, ctl, q0=sc.q0, reference=ref_sp, t_final=t_sp, dt=dt, name=f"setpoint {label}",
                                        plant=sc.plant(robot))
        r1, r2 = runs["dt"], runs["dt/2"]
        for r in (r1, r2):
            if r.status != "ok":  # e.g. --q at a singular configuration: the two runs end at different times
                raise SimulationError(f"hw10: the set-point run from q0 = {np.round(sc.q0, 4).tolist()} failed "
                                      f"({r.message or r.status}); start away from singular configurations and "
                                      "joint limits (--q)")
        out.results["setpoint"] = r1
        e1 = tc.pose_error(x_sp, r1.x[:, list(rows)], rows)
        e2 = tc.pose_error(x_sp, r2.x[::2, list(rows)], rows)
        ea = second_order_response(e0, np.zeros(m), wn, zeta, r1.t)
        d1 = float(np.max(np.abs(e1 - ea)))
        d2 = float(np.max(np.abs(e2 - ea)))
        dR = float(np.max(np.abs(2 * e2 - e1 - ea)))
        metrics["setpoint"] = {"e0": vec(e0), "max_dev_dt": d1, "max_dev_dt2": d2, "max_dev_richardson": dR,
                               "final_error": vec(e1[-1], 10)}
        out.comparisons.append(Comparison("set point: max |x̃ − x̃_analytic| (Richardson)", dR, 0.0,
                                          "x̃̈ + K_D x̃̇ + K_P x̃ = 0", 1e-6))
        write_plots(out, opts, r1, robot, "setpoint", "Operational-space inverse dynamics, set point", rows)
        # (2) straight-line tracking
        T_move = 0.6 * sc.t_final
        traj = line(x0, x_d, T_move) if m in (3, 6) else None
        ref_line = traj if traj is not None else PoseReference(x_d, np.zeros(m), np.zeros(m))
        ctl = tc.OperationalSpaceInverseDynamics(robot, kp, kd, task=rows, armature=sc.armature(robot))
        r3 = simulate_task(robot, ctl, q0=sc.q0, reference=ref_line, t_final=sc.t_final, dt=sc.dt, name="line",
                           plant=sc.plant(robot))
        out.results["line"] = r3
        e3 = tc.pose_error(r3.x_ref[:, list(rows)], r3.x[:, list(rows)], rows)
        metrics["line"] = {"T_move": T_move, "max_tracking_error": float(np.max(np.abs(e3))),
                           "final_error": vec(e3[-1], 10), "final_error_norm": float(np.linalg.norm(e3[-1]))}
        write_plots(out, opts, r3, robot, "line", "Operational-space inverse dynamics, straight line", rows)
    collect_warnings(out, caught)
    metrics["status"] = status_of(out.results)
    out.metrics = metrics
    lines = [
        ("set point, dt", vec(e0), d1, "O(dt): zero-order hold"),
        ("set point, dt/2", vec(e0), d2, "halves with dt"),
        ("Richardson 2e(dt/2) − e(dt)", vec(e0), dR, "< 1e-6 expected"),
    ]
    out.text = "\n".join([
        sc.note,
        f"task {sc.task}; K_P = ω_n² = {kp:g}, K_D = 2ζω_n = {kd:g} (ω_n = {wn:g} rad/s, ζ = {zeta:g}); dt = {sc.dt:g} s",
        "", "(1) set point x_d = x(0) + x̃(0): x̃(t) against the analytic response of x̃̈ + K_D x̃̇ + K_P x̃ = 0",
        table(["run", "x̃(0)", "max |x̃ − x̃_analytic|", "note"], lines, fmt="{:.3g}"),
        "", f"(2) straight line with quintic timing to x_d = {vec(x_d, 4)} in {T_move:g} s: max tracking error "
        f"{metrics['line']['max_tracking_error']:.3g}, final error {metrics['line']['final_error_norm']:.3g}",
    ])
    return out


# ------------------------------------------------------------------------------ seed 002 (a)


@register("seed002_ts_equivalence", "IRB1600: task-space inverse dynamics = nonlinear decoupling torque (seed 002 (a))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002",
          arguments=(Arg(("--samples",), dict(type=int, default=None, help="random states (default 200, quick 20)")),))
def seed002_ts_equivalence(robot_name: str, opts: Options) -> Output:
    """τ_ID = B J_A⁻¹(a_x − J̇_A q̇) + n against τ_ND = J_Aᵀ(Λ a_x + μ + η) at random states."""
    robot = robot_of(robot_name)
    rows = tc.task_rows(robot, None)
    if len(rows) != robot.nv:
        raise SingularityError(f"{robot.name}: the comparison needs a square J_A (a 6-joint arm with the full pose task); "
                               f"it has {robot.nv} joints")
    n_samples = int(extra(opts, "samples", 20 if opts.quick else 200))
    if not 1 <= n_samples <= 100_000:
        raise InputValueError(f"--samples: must be between 1 and 100000, got {n_samples}")
    rng = np.random.default_rng(2)
    rel = []
    skipped = 0
    worst = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        states = [(irb_seed_start(robot) if robot.name == "irb1600" else robot.neutral(), np.zeros(robot.nv))]
        while len(states) < n_samples + 1:
            states.append((robot.random_q(rng, 0.02), rng.normal(size=robot.nv)))
        for q, v in states:
            JA = kin.analytical_jacobian(robot, q, warn=False)[list(rows)]  # the task's rows: square
            if np.linalg.cond(JA) > 1e3:  # near a kinematic or ZYZ singularity Λ is computed with damping
                skipped += 1
                continue
            a = rng.normal(size=len(rows))
            t1 = tc.task_inverse_dynamics_torque(robot, q, v, a, rows=rows)
            t2 = tc.decoupling_torque(robot, q, v, a, rows=rows)
            r = relative_difference(t1, t2, floor=1e-12)  # inf on a non-finite torque (acs.checks)
            rel.append(r)
            if worst is None or r > worst[0]:
                worst = (r, q, t1, t2)
    if not rel:
        raise SingularityError(f"{robot.name}: all {len(states)} sampled states are near a singularity of J_A "
                               "(cond > 1e3); nothing to compare")
    out = Output("seed002_ts_equivalence", robot.name, "Task-space inverse dynamics vs nonlinear decoupling (seed 002 (a))")
    rel_a = np.array(rel)
    out.metrics = {"samples": len(rel), "skipped_near_singular": skipped, "max_relative_difference": float(rel_a.max()),
                   "median_relative_difference": float(np.median(rel_a)),
                   "status": "ok" if within(rel_a.max(), 1e-9) else
                   f"τ_ID and τ_ND differ: max relative difference {fmt_difference(float(rel_a.max()))}"}
    out.comparisons.append(Comparison("max relative |τ_ID − τ_ND|", float(rel_a.max()), 0.0,
                                      "identical when J_A is square: Jᵀ Λ = B J_A⁻¹", 1e-9))
    out.text = "\n".join([
        "τ_ID = B(q) J_A⁻¹ (a_x − J̇_A q̇) + C q̇ + g   (seed 002 eq. (1))",
        "τ_ND = J_Aᵀ (Λ a_x + μ + η),  Λ = (J_A B⁻¹ J_Aᵀ)⁻¹, μ = Λ(J_A B⁻¹ C q̇ − J̇_A q̇), η = Λ J_A B⁻¹ g   (eq. (8))",
        "With J_A square, J_Aᵀ Λ = B J_A⁻¹, so τ_ND = B J_A⁻¹ a_x + C q̇ − B J_A⁻¹ J̇_A q̇ + g = τ_ID.",
        "",
        table(["states", "skipped (cond J_A > 1e3)", "max rel. diff", "median rel. diff"],
              [(len(rel), skipped, float(rel_a.max()), float(np.median(rel_a)))], fmt="{:.3g}"),
        "",
        "States near a singularity are skipped: there acs.dynamics.operational_space damps Λ and the two "
        "torques differ by design (the report's derivation assumes J⁻¹ exists).",
        "The report also concludes that both equal the *joint-space* inverse dynamics with a_q = K_p(q_d − q) − K_v q̇; "
        "that holds only for the structure τ = B a_q + C q̇ + g with a_q = J_A⁻¹(a_x − J̇_A q̇): the task-space "
        "gains act on x̃, not on q̃, so the closed loops differ (straight in x vs in q).",
    ])
    return out


# ------------------------------------------------------------------------------ seed 002 (b), (c)
#
# The report's text admits two readings of the law it ran for (b) and (c):
#   "id" — its "Control Strategies" paragraph: "Equation (1) and (2) are used in the numerical model",
#          τ = B J⁻¹(a_x − J̇ q̇) + C q̇ + g, a_x = K_p x̃ − K_v ẋ with K_p = 16π² I [1/s²], K_v = 40π I [1/s]
#          ("kept same because the inertia will get multiplied to this matrix at later stages in code");
#   "pd" — its results heading "Results from PD controller (with gravity compensation)" (question (b)):
#          τ = g + J_pᵀ(K_p x̃ − K_v J_p q̇) with K_p = 157.9 N/m, K_v = 125.7 N s/m on the 250 kg arm.
# Both are run; which one reproduces the report's two tables is measured, not assumed.

#: the report's error table as printed (identical for α = 0.1 and α = 1): x_d − x per axis [m]
REPORT_TS_ERROR_PRINTED = (0.0004, 0.0011, -0.0014)
#: the report's z row reads (x_d, x, error) = (−0.5, −0.4986, −0.0014) although the goal is z = +0.5: the row is
#: consistent in itself with z's sign flipped. acs compares the row with the flip undone: z = +0.4986, x_d − x = +0.0014
REPORT_TS_ERROR = (0.0004, 0.0011, 0.0014)
#: the report's final x per axis [m], z with the sign flip undone
REPORT_TS_X = (-0.5004, 0.4989, 0.4986)
Z_SIGN_FLIP = ("the report's z row (x_d, x, error) = (−0.5, −0.4986, −0.0014) has z's sign flipped (the goal is "
               "z = +0.5); compared with the flip undone: z = +0.4986, x_d − x = +0.0014")
#: norm of the report's error table for α = 0.1 and 1: ‖(0.0004, 0.0011, 0.0014)‖ = 0.0018 (4 decimals)
REPORT_ALPHA_NORM = round(math.sqrt(sum(e * e for e in REPORT_TS_ERROR)), 4)
#: two tables printed to 4 decimals are identical when no component differs by more than this [m]
SAME_TO_4_DECIMALS = 5e-5

SEED002_LAWS = {
    "id": "task-space inverse dynamics, the report's eq. (1)–(2): τ = B J_p⁺(a_x − J̇_p q̇) + C q̇ + g, "
          "a_x = K_p x̃ − K_v ẋ, K_p = 16π² [1/s²], K_v = 40π [1/s] (B includes r²J_m; the motor damping is not "
          "modelled by the controller; the wrist's null-space motion damped with k_N = 1/s)",
    "pd": "task-space PD + g, the report's heading of (b): τ = g + J_pᵀ(K_p x̃ − K_v J_p q̇), K_p = 16π² N/m, "
          "K_v = 40π N s/m",
}
SEED002_LAW_SHORT = {"id": "inverse dynamics (eq. 1–2)", "pd": "PD + g"}

SEED002_AMBIGUITY = (
    "The report's text is ambiguous about the law of (b)/(c): its 'Control Strategies' paragraph says equations (1) "
    "and (2) — task-space inverse dynamics — are used, with K_p = 16π² I and K_v = 40π I 'because the inertia will "
    "get multiplied' (gains per unit mass, 1/s² and 1/s); its results heading says 'PD controller (with gravity "
    "compensation)' (gains in N/m and N s/m). acs runs both readings.")


def seed002_start_error(robot: Robot) -> NDArray[np.float64]:
    """``x̃(0) = x_goal − p(q0)`` [m] of seed 002 (b) (q0 the IK of the initial pose)."""
    return np.array(IRB_SEED_GOAL[:3]) - pose_of(robot, irb_seed_start(robot))[:3]


def seed002_id_prediction(e0: NDArray, t: NDArray) -> NDArray[np.float64]:
    """The inverse-dynamics reading's closed loop ``x̃̈ + K_v x̃̇ + K_p x̃ = 0`` from rest: x̃(t) (N, 3) [m].

    With an exact model (and no motor damping) the task error of eq. (1)–(2) obeys this equation;
    ω_n = 4π, ζ = 5 make it overdamped (poles −ζω_n ± ω_n√(ζ² − 1) = −1.27 and −124.4 1/s), so the
    error shrinks monotonically along the straight line from the start to the goal.
    """
    return second_order_response(e0, np.zeros(3), SEED002_WN, SEED002_ZETA, t)


def seed002_report_horizon(e0_norm: float, norm: float | None = None) -> float:
    """Time [s] at which the inverse-dynamics reading's error norm ``‖x̃(0)‖ f(t)`` equals ``norm``
    (default: the report's 0.0018 m); the report does not print its run's duration."""
    from scipy.optimize import brentq

    target = float(np.linalg.norm(REPORT_TS_ERROR)) if norm is None else float(norm)
    if not (0 < target < e0_norm):
        raise InputValueError(f"norm: must be in (0, ‖x̃(0)‖ = {e0_norm:.4g}) m, got {target:g}")

    def f(t: float) -> float:
        return float(second_order_response(np.ones(1), np.zeros(1), SEED002_WN, SEED002_ZETA, np.array([t]))[0, 0]) \
            * e0_norm - target

    return float(brentq(f, 0.0, 200.0, xtol=1e-10))


def _seed002_run(robot: Robot, alpha: float, t_final: float, dt: float, *, law: str = "pd",
                 t_report: float | None = None):
    """One run of seed 002 (b)/(c) with ``law`` ("id" or "pd") and motor damping b = α J_m."""
    from ..sim import MotorModel, Plant

    if law not in SEED002_LAWS:
        raise InputValueError(f"law: expected one of {sorted(SEED002_LAWS)}, got {law!r}")
    q0 = irb_seed_start(robot)
    x_goal = np.array(IRB_SEED_GOAL[:3])
    kp, kv = SEED002_WN**2, 2 * SEED002_ZETA * SEED002_WN
    motors = MotorModel.from_robot(robot, alpha=alpha)
    if law == "pd":
        ctl = tc.OperationalSpacePD(robot, kp, kv, gravity_compensation=True, task="position")
    else:
        ctl = tc.OperationalSpaceInverseDynamics(robot, kp, kv, task="position", armature=motors.reflected_inertia)
    plant = Plant(robot, motors=motors)
    ref = PoseReference(x_goal, np.zeros(3), np.zeros(3))
    res = simulate_task(robot, ctl, q0=q0, reference=ref, t_final=t_final, dt=dt, plant=plant,
                        name=f"{law}, alpha={alpha:g}")
    err = np.linalg.norm(res.x[:, :3] - x_goal, axis=1)
    e0 = float(err[0])
    m = {
        "law": law, "alpha": alpha, "final_error": vec(x_goal - res.x[-1, :3], 6), "final_error_norm": float(err[-1]),
        "settling_2pct": settling_time(res.t, err, 0.02 * e0), "settling_1mm": settling_time(res.t, err, 1e-3),
        "final_speed": float(np.max(np.abs(res.v[-1]))),
        "reflected_damping": vec(motors.reflected_damping, 4),
        "wrist_travel": float(np.max(np.abs(res.q[:, 3:] - res.q[0, 3:]))),
        "status": res.status,
    }
    if t_report is not None and t_report <= res.t[-1] + 1e-12:
        k = int(round(t_report / dt))
        m.update({"t_report": float(res.t[k]), "x_at_report": vec(res.x[k, :3], 6),
                  "error_at_report": vec(x_goal - res.x[k, :3], 6), "error_norm_at_report": float(err[k])})
    return res, m


def table_difference(res_a, res_b, goal: NDArray, *, band: tuple[float, float] | None = None) -> float | None:
    """Smallest largest-component difference [m] of the two runs' error tables x_d − x(t), over the
    samples at which *both* error norms lie in ``band`` (default: half to twice the report's 1.8 mm):
    could the two runs, stopped at one common time with an error of the report's size, print the
    same table? None when no sample has both norms in the band."""
    lo, hi = band if band is not None else (0.5 * float(np.linalg.norm(REPORT_TS_ERROR)),
                                            2.0 * float(np.linalg.norm(REPORT_TS_ERROR)))
    n = min(len(res_a.t), len(res_b.t))
    ea, eb = goal - res_a.x[:n, :3], goal - res_b.x[:n, :3]
    na, nb = np.linalg.norm(ea, axis=1), np.linalg.norm(eb, axis=1)
    both = (na >= lo) & (na <= hi) & (nb >= lo) & (nb <= hi)
    if not both.any():
        return None
    return float(np.min(np.max(np.abs(ea - eb), axis=1)[both]))


def _seed002_intro(robot: Robot, t_rep: float, e0: NDArray) -> list[str]:
    from ..ik import ik

    T = np.eye(4)
    T[:3, :3] = kin.rotation_from_zyz(IRB_SEED_GOAL[3:])
    T[:3, 3] = IRB_SEED_GOAL[:3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        goal_ik = ik(robot, T)
    q0 = irb_seed_start(robot)
    return [
        f"start: seed 002's initial pose {vec(IRB_SEED_START, 4)} → q0 = {vec(q0, 4)} (closed-form IK, nearest zero)",
        f"goal: position {vec(IRB_SEED_GOAL[:3])} only (the report: 'you need not control the orientation'); "
        + ("its full goal pose is " + ("reachable" if goal_ik else f"outside the joint limits ({goal_ik.reason.split(':')[0]})")),
        f"gains: ω_n = 4π, ζ = 5 → K_p = 16π² = {SEED002_WN**2:.4f}, K_v = 40π = {2 * SEED002_ZETA * SEED002_WN:.4f}; "
        "plant: rigid body + motors (armature r²J_m, damping r² α J_m)",
        "", SEED002_AMBIGUITY,
        f"  id: {SEED002_LAWS['id']}",
        f"  pd: {SEED002_LAWS['pd']}",
        "",
        f"The report does not print its run's duration. t* = {t_rep:.3f} s is when the inverse-dynamics reading's "
        f"closed loop x̃̈ + K_v x̃̇ + K_p x̃ = 0 brings ‖x̃‖ from ‖x̃(0)‖ = {np.linalg.norm(e0):.4f} m down to the "
        f"report's {np.linalg.norm(REPORT_TS_ERROR):.4f} m; both laws are shown at t* and at the end of the run.",
    ]


def _seed002_horizon(opts: Options, default: float, quick: float) -> float:
    return float(extra(opts, "t_final", quick if opts.quick else default))


@register("seed002_ts_pd", "IRB1600: task-space law between the report's poses, α = 0.1 — both readings "
          "(inverse dynamics eq. (1)–(2), PD + g) (seed 002 (b))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002",
          arguments=(Arg(("--t-final",), dict(type=float, default=None, dest="t_final", help="duration [s]")),))
def seed002_ts_pd(robot_name: str, opts: Options) -> Output:
    """Seed 002 (b): the end effector moved from (0.5, 1, 0.5) to (−0.5, 0.5, 0.5), position only,
    under both readings of the report's law (``id``: eq. (1)–(2); ``pd``: PD + g)."""
    robot = robot_of(robot_name)
    if robot.name != "irb1600":
        raise InputValueError("seed002_ts_pd reproduces the IRB1600 study (its poses and motors); use --robot irb1600")
    t_final = _seed002_horizon(opts, 20.0, 6.0)
    dt = 2e-3
    e0 = seed002_start_error(robot)
    t_rep = seed002_report_horizon(float(np.linalg.norm(e0)))
    out = Output("seed002_ts_pd", robot.name, "Task-space control, α = 0.1, both readings of the report's law "
                 "(seed 002 (b))")
    runs: dict[str, Any] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        for law in ("id", "pd"):
            res, m = _seed002_run(robot, 0.1, t_final, dt, law=law, t_report=t_rep)
            out.results[f"{law}_alpha_0.1"] = res
            runs[law] = m
    collect_warnings(out, caught)
    goal = np.array(IRB_SEED_GOAL[:3])
    has_rep = all("error_at_report" in m for m in runs.values())
    pred = seed002_id_prediction(e0, np.array([t_rep]))[0]
    rows_t = []
    for i, lab in enumerate("xyz"):
        row: list[Any] = [lab, goal[i], REPORT_TS_X[i], REPORT_TS_ERROR[i]]
        for law in ("id", "pd"):
            m = runs[law]
            row += [m["error_at_report"][i] if has_rep else "—", m["final_error"][i]]
        row.append(pred[i])
        rows_t.append(row)
    norm_row = ["‖·‖", "", "", float(np.linalg.norm(REPORT_TS_ERROR))]
    for law in ("id", "pd"):
        norm_row += [runs[law]["error_norm_at_report"] if has_rep else "—", runs[law]["final_error_norm"]]
    norm_row.append(float(np.linalg.norm(pred)))
    rows_t.append(norm_row)
    # the comparisons: each law's error at t* beside the report's table
    if has_rep:
        for law in ("id", "pd"):
            m = runs[law]
            for i, lab in enumerate("xyz"):
                out.comparisons.append(Comparison(
                    f"{law}: {lab}_d − {lab}(t* = {t_rep:.2f} s) [m]", float(m["error_at_report"][i]), REPORT_TS_ERROR[i],
                    f"{SEED002_LAW_SHORT[law]} at the time t* the inverse-dynamics loop reaches the report's 1.8 mm"
                    + ("; " + Z_SIGN_FLIP if lab == "z" else ""), None))
            out.comparisons.append(Comparison(f"{law}: ‖x̃(t*)‖ [m]", float(m["error_norm_at_report"]), REPORT_ALPHA_NORM,
                                              f"{SEED002_LAW_SHORT[law]}; the report's norm 0.0018", None))
    out.metrics = {"laws": runs, "t_final": t_final, "dt": dt, "t_report": t_rep, "start_error": vec(e0, 6),
                   "id_prediction_at_report": vec(pred, 6),
                   "status": status_of(out.results)}
    for law in ("id", "pd"):
        write_plots(out, opts, out.results[f"{law}_alpha_0.1"], robot, f"ts_{law}",
                    f"{SEED002_LAW_SHORT[law]} (seed 002 (b)), α = 0.1", (0, 1, 2))
    t_head = f"t* = {t_rep:.2f} s"
    out.text = "\n".join(_seed002_intro(robot, t_rep, e0) + ["", table(
        ["axis", "x_desired", "report x", "report error", f"id error at {t_head}", f"id error at {t_final:g} s",
         f"pd error at {t_head}", f"pd error at {t_final:g} s", "id closed form at t*"], rows_t, fmt="{:.5f}"),
        f"(errors x_d − x [m]; z row: {Z_SIGN_FLIP})",
        "",
        f"id: the error follows the closed form to {max(abs(a - b) for a, b in zip(runs['id'].get('error_at_report', pred), pred)):.1e} m "
        f"at t*; ζ = 5 is overdamped, so x̃ shrinks along the start→goal line x̃(0) = {vec(e0, 4)} m without overshoot "
        f"and z stays at {goal[2]:g}. pd: K_p = 158 N/m on a 250 kg arm is a soft loop: after {t_final:g} s "
        f"‖x̃‖ = {runs['pd']['final_error_norm']:.3g} m (settling to 1 mm "
        f"{settling_text(runs['pd']['settling_1mm'], t_final)} s; id {settling_text(runs['id']['settling_1mm'], t_final)} s).",
        "Neither reading reproduces the report's signs: its x = −0.5004 and y = 0.4989 lie beyond the goal (an "
        "overshoot the overdamped id loop cannot make from rest) and its z moved 1.4 mm (id keeps z = 0.5). Which law "
        "reproduces the report's *two identical* tables (α = 0.1 and 1) is measured by seed002_motor_damping."])
    return out


@register("seed002_motor_damping", "IRB1600: motor damping b = αJ under both readings of the report's task-space law "
          "(seed 002 (c))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002",
          arguments=(Arg(("--alphas",), dict(type=float, nargs="+", default=None, help="values of α (default 0.1 1 10 100)")),
                     Arg(("--t-final",), dict(type=float, default=None, dest="t_final", help="duration [s]"))))
def seed002_motor_damping(robot_name: str, opts: Options) -> Output:
    """Seed 002 (c): error at t* and at the end, settling times, per α and per reading of the law;
    the verdict which reading makes the α = 0.1 and α = 1 tables identical, as the report prints them."""
    robot = robot_of(robot_name)
    if robot.name != "irb1600":
        raise InputValueError("seed002_motor_damping needs the IRB1600's motors; use --robot irb1600")
    alphas = [float(a) for a in extra(opts, "alphas", [0.1, 1.0, 10.0, 100.0])]
    if any(not (math.isfinite(a) and a >= 0) for a in alphas):
        raise InputValueError(f"--alphas: every α must be ≥ 0, got {alphas}")
    t_final = _seed002_horizon(opts, 30.0, 6.0)
    dt = 2e-3
    e0 = seed002_start_error(robot)
    t_rep = seed002_report_horizon(float(np.linalg.norm(e0)))
    goal = np.array(IRB_SEED_GOAL[:3])
    out = Output("seed002_motor_damping", robot.name, "Motor damping b = αJ under both readings of the report's "
                 "task-space law (seed 002 (c))")
    rows_t, per = [], {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        for law in ("id", "pd"):
            per[law] = {}
            for a in alphas:
                res, m = _seed002_run(robot, a, t_final, dt, law=law, t_report=t_rep)
                out.results[f"{law}_alpha_{a:g}"] = res
                per[law][f"{a:g}"] = m
                rows_t.append((law, f"{a:g}", m["reflected_damping"][0],
                               m["error_at_report"] if "error_at_report" in m else "—",
                               m.get("error_norm_at_report", "—"), m["final_error_norm"],
                               settling_text(m["settling_2pct"], t_final), settling_text(m["settling_1mm"], t_final),
                               m["wrist_travel"]))
                write_plots(out, opts, res, robot, f"{law}_alpha_{a:g}",
                            f"{SEED002_LAW_SHORT[law]}, motor damping α = {a:g}", (0, 1, 2))
    collect_warnings(out, caught)
    bad = [f"{law} α = {k}" for law in per for k, m in per[law].items() if m["status"] != "ok"]
    # the verdict: the α = 0.1 and α = 1 tables, as the report prints them (identical to 4 decimals, norm 0.0018)
    verdict: dict[str, Any] = {}
    if "0.1" in per["id"] and "1" in per["id"]:
        for law in ("id", "pd"):
            ra, rb = out.results[f"{law}_alpha_0.1"], out.results[f"{law}_alpha_1"]
            ma, mb = per[law]["0.1"], per[law]["1"]
            d_rep = (float(np.max(np.abs(np.subtract(ma["error_at_report"], mb["error_at_report"]))))
                     if "error_at_report" in ma else None)
            verdict[law] = {"difference_at_report": d_rep, "min_difference_report_size": table_difference(ra, rb, goal),
                            "norms_at_report": [ma.get("error_norm_at_report"), mb.get("error_norm_at_report")]}
            verdict[law]["reproduces"] = bool(d_rep is not None and d_rep < SAME_TO_4_DECIMALS)
    out.metrics = {"alphas": alphas, "t_final": t_final, "dt": dt, "t_report": t_rep, "runs": per, "verdict": verdict,
                   "status": "ok" if not bad else "diverged: " + ", ".join(bad)}
    for law in per:
        for k, m in per[law].items():
            if "error_norm_at_report" in m:
                out.comparisons.append(Comparison(
                    f"{law}, α = {k}: ‖x̃(t* = {t_rep:.2f} s)‖ [m]", m["error_norm_at_report"],
                    REPORT_ALPHA_NORM if k in ("0.1", "1") else None,
                    f"{SEED002_LAW_SHORT[law]}; report: the same errors (0.0004, 0.0011, 0.0014) for α = 0.1 and 1, "
                    "norm 0.0018", None))
    for law, v in verdict.items():
        if v["difference_at_report"] is not None:
            out.comparisons.append(Comparison(
                f"{law}: max |table(α = 0.1) − table(α = 1)| at t* [m]", v["difference_at_report"], 0.0,
                "the report prints the two tables identical to 4 decimals (< 5e-5 apart)", SAME_TO_4_DECIMALS))
    text = _seed002_intro(robot, t_rep, e0) + ["", table(
        ["law", "α [1/s]", "r²αJ_m J1 [N m s/rad]", "x̃(t*) [m]", "‖x̃(t*)‖", f"‖x̃({t_final:g} s)‖", "t_s 2 % [s]",
         "t_s 1 mm [s]", "wrist travel [rad]"], rows_t, fmt="{:.4g}")]
    if verdict:
        text += ["", "Which reading reproduces the report's two near-identical tables (α = 0.1 and 1: (0.0004, 0.0011, "
                 "0.0014) with z's sign flip undone, norm 0.0018)?",
                 table(["law", "max |Δ table| at t* [m]", "min over t of max |Δ table|, both ‖x̃‖ in 0.9–3.6 mm [m]",
                        "‖x̃(t*)‖ α = 0.1 / 1",
                        "same to 4 decimals"],
                       [(law, v["difference_at_report"] if v["difference_at_report"] is not None else "—",
                         "never" if v["min_difference_report_size"] is None else v["min_difference_report_size"],
                         " / ".join("—" if x is None else f"{x:.4f}" for x in v["norms_at_report"]),
                         "yes" if v["reproduces"] else "no") for law, v in verdict.items()], fmt="{:.2g}")]
        winners = [law for law, v in verdict.items() if v["reproduces"]]
        text += ["verdict: " + (f"the {', '.join(SEED002_LAW_SHORT[w] for w in winners)} reading reproduces them"
                                if winners else "neither reading reproduces them")
                 + " (same to 4 decimals at t*, norm ≈ 0.0018 m); the signs of the report's components are "
                   "reproduced by neither (see seed002_ts_pd)."]
    text += [
        "",
        "Why (inverse dynamics): the law cancels B(q) (with r²J_m), C q̇ and g; the motor damping r²αJ_m q̇ is the only",
        "unmodelled torque, and it is small against B K_v ẋ-sized commands until α ≈ 10: the task error then follows",
        "x̃̈ + K_v x̃̇ + K_p x̃ = 0 whatever α, so a run stopped at the same time prints the same table for α = 0.1 and 1 —",
        "the report's finding, and its explanation 'the controller is able to overcome the variation in friction' is",
        "right for this law. At α = 100 the unmodelled damping slows the loop visibly.",
        "Why (PD + g): b = αJ_m is viscous, a torque r²αJ_m q̇ that vanishes at rest, so the equilibrium J_pᵀ K_p x̃ = 0",
        "(g compensated) is the same for every α: x̃ = 0 for a full-rank J_p; α changes only the transient. Small α",
        "leaves the wrist (the 3-dimensional null space of the position task) almost undamped: it keeps turning,",
        "couples back into the position and the error decays slowly and not monotonically; moderate α settles fastest;",
        "large α (r²αJ_m ≫ J_pᵀK_vJ_p) is overdamped and slow. The α = 0.1 and α = 1 runs differ by centimetres while",
        "their errors are millimetre-sized: this law cannot print the report's two identical tables.",
        "Coulomb friction (not modelled by b = αJ) would, unlike viscous damping, leave a true steady-state error.",
        "(The runs record the limit violations as warnings but do not stop the joints there — Plant(limits=\"stop\") would: the wrist travel column shows how far the wrist turns.)",
    ]
    out.text = "\n".join(text)
    return out
