"""``acs linear EXPERIMENT --robot R``: the linear analysis of an experiment's closed loops.

Not a homework (it registers none): it rebuilds the loops of hw6, hw7, hw9, hw10 and seed 002's
studies with the experiments' own gains, set points and plants
([`acs.experiments.scenarios`][acs.experiments.scenarios]),
linearizes each at its equilibrium ([`acs.linear`][acs.linear]) and prints the poles, ωn, ζ, the predicted
2 % settling time and the sampled loop's largest |λ|. For seed 002's independent-joint loops it
adds the per-joint transfer functions on the motor + link model, their gain and phase margins
(continuous and sampled), Bode plots and the spread of the poles over sampled configurations.

`analyse` is the library entry point (the report's hook `report_section` calls it);
`add_parser` / `main` are the command line.
"""
from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from .. import kinematics as kin
from .. import linear as lin
from ..control import task as tc
from ..control.base import PoseReference
from ..errors import InputValueError, unknown_name
from ..ik import task_ik
from ..io import jsonable
from ..linear import Analysis, pole_spread
from ..robot import Robot, load
from ..sim import MotorModel, Plant
from ..user_law import add_controller_arguments, add_lock_argument
from . import default_out_dir, get
from . import scenarios as scn
from ._run import out_arg, robot_arg

# ------------------------------------------------------------------------------ the experiments' loops


def _task_ik(robot: Robot, x: NDArray[np.float64], q0: NDArray[np.float64], rows: Any) -> NDArray[np.float64]:
    with warnings.catch_warnings():  # a singular or limit warning of the target: the experiment says it
        warnings.simplefilter("ignore", UserWarning)
        return task_ik(robot, x, q0, task=rows)


def _hw6(robot: Robot, _quick: bool) -> Analysis:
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


def _hw7(robot: Robot, _quick: bool) -> Analysis:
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
    w_max = loop_boundary(lp, "wn", tol=1e-6)
    an.boundary = {"what": "largest stable ωn of the exact inverse dynamics", "value": w_max, "dt": dt}
    an.notes.append(f"ωn = {wn:g} rad/s, ζ = 1 (Kp = ωn², Kd = 2ωn): the exact model's poles are the double "
                    f"integrators' −ωn; the sampled loop is the ZOH double integrator with its boundary at "
                    f"ωn·dt = {w_max * dt:.5g}")
    return an


def _hw9(robot: Robot, _quick: bool) -> Analysis:
    sc = scn.task_scenario(robot)
    rows = tc.task_rows(robot, sc.task)
    x_d = kin.pose_vector(robot, sc.q_target.tolist())[list(rows)]
    q_t = _task_ik(robot, x_d, sc.q_target, list(rows))
    an = Analysis("hw9", robot.name)
    add = an.adder(sc.plant(robot), PoseReference.at_rest(x_d), sc.dt)
    add("pd_g", "operational-space PD + g",
        tc.OperationalSpacePD(robot, sc.kp, sc.kd, gravity_compensation=True, task=rows), q_t)
    try:
        q_eq = tc.pd_equilibrium_without_gravity(robot, x_d, sc.kp, q_t, task=rows)
        add("pd_no_g", "operational-space PD without g",
            tc.OperationalSpacePD(robot, sc.kp, sc.kd, gravity_compensation=False, task=rows), q_eq,
            "at rest where J_Aᵀ K_P x̃ = g(q)")
    except Exception as exc:  # noqa: BLE001 - UnreachableError: no rest configuration nearby
        an.notes.append(f"PD without g: {exc}")
    an.notes.append(f"task {sc.task}, K_P = {np.round(sc.kp, 4).tolist()}, K_D = {np.round(sc.kd, 4).tolist()}, "
                    f"dt = {sc.dt:g} s; {sc.note}")
    return an


