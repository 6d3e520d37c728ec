"""Joint-space control: homeworks 6, 7, 8 (seed 000), seed 001 §4.1–4.2 and seed 002's first two sections.

Each experiment simulates the report's runs, prints the report's table (steady-state error per
joint, numerical beside the theoretical prediction), writes PNG plots (q and q_d, error and τ per
joint; θ̂ for adaptive control) and returns its metrics and the comparisons with the reports'
printed numbers (``published.json``). Set points, gains and plants:
[`acs.experiments.scenarios`][acs.experiments.scenarios].

=================  =====================================================================  ==========
name               what                                                                   seed
=================  =====================================================================  ==========
``hw6``            PD, PD + g(q), PD + g(q_d), PD + g with a noisy reference              000 §6
``hw7``            JS inverse dynamics: double integrators, wrong B/n, 0.95 g, ωn sweep    000 §7
``hw8``            Slotine–Li adaptive control (link1; an arm through the regressor)      000 §8
``seed001_joint``  the RPR's PD + g (g′, g(q_d), tracking), inverse dynamics (off)        001 §4.1–4.2
``seed002_ijc``    IRB1600: independent joint control vs PD + g, the report's states      002 (a)–(c)
``seed002_jsid``   IRB1600: IK of the goal poses; PD + g, quintic, inv. dyn., 0.95 g      002 (a)–(e)
=================  =====================================================================  ==========
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from .. import linear as lin
from .. import plotting
from .. import trajectory as tr
from ..control import joint as jc
from ..control.adaptive import ArmRegressor, Link1Regressor, SlotineLi, excitation
from ..control.base import Reference, State
from ..errors import InputValueError
from ..ik import ik_branches
from ..linear import Analysis, pole_spread
from ..loop import largest_stable
from ..response import decay_rate, step_settling_time
from ..robot import Robot
from ..sim import Plant, Result, simulate
from ..user_law import load_law, user_loop
from . import Column, NoConfig, Run, Table, option, published, register
from . import scenarios as scn
from ._run import QUICK_FIGURES
from .scenarios import (
    HW6_TARGETS,
    HW6_WN,
    HW6_WN_OTHER,
    IRB_SEED_GOAL,
    IRB_SEED_START,
    hw6_loops,
    hw7_loops,
    ijc_loops,
    jsid_loops,
)

# ----------------------------------------------------------------------------- helpers


def _start(run: Run, title: str, joints: int | None = None, study: str = "") -> Robot:
    """The run's robot (of ``joints`` joints when the study needs them), this module's figure rules
    (at most `QUICK_FIGURES` in a --quick run; a diverged run's tracking figure) and its title."""
    robot = run.robot
    if joints is not None and robot.nv != joints:
        raise InputValueError(f"{run.name}: {study}, {robot.name} has {robot.nv} joints")
    run.out.title = title
    run.quick_figures = QUICK_FIGURES
    run.on_diverged = lambda r, key, res: _tracking_figures(r, key, [res], [key], f"{key} (diverged)")
    return robot


def _set_point(run: Run, fallback: ArrayLike) -> NDArray[np.float64]:
    """``--q``, else the arm's hw6 set point (`HW6_TARGETS`), else ``fallback``."""
    q = run.q
    q_d = run.robot.check_q(q if q is not None else HW6_TARGETS.get(run.robot.name, fallback), "q_d")
    run.robot.warn_limits(q_d, "q_d")
    return q_d


def _gain(value: tuple[float, ...] | None, default: NDArray[np.float64], n: int, name: str) -> NDArray[np.float64]:
    """A ``--kp``/``--kd`` override (one gain or one per joint), else ``default``."""
    return default if value is None else jc.check_gain(value if len(value) > 1 else value[0], n, name)


def _joints(robot: Robot) -> Column:
    """The first column of a per-joint table: J1, J2, …"""
    return Column("joint", [f"J{i + 1}" for i in range(robot.nv)])


def _units(robot: Robot) -> tuple[str, str, str]:
    """The units of a joint's coordinate, stiffness and effort: revolute (rad, N m/rad, N m), prismatic
    (m, N/m, N), or both (``rad | m``) for an arm with both kinds."""
    kinds = set(robot.joint_types)
    if kinds == {"revolute"}:
        return "rad", "N m/rad", "N m"
    if kinds == {"prismatic"}:
        return "m", "N/m", "N"
    return "rad | m", "N m/rad | N/m", "N m | N"


def _limit_warnings(robot: Robot, q_i: NDArray[np.float64], q_f: NDArray[np.float64], prefix: str = "",
                    note: str = "", tol: float = 1e-6) -> list[str]:
    """One message per joint of the start ``q_i`` and of the goal ``q_f`` beyond its limits by more than
    ``tol`` (the reports print π as 3.1415927, a hair above the limit ±π: that is not a violation),
    ending in ``— this holds <note>`` when a note is given."""
    tail = f" — this holds {note}" if note else ""
    return [f"{robot.name}: {prefix}{name}[{i}] = {q[i]:.4f} is beyond joint {i + 1}'s limits [{robot.lower[i]:.4f}, "
            f"{robot.upper[i]:.4f}] (the run does not stop there: Plant(limits=\"stop\") would){tail}"
            for name, q in (("q_initial", q_i), ("q_final", q_f))
            for i in np.flatnonzero(~robot.within_limits(q, tol=tol))]


def _tracking_figures(run: Run, key: str, results: Sequence[Result], labels: Sequence[str], title: str) -> None:
    """One [`acs.plotting.joint_tracking`][acs.plotting.joint_tracking] figure per run not drawn yet (q and q_d, e, τ
    per joint)
    and, for several runs, [`acs.plotting.compare`][acs.plotting.compare] overlays of q and of the error."""
    title = plotting.run_title(run.name, run.robot.name, title)
    drawn: set[int] = run.__dict__.setdefault("_tracked", set())
    many = len(results) > 1
    for res, lab in zip(results, labels, strict=True):
        if id(res) not in drawn:
            drawn.add(id(res))
            what = f"{title}; this run: {lab}" if many else title
            slug = "".join(c if c.isalnum() else "_" for c in lab).strip("_").lower() or "run"
            run.figure(f"{key}__{slug}" if many else key,
                       lambda r=res, s=what: plotting.joint_tracking(r, title=s))
    if many:
        rs, ls = list(results), list(labels)
        run.figure(f"{key}__compare_q", lambda: plotting.compare(rs, ls, quantity="q", title=title))
        run.figure(f"{key}__compare_error", lambda: plotting.compare(rs, ls, quantity="error", reference=False,
                                                                     title=title))


def _rms(e: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per joint (column): the root mean square of ``e``."""
    return np.sqrt(np.mean(e**2, axis=0))


def _user_law(run: Run, loops: dict[str, Any], key: str, t_step: float) -> bool:
    """With ``--controller``: the user's law in place of the course's in loop ``key`` of the homework
    (`acs.user_law.user_loop`), simulated beside it — the final error, the settling time and the
    peak torque of both, the same plots and the plant's limit checks; False without ``--controller``."""
    if run.opts.controller is None:
        return False
    robot = run.robot
    law = load_law(run.opts.controller)
    course = loops[key]
    lp = user_loop(course, law, run.opts.params)
    tm = lp.timing
    r_u = run.sim("user", lp.plant, lp.controller(), reference=lp.reference, q0=lp.q0, v0=lp.v0,
                  t_final=tm.t_final, dt=tm.dt, name=law.name)
    r_c = run.sim(key, course.plant, course.controller(), reference=course.reference, q0=course.q0, v0=course.v0,
                  t_final=tm.t_final, dt=tm.dt)
    u, _, tu = _units(robot)
    run.print(f"robot {robot.name}: your law {law.label}, parameters "
              + (", ".join(f"{k} = {v!r}" for k, v in lp.params.items()) or "none"),
              f"on the loop {course.name!r} of {run.name} ({course.label}): {course.note}",
              f"dt = {tm.dt:g} s (RK4, torque held), horizon {tm.t_final:g} s", "")
    run.table(Table([_joints(robot),
                     Column("e yours", r_u.final_error(), unit=u, key="error_user"),
                     Column(f"e {key}", r_c.final_error(), unit=u, key=f"error_{key}"),
                     Column("t_s yours", step_settling_time(r_u.t, r_u.q_ref - r_u.q, t_step), unit="s",
                            key="settling_time_user"),
                     Column(f"t_s {key}", step_settling_time(r_c.t, r_c.q_ref - r_c.q, t_step), unit="s",
                            key=f"settling_time_{key}"),
                     Column("max|τ| yours", np.max(np.abs(r_u.tau), axis=0), unit=tu, key="peak_tau_user"),
                     Column(f"max|τ| {key}", np.max(np.abs(r_c.tau), axis=0), unit=tu, key=f"peak_tau_{key}")],
                    title=f"Your law beside the course's ({course.label}): e = q_d − q(t_final), 2 % settling time "
                          "and peak torque"))
    run.metrics.update({"controller": law.spec, "user_params": dict(lp.params), "q_d": lp.held_reference().q})
    _tracking_figures(run, "user", [r_u, r_c], [law.name, course.label], f"your law {law.name} vs {course.label}")
    return True


# ============================================================================ hw6: PD laws


# ----------------------------------------------------------------------------- linear analyses (acs linear)


def hw6_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear hw6``: hw6's PD loops at their rest points, and the PD + g boundary in ωn."""
    loops = scn.hw6_loops(robot)
    lp = loops["pd_gravity"]
    q_d, wn, dt = np.asarray(lp.held_reference().q, dtype=float), lp.params["wn"], lp.timing.dt
    kp = lp.controller().kp
    an = Analysis("hw6", robot.name, boundary_loop=lp)
    an.add_loop(lp)
    try:
        e = q_d - loops["pd"].rest()
        an.add_loop(loops["pd"], f"at rest where Kp e = g(q_d − e), e = {np.round(e, 5).tolist()}")
    except InputValueError as exc:
        an.notes.append(f"PD without g: no equilibrium near q_d ({exc})")
    c = an.add_loop(loops["pd_gravity_qd"]).lin
    lam = float(np.linalg.eigvalsh(np.diag(kp) + dyn.gravity_stiffness(robot, q_d)).min())
    J = "(B_ii(q_d) + r²J_m)" if lp.plant.motors is not None else "B_ii(q_d)"
    an.notes.append(f"hw6's condition: smallest eigenvalue of Kp + ∂g/∂q(q_d) = {lam:.5g} "
                    f"({'> 0' if lam > 0 else '< 0'}); the linear model of PD + g(q_d): max Re λ = "
                    f"{np.max(c.poles.real):.5g} ({'stable' if lin.is_stable(c, discrete=False) else 'unstable'})"
                    f"; ωn = {wn:g} rad/s, Kp = ωn² {J}, Kd = 2 ωn {J}, dt = {dt:g} s")
    return an


def hw7_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear hw7``: hw7's inverse-dynamics loops, and the exact model's boundary in ωn."""
    loops = scn.hw7_loops(robot)
    lp = loops["nominal"]
    wn, dt = lp.params["wn"], lp.timing.dt
    an = Analysis("hw7", robot.name, boundary_loop=lp)
    an.add_loop(lp)
    try:
        an.add_loop(loops["wrong_matrices"], "at its offset equilibrium")
    except InputValueError as exc:
        an.notes.append(f"wrong matrices: no equilibrium near q_d ({exc})")
    an.add_loop(loops["gravity_0.95"], "at its offset equilibrium")
    w_max = largest_stable(lp, "wn", tol=1e-6)
    an.boundary = {"what": "largest stable ωn of the exact inverse dynamics", "value": w_max, "dt": dt}
    an.notes.append(f"ωn = {wn:g} rad/s, ζ = 1 (Kp = ωn², Kd = 2ωn): the exact model's poles are the double "
                    f"integrators' −ωn; the sampled loop is the ZOH double integrator with its boundary at "
                    f"ωn·dt = {w_max * dt:.5g}")
    return an


def ijc_linear(robot: Robot, quick: bool) -> Analysis:
    """``acs linear seed002_ijc``: the loops, per-joint transfer functions and the pole spread."""
    loops = scn.ijc_loops(scn.irb_with_motors(robot))
    lp = loops["independent_joint"]
    plant, ctrl, dt, wn = lp.plant, lp.controller(), lp.timing.dt, lp.params["wn"]
    q_f = np.asarray(lp.held_reference().q, dtype=float)
    an = Analysis("seed002_ijc", robot.name, boundary_loop=lp)
    an.add_loop(lp, lp.note)
    an.add_loop(loops["pd_gravity"])
    an.loops = lin.joint_loops(plant, ctrl, lp.rest(), dt=dt)
    an.spread = pole_spread(robot, plant, wn=wn, q_design=q_f, samples=12 if quick else 60, dt=dt)
    an.notes.append("The design: each joint's J_eff s² + K Kv s + K Kp = J_eff (s + ωn)², ωn = 10π; the full "
                    "linearization adds the inertia coupling, the gravity stiffness ∂g/∂q and ∂Kp/∂q · e (gains "
                    "updated at q while the arm sags by e).")
    return an


def jsid_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear seed002_jsid``: each declared loop at its rest point."""
    loops = scn.jsid_loops(scn.irb_with_motors(robot))
    an = Analysis("seed002_jsid", robot.name)
    for lp in loops.values():
        an.add_loop(lp, lp.note)
    return an


def seed001_joint_linear(robot: Robot, _quick: bool) -> Analysis:
    """``acs linear seed001_joint``: the set-point loops of seed 001 §4.1 at their rest points (the
    tracking loops follow a sinusoid: no rest point to linearize at)."""
    loops = scn.seed001_joint_loops(robot)
    an = Analysis("seed001_joint", robot.name)
    for key in ("pd_gravity", "pd_gravity_qd"):
        an.add_loop(loops[key])
    try:
        an.add_loop(loops["pd_gravity_wrong"], "at rest where Kp e = 0.2 g(q_d − e)")
    except InputValueError as exc:
        an.notes.append(f"PD + g′: no equilibrium near q_d ({exc})")
    return an


@dataclass(frozen=True)
class Hw6Config:
    """The PD design (ωn, or the gains themselves) and the reference noise."""

    wn: float | None = option(None, "closed-loop natural frequency ωn", unit="rad/s", positive=True)
    kp: tuple[float, ...] | None = option(None, "proportional gains (one or per joint)")
    kd: tuple[float, ...] | None = option(None, "derivative gains (one or per joint)")
    noise: float = option(0.01, "σ of the reference noise", unit="rad", nonnegative=True)


@register("hw6", "Joint-space PD: with g(q), without g, with constant g(q_d), with a noisy reference",
          robots=("rrr", "rpr", "irb1600"), group="joint control", config=Hw6Config, loops=hw6_loops,
          linear=hw6_linear, sweep=scn.HW6_SWEEP)
def hw6(run: Run, cfg: Hw6Config) -> None:
    """Seed 000 §6: step at t = 1 s from the home pose to a set point, PD gains from ``--wn``
    (default 4 rad/s, deliberately low as in the report) or ``--kp/--kd``. With ``--controller`` the
    user's law runs in the loop of PD + g(q) beside it instead (`_user_law`)."""
    robot = _start(run, "Joint-space PD control with and without gravity compensation")
    n, q0 = robot.nv, robot.home()
    q_d = _set_point(run, robot.random_q(np.random.default_rng(6), margin=0.3))
    wn = cfg.wn if cfg.wn is not None else HW6_WN.get(robot.name, HW6_WN_OTHER)
    loops = hw6_loops(robot, q_d=q_d, wn=wn, quick=run.quick, noise=cfg.noise)
    plant = loops["pd_gravity"].plant
    arm = plant.motors.reflected_inertia if plant.motors is not None else None
    kp, kd = jc.decoupled_pd_gains(robot, q_d, wn, armature=arm)
    kp, kd = _gain(cfg.kp, kp, n, "kp"), _gain(cfg.kd, kd, n, "kd")
    if cfg.kp is not None or cfg.kd is not None:
        loops = {key: lp.with_params(kp=kp, kd=kd) for key, lp in loops.items()}
    if _user_law(run, loops, "pd_gravity", 1.0):
        return
    t_step, t_final, dt = 1.0, loops["pd_gravity"].timing.t_final, loops["pd_gravity"].timing.dt
    r_g, r_pd, r_gd, r_noise = [run.sim(key, lp.plant, lp.controller(), reference=lp.reference, q0=lp.q0,
                                        t_final=lp.timing.t_final, dt=lp.timing.dt) for key, lp in loops.items()]

    try:
        e_pd_theory = jc.pd_steady_state_error(robot, kp, q_d)
    except InputValueError as exc:  # no equilibrium near q_d (gains too low for the arm): the runs still stand
        warnings.warn(f"hw6: no steady-state prediction for the PD without g ({exc}); its column shows —",
                      stacklevel=2)
        e_pd_theory = None
    e_pd = r_pd.final_error()
    after = r_noise.t >= t_step + 3.0  # the noisy run beside the clean one (the same time grid) after the transient
    lam_qd = float(np.linalg.eigvalsh(np.diag(kp) + dyn.gravity_stiffness(robot, q_d)).min())
    zero = np.zeros(n)
    b_txt = "(B_ii(q_d) + r²J_m)" if arm is not None else "B_ii(q_d)"
    run.print(f"robot {robot.name}: step at t = {t_step:g} s from q0 = {np.round(q0, 4).tolist()} to "
              f"q_d = {np.round(q_d, 4).tolist()}; Kp = ωn² {b_txt}, Kd = 2 ωn {b_txt}, ωn = {wn:g} rad/s"
              if cfg.kp is None else f"robot {robot.name}: Kp = {kp.tolist()}, Kd = {kd.tolist()}",
              f"dt = {dt:g} s (RK4, torque held), horizon {t_final:g} s; plant: "
              + ("rigid body + the motors' reflected inertia r²J_m, friction zero" if arm is not None else
                 "rigid body"),
              "")
    u, ku, tu = _units(robot)
    run.table(Table([_joints(robot), Column("Kp", kp, unit=ku, key="kp"),
                     Column("PD+g(q)", r_g.final_error(), unit=u, key="error_pd_gravity"),
                     Column("theory", zero, unit=u),
                     Column("PD (no g)", e_pd, unit=u, key="error_pd"),
                     Column("theory*", [None] * n if e_pd_theory is None else e_pd_theory, unit=u),
                     Column("PD+g(q_d)", r_gd.final_error(), unit=u, key="error_pd_gravity_qd"),
                     Column("theory", zero, unit=u)],
                    title="Steady-state error e = q_d − q(t_final)",
                    note="  * the solution of Kp e = g(q_d − e) (Newton)"))
    run.print(f"PD + g(q_d) holds q_d iff Kp + ∂g/∂q(q_d) > 0: its smallest eigenvalue is {lam_qd:.4g} "
              f"({'stable' if lam_qd > 0 else 'NOT stable: the arm settles elsewhere'})", "")
    run.table(Table([_joints(robot),
                     Column("max diff", np.max(np.abs(r_g.q - r_gd.q), axis=0), unit=u,
                            key="transient_difference_g_vs_gqd"),
                     Column("t_s g(q)", step_settling_time(r_g.t, r_g.q_ref - r_g.q, t_step), unit="s",
                            key="settling_time_g"),
                     Column("t_s g(q_d)", step_settling_time(r_gd.t, r_gd.q_ref - r_gd.q, t_step), unit="s",
                            key="settling_time_gqd")],
                    title="Transient: max |q_g(q) − q_g(q_d)| and the 2 % settling time after the step"))
    run.table(Table([_joints(robot), Column("RMS dq", _rms(r_noise.q[after] - r_g.q[after]), unit=u,
                                                    key="noise_rms_deviation"),
                     Column("RMS dtau", _rms(r_noise.tau[after] - r_g.tau[after]), unit=tu,
                            key="noise_rms_torque")],
                    title=f"Noisy reference (σ = {cfg.noise:g} rad, held 10 ms, seed 6): RMS deviation from the "
                    "noise-free run and RMS extra torque after the transient"))
    run.print("Before the step (t < 1 s) the PD without g lets the gravity-loaded joints fall (q_d = q0 there).")
    run.metrics.update({
        "q_d": q_d, "kd": kd, "wn": wn, "armature": arm, "error_pd_theory": e_pd_theory,
        "max_abs_error_pd_vs_theory": None if e_pd_theory is None else float(np.max(np.abs(e_pd - e_pd_theory))),
        "min_eig_kp_plus_dg": lam_qd, "noise_sigma": cfg.noise})
    _tracking_figures(run, "pd_gravity", [r_g], ["PD+g(q)"], "PD + g(q)")
    _tracking_figures(run, "pd_no_gravity", [r_pd], ["PD"], "PD without gravity compensation")
    _tracking_figures(run, "pd_g_vs_gqd", [r_g, r_gd], ["g(q)", "g(q_d)"], "PD + g(q) vs PD + g(q_d)")
    _tracking_figures(run, "pd_gravity_noise", [r_noise], ["noisy q_d"], "PD + g(q) with a noisy reference")


# ============================================================================ hw7: inverse dynamics

HW7_WN_SWEEP = (2.0, 5.0, 10.0, 20.0, 50.0)


@dataclass(frozen=True)
class Hw7Config:
    wn: float = option(10.0, "ωn of the outer loop", unit="rad/s", positive=True)
    zeta: float = option(1.0, "damping ratio", nonnegative=True)


@register("hw7", "Joint-space inverse dynamics: double integrators, wrong B and n, 0.95 g, settling time vs torque",
          robots=("rrr", "rpr", "irb1600"), group="joint control", config=Hw7Config, loops=hw7_loops,
          linear=hw7_linear, sweep=scn.HW7_SWEEP)
def hw7(run: Run, cfg: Hw7Config) -> None:
    """Seed 000 §7 (+ seed 002 (e)): a step from home to the hw6 set point at t = 0. With ``--controller``
    the user's law runs in the loop of the exact inverse dynamics beside it instead (`_user_law`)."""
    robot = _start(run, "Joint-space inverse dynamics control")
    n, q0 = robot.nv, robot.home()
    q_d = _set_point(run, q0 + 0.3)
    wn, zeta = cfg.wn, cfg.zeta
    kp, kd = jc.critically_damped_gains(np.full(n, wn), zeta)
    loops = hw7_loops(robot, q_d=q_d, wn=wn, zeta=zeta, quick=run.quick)
    if _user_law(run, loops, "nominal", 0.0):
        return
    dt, t_final = loops["nominal"].timing.dt, loops["nominal"].timing.t_final
    plant = loops["nominal"].plant  # the IRB1600 with its rotors (r²J_m); the controllers model them too
    arm = plant.motors.reflected_inertia if plant.motors is not None else None
    common: dict[str, Any] = dict(q0=q0, reference=loops["nominal"].reference, dt=dt)
    ctrl = loops["nominal"].controller()
    r_nom = run.sim("nominal", plant, ctrl, t_final=t_final, **common)
    e_sim = r_nom.q_ref - r_nom.q
    e_cont = jc.second_order_error(r_nom.t, q_d - q0, np.zeros(n), kp, kd)
    e_zoh = jc.zoh_double_integrator(r_nom.t, q_d - q0, np.zeros(n), kp, kd, dt)
    # y = q̈ at every sample (seed 000 §7.5's check of the double integrators)
    y = np.array([ctrl.outer_loop(State(r_nom.q[k], r_nom.v[k]), Reference(r_nom.q_ref[k], r_nom.v_ref[k], a))
                  for k, a in enumerate(r_nom.a_ref)])
    acc_dev = float(np.max(np.abs(r_nom.a - y)))

    # wrong matrices (seed 000 §7.4) and the 5 % gravity underestimate (seed 002 (e))
    wrong = loops["wrong_matrices"]
    r_wrong = run.sim("wrong_matrices", wrong.plant, wrong.controller(), t_final=wrong.timing.t_final, **common)
    try:
        e_wrong_th = jc.inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.2, mass_matrix_scale=0.1,
                                                     armature=arm)
        wrong_note = "  the offset is 8 (B Kp)⁻¹ g at q_ss: B × 0.1 divides the loop gain by 10."
    except InputValueError:
        e_wrong_th = np.full(n, np.nan)
        wrong_note = ("  no equilibrium near q_d: Kp e = 8 B⁻¹ g(q_d − e) has no solution close to the target "
                      "(the arm is not held there; compare the plot)")
    g95 = loops["gravity_0.95"]
    r_95 = run.sim("gravity_0.95", g95.plant, g95.controller(), t_final=g95.timing.t_final, **common)
    e_95 = r_95.final_error()
    e_95_exact, e_95_first = (jc.inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.95, exact=exact,
                                                                 armature=arm) for exact in (True, False))

    # settling time vs peak torque (seed 000 §7.1, last question)
    sweep = []
    for w in HW7_WN_SWEEP:
        if w * dt > 0.5:
            continue
        r = simulate(plant, loops["nominal"].controller(wn=w, zeta=1.0),
                     t_final=max(1.0 if run.quick else 2.0, round(10.0 / w / dt) * dt), name=f"wn={w:g}", **common)
        sweep.append({"wn": w, "settling_theory": 5.8339 / w,
                      "settling_sim": float(np.max(step_settling_time(r.t, r.q_ref - r.q))),
                      "peak_tau": np.max(np.abs(r.tau), axis=0)})

    run.print(f"robot {robot.name}: step from q0 = {np.round(q0, 4).tolist()} to q_d = {np.round(q_d, 4).tolist()}, "
              f"Kp = ωn² = {kp[0]:g}, Kd = 2 ζ ωn = {kd[0]:g} (ωn = {wn:g} rad/s, ζ = {zeta:g}), dt = {dt:g} s",
              "plant and controller model: rigid body + the motors' reflected inertia r²J_m, friction zero"
              if arm is not None else "plant: rigid body (+ URDF damping, modelled by the controller)", "")
    u = _units(robot)[0]
    run.table(Table([_joints(robot),
                     Column("max|Δ| cont.", np.max(np.abs(e_sim - e_cont), axis=0), unit=u, key="max_dev_continuous"),
                     Column("max|Δ| ZOH", np.max(np.abs(e_sim - e_zoh), axis=0), unit=u, key="max_dev_zoh")],
                    title="Nominal model: simulated e(t) vs the double integrators ë + Kd ė + Kp e = 0",
                    note="  continuous: differs by O(dt) (the torque is held over each period); ZOH: the exact "
                    f"sampled double integrator. At every sample q̈ = y to {acc_dev:.1e}."))
    run.table(Table([_joints(robot), Column("e sim", r_wrong.final_error(), unit=u, key="error_wrong_matrices"),
                     Column("e theory", e_wrong_th, unit=u, key="error_wrong_matrices_theory")],
                    title="Wrong matrices (B × 0.1, n = C q̇ + g × 0.2): steady offset vs Kp e = (0.8 / 0.1) B⁻¹ g",
                    note=wrong_note))
    rel = [(e - f) / f if abs(f) > 1e-12 else 0.0 for e, f in zip(e_95, e_95_first, strict=True)]
    run.table(Table([_joints(robot), Column("e sim", e_95, unit=u, key="error_0.95g"),
                     Column("exact", e_95_exact, unit=u, key="error_0.95g_exact"),
                     Column("1st order", e_95_first, unit=u, key="error_0.95g_first_order"),
                     Column("rel. diff", rel, unit="1")],
                    title="Gravity underestimated by 5 % (ĝ = 0.95 g): steady offset vs (B Kp)⁻¹ · 0.05 g",
                    note="  not zero: 0.95 g leaves the offset above, small because Kp = ωn² is large."))
    run.table(Table.from_rows(["ωn", "t_s theory", "t_s sim", *[f"max|τ{i + 1}|" for i in range(n)]],
                              [[s["wn"], s["settling_theory"], s["settling_sim"], *s["peak_tau"]] for s in sweep],
                              units=["rad/s", "s", "s",
                                     *["N" if k == "prismatic" else "N m" for k in robot.joint_types]],
                              title="Settling time (2 %) vs peak torque, critically damped, step of the same size",
                              note="  t_s = 5.83 / ωn; the peak torque grows as ωn² (B Kp e0 at t = 0): halving t_s "
                              "costs 4× the torque."))
    run.metrics.update({"q_d": q_d, "wn": wn, "zeta": zeta, "dt": dt, "armature": arm, "max_acc_minus_y": acc_dev,
                        "sweep": sweep})
    _tracking_figures(run, "nominal", [r_nom], ["nominal"], "Inverse dynamics, nominal model")
    _tracking_figures(run, "wrong_matrices", [r_nom, r_wrong], ["nominal", "B×0.1, n×0.2"],
                      "Inverse dynamics with wrong matrices")
    _tracking_figures(run, "gravity_095", [r_nom, r_95], ["nominal", "0.95 g"], "Inverse dynamics, 0.95 g")
    run.figure("double_integrator", lambda: plotting.double_integrator(
        r_nom.t, e_sim, e_cont, e_zoh, title=plotting.run_title(
            run.name, robot.name, "inverse dynamics = double integrators (simulated error vs the closed-loop model)"),
        units=["m" if k == "prismatic" else "rad" for k in robot.joint_types]))


