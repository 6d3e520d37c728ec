"""Operational-space control: homeworks 9–10 (seed 000), seed 001 §4.3, seed 002's task-space study.

* ``hw9`` — operational-space PD with and without gravity compensation; the offset without g
  is checked against the solution of ``J_Aᵀ K_P x̃ = g(q)``.
* ``hw10`` — operational-space inverse dynamics: a set point with an initial error (the error
  against the analytic second-order response) and a straight-line quintic tracking run.
* ``seed001_os_pd`` — the RPR arm's operational-space PD with gravity compensation.
* ``seed002_ts_equivalence`` — (a) task-space inverse dynamics vs nonlinear decoupling torques.
* ``seed002_ts_pd`` — (b) the IRB1600's end effector (position only) moved between the report's poses
  with its gains (ω_n = 4π, ζ = 5: K_p = 16π², K_v = 40π), α = 0.1, under both readings of the report's
  ambiguous text: task-space inverse dynamics (its eq. (1)–(2)) and task-space PD + g (its heading of (b)).
* ``seed002_motor_damping`` — (c) motor damping b = α J_m for several α under both readings: error at the
  time t* the inverse-dynamics loop reaches the report's 1.8 mm and at the end, settling times, and the
  verdict which reading prints the report's two identical tables (the inverse dynamics one; the norm 0.0018
  matches by construction of t*, the components do not).

The scenarios (start, target, gains per arm) are
[`acs.experiments.scenarios.task_scenario`][acs.experiments.scenarios.task_scenario].
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .. import kinematics as kin
from .. import plotting
from ..checks import fmt_difference, relative_difference, within
from ..control import task as tc
from ..control.base import PoseReference
from ..errors import InputValueError, SimulationError, SingularityError
from ..ik import ik
from ..linear import Analysis
from ..robot import Robot
from ..sim import MotorModel, Plant, Result, closest_error_difference, simulate, step_halving_deviation
from . import Column, Run, Table, option, register, scenarios
from ._run import second_order_response, settling_text, settling_time
from .scenarios import IRB_SEED_GOAL, IRB_SEED_START, SEED002_WN, SEED002_ZETA, irb_seed_start, vec

GROUP = "operational space"


@dataclass(frozen=True)
class TaskConfig:
    target: tuple[float, ...] | None = option(None, "task target: x y z (position) or x y z φ ϑ ψ (pose, ZYZ)",
                                              unit="m, rad", metavar="X")
    task: str | None = option(None, "task rows (default: position for 3-DoF arms, pose for 6)",
                              choices=sorted(tc.TASKS))
    t_final: float | None = option(None, "duration", unit="s", positive=True)


def _setup(run: Run, cfg: TaskConfig) -> tuple[scenarios.Scenario, tuple[int, ...], NDArray, NDArray]:
    """The arm's task scenario with the command-line overrides, its task rows, its target x_d and a
    configuration reaching x_d."""
    sc = scenarios.task_overrides(run.robot, scenarios.task_scenario(run.robot), q=run.q, task=cfg.task,
                                  target=cfg.target, quick=run.quick, t_final=cfg.t_final)
    rows = tc.task_rows(run.robot, sc.task)
    return (sc, rows, *scenarios.task_target(run.robot, sc, rows, cfg.target))


def _loops(run: Run, cfg: TaskConfig) -> dict[str, Any]:
    """The task-space loops (`acs.experiments.scenarios.task_loops`) with the command-line overrides."""
    return scenarios.task_loops(run.robot, q=run.q, task=cfg.task, target=cfg.target, quick=run.quick,
                                t_final=cfg.t_final)


def _plot(run: Run, key: str, res: Result, rows: Any, title: str) -> None:
    run.figure(f"{key}_task", lambda: plotting.task_tracking(
        res, rows=rows, title=plotting.run_title(run.name, run.robot.name, title)))


# ------------------------------------------------------------------------------ hw9


def _os_pd(run: Run, cfg: TaskConfig) -> None:
    robot = run.robot
    sc, rows, x_d, q_t = _setup(run, cfg)
    r, m = list(rows), len(rows)
    run.metrics.update({"task": sc.task, "rows": [tc.ROW_NAMES[i] for i in rows], "x_d": vec(x_d, 6),
                        "kp": vec(sc.kp), "kd": vec(sc.kd), "q0": vec(sc.q0), "t_final": sc.t_final, "dt": sc.dt})
    lines = []
    loops = _loops(run, cfg)
    for tag, grav in (("pd_g", True), ("pd_no_g", False)):
        lp = loops[tag]
        res = run.sim(tag, lp.plant, lp.controller(), q0=lp.q0, reference=lp.reference, t_final=lp.timing.t_final,
                      dt=lp.timing.dt)
        x_end = res.x[-1, r]
        e_end = tc.pose_error(x_d, x_end, rows)
        if grav:
            pred_e, how = np.zeros(m), "0 (g compensated, J_A full rank)"
        else:
            q_eq = tc.pd_equilibrium_without_gravity(robot, x_d, sc.kp, q_t, task=rows)
            pred_e, how = tc.pose_error(x_d, kin.pose_vector(robot, q_eq)[r], rows), "solution of J_Aᵀ K_P x̃ = g(q)"
            run.metrics[f"{tag}_q_equilibrium"] = vec(q_eq, 8)
        dev = float(np.max(np.abs(e_end - pred_e)))
        run.metrics[tag] = {"x_final": vec(x_end, 8), "error": vec(e_end, 8),
                            "error_norm": float(np.linalg.norm(e_end)), "predicted_error": vec(pred_e, 8),
                            "deviation_from_prediction": dev, "final_speed": float(np.max(np.abs(res.v[-1]))),
                            "status": res.status}
        lines.append(("PD + g" if grav else "PD, no g", x_end, e_end, pred_e, dev, how))
        run.compare(f"{tag}: max |x̃ − x̃_predicted|", dev, 0.0, how, 1e-4)
        _plot(run, tag, res, rows, "Operational-space PD" + (" + gravity compensation" if grav
                                                             else " without gravity compensation"))
    run.print(sc.note, f"task: {sc.task} ({', '.join(tc.ROW_NAMES[i] for i in rows)}), K_P = {vec(sc.kp)}, "
              f"K_D = {vec(sc.kd)}, t = {sc.t_final:g} s, dt = {sc.dt:g} s", f"x_d = {vec(x_d, 5)}", "")
    run.table(Table.from_rows(["law", "x(t_f)", "x̃(t_f)", "x̃ predicted", "|x̃ − pred|", "prediction"], lines,
                              fmt="{:.5g}"))


# ------------------------------------------------------------------------------ linear analyses (acs linear)


def hw9_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear hw9``: the operational-space PD with and without g at their rest points."""
    sc = scenarios.task_scenario(robot)
    loops = scenarios.task_loops(robot)
    an = Analysis("hw9", robot.name)
    an.add_loop(loops["pd_g"])
    try:
        an.add_loop(loops["pd_no_g"], "at rest where J_Aᵀ K_P x̃ = g(q)")
    except Exception as exc:  # noqa: BLE001 - UnreachableError: no rest configuration nearby
        an.notes.append(f"PD without g: {exc}")
    an.notes.append(f"task {sc.task}, K_P = {np.round(sc.kp, 4).tolist()}, K_D = {np.round(sc.kd, 4).tolist()}, "
                    f"dt = {sc.dt:g} s; {sc.note}")
    return an