def _hw10(robot: Robot, _quick: bool) -> Analysis:
    sc = scn.task_scenario(robot)
    rows = tc.task_rows(robot, sc.task)
    m = len(rows)
    x_sp = kin.pose_vector(robot, sc.q0.tolist())[list(rows)] + sc.offset[list(rows)]
    kp, kd = sc.wn**2, 2 * sc.zeta * sc.wn
    an = Analysis("hw10", robot.name)
    ctrl = tc.OperationalSpaceInverseDynamics(robot, kp, kd, task=rows, armature=sc.armature(robot))
    add = an.adder(sc.plant(robot), PoseReference.at_rest(x_sp), sc.dt)
    add("setpoint", "operational-space inverse dynamics (set point)", ctrl, _task_ik(robot, x_sp, sc.q0, rows))
    an.notes.append(f"K_P = ωn² = {kp:g}, K_D = 2ζωn = {kd:g} (ωn = {sc.wn:g}, ζ = {sc.zeta:g}), dt = {sc.dt:g} s: "
                    f"the task error obeys x̃̈ + K_D x̃̇ + K_P x̃ = 0, {m} double poles at −ωn"
                    + (f" and {robot.nv - m} null-space modes" if m < robot.nv else ""))
    return an


def _irb(robot: Robot) -> Robot:
    if robot.nv != 6 or robot.motors is None:
        raise InputValueError(f"seed 002's loops are for the 6-DoF IRB1600 with its motors; {robot.name} has "
                              f"{robot.nv} joints{'' if robot.motors else ' and no motor data'} (use --robot irb1600)")
    return robot


def _seed002_ijc(robot: Robot, quick: bool) -> Analysis:
    loops = scn.ijc_loops(_irb(robot))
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


def _seed002_jsid(robot: Robot, _quick: bool) -> Analysis:
    loops = scn.jsid_loops(_irb(robot))
    an = Analysis("seed002_jsid", robot.name)
    for lp in loops.values():
        an.add_loop(lp, lp.note)
    return an


#: seed 002's task-space PD studies: the motor damping α values and the note of each
TS_PD_STUDIES = {
    "seed002_ts_pd": ((0.1,), "Position task on a 6-joint arm: 3 null-space directions. Their positions are neutral "
                      "(3 poles at 0: any configuration with x(q) = x_goal is an equilibrium) and their velocities are "
                      "damped only by the motors' r² α J_m: the slow wrist motion of seed002_motor_damping."),
    "seed002_motor_damping": ((0.1, 1.0, 10.0, 100.0), "α moves only the velocity poles: viscous damping vanishes at "
                              "rest, so the equilibrium and the 3 neutral null-space positions (poles at 0) are the "
                              "same for every α."),
}


def _ts_pd(experiment: str) -> Callable[[Robot, bool], Analysis]:
    alphas, note = TS_PD_STUDIES[experiment]

    def analysis(robot: Robot, _quick: bool) -> Analysis:
        robot = _irb(robot)
        goal = np.array(scn.IRB_SEED_GOAL[:3])
        q_goal = _task_ik(robot, goal, scn.irb_seed_start(robot), "position")
        kp, kv = scn.SEED002_WN**2, 2 * scn.SEED002_ZETA * scn.SEED002_WN
        an = Analysis(experiment, robot.name, notes=[note])
        for a in alphas:
            plant = Plant(robot, motors=MotorModel.from_robot(robot, alpha=a))
            add = an.adder(plant, PoseReference.at_rest(goal), 2e-3)
            add(f"alpha_{a:g}", f"task-space PD + g, α = {a:g}",
                tc.OperationalSpacePD(robot, kp, kv, gravity_compensation=True, task="position"), q_goal,
                "an equilibrium of the 3-dimensional set x(q) = x_goal (IK from q0)")
        return an

    return analysis