# ============================================================================ hw8: adaptive control

#: seed 000 hw8 does not print A, ω, nor the gains: acs's choices
HW8 = {"A": 1.0, "omega": 2.0, "kd": 100.0, "lam": 5.0, "rate": 0.2, "square_A": 2.0, "square_P": 4.0,
       "pe_offset": math.pi / 2}

#: the hw8 cases in words (figure titles): the reference and the initial estimate θ̂(0)
_HW8_REFS = {"sinusoid": "sinusoid q_d", "square": "square-wave q̈_d", "pe": "offset sinusoid (PE)"}
_THETA0 = {"zero": "θ̂(0) = 0", "0.7": "θ̂(0) = 0.7 θ"}


def _slotine_li(run: Run, key: str, label: str, plant: Plant, ctrl: SlotineLi, theta: NDArray[np.float64],
                window: float, sel: Sequence[int] | None = None, **sim: Any) -> tuple[Result, Any, Any, Any]:
    """One Slotine–Li run ``key`` and its figures (tracking; θ̂ of the parameters ``sel``, default all):
    the result, the θ̂ log (t, θ̂) and per joint the largest |e| over the first and the last ``window``
    seconds (shape (2, n))."""
    res = run.sim(key, plant, ctrl, **sim)
    tt, TH = ctrl.theta_log
    first, last = res.t <= window, res.t >= res.t[-1] - window
    e_max = np.array([np.max(np.abs(res.q_ref[k] - res.q[k]), axis=0) for k in (first, last)])
    _tracking_figures(run, key, [res], [key], f"Slotine–Li adaptive control, {label}")
    idx = list(range(len(theta))) if sel is None else list(sel)
    names, units = [ctrl.regressor.names[i] for i in idx], [ctrl.regressor.units[i] for i in idx]
    what = "θ̂" if sel is None else "θ̂ (masses and friction)"
    run.figure(f"{key}_theta", lambda: plotting.parameters(
        tt, TH[:, idx], theta[idx], names, units=units,
        title=plotting.run_title(run.name, run.robot.name, f"{what} of Slotine–Li, {label}")))
    return res, tt, TH, e_max