def hw10_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear hw10``: the operational-space inverse dynamics at its set point."""
    sc = scenarios.task_scenario(robot)
    m = len(tc.task_rows(robot, sc.task))
    kp, kd = sc.wn**2, 2 * sc.zeta * sc.wn
    an = Analysis("hw10", robot.name)
    an.add_loop(scenarios.task_loops(robot)["setpoint"])
    an.notes.append(f"K_P = ωn² = {kp:g}, K_D = 2ζωn = {kd:g} (ωn = {sc.wn:g}, ζ = {sc.zeta:g}), dt = {sc.dt:g} s: "
                    f"the task error obeys x̃̈ + K_D x̃̇ + K_P x̃ = 0, {m} double poles at −ωn"
                    + (f" and {robot.nv - m} null-space modes" if m < robot.nv else ""))
    return an


def _ts_pd(experiment: str, alphas: tuple[float, ...], note: str) -> Callable[[Robot, bool], Analysis]:
    """The linear analysis of seed 002's task-space PD + g at the goal, one loop per motor damping α."""

    def analysis(robot: Robot, _quick: bool) -> Analysis:
        robot = scenarios.irb_with_motors(robot)
        goal = np.array(scenarios.IRB_SEED_GOAL[:3])
        q_goal = scenarios.quiet_task_ik(robot, goal, scenarios.irb_seed_start(robot), "position")
        kp, kv = scenarios.SEED002_WN**2, 2 * scenarios.SEED002_ZETA * scenarios.SEED002_WN
        an = Analysis(experiment, robot.name, notes=[note])
        for a in alphas:
            plant = Plant(robot, motors=MotorModel.from_robot(robot, alpha=a))
            add = an.adder(plant, PoseReference.at_rest(goal), 2e-3)
            add(f"alpha_{a:g}", f"task-space PD + g, α = {a:g}",
                tc.OperationalSpacePD(robot, kp, kv, gravity_compensation=True, task="position"), q_goal,
                "an equilibrium of the 3-dimensional set x(q) = x_goal (IK from q0)")
        return an

    return analysis