ANALYSES: dict[str, Callable[[Robot, bool], Analysis]] = {
    "hw6": _hw6, "hw7": _hw7, "hw9": _hw9, "hw10": _hw10, "seed002_ijc": _seed002_ijc, "seed002_jsid": _seed002_jsid,
    "seed002_ts_pd": _ts_pd("seed002_ts_pd"), "seed002_motor_damping": _ts_pd("seed002_motor_damping"),
}


def analyse(experiment: str, robot_name: str | None = None, *, quick: bool = False,
            lock: dict[str, float] | None = None) -> Analysis:
    """The linear analysis of ``experiment``'s loops on ``robot_name`` (default the first robot of its
    registration, whose robots are the ones the report shows it for; ``lock``: joints of a URDF file
    locked at a value, as `acs.load`)."""
    if experiment not in ANALYSES:
        raise unknown_name("experiment for 'acs linear'", experiment, ANALYSES)
    return ANALYSES[experiment](load(robot_name or get(experiment).robots[0], lock=lock), quick)


# ------------------------------------------------------------------------------ figures


def _save_figures(an: Analysis, out_dir: Path) -> list[Path]:
    """Write ``linear_poles.png`` (and for seed002_ijc ``linear_bode.png``, ``linear_pole_spread.png``)."""
    from .. import plotting

    return [plotting.save(fig, Path(out_dir) / f"{stem}.png") for stem, fig in plotting.linear_analysis(an).items()]


# ------------------------------------------------------------------------------ report hook, checks, CLI


def report_section(experiment: str, robot_name: str, out: Any = None, out_dir: Path | None = None, *,
                   quick: bool = True) -> str:
    """The report's hook: the pole table (and margins) of ``experiment`` on ``robot_name``, or "".

    With ``out`` (an [`Output`][acs.experiments._run.Output]) the text is appended to ``out.text``, the
    numbers go to ``out.metrics["linear"]`` and, with ``out_dir``, the figures are written there and
    listed in ``out.files``. Never raises: a failure becomes one line of the section.
    """
    if experiment not in ANALYSES or Path(str(robot_name)).stem not in get(experiment).robots:
        return ""
    files: list[Path] = []
    try:
        an = analyse(experiment, robot_name, quick=quick)
        body, metrics = an.text(), an.metrics()
        files = _save_figures(an, out_dir) if out_dir is not None and out is not None else []
    except Exception as exc:  # noqa: BLE001 - the report shows the failure and goes on
        body, metrics = f"(linear analysis failed: {type(exc).__name__}: {exc})", {}
    section = "\n\nLinear analysis (acs linear " + experiment + f" --robot {robot_name})\n" + body
    if out is not None:
        out.text = (out.text or "") + section
        if isinstance(out.metrics, dict):
            out.metrics["linear"] = metrics
        out.files.extend(files)
    return section


def loop_boundary(loop: Any, param: str, *, tol: float = 1e-7) -> float:
    """The largest stable ``param`` of ``loop``'s sampled linearization, bisected in [1, 4/dt]."""
    from ..loop import stability_boundary

    return stability_boundary(loop, param, 1.0, 4.0 / loop.timing.dt, tol=tol)


def check(an: Analysis, *, steps: int = 150) -> dict[str, Any]:
    """Prediction against simulation for each loop of ``an``.

    Poles: [`acs.linear.fit_check`][acs.linear.fit_check] (least squares on simulated ±1e-5 responses against the
    linear sampled model; the largest |Δz| and |Δs| = |ln z_fit − ln z_lin| / dt). Boundary (hw7:
    exact inverse dynamics, hw6: PD + g(q), seed002_ijc: independent joint control at its sagged
    equilibrium for each ωn): the predicted largest stable ωn at dt against the simulation
    ([`acs.linear.boundary_check`][acs.linear.boundary_check]).
    """
    out: dict[str, Any] = an.fit_checks(steps=steps)
    lp = an.boundary_loop
    if lp is not None:
        out["boundary"] = lin.boundary_check(an.cases[0], lambda w: lp.controller(wn=w),
                                             equilibrium=lambda w: lp.rest(wn=w))
    return out