@register("hw8", "Adaptive control (Slotine–Li): 1-DoF link with θ̂₀ = 0, 0.7 θ, sinusoid and square wave; an arm "
          "through the regressor", robots=("link1", "rrr"), group="joint control", default_robot="link1",
          config=NoConfig)
def hw8(run: Run, _cfg: NoConfig) -> None:
    (_hw8_link if run.robot.nv == 1 else _hw8_arm)(run)


def _hw8_link(run: Run) -> None:
    robot = _start(run, "Adaptive control of the 1-DoF link (Slotine–Li)")
    reg = Link1Regressor()
    theta = reg.parameters(robot)
    kd, lam, F, A, w = HW8["kd"], HW8["lam"], robot.damping, HW8["A"], HW8["omega"]
    T, dt, t_final = 2 * math.pi / w, 2e-3, 6.0 if run.quick else 40.0
    plant = Plant(robot)
    refs = {"sinusoid": (tr.sinusoid(A, w), T), "pe": (tr.sinusoid(A, w, offset=HW8["pe_offset"]), T),
            "square": (tr.square_wave_acceleration(HW8["square_A"], HW8["square_P"]), HW8["square_P"])}
    # R = <Wᵀ (K_D + F)⁻¹ W> at Γ = 1; Γ from the PE reference's so that every direction converges at `rate`
    def excite(gamma: Any) -> dict[str, Any]:
        return {k: excitation(reg, r, t0=0.0, period=P, kd=kd, lam=lam, gamma=gamma, friction=F)
                for k, (r, P) in refs.items()}

    unit = excite(1.0)
    gamma = unit["pe"].adaptation_gain(HW8["rate"])
    ex = excite(gamma)
    starts = {"zero": np.zeros(3), "0.7": 0.7 * theta}
    rows, metrics = [], {}
    for head, exk, th0 in (("sin", "sinusoid", "zero"), ("sin", "sinusoid", "0.7"), ("square", "square", "0.7"),
                           ("pe", "pe", "0.7"), ("pe", "pe", "zero")):
        key = f"{head}_theta0_{th0}"
        ctrl = SlotineLi(reg, starts[th0], kd=kd, lam=lam, gamma=gamma)
        res, tt, TH, e_max = _slotine_li(run, key, f"{_HW8_REFS[exk]}, {_THETA0[th0]}", plant, ctrl, theta, T,
                                         q0=[HW8["pe_offset"] if exk == "pe" else 0.0], reference=refs[exk][0],
                                         t_final=t_final, dt=dt)
        err = ctrl.parameter_error(theta)
        e_first, e_last = float(np.max(e_max[0])), float(np.max(e_max[1]))
        rate = decay_rate(tt, err, 0.25 * t_final, 0.75 * t_final)
        rows.append([key, e_first, e_last, err[0], err[-1], ex[exk].slowest_rate, rate])
        metrics[key] = {"theta_hat_final": TH[-1], "theta_error_final": float(err[-1]),
                        "max_error_first_period": e_first, "max_error_last_period": e_last,
                        "predicted_slowest_rate": ex[exk].slowest_rate, "measured_rate": rate}

    run.print(f"link1: I q̈ + F q̇ + G sin q = τ, θ = (I, F, G) = {np.round(theta, 4).tolist()} (q = 0 up)",
              f"Slotine–Li: K_D = {kd:g}, Λ = {lam:g}, Γ = diag({', '.join(f'{g:.4g}' for g in gamma)}) "
              f"(designed for an averaged rate {HW8['rate']:g} 1/s on the PE reference), dt = {dt:g} s, "
              f"horizon {t_final:g} s", "",
              f"references: sinusoid q_d = {A:g} sin({w:g} t); square-wave q̈_d = ±{HW8['square_A']:g} rad/s², period "
              f"{HW8['square_P']:g} s; PE: q_d = π/2 + {A:g} sin({w:g} t)", "")
    run.table(Table.from_rows(["case", "max|e| 1st", "max|e| last", "|θ̃|/|θ| 0", "|θ̃|/|θ| end", "rate pred",
                               "rate meas"], rows))
    run.table(Table.from_rows(["reference", "λ1", "λ2", "λ3", "λmax/λmin"],
                              [[k, *unit[k].eigenvalues, unit[k].condition] for k in ("sinusoid", "square", "pe")],
                              title="Persistent excitation: eigenvalues of R = <Wᵀ (K_D + F)⁻¹ W> over one period "
                              "(Γ = 1)",
                              note="""\
  The report's sinusoid about q = 0 is exciting only through the odd harmonics of sin(A sin ωt)
  (2 J3(A) sin 3ωt + …): I and G are nearly collinear (q̈_d = −Aω² sin ωt, sin q_d ≈ 2 J1(A) sin ωt),
  so one direction of θ is learnt ~10³–10⁴ times slower: in practice not persistently exciting — θ̂
  stops short of θ while the tracking error still goes to zero (as the report saw with 0.7 θ). The
  offset sinusoid makes R nearly diagonal (E[sin q_d] ≠ 0) and θ̂ → θ at the designed rate; the
  residual bias ~0.1–0.3 % comes from the 2 ms zero-order hold."""), blank=False)
    run.metrics.update({"theta": theta, "gamma": gamma, "kd": kd, "lam": lam, "cases": metrics,
                        "excitation_eigenvalues": {k: v.eigenvalues for k, v in ex.items()}})


