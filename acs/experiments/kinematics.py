"""Homework 1: DH table, H_i^0, forward kinematics, all IK solutions, J and J_A.

``acs hw1 --robot rrr|rpr|irb1600|ur5|panda|<urdf> [--q ...] [--json] [--symbolic]``.

For the IRB1600 it also solves seed 002's goal poses ``[0.5, 1, 0.5, π/3, π/6, π/4]`` and
``[−0.5, 0.5, 0.5, π/3, π/6, π/4]`` for three Euler conventions and sets the solutions beside
the report's ``q_i``, ``q_f`` (see ``docs/kinematics.md``).
"""
from __future__ import annotations

import math
import warnings
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .. import kinematics as kin
from ..checks import fmt_difference, within
from ..ik import ik
from ..robot import Robot
from . import Column, NoConfig, Run, Table, register
from ._run import fmt_matrix, fmt_vector
from .scenarios import EULER_CONVENTIONS, SEED002_POSES, SEED002_Q, default_q

#: below this smallest singular value of J [m, rad] hw1 warns that q is singular
SINGULAR_SIGMA = 1e-6
#: largest FK residual of an IK solution hw1 accepts [m, rad]
IK_RESIDUAL_TOL = 1e-8
#: numbers of the printed text: 4 decimals (the metrics keep every digit)
F4 = "{:.4f}"


def seed002_goal_pose_study(robot: Robot) -> dict[str, Any]:
    """Seed 002's goal poses on acs's IRB1600, for each Euler convention, beside its ``q_i``, ``q_f``.

    Returns, per pose and convention: every solution of the kinematics (``candidates``), those
    inside the joint limits (``solutions``), the candidate nearest the report's q (max-norm
    distance [rad]); and, per pose, the FK of the report's q on acs's model with its position
    error [m], and the flange-to-wrist distance the report's ``q1`` would require
    (model-independent: ``ρ |sin(azimuth(p) − q1)|`` for an arm whose joint 1 is a vertical axis
    through the base origin and whose wrist centre lies in the plane of ``q1``).
    """
    out: dict[str, Any] = {}
    for key, x in SEED002_POSES.items():
        q_rep = np.array(SEED002_Q[key])
        T_rep = kin.fk(robot, q_rep)
        p = np.array(x[:3])
        rho = math.hypot(p[0], p[1])
        entry: dict[str, Any] = {
            "pose": list(x), "report_q": q_rep.tolist(),
            "report_q_fk_position": T_rep[:3, 3].tolist(),
            "report_q_position_error_m": float(np.linalg.norm(T_rep[:3, 3] - p)),
            "report_q_within_limits": bool(np.all(robot.within_limits(q_rep))),
            "required_wrist_offset_m": float(rho * abs(math.sin(math.atan2(p[1], p[0]) - q_rep[0]))),
            "conventions": {},
        }
        for axes in EULER_CONVENTIONS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                res = ik(robot, kin.pose_from_position_euler(x, axes), q_ref=q_rep)
            cands = np.vstack([res.solutions, res.rejected]) if len(res.rejected) else res.solutions
            d = np.max(np.abs(cands - q_rep), axis=1) if len(cands) else np.zeros(0)
            entry["conventions"][axes] = {
                "n_candidates": res.n_candidates, "n_within_limits": len(res),
                "solutions": res.solutions.tolist(), "residuals": res.residuals.tolist(),
                "rejected": res.rejected.tolist(), "reason": res.reason,
                "nearest_to_report": cands[int(np.argmin(d))].tolist() if len(d) else None,
                "nearest_distance_rad": float(d.min()) if len(d) else None,
            }
        out[key] = entry
    return out


def _symbolic_text(robot: Robot) -> tuple[str, dict[str, Any]]:
    """Symbolic H_n^0 and J of a DH arm, from [`acs.symbolic`][acs.symbolic] (imported lazily)."""
    if robot.definition is None:
        return "symbolic: only for DH arms (rrr, rpr, irb1600, link1); this robot is a plain URDF", {}
    try:
        from ..symbolic import SymbolicArm  # lazy: sympy is slow to import
    except ImportError as exc:
        return f"symbolic: acs.symbolic is not available ({exc}); closed forms not printed", {}
    import sympy as sp

    arm = SymbolicArm(robot.definition)
    simplify = robot.nq <= 3
    H, J = arm.ee_pose(simplify=simplify), arm.jacobian(simplify=simplify)
    n = len(robot.definition.rows)
    lines = [f"symbolic H_{n}^0 (end effector){'' if simplify else ' (not simplified)'}:",
             *arm.entry_lines("H", H[:3, :], skip_zeros=False), "symbolic J (rows ṗ, ω; base axes):",
             *arm.entry_lines("J", J, skip_zeros=False)]
    data = {"H": arm.entries(H), "J": arm.entries(J), "latex_H": sp.latex(H), "latex_J": sp.latex(J)}
    return "\n".join(lines), data


# ------------------------------------------------------------------------------ the homework