def add_parser(sub: Any) -> None:
    """Add the ``linear`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("linear", help="poles, ωn, ζ, settling, margins of an experiment's closed loops",
                       description="Linearize an experiment's closed loops at their equilibria (acs.linear)",
                       epilog="examples:\n  acs linear hw6 --robot rrr            # the PD loops' poles, ωn, ζ\n"
                              "  acs linear hw7 --robot rpr --check    # and the poles fitted from simulated steps",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", metavar="EXPERIMENT", help=f"one of: {', '.join(ANALYSES)}")
    p.add_argument("--robot", type=robot_arg, default=None,
                   help="robot name or URDF path (default the experiment's first)")
    p.add_argument("--out", type=out_arg, default=None, help="folder of the plots (default out/linear/<exp>/<robot>)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--quick", action="store_true", help="fewer sampled configurations for the pole spread")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--check", action="store_true",
                   help="also simulate: poles fitted from small-step responses (and, for hw6/hw7, the divergence "
                        "boundary on a 1 %% grid) against the linear model")
    add_lock_argument(p)
    add_controller_arguments(p)


#: the course's loop the user's law takes the place of, per experiment (``--controller``)
USER_LAW_LOOPS = {"hw6": "pd_gravity", "hw7": "nominal"}


def user_analysis(experiment: str, robot_name: str | None, controller: str, params: dict[str, str] | None = None,
                  *, lock: dict[str, float] | None = None) -> Analysis:
    """The user's law (`acs.user_law`) in the loop of ``experiment`` (hw6: PD + g(q), hw7: the exact
    inverse dynamics) linearized beside the course's law, at the set point (the law's Jacobians where it
    writes them, else central differences)."""
    from ..user_law import load_law, user_loop

    if experiment not in USER_LAW_LOOPS:
        raise InputValueError(f"--controller: acs linear takes your law on {', '.join(USER_LAW_LOOPS)}, "
                              f"not on {experiment}")
    robot = load(robot_name or get(experiment).robots[0], lock=lock)
    loops = scn.hw6_loops(robot) if experiment == "hw6" else scn.hw7_loops(robot)
    course = loops[USER_LAW_LOOPS[experiment]]
    law = load_law(controller)
    lp = user_loop(course, law, params)
    an = Analysis(experiment, robot.name)
    an.add_loop(lp, "at the set point (the residual says how far from rest that is)")
    an.add_loop(course)
    given = ", ".join(f"{k} = {v!r}" for k, v in lp.params.items()) or "no parameters"
    an.notes.append(f"your law {law.label} ({given}) in the loop {course.name!r}: {course.note}")
    return an


def main(args: Any) -> int:
    """Run ``acs linear``; returns the exit code."""
    from ..user_law import parse_lock, parse_pairs

    lock = parse_lock(getattr(args, "lock", None))
    params = parse_pairs(getattr(args, "param", None), "--param")
    if params and getattr(args, "controller", None) is None:
        raise InputValueError("--param: sets a parameter of --controller's law; give --controller FILE.py:NAME")
    if getattr(args, "controller", None) is not None:
        an = user_analysis(args.experiment, args.robot, args.controller, params, lock=lock)
    else:
        an = analyse(args.experiment, args.robot, quick=args.quick, lock=lock)
    checks = check(an) if getattr(args, "check", False) else {}
    files = [] if args.no_plots else _save_figures(an, args.out or default_out_dir(f"linear/{an.experiment}", an.robot))
    if args.json:
        print(json.dumps(jsonable({"experiment": an.experiment, "robot": an.robot, "metrics": an.metrics(),
                                   "check": checks, "files": files}), indent=2))
        return 0
    print(f"== linear {an.experiment} ({an.robot})")
    print(an.text())
    if checks:
        print("\n" + lin.check_text(checks))
    for f in files:
        print(f"wrote {f}")
    return 0