def _hw8_arm(run: Run) -> None:
    robot = _start(run, f"Adaptive control of {run.robot.name} through Pinocchio's regressor (Slotine–Li)")
    n = robot.nv
    reg = ArmRegressor(robot, friction=True)
    theta = reg.parameters()
    q_c = robot.home()
    omega = 1.0 + 0.37 * np.arange(n)
    ref = tr.sinusoid(np.full(n, 0.5), omega, offset=q_c + 0.3)
    kd = 10.0 * np.diag(dyn.mass_matrix(robot, q_c + 0.3))
    lam, dt, t_final, rho = 5.0, 2e-3, 6.0 if run.quick else 30.0, 1.0
    # Γ_i = ρ / R_ii from the excitation of the reference over 20 s (floored at 1 % of the largest R_ii,
    # so unexcited parameters adapt at a bounded gain)
    ex = excitation(reg, ref, t0=0.0, period=20.0, samples=1000, kd=kd, lam=lam, gamma=1.0)
    gamma = ex.adaptation_gain(rho, floor=1e-2)
    plant = Plant(robot)
    sel = [i for i, nm in enumerate(reg.names) if nm.startswith("m_") or nm.startswith("F_")]
    rows, met = [], {}
    for th0, start in (("0.7", 0.7 * theta), ("zero", np.zeros_like(theta))):
        key = f"theta0_{th0}"
        ctrl = SlotineLi(reg, start, kd=kd, lam=lam, gamma=gamma)
        res, _, TH, e_max = _slotine_li(run, key, _THETA0[th0], plant, ctrl, theta, 2.0, sel, q0=ref(0.0).q,
                                        v0=ref(0.0).v, reference=ref, t_final=t_final, dt=dt)
        # the torque the estimate predicts along the reference vs the true one (what adaptation learns)
        k_idx = np.flatnonzero(res.t >= res.t[-1] - 2.0)[:: max(1, int(0.05 / dt))]
        tau_err = float(np.max([np.max(np.abs(reg(res.q_ref[k], res.v_ref[k], res.v_ref[k], res.a_ref[k])
                                              @ (TH[k] - theta))) for k in k_idx])) if k_idx.size else float("nan")
        err = ctrl.parameter_error(theta)
        rows.append([key, float(np.max(e_max[0])), float(np.max(e_max[1])), float(err[0]), float(err[-1]), tau_err])
        met[key] = {"max_error_first_2s": e_max[0], "max_error_last_2s": e_max[1], "theta_hat_final": TH[-1],
                    "max_torque_prediction_error_last_2s": tau_err}
    run.print(f"{robot.name}: θ = 10 inertial parameters per body + viscous friction per joint ({reg.n_params} in "
              "all);",
              "W = Y(q, 0, q̈_r) + ¼ [Y(q, q̇+q̇_r, 0) − Y(q, q̇−q̇_r, 0)] from Pinocchio's joint torque regressor",
              f"q_d = q_c + 0.3 + 0.5 sin(ω_i t), ω = {np.round(omega, 2).tolist()} rad/s; K_D = 10 B_ii, Λ = {lam:g}, "
              f"Γ_i = {rho:g} / max(R_ii, 0.01 max R), dt = {dt:g} s, horizon {t_final:g} s", "")
    run.table(Table.from_rows(["case", "max|e| 2s", "max|e| last", "|θ̃|/|θ| 0", "|θ̃|/|θ| end", "max|Wθ̃| last"], rows))
    run.table(Table([_joints(robot),
                     *[Column(f"{k} first", met[k]["max_error_first_2s"]) for k in met],
                     *[Column(f"{k} last", met[k]["max_error_last_2s"]) for k in met]],
                    title="Per joint: max |e| over the first and the last 2 s [rad]"))
    run.print("The tracking error decreases with either θ̂₀ (V̇ = −sᵀ(K_D + F)s); θ̂ itself need not approach θ: "
              f"{int(np.sum(ex.eigenvalues < 1e-9 * ex.eigenvalues.max()))} of the {reg.n_params} directions of θ are "
              "not excited by this reference (only base-parameter combinations enter W θ).")
    run.metrics.update({"cases": met, "n_params": reg.n_params, "gamma": gamma,
                        "excitation_eigenvalues": ex.eigenvalues})