@register("hw9", "Operational-space PD with and without gravity compensation", robots=("rrr", "rpr", "irb1600"),
          group=GROUP, default_robot="rrr", config=TaskConfig, loops=scenarios.task_loops,
          linear=hw9_linear, sweep=scenarios.HW9_SWEEP)
def hw9(run: Run, cfg: TaskConfig) -> None:
    """Seed 000 §9: τ = g(q) + J_Aᵀ(K_P x̃ − K_D J_A q̇), then without g(q)."""
    _os_pd(run, cfg)


@register("seed001_os_pd", "RPR: operational-space PD with gravity compensation (seed 001 §4.3)", robots=("rpr",),
          group=GROUP, default_robot="rpr", seed="001", config=TaskConfig)
def seed001_os_pd(run: Run, cfg: TaskConfig) -> None:
    """Seed 001 §4.3: the RPR arm's operational-space PD with gravity compensation (and, for contrast, without)."""
    run.out.title = "Operational-space PD with gravity compensation (seed 001 §4.3)"
    _os_pd(run, cfg)
    run.print("Seed 001 shows only the scheme and a plot; with g(q) compensated and J_A of full rank the end "
              "effector reaches x_d (the error above is the simulation's residual at t_f).")


# ------------------------------------------------------------------------------ hw10


@register("hw10", "Operational-space inverse dynamics", robots=("rrr", "rpr", "irb1600"), group=GROUP,
          default_robot="rrr", config=TaskConfig, loops=scenarios.task_loops, linear=hw10_linear,
          sweep=scenarios.HW10_SWEEP)
def hw10(run: Run, cfg: TaskConfig) -> None:
    """Seed 000 §10: y = J_A⁻¹(ẍ_d + K_D x̃̇ + K_P x̃ − J̇_A q̇), τ = B y + n.

    (1) a set point with an initial error x̃(0): the error against the analytic response of
    x̃̈ + K_D x̃̇ + K_P x̃ = 0 (the run at dt and at dt/2, and their Richardson extrapolation
    2 x̃(dt/2) − x̃(dt), which removes the O(dt) effect of the zero-order hold);
    (2) a straight line with quintic timing from the start to the target.
    """
    sc, rows, x_d, _ = _setup(run, cfg)
    r, m = list(rows), len(rows)
    wn, zeta = sc.wn, sc.zeta
    kp, kd = wn**2, 2 * zeta * wn
    run.metrics.update({"task": sc.task, "wn": wn, "zeta": zeta, "kp": kp, "kd": kd, "dt": sc.dt})

    loops = _loops(run, cfg)
    sp, ln_loop = loops["setpoint"], loops["line"]

    # (1) set point with an initial error; the dt/2 run is a convergence check (not kept as a result)
    e0 = sc.offset[r]
    x_sp = sp.held_reference().x
    kw: dict[str, Any] = {"q0": sp.q0, "reference": sp.reference, "t_final": sp.timing.t_final}
    r1 = run.sim("setpoint", sp.plant, sp.controller(), name="setpoint dt", stop=False, dt=sp.timing.dt, **kw)
    r2 = simulate(sp.plant, sp.controller(), name="setpoint dt/2", dt=sp.timing.dt / 2, **kw)
    for res in (r1, r2):
        if res.status != "ok":  # e.g. --q at a singular configuration: the two runs end at different times
            raise SimulationError(f"hw10: the set-point run from q0 = {np.round(sc.q0, 4).tolist()} failed "
                                  f"({res.message or res.status}); start away from singular configurations and "
                                  "joint limits (--q)")
    e1 = tc.pose_error(x_sp, r1.x[:, r], rows)
    e2 = tc.pose_error(x_sp, r2.x[:, r], rows)
    d1, d2, dR = step_halving_deviation(e1, e2, second_order_response(e0, np.zeros(m), wn, zeta, r1.t))
    run.metrics["setpoint"] = {"e0": vec(e0), "max_dev_dt": d1, "max_dev_dt2": d2, "max_dev_richardson": dR,
                               "final_error": vec(e1[-1], 10)}
    run.compare("set point: max |x̃ − x̃_analytic| (Richardson)", dR, 0.0, "x̃̈ + K_D x̃̇ + K_P x̃ = 0", 1e-6)
    _plot(run, "setpoint", r1, rows, "Operational-space inverse dynamics, set point")
    # (2) straight-line tracking
    T_move = 0.6 * sc.t_final
    r3 = run.sim("line", ln_loop.plant, ln_loop.controller(), q0=ln_loop.q0, reference=ln_loop.reference,
                 t_final=ln_loop.timing.t_final, dt=ln_loop.timing.dt)
    e3 = tc.pose_error(r3.x_ref[:, r], r3.x[:, r], rows)
    ln = run.metrics["line"] = {"T_move": T_move, "max_tracking_error": float(np.max(np.abs(e3))),
                                "final_error": vec(e3[-1], 10), "final_error_norm": float(np.linalg.norm(e3[-1]))}
    _plot(run, "line", r3, rows, "Operational-space inverse dynamics, straight line")
    run.print(sc.note, f"task {sc.task}; K_P = ω_n² = {kp:g}, K_D = 2ζω_n = {kd:g} (ω_n = {wn:g} rad/s, "
              f"ζ = {zeta:g}); dt = {sc.dt:g} s", "",
              "(1) set point x_d = x(0) + x̃(0): x̃(t) against the analytic response of x̃̈ + K_D x̃̇ + K_P x̃ = 0")
    run.table(Table.from_rows(["run", "x̃(0)", "max |x̃ − x̃_analytic|", "note"], [
        ("set point, dt", vec(e0), d1, "O(dt): zero-order hold"), ("set point, dt/2", vec(e0), d2, "halves with dt"),
        ("Richardson 2e(dt/2) − e(dt)", vec(e0), dR, "< 1e-6 expected")], fmt="{:.3g}"))
    run.print(f"(2) straight line with quintic timing to x_d = {vec(x_d, 4)} in {T_move:g} s: max tracking error "
              f"{ln['max_tracking_error']:.3g}, final error {ln['final_error_norm']:.3g}")