@register("hw1", "Kinematics: DH table, H_i^0, FK, all IK solutions, J and J_A",
          robots=("rrr", "rpr", "irb1600"), group="kinematics", seed="000", config=NoConfig)
def hw1(run: Run, _cfg: NoConfig) -> None:
    """Seed 000 §1 (and 001 §2, 002's IK) for any arm."""
    robot = run.robot
    run.out.title = "Kinematics: DH table, H_i^0, FK, IK, J, J_A"
    q = robot.check_q(run.q, "--q") if run.q is not None else default_q(robot)
    metrics = run.metrics
    metrics["q"] = q.tolist()
    run.results["pose"] = q  # the configuration printed: what --animate/--live show
    robot.warn_limits(q, "--q")

    if robot.definition is not None:
        run.table(Table.from_rows(["row", "joint", "a", "α", "d", "θ"], robot.definition.table(), fmt=F4,
                                  title="DH table (standard DH: H_i^{i-1} = Rz(θ) Tz(d) Tx(a) Rx(α); lengths m, "
                                  "angles rad)"), blank=False)
        metrics["dh_table"] = [{"row": f"{i}-{i + 1}", "joint": r.joint, "a": r.a, "alpha": r.alpha, "d": r.d,
                                "theta": r.theta} for i, r in enumerate(robot.definition.rows)]
        E = np.array(robot.definition.ee, dtype=float)
        metrics["ee_in_last_dh_frame"] = E.tolist()
        if not np.allclose(E, np.eye(4)):
            run.print(f"end-effector frame in DH frame {len(robot.definition.rows)}:", fmt_matrix(E, indent="    "))
    else:
        names = [robot.model.names[i + 1] for i in range(robot.nq)]
        run.table(Table([Column("joint", names), Column("type", robot.joint_types),
                         Column("lower", robot.lower, fmt=F4), Column("upper", robot.upper, fmt=F4)],
                        title=f"no DH table: {robot.urdf_path} is a plain URDF; its joints:"), blank=False)
        metrics["joints"] = [{"name": nm, "type": t, "lower": float(lo), "upper": float(hi)}
                             for nm, t, lo, hi in zip(names, robot.joint_types, robot.lower, robot.upper)]
    run.print("", f"q = {fmt_vector(q, F4)}  [rad{', m' if 'prismatic' in robot.joint_types else ''}]", "")

    names, frames = kin.joint_frames(robot, q)
    for nm, H in zip(names, frames):
        run.print(f"{nm} =", fmt_matrix(H))
    metrics["frames"] = {nm: H.tolist() for nm, H in zip(names, frames)}

    T = kin.fk(robot, q)
    x = kin.pose_vector(robot, q)
    run.print("", f"forward kinematics of frame {robot.ee_frame!r}:", fmt_matrix(T),
              f"  p = {fmt_vector(T[:3, 3], F4)} m,  ZYZ (φ, ϑ, ψ) = {fmt_vector(x[3:], F4)} rad", "")
    metrics["fk"] = {"T": T.tolist(), "p": T[:3, 3].tolist(), "zyz": x[3:].tolist()}

    problems = _ik_section(run, q, T)

    J = kin.jacobian(robot, q)
    JA = kin.analytical_jacobian(robot, q)
    rows_used = slice(0, 3) if robot.nq <= 3 else slice(0, 6)
    sv = np.linalg.svd(J[rows_used], compute_uv=False)
    sigma_min = float(sv[min(J[rows_used].shape) - 1]) if sv.size else 0.0
    manip = float(np.prod(sv))  # Yoshikawa's √det(J Jᵀ) = the product of the singular values
    run.print("", "geometric Jacobian J (rows ṗ [m/s], ω [rad/s]; base axes):", fmt_matrix(J),
              "analytical Jacobian J_A (rows ṗ, ZYZ rates φ̇ ϑ̇ ψ̇):", fmt_matrix(JA),
              f"  smallest singular value of the {'position rows of J' if robot.nq <= 3 else 'J'}: {sigma_min:.4g}; "
              f"manipulability (product of the singular values) {manip:.4g}")
    singular = sigma_min < SINGULAR_SIGMA
    if singular:
        run.warn(f"{robot.name}: J is singular at q = {fmt_vector(q, F4)} (σ_min = {sigma_min:.2e})")
    zyz_singular = bool(abs(math.sin(x[4])) < 1e-3)
    TA = np.eye(6)  # the RRR's J = T_A J_A identity, shown (the report's §1.5.2)
    TA[3:, 3:] = kin.zyz_rate_matrix(x[3:])
    metrics.update(jacobian=J.tolist(), analytical_jacobian=JA.tolist(), sigma_min=sigma_min, manipulability=manip,
                   singular=singular, zyz_singular=zyz_singular,
                   ta_ja_minus_j=None if zyz_singular else float(np.abs(TA @ JA - J).max()))

    report = HW1_REPORT.get(robot.definition.name if robot.definition is not None else None)
    if report is not None:
        run.print("")
        report(run)
    if run.opts.symbolic:
        sym_text, sym = _symbolic_text(robot)
        run.print("", sym_text)
        if sym:
            metrics["symbolic"] = sym
    for msg in problems:  # a warning too, issued last (where the warnings list always had it)
        run.warn(msg)
    if not within(float(metrics["ik"]["max_residual"]), IK_RESIDUAL_TOL):  # NaN included
        problems.append(f"IK residual {fmt_difference(metrics['ik']['max_residual'])} above {IK_RESIDUAL_TOL:g}")
    if problems:
        run.fail("IK check failed: " + "; ".join(problems))