# ============================================================================ seed 001: RPR


@dataclass(frozen=True)
class Seed001JointConfig:
    wn: float = option(10.0, "ωn", unit="rad/s", positive=True)


@register("seed001_joint",
          "RPR (seed 001 §4.1–4.2): PD + g, wrong g′, g(q_d), tracking; inverse dynamics, matrices off",
          robots=("rpr",), group="joint control", seed="001", config=Seed001JointConfig,
          loops=scn.seed001_joint_loops, linear=seed001_joint_linear, sweep=scn.SEED001_JOINT_SWEEP)
def rpr_joint(run: Run, cfg: Seed001JointConfig) -> None:
    """Seed 001 prints figures only: acs chooses the set point, gains and the "off" models
    (g′: masses × 0.8; inverse dynamics with every mass × 1.5)."""
    robot = _start(run, "RPR joint-space control (seed 001 §4.1–4.2)", 3, "seed 001's study is for the 3-DoF RPR arm")
    n, q0 = robot.nv, robot.home()
    q_d = _set_point(run, q0 + 0.2)
    wn = cfg.wn
    kp, kd = jc.decoupled_pd_gains(robot, q_d, wn)
    loops = scn.seed001_joint_loops(robot, q_d=q_d, wn=wn, quick=run.quick)
    dt = loops["pd_gravity"].timing.dt
    r_g, r_gw, r_gd, r_tr, r_id, r_off = [
        run.sim(key, lp.plant, lp.controller(), reference=lp.reference, q0=lp.q0, dt=lp.timing.dt,
                t_final=lp.timing.t_final) for key, lp in loops.items()]

    last = r_tr.t >= r_tr.t[-1] - 2.0  # the tracking runs share one time grid
    rms = [_rms(r.q_ref[last] - r.q[last]) for r in (r_tr, r_id, r_off)]
    zero = np.zeros(n)
    run.print(f"rpr: step at 0.5 s to q_d = {np.round(q_d, 4).tolist()}; PD: Kp = ωn² B_ii(q_d), Kd = 2 ωn B_ii(q_d), "
              f"ωn = {wn:g} rad/s; inverse dynamics Kp = ωn², Kd = 2 ωn; dt = {dt:g} s", "")
    # predictions: wrong g′ leaves Kp e = g(q) − g′(q) = 0.2 g(q) (masses × 0.8)
    run.table(Table([_joints(robot), Column("PD+g", r_g.final_error(), key="error_pd_gravity"),
                     Column("theory", zero), Column("PD+g′", r_gw.final_error(), key="error_pd_gravity_wrong"),
                     Column("theory*", jc.pd_steady_state_error(robot, kp, q_d, residual_gravity=0.2),
                            key="error_pd_gravity_wrong_theory"),
                     Column("PD+g(q_d)", r_gd.final_error(), key="error_pd_gravity_qd"), Column("theory", zero)],
                    title="Set point: steady-state error [rad | m]",
                    note="  * g′ = g with masses × 0.8: Kp e = 0.2 g(q_d − e)"))
    run.table(Table([_joints(robot), Column("PD+g", rms[0], key="rms_tracking_pd_gravity"),
                     Column("inv. dyn.", rms[1], key="rms_tracking_inverse_dynamics"),
                     Column("inv. dyn. off", rms[2], key="rms_tracking_inverse_dynamics_off")],
                    title="Tracking q_d = q0 + (0.3, 0.1, 0.4) sin((1, 1.5, 2) t): RMS error over the last 2 s",
                    note="  PD + g lags a moving reference (no feed-forward); inverse dynamics tracks it to the "
                    "sampling error;\n  with every mass × 1.5 in the controller the error grows but stays bounded."),
              blank=False)
    run.metrics.update({"q_d": q_d, "kp": kp, "kd": kd})
    _tracking_figures(run, "pd_gravity", [r_g, r_gw, r_gd], ["g(q)", "g′(q)", "g(q_d)"], "PD + g (seed 001 Fig. 6–8)")
    _tracking_figures(run, "pd_gravity_tracking", [r_tr], ["PD+g"], "PD + g, tracking (Fig. 9)")
    _tracking_figures(run, "inverse_dynamics", [r_id, r_off], ["exact", "masses × 1.5"],
                      "Inverse dynamics (Fig. 11–12)")