# ------------------------------------------------------------------------------ seed 002 (a)


@dataclass(frozen=True)
class EquivalenceConfig:
    samples: int | None = option(None, "random states (default 200, quick 20)", low=1, high=100_000)


@register("seed002_ts_equivalence", "IRB1600: task-space inverse dynamics = nonlinear decoupling torque (seed 002 (a))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002", config=EquivalenceConfig)
def seed002_ts_equivalence(run: Run, cfg: EquivalenceConfig) -> None:
    """τ_ID = B J_A⁻¹(a_x − J̇_A q̇) + n against τ_ND = J_Aᵀ(Λ a_x + μ + η) at random states."""
    robot = run.robot
    run.out.title = "Task-space inverse dynamics vs nonlinear decoupling (seed 002 (a))"
    rows = tc.task_rows(robot, None)
    if len(rows) != robot.nv:
        raise SingularityError(f"{robot.name}: the comparison needs a square J_A (a 6-joint arm with the full pose "
                               f"task); it has {robot.nv} joints")
    n_samples = cfg.samples if cfg.samples is not None else (20 if run.quick else 200)
    rng = np.random.default_rng(2)
    rel, skipped = [], 0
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
            rel.append(relative_difference(t1, t2, floor=1e-12))  # inf on a non-finite torque (acs.checks)
    if not rel:
        raise SingularityError(f"{robot.name}: all {len(states)} sampled states are near a singularity of J_A "
                               "(cond > 1e3); nothing to compare")
    worst, median = float(np.max(rel)), float(np.median(rel))
    run.metrics.update({"samples": len(rel), "skipped_near_singular": skipped, "max_relative_difference": worst,
                        "median_relative_difference": median})
    if not within(worst, 1e-9):
        run.fail(f"τ_ID and τ_ND differ: max relative difference {fmt_difference(worst)}")
    run.compare("max relative |τ_ID − τ_ND|", worst, 0.0, "identical when J_A is square: Jᵀ Λ = B J_A⁻¹", 1e-9)
    run.print("τ_ID = B(q) J_A⁻¹ (a_x − J̇_A q̇) + C q̇ + g   (seed 002 eq. (1))",
              "τ_ND = J_Aᵀ (Λ a_x + μ + η),  Λ = (J_A B⁻¹ J_Aᵀ)⁻¹, μ = Λ(J_A B⁻¹ C q̇ − J̇_A q̇), η = Λ J_A B⁻¹ g   "
              "(eq. (8))",
              "With J_A square, J_Aᵀ Λ = B J_A⁻¹, so τ_ND = B J_A⁻¹ a_x + C q̇ − B J_A⁻¹ J̇_A q̇ + g = τ_ID.", "")
    run.table(Table.from_rows(["states", "skipped (cond J_A > 1e3)", "max rel. diff", "median rel. diff"],
                              [(len(rel), skipped, worst, median)], fmt="{:.3g}"))
    run.print("States near a singularity are skipped: there acs.dynamics.operational_space damps Λ and the two "
              "torques differ by design (the report's derivation assumes J⁻¹ exists).",
              "The report also concludes that both equal the *joint-space* inverse dynamics with a_q = K_p(q_d − q) "
              "− K_v q̇; that holds only for the structure τ = B a_q + C q̇ + g with a_q = J_A⁻¹(a_x − J̇_A q̇): the "
              "task-space gains act on x̃, not on q̃, so the closed loops differ (straight in x vs in q).")