def _ik_section(run: Run, q: NDArray[np.float64], T: NDArray[np.float64]) -> list[str]:
    """All IK solutions of the FK pose, printed and in ``metrics["ik"]``; the problems found."""
    robot = run.robot
    # all solutions of the FK pose (its position for fewer than 6 joints), nearest q first; closed form where
    # available, else damped least squares from the home pose
    res = ik(robot, T if robot.nq >= 6 else T[:3, 3], q_ref=q, q0=robot.home())
    if res.method == "numeric":
        count = f"{len(res)} solution (damped least squares, {res.n_candidates} start(s); no closed form)"
    else:
        count = (f"{len(res)} solution(s) within the joint limits, of {res.n_candidates} distinct solution(s) "
                 "of the kinematics")
    run.print(f"inverse kinematics of that {'position' if res.mode == 'position' else 'pose'} ({res.method}): {count}")
    if len(res):
        S = np.asarray(res.solutions)
        run.table(Table([Column("#", list(range(1, len(res) + 1))),
                         *[Column(f"q{i + 1}", S[:, i], fmt=F4) for i in range(robot.nq)],
                         Column("FK residual", res.residuals, fmt="{:.1e}"),
                         Column("|q − q_ref|", np.linalg.norm(S - q, axis=1), fmt=F4)]), blank=False)
    if res.reason:
        run.print(f"  no solution: {res.reason}")
    if len(res.rejected):
        run.print(f"  {len(res.rejected)} solution(s) of the kinematics outside the joint limits:",
                  fmt_matrix(res.rejected, indent="    "))
    run.print(*[f"  note: {n}" for n in res.notes])
    q_in = robot.in_limits(q)  # the turn of q inside the limits: the one IK returns
    found_q = bool(any(np.max(np.abs(s - q_in)) < 1e-7 for s in res.solutions))
    problems = []
    if res.method != "numeric" and np.all(robot.within_limits(q)) and not found_q and not res.notes:
        problems.append("IK did not return the configuration it started from")
    run.metrics["ik"] = {**res.as_dict(), "contains_q": found_q}
    return problems


def _seed002_section(run: Run) -> None:
    study = run.results["seed002"] = run.metrics["seed002"] = seed002_goal_pose_study(run.robot)
    run.print("seed 002 goal poses [x, y, z, π/3, π/6, π/4] (its task-space section) and its IK results q_i, q_f "
              "(its joint-space table):")
    for key, e in study.items():
        run.print(f"  {key}: pose {fmt_vector(e['pose'], F4)}; report q = {fmt_vector(e['report_q'], F4)}",
                  f"    FK of the report's q on acs's IRB1600: p = {fmt_vector(e['report_q_fk_position'], F4)} m "
                  f"(error {e['report_q_position_error_m']:.3f} m); within acs's limits: "
                  f"{'yes' if e['report_q_within_limits'] else 'no'}",
                  f"    the report's q1 would need the flange {e['required_wrist_offset_m']:.3f} m off the wrist "
                  "centre (the IRB1600's is 0.065 m)")
        conv = e["conventions"]
        run.table(Table([Column("Euler", list(conv)), Column("R =", [EULER_CONVENTIONS[a] for a in conv]),
                         Column("solutions", [c["n_candidates"] for c in conv.values()]),
                         Column("in limits", [c["n_within_limits"] for c in conv.values()]),
                         Column("nearest to report", [c["nearest_distance_rad"] for c in conv.values()], unit="rad",
                                fmt=F4)]), blank=False)
        run.print(*[f"    {axes}: {fmt_vector(s, F4)}" for axes, c in conv.items() for s in c["solutions"]])
        run.compare(f"seed 002 q_{key[0]}: FK position error of the report's q on acs's kinematics [m]",
                    round(e["report_q_position_error_m"], 4), 0.0,
                    "the report's IK result does not reproduce its goal pose on ABB's kinematics (its own DH model "
                    "or an unprinted pose; see docs/kinematics.md)")
        zyx = conv["zyx"]
        run.compare(f"seed 002 q_{key[0]}: IK solutions within the joint limits (zyx Euler)", zyx["n_within_limits"],
                    None, zyx["reason"] or "closed form, all solutions; the report gives one")


#: hw1's study of a report, per shipped arm (seed 002's goal poses and IK results on the IRB1600)
HW1_REPORT: dict[str | None, Callable[[Run], None]] = {"irb1600": _seed002_section}