# ============================================================================ seed 002: IRB1600

#: the report's joint vectors come from a model whose zeros and signs are unknown: limit statements about them
#: hold on acs's model (ABB's zeros, signs and ranges) only
REPORT_Q_LIMIT_CAVEAT = ("on acs's model (ABB's joint zeros, signs and ranges) only; the report's joint values come "
                         "from its own model, whose zeros and signs are unknown (its IK results miss its printed poses "
                         "by 1.03 m and 0.64 m on acs's kinematics), so a violation of the real arm's limits is not "
                         "established")
IRB_STUDY = "seed 002's study is for the 6-DoF IRB1600"


def report_ijc_table_consistency(rows: Sequence[Sequence[float]]) -> dict[str, Any]:
    """Check seed 002's independent-joint table (rows q_desired, q_final, numerical error, theoretical
    error) against itself: ``q_d − q_final`` beside the printed error, and the relative error
    ``(q_final − q_d)/q_d`` that the printed column resembles."""
    a = np.asarray(rows, dtype=float)
    qd, qf, err = a[:, 0], a[:, 1], a[:, 2]
    diff = qd - qf
    rel = (qf - qd) / qd
    digits = [len(np.format_float_positional(float(e), trim="-").partition(".")[2]) for e in err]  # printed decimals
    same = [round(float(r), d) == float(e) for r, e, d in zip(rel, err, digits, strict=True)]
    mag = [not s_ and round(abs(float(r)), d) == abs(float(e))
           for s_, r, e, d in zip(same, rel, err, digits, strict=True)]
    names = [f"J{i + 1}" for i in range(len(err))]
    return {"q_d_minus_q_final": diff, "printed_error": err, "relative_error": rel,
            "max_mismatch_absolute": float(min(np.max(np.abs(diff - err)), np.max(np.abs(-diff - err)))),
            "consistent": bool(np.all(np.abs(diff - err) <= 1e-3) or np.all(np.abs(-diff - err) <= 1e-3)),
            "relative_matches": [n for n, s_ in zip(names, same, strict=True) if s_],
            "relative_magnitude_only": [n for n, m in zip(names, mag, strict=True) if m],
            "relative_mismatch": [n for n, s_, m in zip(names, same, mag, strict=True) if not s_ and not m]}


@register("seed002_ijc", "IRB1600: independent joint control vs PD + g from seed 002's states (ωn = 10π, ζ = 1)",
          robots=("irb1600",), group="joint control", seed="002", config=NoConfig, loops=ijc_loops,
          linear=ijc_linear, sweep=scn.IJC_SWEEP)
def ijc(run: Run, _cfg: NoConfig) -> None:
    robot = _start(run, "Independent joint control vs PD + g (seed 002 (a)–(c))", 6, IRB_STUDY)
    n = robot.nv
    pub = published()["002_irb1600"]["independent_joint"]
    q0, q_f, v0 = (np.array(pub[k], dtype=float) for k in ("q_initial", "q_final", "qd_initial"))
    limits = _limit_warnings(robot, q0, q_f, note=REPORT_Q_LIMIT_CAVEAT)
    for msg in limits:
        warnings.warn(msg, stacklevel=2)
    loops = ijc_loops(robot, quick=run.quick)
    lp = loops["independent_joint"]
    plant, ctrl = lp.plant, lp.controller()
    c: dict[str, Any] = dict(q0=lp.q0, v0=lp.v0, reference=lp.reference, t_final=lp.timing.t_final, dt=lp.timing.dt)
    r_ijc = run.sim("independent_joint", plant, ctrl, **c)
    J_f = ctrl.effective_inertia(q_f)
    r_pd = run.sim("pd_gravity", loops["pd_gravity"].plant, loops["pd_gravity"].controller(), **c)
    e_ijc, e_pd = r_ijc.final_error(), r_pd.final_error()
    e_exact = ctrl.steady_state_error(q_f)
    kp_f, _ = ctrl.gains(q_f)
    run.print("IRB1600 (assumed masses, docs/robots.md), plant: rigid body + rotor inertia r² J_m, friction zero",
              f"from q0 = {np.round(q0, 4).tolist()}, v0 = {v0.tolist()} rad/s to q_f = {np.round(q_f, 4).tolist()}, "
              f"horizon {c['t_final']:g} s, dt = {c['dt']:g} s",
              "Independent joint: τ = K u, u = Kp e − Kv q̇, Kp = ωn² J_eff / K, Kv = 2 ωn J_eff / K, "
              "J_eff = r² J_m + d_ii(q) (updated each period), K = 10 √J_m / R", "")
    run.table(Table([_joints(robot), Column("q_d", q_f, key="q_final"),
                     Column("e IJC sim", e_ijc, key="error_ijc"), Column("e theory", e_exact, key="error_ijc_theory"),
                     Column("1st order", ctrl.first_order_error(q_f), key="error_ijc_first_order"),
                     # the report's R · gravload(q_final) / Kp with R = 1 Ω
                     Column("seed formula", dyn.gravity(robot, q_f) / kp_f, key="error_seed_formula"),
                     Column("e PD+g sim", e_pd, key="error_pd_gravity")],
                    title="Steady-state error e = q_d − q [rad]",
                    note="  theory: K Kp(q) e = g(q), q = q_d − e (coupling vanishes at rest: only g(q_ss) and "
                    "d_ii(q_ss) enter);\n  1st order: g(q_d) / (K Kp(q_d)); seed formula: R g(q_d) / Kp (the "
                    "report's: it omits K)."))
    run.table(Table([_joints(robot), Column("K", ctrl.motor_constant, key="K"),
                     Column("J_eff(q_d)", J_f, key="J_eff_final"), Column("Kp(q_d)", kp_f, key="kp_final"),
                     Column("t_s IJC", step_settling_time(r_ijc.t, r_ijc.q_ref - r_ijc.q), key="settling_ijc"),
                     Column("t_s PD+g", step_settling_time(r_pd.t, r_pd.q_ref - r_pd.q), key="settling_pd"),
                     Column("max|τ| IJC", np.max(np.abs(r_ijc.tau), axis=0))]), blank=bool(limits))
    if limits:
        run.print(*[f"warning: {w}" for w in limits])
    pub_ijc, pub_pd = pub["ijc_table"]["rows"], pub["pd_gravity_table"]["rows"]
    consistency = report_ijc_table_consistency(pub_ijc)
    run.print("", "The report's independent-joint table is internally inconsistent: its q_desired − q_final is",
              f"  {np.round(consistency['q_d_minus_q_final'], 4).tolist()} rad, its 'numerical error' column",
              f"  {consistency['printed_error'].tolist()} — neither q_d − q nor q − q_d (largest mismatch "
              f"{consistency['max_mismatch_absolute']:.4f} rad).",
              "  The column matches the relative error (q_final − q_d)/q_d = "
              f"{np.round(consistency['relative_error'], 4).tolist()}",
              f"  to its digits on {', '.join(consistency['relative_matches'])}, in magnitude only on "
              f"{', '.join(consistency['relative_magnitude_only']) or '—'}, not on "
              f"{', '.join(consistency['relative_mismatch']) or '—'} (a reading, not established).",
              "  acs compares its error with the printed error column and its final q with the q_final column.")
    for i in range(n):
        why = ("the report's run had not settled (joint carries no gravity load, any error is transient)"
               if abs(e_exact[i]) < 1e-9 else
               "acs's IRB1600 masses and motor data are assumed (ABB does not publish them); the report's "
               "theoretical column used R g / Kp, without the motor constant K")
        run.compare(f"IJC steady error J{i + 1} [rad]", float(e_ijc[i]), pub_ijc[i][2], why)
        run.compare(f"IJC theoretical error J{i + 1} [rad]", float(e_exact[i]), pub_ijc[i][3],
                    "acs: K Kp e = g(q_d − e) solved exactly; report: R gravload(q_final) / Kp")
        run.compare(f"IJC final q J{i + 1} [rad]", float(r_ijc.q[-1, i]), pub_ijc[i][1],
                    f"the report's q_final column; its q_d − q_final = {consistency['q_d_minus_q_final'][i]:.4f} "
                    f"disagrees with its own error column ({pub_ijc[i][2]:g}): the table is internally inconsistent")
    for i in range(n):
        run.compare(f"PD+g steady error J{i + 1} [rad]", float(e_pd[i]), pub_pd[i][2],
                    "PD + exact g(q) has zero steady-state error; the report's nonzero values mean its run had not "
                    "settled (its gains were by trial and error)")
    run.metrics.update({"q_initial": q0, "v_initial": v0, "joint_limit_warnings": limits,
                        "max_abs_ijc_vs_theory": float(np.max(np.abs(e_ijc - e_exact))),
                        "report_table_consistency": consistency})
    _tracking_figures(run, "ijc_vs_pd", [r_ijc, r_pd], ["independent joint", "PD+g"],
                      "independent joint control vs PD + g")