# ------------------------------------------------------------------------------ seed 002 (b), (c)
#
# The report's text admits two readings of the law it ran for (b) and (c) (SEED002_AMBIGUITY, in the
# report's words, and SEED002_LAWS): "id", its eq. (1)–(2), and "pd", the heading of its results (with
# K_p = 157.9 N/m, K_v = 125.7 N s/m on the 250 kg arm). Both are run; which one gives the report's two
# identical tables (α = 0.1 and α = 1) is measured, not assumed. Their norm 0.0018 is no test of a reading:
# t* is solved so that the id reading's norm equals it.

#: the report's error table x_d − x per axis [m], identical for α = 0.1 and α = 1, as printed (0.0004, 0.0011,
#: −0.0014) but for the sign of z: its z row reads (x_d, x, error) = (−0.5, −0.4986, −0.0014) although the goal is
#: z = +0.5, consistent in itself with z's sign flipped; acs compares it with the flip undone (Z_SIGN_FLIP)
REPORT_TS_ERROR = (0.0004, 0.0011, 0.0014)
#: the report's final x per axis [m], z with the sign flip undone
REPORT_TS_X = (-0.5004, 0.4989, 0.4986)
Z_SIGN_FLIP = ("the report's z row (x_d, x, error) = (−0.5, −0.4986, −0.0014) has z's sign flipped (the goal is "
               "z = +0.5); compared with the flip undone: z = +0.4986, x_d − x = +0.0014")
#: norm of the report's error table for α = 0.1 and 1: ‖(0.0004, 0.0011, 0.0014)‖ = 0.0018 (4 decimals)
REPORT_ALPHA_NORM = round(math.sqrt(sum(e * e for e in REPORT_TS_ERROR)), 4)
#: error norms "of the report's size" [m]: half to twice its 1.8 mm (where the verdict looks for two equal tables)
REPORT_BAND = (0.5 * float(np.linalg.norm(REPORT_TS_ERROR)), 2.0 * float(np.linalg.norm(REPORT_TS_ERROR)))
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


def seed002_report_horizon(e0_norm: float, norm: float | None = None) -> float:
    """Time [s] at which the inverse-dynamics reading's error norm ``‖x̃(0)‖ f(t)`` equals ``norm``
    (default: the report's 0.0018 m); the report does not print its run's duration."""
    from scipy.optimize import brentq

    target = float(np.linalg.norm(REPORT_TS_ERROR)) if norm is None else float(norm)
    if not (0 < target < e0_norm):
        raise InputValueError(f"norm: must be in (0, ‖x̃(0)‖ = {e0_norm:.4g}) m, got {target:g}")
    unit = np.ones(1), np.zeros(1), SEED002_WN, SEED002_ZETA  # x̃(0) = 1, x̃̇(0) = 0
    return float(brentq(lambda t: float(second_order_response(*unit, np.array([t]))[0, 0]) * e0_norm - target,
                        0.0, 200.0, xtol=1e-10))


def _seed002_run(robot: Robot, alpha: float, t_final: float, dt: float, *, law: str = "pd",
                 t_report: float | None = None, run: Run | None = None) -> tuple[Result, dict[str, Any]]:
    """One run of seed 002 (b)/(c) with ``law`` ("id" or "pd") and motor damping b = α J_m (a run of
    ``run``, kept as ``<law>_alpha_<α>``, when given)."""
    if law not in SEED002_LAWS:
        raise InputValueError(f"law: expected one of {sorted(SEED002_LAWS)}, got {law!r}")
    q0 = irb_seed_start(robot)
    x_goal = np.array(IRB_SEED_GOAL[:3])
    kp, kv = SEED002_WN**2, 2 * SEED002_ZETA * SEED002_WN
    motors = MotorModel.from_robot(robot, alpha=alpha)
    if law == "pd":
        ctl: Any = tc.OperationalSpacePD(robot, kp, kv, gravity_compensation=True, task="position")
    else:
        ctl = tc.OperationalSpaceInverseDynamics(robot, kp, kv, task="position", armature=motors.reflected_inertia)
    kw: dict[str, Any] = {"q0": q0, "reference": PoseReference.at_rest(x_goal),
                          "t_final": t_final, "dt": dt, "name": f"{law}, alpha={alpha:g}"}
    plant = Plant(robot, motors=motors)
    res = simulate(plant, ctl, **kw) if run is None else run.sim(f"{law}_alpha_{alpha:g}", plant, ctl, stop=False, **kw)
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


@dataclass(frozen=True)
class Seed002Config:
    t_final: float | None = option(None, "duration", unit="s", positive=True)


@dataclass(frozen=True)
class MotorDampingConfig:
    alphas: tuple[float, ...] = option((0.1, 1.0, 10.0, 100.0), "values of α", unit="1/s", nonnegative=True)
    t_final: float | None = option(None, "duration", unit="s", positive=True)