def seed002_ik_configurations(robot: Robot, axes: str = "zyz") -> dict[str, Any]:
    """q_i and q_f of seed 002 (b)–(e) from the report's printed goal poses, with acs's closed-form IK.

    The poses are the ones the report prints (its task-space section): ``(0.5, 1, 0.5, π/3, π/6, π/4)``
    and ``(−0.5, 0.5, 0.5, π/3, π/6, π/4)`` (position [m], Euler angles [rad], ``axes`` convention,
    default ZYZ as everywhere in acs). Every solution of the kinematics is listed
    ([`acs.ik.ik_branches`][acs.ik.ik_branches]); the chosen one is the solution inside the joint limits nearest the
    report's joint vector (max-norm |Δq|∞, the 2π turn of J4/J6 nearest it); when no solution is
    inside the limits, the solution nearest the report's vector, with its violation named.

    Returns
    -------
    dict
        Per ``"initial"``/``"final"``: ``pose``, ``report_q``, ``solutions`` (list of dicts: ``name``,
        ``q``, ``within_limits``, ``excess`` [rad], ``distance_to_report`` [rad]), ``chosen`` (one of
        them), ``rule`` (how it was chosen).
    """
    pub = published()["002_irb1600"]["joint_space_inverse_dynamics"]
    out: dict[str, Any] = {}
    for key, x in (("initial", IRB_SEED_START), ("final", IRB_SEED_GOAL)):
        q_rep = np.array(pub[f"q_{key}"], dtype=float)
        # a stable name per branch: ordered by (q1, q3, q5)
        br = ik_branches(robot, kin.pose_from_position_euler(x, axes), q_rep, order=(0, 2, 4))
        sols = [{"name": f"{axes.upper()} IK solution {rank + 1}/{len(br.branches)} (q1 = {b.q[0]:+.4f}, "
                         f"q3 = {b.q[2]:+.4f}, q5 {'>' if b.q[4] > 0 else '<'} 0)",
                 "q": b.q, "within_limits": b.within_limits, "excess": b.excess, "distance_to_report": b.distance}
                for rank, b in enumerate(br.branches)]
        best = br.branches[br.chosen]
        if br.n_within_limits:
            rule = "inside the joint limits and nearest the report's vector (|Δq|∞)"
        else:
            viol = ", ".join(f"J{j + 1} by {best.excess[j]:.4f} rad" for j in np.flatnonzero(best.excess > 1e-9))
            rule = (f"no solution is inside the joint limits ({br.result.reason or 'all violate them'}): the one "
                    f"nearest the report's vector (|Δq|∞), beyond the limits ({viol})")
        out[key] = {"pose": list(x), "axes": axes, "report_q": q_rep, "solutions": sols, "chosen": sols[br.chosen],
                    "rule": rule, "n_within_limits": br.n_within_limits}
    return out


def _jsid_reference(robot: Robot, case: str, q_i: NDArray[np.float64], q_f: NDArray[np.float64], T: float,
                    limit_note: str) -> tuple[Any, list[str]]:
    """The quintic of one start/goal pair and the warnings about it (its limits, its speed), issued."""
    with warnings.catch_warnings(record=True) as caught:  # re-issued below, named by the case
        warnings.simplefilter("always")
        traj = tr.quintic(q_i, q_f, T, robot=robot)  # warns: the 1 s motion is too fast for J1
    messages = _limit_warnings(robot, q_i, q_f, f"{case}: ", limit_note)
    # a joint whose start or goal lies outside its range is named above; the path's message names the others
    posed = {i for q in (q_i, q_f) for i in np.flatnonzero(~robot.within_limits(q))}
    tail = f" — this holds {limit_note}" if limit_note else ""
    for w in caught:
        if not isinstance(w.message, tr.PathLimitWarning):
            messages.append(f"{case}: {w.message}")
        elif w.message.joint not in posed:
            messages.append(f"{robot.name}: {case}: the planned {w.message} (the run does not stop there: "
                            f"Plant(limits=\"stop\") would){tail}")
    for msg in messages:
        warnings.warn(msg, stacklevel=3)
    return traj, messages


def _jsid_case(run: Run, case: str, q_i: NDArray[np.float64], q_f: NDArray[np.float64], T: float, traj: Any,
               messages: list[str]) -> tuple[dict[str, Any], tuple[Result, Result, Result]]:
    """One start/goal pair of seed 002 (b)–(e): PD + g, quintic + inverse dynamics, and 0.95 g."""
    robot = run.robot
    n = robot.nv
    loops = jsid_loops(robot, q_i=q_i, q_f=q_f, reference=traj, case=case, quick=run.quick)
    first = loops[f"{case}_inverse_dynamics"]
    arm = first.plant.motors.reflected_inertia
    wn, dt, t_final = first.params["wn"], first.timing.dt, first.timing.t_final
    kp, kd = jc.critically_damped_gains(np.full(n, wn))
    r_pd, r_id, r_95 = [run.sim(key, lp.plant, lp.controller(), reference=lp.reference, q0=lp.q0,
                                t_final=lp.timing.t_final, dt=lp.timing.dt) for key, lp in loops.items()]
    offset = {exact: jc.inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=0.95, armature=arm, exact=exact)
              for exact in (True, False)}
    k_T = int(round(T / dt))
    coeffs = np.asarray(tr.quintic_coefficients(q_i, q_f, T))
    tables = [
        Table([_joints(robot), *[Column(f"a{j}", coeffs[:, j]) for j in range(6)]],
              title="Quintic coefficients (a0 … a5)"),
        Table([_joints(robot), Column("q_d", q_f), Column("PD+g", r_pd.q[-1]), Column("inv. dyn.", r_id.q[-1]),
               Column("0.95 g", r_95.q[-1])], title="Final q [rad] (t = horizon)"),
        Table([_joints(robot), Column("PD+g end", r_pd.final_error(), key="error_pd_gravity"),
               Column("ID at T", r_id.q_ref[k_T] - r_id.q[k_T], key="error_inverse_dynamics_at_T"),
               Column("ID end", r_id.final_error(), key="error_inverse_dynamics"),
               Column("0.95g at T", r_95.q_ref[k_T] - r_95.q[k_T], key="error_0.95g_at_T"),
               Column("0.95g end", r_95.final_error(), key="error_0.95g"),
               Column("(BKp)⁻¹.05g", offset[False], key="error_0.95g_first_order"),
               Column("exact", offset[True], key="error_0.95g_exact")], title="Errors e = q_d − q [rad]"),
        Table([_joints(robot), Column("max|e| ID", np.max(np.abs(r_id.q_ref - r_id.q), axis=0),
                                              key="max_tracking_error_id"),
               Column("max|e| 0.95g", np.max(np.abs(r_95.q_ref - r_95.q), axis=0), key="max_tracking_error_0.95g")],
              title="Largest tracking error over the run [rad]")]
    run.print(f"q_i = {np.round(q_i, 4).tolist()}, q_f = {np.round(q_f, 4).tolist()}", "")
    metrics = {"q_initial": q_i, "q_final": q_f, "T": T, "kp": kp, "kd": kd, "t_final": t_final, "dt": dt,
               "quintic_coefficients": coeffs, "warnings": messages}
    run.print("\n\n".join(table.text() for table in tables))
    for table in tables:
        metrics.update(table.metrics())
    return metrics, (r_pd, r_id, r_95)


@register("seed002_jsid", "IRB1600: PD + g vs quintic + inverse dynamics, exact and with 0.95 g, from the IK of the "
          "report's goal poses and from its printed joint vectors (seed 002 (a)–(e))",
          robots=("irb1600",), group="joint control", seed="002", config=NoConfig, loops=jsid_loops,
          linear=jsid_linear, sweep=scn.JSID_SWEEP)
def jsid(run: Run, _cfg: NoConfig) -> None:
    """Seed 002 (a)–(e). (a): q_i, q_f by acs's closed-form IK from the report's printed goal poses
    (`seed002_ik_configurations`: every solution, the chosen one named); the study (b)–(e) runs
    from them (case ``ik``) and, labelled as a second case, from the report's printed joint vectors
    (case ``report``, which the report's tables are compared with)."""
    robot = _start(run, "IK of the goal poses, PD + g and joint-space inverse dynamics (seed 002 (a)–(e))", 6,
                   IRB_STUDY)
    n = robot.nv
    pub = published()["002_irb1600"]["joint_space_inverse_dynamics"]
    T = float(pub["T"])
    iks = seed002_ik_configurations(robot)
    run.print("IRB1600 (assumed masses), plant: rigid body + r² J_m, friction zero; quintic from q_i to q_f in "
              f"T = {T:g} s; ωn = 10π, ζ = 1: Kp = ωn², Kd = 2ζωn; PD + g: Kp = ωn² J_eff(q_f), Kd = 2 ωn J_eff(q_f)",
              "", "(a) inverse kinematics of the report's printed goal poses (closed form, ZYZ Euler angles; "
              "acs hw1 --robot irb1600 lists the zyx and xyz conventions too)")
    for key, e in iks.items():
        run.print(f"  {key} pose {np.round(e['pose'], 4).tolist()}: {len(e['solutions'])} solutions, "
                  f"{e['n_within_limits']} inside the joint limits; the report's vector "
                  f"{np.round(e['report_q'], 4).tolist()}")
        sols = e["solutions"]
        run.table(Table([Column("solution", [f"{k + 1}" for k in range(len(sols))]),
                         *[Column(f"q{j + 1}", [s["q"][j] for s in sols]) for j in range(n)],
                         Column("in limits", ["yes" if s["within_limits"] else "no: " + ",".join(
                             f"J{j + 1}" for j in np.flatnonzero(s["excess"] > 1e-9)) for s in sols]),
                         Column("|Δq|∞ report", [s["distance_to_report"] for s in sols])]), blank=False)
        run.print(f"  chosen: {e['chosen']['name']} — {e['rule']}")
    starts = {"ik": (iks["initial"]["chosen"]["q"], iks["final"]["chosen"]["q"],
                     "case ik: from acs's IK of the report's goal poses", ""),
              "report": (np.array(pub["q_initial"], dtype=float), np.array(pub["q_final"], dtype=float),
                         "case report: from the report's printed joint vectors q_i, q_f (the report's tables are "
                         "compared with this case)", REPORT_Q_LIMIT_CAVEAT)}
    refs = {case: _jsid_reference(robot, case, qi, qf, T, note) for case, (qi, qf, _, note) in starts.items()}
    cases, results = {}, {}
    for case, (qi, qf, label, _) in starts.items():
        run.print("", "", f"== {label}")
        cases[case], results[case] = _jsid_case(run, case, qi, qf, T, *refs[case])
    rep, ikc = cases["report"], cases["ik"]
    messages = [m for _, msgs in refs.values() for m in msgs]
    run.print("", "Verdict on seed 002's claim (\"with 5 % error in g the controller follows with zero error\"): "
              "refuted in principle —",
              f"the offset is (B Kp)⁻¹ · 0.05 g = {np.round(rep['error_0.95g_first_order'], 6).tolist()} rad (case "
              f"report), max {np.max(np.abs(rep['error_0.95g'])):.2e} rad simulated; case ik: max "
              f"{np.max(np.abs(ikc['error_0.95g'])):.2e} rad;",
              "it rounds to 0 at the report's 4 decimals on most joints because Kp = ωn² ≈ 987 s⁻² is stiff.",
              *(["", *[f"warning: {w}" for w in messages]] if messages else []))
    r_pd, r_id, r_95 = results["report"]
    pub_coef = pub["quintic_coefficients"]["rows"]
    for i in range(n):
        for j in (3, 4, 5):
            # the report printed q_i, q_f to 4 decimals: |ΔΔ| ≤ 1e-4 moves a3, a4, a5 = (10, −15, 6) Δ / T^k
            run.compare(f"quintic a{j} J{i + 1} (case report)", float(rep["quintic_coefficients"][i][j]),
                        pub_coef[i][j], "from the printed (4-decimal) q_i, q_f; the report used unrounded ones",
                        tolerance={3: 10.0, 4: 15.0, 5: 6.0}[j] * 1e-4 / T**j)
    rows = pub["final_q_table"]["rows"]
    for i in range(n):
        run.compare(f"final q PD+g J{i + 1} [rad] (case report)", float(r_pd.q[-1, i]), rows[i][1],
                    "PD + exact g(q) converges to q_d; the report's residuals mean its run had not settled")
        run.compare(f"final q inverse dynamics J{i + 1} [rad] (case report)", float(r_id.q[-1, i]), rows[i][2], "",
                    tolerance=5e-5)
        run.compare(f"final q inverse dynamics 0.95 g J{i + 1} [rad] (case report)", float(r_95.q[-1, i]), rows[i][3],
                    "offset (B Kp)⁻¹ 0.05 g with acs's assumed masses; the report rounds to 4 decimals", tolerance=5e-4)
    for i in range(n):  # the IK case ends elsewhere: its 0.95 g error beside the report's q_d − q(0.95 g)
        run.compare(f"0.95 g error q_d − q J{i + 1} [rad] (case ik)", float(ikc["error_0.95g"][i]),
                    round(rows[i][0] - rows[i][3], 4),
                    "acs's IK configuration q_f differs from the report's: (B Kp)⁻¹ 0.05 g there", tolerance=5e-4)
    run.compare("0.95 g steady offset, max over joints [rad] (case report)", float(np.max(np.abs(rep["error_0.95g"]))),
                0.0, "seed 002 claims zero error; acs: (B Kp)⁻¹ · 0.05 g ≠ 0")
    run.metrics.update({
        "ik": {key: {**e, "chosen": e["chosen"]["name"], "chosen_q": e["chosen"]["q"]} for key, e in iks.items()},
        "cases": cases, "warnings": messages})
    for case in ("ik", "report"):
        _tracking_figures(run, f"{case}_pd_vs_inverse_dynamics", list(results[case]), ["PD+g", "inv. dyn.", "0.95 g"],
                          f"case {case}: PD + g vs inverse dynamics")