def _seed002_setup(run: Run, title: str, t_final: float | None, default: float) -> tuple[Robot, float, NDArray, float]:
    """The IRB1600 (refused otherwise), the duration, x̃(0) and t*; prints the study's set-up."""
    robot = run.robot
    if robot.name != "irb1600":
        raise InputValueError(f"{run.name} reproduces the IRB1600 study (its poses and motors); use --robot irb1600")
    run.out.title = title
    q0 = irb_seed_start(robot)
    e0 = np.array(IRB_SEED_GOAL[:3]) - kin.pose_vector(robot, q0)[:3]  # q0: the IK of the initial pose
    t_rep = seed002_report_horizon(float(np.linalg.norm(e0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        goal_ik = ik(robot, kin.pose_from_position_euler(IRB_SEED_GOAL))
    run.print(
        f"start: seed 002's initial pose {vec(IRB_SEED_START, 4)} → q0 = {vec(q0, 4)} (closed-form IK, nearest zero)",
        f"goal: position {vec(IRB_SEED_GOAL[:3])} only (the report: 'you need not control the orientation'); "
        + "its full goal pose is "
        + ("reachable" if goal_ik else f"outside the joint limits (all {len(goal_ik.rejected)} solutions of its "
           "kinematics violate them)" if goal_ik.reason.startswith("outside joint limits")
           else f"not reachable ({goal_ik.reason})"),
        f"gains: ω_n = 4π, ζ = 5 → K_p = 16π² = {SEED002_WN**2:.4f}, K_v = 40π = {2 * SEED002_ZETA * SEED002_WN:.4f}; "
        "plant: rigid body + motors (armature r²J_m, damping r² α J_m)",
        "", SEED002_AMBIGUITY,
        f"  id: {SEED002_LAWS['id']}",
        f"  pd: {SEED002_LAWS['pd']}",
        "",
        f"The report does not print its run's duration. t* = {t_rep:.3f} s is when the inverse-dynamics reading's "
        f"closed loop x̃̈ + K_v x̃̇ + K_p x̃ = 0 brings ‖x̃‖ from ‖x̃(0)‖ = {np.linalg.norm(e0):.4f} m down to the "
        f"report's {np.linalg.norm(REPORT_TS_ERROR):.4f} m; both laws are shown at t* and at the end of the run. The "
        "id reading's norm at t* matches the report's by this construction (no evidence for either reading); "
        "its components and the α = 0.1 / α = 1 comparison are what is measured.", "")
    return robot, float(t_final if t_final is not None else 6.0 if run.quick else default), e0, t_rep


@register("seed002_ts_pd", "IRB1600: task-space law between the report's poses, α = 0.1 — both readings "
          "(inverse dynamics eq. (1)–(2), PD + g) (seed 002 (b))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002", config=Seed002Config,
          linear=_ts_pd("seed002_ts_pd", (0.1,), "Position task on a 6-joint arm: 3 null-space directions. Their "
                        "positions are neutral (3 poles at 0: any configuration with x(q) = x_goal is an equilibrium) "
                        "and their velocities are damped only by the motors' r² α J_m: the slow wrist motion of "
                        "seed002_motor_damping."))
def seed002_ts_pd(run: Run, cfg: Seed002Config) -> None:
    """Seed 002 (b): the end effector moved from (0.5, 1, 0.5) to (−0.5, 0.5, 0.5), position only,
    under both readings of the report's law (``id``: eq. (1)–(2); ``pd``: PD + g)."""
    robot, t_final, e0, t_rep = _seed002_setup(
        run, "Task-space control, α = 0.1, both readings of the report's law (seed 002 (b))", cfg.t_final, 20.0)
    dt = 2e-3
    runs = {law: _seed002_run(robot, 0.1, t_final, dt, law=law, t_report=t_rep, run=run)[1] for law in ("id", "pd")}
    goal = np.array(IRB_SEED_GOAL[:3])
    has_rep = all("error_at_report" in m for m in runs.values())
    # with an exact model (no motor damping) eq. (1)–(2) make the task error obey x̃̈ + K_v x̃̇ + K_p x̃ = 0; ω_n = 4π,
    # ζ = 5 make it overdamped (poles −ζω_n ± ω_n√(ζ² − 1) = −1.27 and −124.4 1/s): x̃ shrinks monotonically along
    # the straight line from the start to the goal
    pred = second_order_response(e0, np.zeros(3), SEED002_WN, SEED002_ZETA, np.array([t_rep]))[0]
    # the table: per axis, then the norm; each law's error x_d − x at t* (when the runs got there) and at the end
    columns = [Column("axis", [*"xyz", "‖·‖"]), Column("x_desired", [*goal, ""]),
               Column("report x", [*REPORT_TS_X, ""]),
               Column("report error", [*REPORT_TS_ERROR, float(np.linalg.norm(REPORT_TS_ERROR))])]
    for law, m in runs.items():
        columns += [Column(f"{law} error at t* = {t_rep:.2f} s",
                           [*m["error_at_report"], m["error_norm_at_report"]] if has_rep else [None] * 4),
                    Column(f"{law} error at {t_final:g} s", [*m["final_error"], m["final_error_norm"]])]
    columns.append(Column("id closed form at t*", [*pred, float(np.linalg.norm(pred))]))
    if has_rep:  # the comparisons: each law's error at t* beside the report's table
        for law, m in runs.items():
            for i, lab in enumerate("xyz"):
                run.compare(f"{law}: {lab}_d − {lab}(t* = {t_rep:.2f} s) [m]", float(m["error_at_report"][i]),
                            REPORT_TS_ERROR[i], f"{SEED002_LAW_SHORT[law]} at the time t* the inverse-dynamics loop "
                            "reaches the report's 1.8 mm" + ("; " + Z_SIGN_FLIP if lab == "z" else ""))
            run.compare(f"{law}: ‖x̃(t*)‖ [m]", float(m["error_norm_at_report"]), REPORT_ALPHA_NORM,
                        f"{SEED002_LAW_SHORT[law]}; the report's norm 0.0018"
                        + ("; t* is solved for it, so the id reading matches it by construction" if law == "id"
                           else ""))
    run.metrics.update({"laws": runs, "t_final": t_final, "dt": dt, "t_report": t_rep, "start_error": vec(e0, 6),
                        "id_prediction_at_report": vec(pred, 6)})
    for law in ("id", "pd"):
        _plot(run, f"ts_{law}", run.results[f"{law}_alpha_0.1"], (0, 1, 2),
              f"{SEED002_LAW_SHORT[law]} (seed 002 (b)), α = 0.1")
    run.table(Table(columns, fmt="{:.5f}", note=f"(errors x_d − x [m]; z row: {Z_SIGN_FLIP})"))
    id_rep = runs["id"].get("error_at_report", pred)
    run.print(
        f"id: the error follows the closed form to {max(abs(a - b) for a, b in zip(id_rep, pred)):.1e} m "
        f"at t*; ζ = 5 is overdamped, so x̃ shrinks along the start→goal line x̃(0) = {vec(e0, 4)} m without overshoot "
        f"and z stays at {goal[2]:g}. pd: K_p = 158 N/m on a 250 kg arm is a soft loop: after {t_final:g} s "
        f"‖x̃‖ = {runs['pd']['final_error_norm']:.3g} m (settling to 1 mm "
        f"{settling_text(runs['pd']['settling_1mm'], t_final)} s; "
        f"id {settling_text(runs['id']['settling_1mm'], t_final)} s).",
        "Neither reading reproduces the report's signs: its x = −0.5004 and y = 0.4989 lie beyond the goal (an "
        "overshoot the overdamped id loop cannot make from rest) and its z moved 1.4 mm (id keeps z = 0.5). Which law "
        "reproduces the report's *two identical* tables (α = 0.1 and 1) is measured by seed002_motor_damping.")


def _components(m: dict[str, Any]) -> str:
    """``(x, y, z)`` of a run's error at t* to 4 decimals, or a note that the run ended before t*."""
    e = m.get("error_at_report")
    return "(not reached: the run ends before t*)" if e is None else "(" + ", ".join(f"{x:.4f}" for x in e) + ")"


@register("seed002_motor_damping", "IRB1600: motor damping b = αJ under both readings of the report's task-space law "
          "(seed 002 (c))",
          robots=("irb1600",), group=GROUP, default_robot="irb1600", seed="002", config=MotorDampingConfig,
          linear=_ts_pd("seed002_motor_damping", (0.1, 1.0, 10.0, 100.0), "α moves only the velocity poles: viscous "
                        "damping vanishes at rest, so the equilibrium and the 3 neutral null-space positions (poles at "
                        "0) are the same for every α."))
def seed002_motor_damping(run: Run, cfg: MotorDampingConfig) -> None:
    """Seed 002 (c): error at t* and at the end, settling times, per α and per reading of the law;
    the verdict which reading makes the α = 0.1 and α = 1 tables identical, as the report prints them."""
    robot, t_final, e0, t_rep = _seed002_setup(run, "Motor damping b = αJ under both readings of the report's "
                                               "task-space law (seed 002 (c))", cfg.t_final, 30.0)
    alphas, dt, goal = list(cfg.alphas), 2e-3, np.array(IRB_SEED_GOAL[:3])
    rows_t: list[tuple[Any, ...]] = []
    per: dict[str, dict[str, Any]] = {}
    for law in ("id", "pd"):
        per[law] = {}
        for a in alphas:
            res, m = _seed002_run(robot, a, t_final, dt, law=law, t_report=t_rep, run=run)
            per[law][f"{a:g}"] = m
            rows_t.append((law, f"{a:g}", m["reflected_damping"][0], m.get("error_at_report"),
                           m.get("error_norm_at_report"), m["final_error_norm"],
                           settling_text(m["settling_2pct"], t_final), settling_text(m["settling_1mm"], t_final),
                           m["wrist_travel"]))
            _plot(run, f"{law}_alpha_{a:g}", res, (0, 1, 2), f"{SEED002_LAW_SHORT[law]}, motor damping α = {a:g}")
    # the verdict: the α = 0.1 and α = 1 tables, as the report prints them (identical to 4 decimals, norm 0.0018)
    verdict: dict[str, Any] = {}
    if "0.1" in per["id"] and "1" in per["id"]:
        for law in ("id", "pd"):
            ma, mb = per[law]["0.1"], per[law]["1"]
            d_rep = (float(np.max(np.abs(np.subtract(ma["error_at_report"], mb["error_at_report"]))))
                     if "error_at_report" in ma else None)
            verdict[law] = {"difference_at_report": d_rep, "min_difference_report_size": closest_error_difference(
                                run.results[f"{law}_alpha_0.1"], run.results[f"{law}_alpha_1"], goal, REPORT_BAND),
                            "norms_at_report": [ma.get("error_norm_at_report"), mb.get("error_norm_at_report")],
                            "reproduces": bool(d_rep is not None and d_rep < SAME_TO_4_DECIMALS)}
    run.metrics.update({"alphas": alphas, "t_final": t_final, "dt": dt, "t_report": t_rep, "runs": per,
                        "verdict": verdict})
    for law in per:
        for k, m in per[law].items():
            if "error_norm_at_report" in m:
                run.compare(f"{law}, α = {k}: ‖x̃(t* = {t_rep:.2f} s)‖ [m]", m["error_norm_at_report"],
                            REPORT_ALPHA_NORM if k in ("0.1", "1") else None,
                            f"{SEED002_LAW_SHORT[law]}; report: the same errors (0.0004, 0.0011, 0.0014) for α = 0.1 "
                            "and 1, norm 0.0018" + ("; t* is solved so that the id reading's α = 0.1 norm is 0.0018: "
                                                    "matching it is by construction, not a finding" if law == "id"
                                                    else ""))
    for law, v in verdict.items():
        if v["difference_at_report"] is not None:
            run.compare(f"{law}: max |table(α = 0.1) − table(α = 1)| at t* [m]", v["difference_at_report"], 0.0,
                        "the report prints the two tables identical to 4 decimals (< 5e-5 apart)", SAME_TO_4_DECIMALS)
    run.table(Table.from_rows(["law", "α [1/s]", "r²αJ_m J1 [N m s/rad]", "x̃(t*) [m]", "‖x̃(t*)‖",
                               f"‖x̃({t_final:g} s)‖", "t_s 2 % [s]", "t_s 1 mm [s]", "wrist travel [rad]"], rows_t,
                              fmt="{:.4g}"))
    if verdict:
        run.print("Which reading gives the report's finding, the same table for α = 0.1 and α = 1 (printed (0.0004, "
                  "0.0011, 0.0014) with z's sign flip undone, norm 0.0018)?")
        run.table(Table.from_rows(
            ["law", "max |Δ table| at t* [m]", "min over t of max |Δ table|, both ‖x̃‖ in 0.9–3.6 mm [m]",
             "‖x̃(t*)‖ α = 0.1 / 1", "same to 4 decimals"],
            [(law, v["difference_at_report"], "never" if v["min_difference_report_size"] is None
              else v["min_difference_report_size"], " / ".join("—" if x is None else f"{x:.4f}"
                                                              for x in v["norms_at_report"]), v["reproduces"])
             for law, v in verdict.items()], fmt="{:.2g}"), blank=False)
        winners = [law for law, v in verdict.items() if v["reproduces"]]
        run.print("verdict: " + (f"the {', '.join(SEED002_LAW_SHORT[w] for w in winners)} reading gives the same "
                                 "table for α = 0.1 and α = 1" if winners else "neither reading gives the same table "
                                 "for α = 0.1 and α = 1")
                  + " (to 4 decimals at t*) — the one finding reproduced; the norm ≈ 0.0018 m holds by construction "
                    "(t* is solved for it), and the components " + _components(per["id"]["0.1"])
                  + " of the id reading are not the report's (0.0004, 0.0011, 0.0014) (see seed002_ts_pd).", "")
    run.print(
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
        "(The runs record the limit violations as warnings but do not stop the joints there — Plant(limits=\"stop\") "
        "would: the wrist travel column shows how far the wrist turns.)")
