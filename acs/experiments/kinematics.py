"""Homework 1: DH table, H_i^0, forward kinematics, all IK solutions, J and J_A.

``acs hw1 --robot rrr|rpr|irb1600|ur5|panda|<urdf> [--q ...] [--json] [--symbolic]``.

For the IRB1600 it also solves seed 002's goal poses ``[0.5, 1, 0.5, π/3, π/6, π/4]`` and
``[−0.5, 0.5, 0.5, π/3, π/6, π/4]`` for three Euler conventions and sets the solutions beside
the report's ``q_i``, ``q_f`` (see ``docs/kinematics.md``).
"""
from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from .. import kinematics as kin
from ..checks import fmt_difference, within
from ..ik import IKResult, has_closed_form, ik, ik_numeric
from ..robot import Robot, load
from . import Comparison, Options, Output, register

#: seed 002 (task-space section): goal poses (position [m], Euler angles [rad])
SEED002_POSES: dict[str, tuple[float, ...]] = {
    "initial": (0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4),
    "final": (-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4),
}
#: seed 002 (joint-space inverse dynamics table): its IK results q_i, q_f [rad]
SEED002_Q: dict[str, tuple[float, ...]] = {
    "initial": (2.1845, -0.5092, 1.0618, 0.1590, 0.3621, -1.0926),
    "final": (-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357),
}
#: Euler conventions a Robotics Toolbox user may have meant, R = R_a1(θ1) R_a2(θ2) R_a3(θ3)
EULER_CONVENTIONS: dict[str, str] = {
    "zyx": "rotz·roty·rotx (RTB 10 rpy2tr default, MATLAB eul2tform)",
    "xyz": "rotx·roty·rotz (RTB 9 rpy2tr default)",
    "zyz": "rotz·roty·rotz (eul2tr, the course's ZYZ)",
}

SINGULAR_SIGMA = 1e-6


# ------------------------------------------------------------------------------ formatting


def fmt_num(x: float, digits: int = 4) -> str:
    x = float(x)
    if abs(x) < 0.5 * 10.0**-digits:
        x = 0.0
    return f"{x:.{digits}f}"


def fmt_matrix(M: np.ndarray, digits: int = 4, indent: str = "  ") -> str:
    """Rows of a matrix with right-aligned columns."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    cells = [[fmt_num(v, digits) for v in row] for row in M]
    width = max([digits + 4, *(len(c) for row in cells for c in row)])
    return "\n".join(indent + "  ".join(c.rjust(width) for c in row) for row in cells)


def fmt_table(headers: Sequence[str], rows: Sequence[Sequence[Any]], indent: str = "  ") -> str:
    """A plain aligned table (numbers right-aligned, text left-aligned)."""
    text = [[str(h) for h in headers]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in text) for i in range(len(headers))]
    numeric = [all(_is_number(r[i]) for r in text[1:]) for i in range(len(headers))]
    out = []
    for k, row in enumerate(text):
        cells = [c.rjust(w) if numeric[i] else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths))]
        out.append(indent + "  ".join(cells).rstrip())
        if k == 0:
            out.append(indent + "  ".join("-" * w for w in widths))
    return "\n".join(out)


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def fmt_vector(v: Sequence[float], digits: int = 4) -> str:
    return "(" + ", ".join(fmt_num(x, digits) for x in v) + ")"


# ------------------------------------------------------------------------------ pieces


def dh_table_rows(robot: Robot) -> list[dict[str, Any]]:
    """The DH rows of a shipped arm: a [m], α [rad], d [m], θ [rad] and the joint variable."""
    rows = []
    k = 0
    for i, r in enumerate(robot.definition.rows, start=1):  # type: ignore[union-attr]
        if r.joint == "fixed":
            var = "-"
        else:
            k += 1
            var = f"q{k}"
        theta = _with_offset(var, r.theta) if r.joint == "revolute" else fmt_num(r.theta)
        d = _with_offset(var, r.d) if r.joint == "prismatic" else fmt_num(r.d)
        rows.append({"row": f"{i - 1}-{i}", "joint": r.joint, "a": r.a, "alpha": r.alpha, "d": r.d, "theta": r.theta,
                     "a_text": fmt_num(r.a), "alpha_text": fmt_num(r.alpha), "d_text": d, "theta_text": theta})
    return rows


def _with_offset(var: str, offset: float) -> str:
    """``q2 − 1.5708``, ``q2 + 0.3000`` or ``q2``."""
    if abs(offset) < 1e-12:
        return var
    return f"{var} {'−' if offset < 0 else '+'} {abs(offset):.4f}"


def joint_frames(robot: Robot, q: np.ndarray) -> tuple[list[str], list[np.ndarray]]:
    """``H_i^0``: the DH frames of a shipped arm, else each joint's frame of the URDF."""
    if robot.definition is not None:
        return [f"H_{i}^0" for i in range(1, len(robot.definition.rows) + 1)], kin.dh_frames(robot, q)[1:]
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    names = [f"joint {robot.model.names[i]}" for i in range(1, robot.model.njoints)]
    return names, [np.array(data.oMi[i].homogeneous) for i in range(1, robot.model.njoints)]


def solve_fk_pose(robot: Robot, q: np.ndarray, T: np.ndarray) -> IKResult:
    """All IK solutions of the pose ``T`` (closed form where available), nearest ``q`` first."""
    target = T if robot.nq >= 6 else T[:3, 3]
    if has_closed_form(robot):
        return ik(robot, target, q_ref=q)
    start = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    return ik_numeric(robot, target, q0=start, q_ref=q)


def seed002_goal_pose_study(robot: Robot | None = None) -> dict[str, Any]:
    """Seed 002's goal poses on acs's IRB1600, for each Euler convention, beside its ``q_i``, ``q_f``.

    Returns, per pose and convention: every solution of the kinematics (``candidates``), those
    inside the joint limits (``solutions``), the candidate nearest the report's q (max-norm
    distance [rad]); and, per pose, the FK of the report's q on acs's model with its position
    error [m], and the flange-to-wrist distance the report's ``q1`` would require
    (model-independent: ``ρ |sin(azimuth(p) − q1)|`` for an arm whose joint 1 is a vertical axis
    through the base origin and whose wrist centre lies in the plane of ``q1``).
    """
    robot = robot or load("irb1600")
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
            T = kin.pose_from_position_euler(x, axes)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                res = ik(robot, T, q_ref=q_rep)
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
    """Symbolic H_n^0 and J of a DH arm, from :mod:`acs.symbolic` (imported lazily)."""
    if robot.definition is None:
        return "symbolic: only for DH arms (rrr, rpr, irb1600, link1); this robot is a plain URDF", {}
    try:
        from ..symbolic import SymbolicArm  # lazy: sympy is slow to import
    except ImportError as exc:  # the module is written by another helper; say so plainly
        return f"symbolic: acs.symbolic is not available ({exc}); closed forms not printed", {}
    import sympy as sp

    arm = SymbolicArm(robot.definition)
    simplify = robot.nq <= 3
    H = arm.ee_pose(simplify=simplify)
    J = arm.jacobian(simplify=simplify)
    n = len(robot.definition.rows)
    lines = [f"symbolic H_{n}^0 (end effector){'' if simplify else ' (not simplified)'}:"]
    for i in range(3):
        for j in range(4):
            lines.append(f"  H[{i + 1},{j + 1}] = {sp.sstr(H[i, j])}")
    lines.append("symbolic J (rows ṗ, ω; base axes):")
    for i in range(J.rows):
        for j in range(J.cols):
            lines.append(f"  J[{i + 1},{j + 1}] = {sp.sstr(J[i, j])}")
    data = {"H": [[sp.sstr(H[i, j]) for j in range(4)] for i in range(4)],
            "J": [[sp.sstr(J[i, j]) for j in range(J.cols)] for i in range(J.rows)],
            "latex_H": sp.latex(H), "latex_J": sp.latex(J)}
    return "\n".join(lines), data


#: largest FK residual of an IK solution hw1 accepts [m, rad]
IK_RESIDUAL_TOL = 1e-8

#: hw1's configuration without ``--q``: generic (not singular, all IK branches present); the
#: arms' home poses are singular (RRR and RPR stretched, IRB1600 wrist at q5 = 0)
HW1_DEFAULT_Q: dict[str, tuple[float, ...]] = {
    "rrr": (math.pi / 6, math.pi / 3, 2 * math.pi / 3),
    "rpr": (math.pi / 6, 0.1, math.pi / 4),
    "irb1600": (math.pi / 6, math.pi / 6, -math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2),
}


def default_q(robot: Robot) -> np.ndarray:
    """hw1's configuration when ``--q`` is not given (see :data:`HW1_DEFAULT_Q`), else home / neutral."""
    if robot.definition is not None and robot.definition.name in HW1_DEFAULT_Q:
        return np.array(HW1_DEFAULT_Q[robot.definition.name])
    for name in ("home",):
        if name in robot.named_poses:
            return robot.pose(name)
    return robot.neutral()


# ------------------------------------------------------------------------------ the homework


@register("hw1", "Kinematics: DH table, H_i^0, FK, all IK solutions, J and J_A",
          robots=("rrr", "rpr", "irb1600"), group="kinematics", seed="000")
def hw1(robot_name: str, opts: Options) -> Output:
    """Seed 000 §1 (and 001 §2, 002's IK) for any arm."""
    robot = load(robot_name)
    q = robot.check_q(opts.q, "--q") if opts.q is not None else default_q(robot)
    out = Output("hw1", robot.name, title="Kinematics: DH table, H_i^0, FK, IK, J, J_A")
    text: list[str] = []
    metrics: dict[str, Any] = {"q": q.tolist()}
    caught: list[str] = []
    out.results["pose"] = q  # the configuration printed: what --animate/--live show

    def note(msg: str) -> None:
        caught.append(msg)

    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        robot.warn_limits(q, "--q")

        # DH table
        if robot.definition is not None:
            rows = dh_table_rows(robot)
            text.append("DH table (standard DH: H_i^{i-1} = Rz(θ) Tz(d) Tx(a) Rx(α); lengths m, angles rad)")
            text.append(fmt_table(["row", "joint", "a", "α", "d", "θ"],
                                  [[r["row"], r["joint"], r["a_text"], r["alpha_text"], r["d_text"], r["theta_text"]]
                                   for r in rows]))
            metrics["dh_table"] = [{k: r[k] for k in ("row", "joint", "a", "alpha", "d", "theta")} for r in rows]
            E = np.array(robot.definition.ee, dtype=float)
            metrics["ee_in_last_dh_frame"] = E.tolist()
            if not np.allclose(E, np.eye(4)):
                text.append(f"end-effector frame in DH frame {len(rows)}:")
                text.append(fmt_matrix(E, indent="    "))
        else:
            text.append(f"no DH table: {robot.urdf_path} is a plain URDF; its joints:")
            jrows = [[robot.model.names[i + 1], t, fmt_num(lo), fmt_num(hi)]
                     for i, (t, lo, hi) in enumerate(zip(robot.joint_types, robot.lower, robot.upper))]
            text.append(fmt_table(["joint", "type", "lower", "upper"], jrows))
            metrics["joints"] = [{"name": r[0], "type": r[1], "lower": float(robot.lower[i]),
                                  "upper": float(robot.upper[i])} for i, r in enumerate(jrows)]
        text.append("")
        text.append(f"q = {fmt_vector(q)}  [rad{', m' if 'prismatic' in robot.joint_types else ''}]")

        # frames
        names, frames = joint_frames(robot, q)
        text.append("")
        for nm, H in zip(names, frames):
            text.append(f"{nm} =")
            text.append(fmt_matrix(H))
        metrics["frames"] = {nm: H.tolist() for nm, H in zip(names, frames)}

        # FK
        T = kin.fk(robot, q)
        x = kin.pose_vector(robot, q)
        text.append("")
        text.append(f"forward kinematics of frame {robot.ee_frame!r}:")
        text.append(fmt_matrix(T))
        text.append(f"  p = {fmt_vector(T[:3, 3])} m,  ZYZ (φ, ϑ, ψ) = {fmt_vector(x[3:])} rad")
        metrics["fk"] = {"T": T.tolist(), "p": T[:3, 3].tolist(), "zyz": x[3:].tolist()}

        # IK
        res = solve_fk_pose(robot, q, T)
        text.append("")
        what = "position" if res.mode == "position" else "pose"
        if res.method == "numeric":
            count = f"{len(res)} solution (damped least squares, {res.n_candidates} start(s); no closed form)"
        else:
            count = (f"{len(res)} solution(s) within the joint limits, of {res.n_candidates} distinct solution(s) "
                     "of the kinematics")
        text.append(f"inverse kinematics of that {what} ({res.method}): {count}")
        if len(res):
            headers = ["#", *[f"q{i + 1}" for i in range(robot.nq)], "FK residual", "|q − q_ref|"]
            rows_ik = [[str(k + 1), *[fmt_num(v) for v in s], f"{r:.1e}", fmt_num(np.linalg.norm(s - q))]
                       for k, (s, r) in enumerate(zip(res.solutions, res.residuals))]
            text.append(fmt_table(headers, rows_ik))
        if res.reason:
            text.append(f"  no solution: {res.reason}")
        if len(res.rejected):
            text.append(f"  {len(res.rejected)} solution(s) of the kinematics outside the joint limits:")
            text.append(fmt_matrix(res.rejected, indent="    "))
        for n in res.notes:
            text.append(f"  note: {n}")
        found_q = bool(any(np.max(np.abs(s - q)) < 1e-7 for s in res.solutions))
        if res.method != "numeric" and np.all(robot.within_limits(q)) and not found_q and not res.notes:
            note("IK did not return the configuration it started from")
        metrics["ik"] = {"method": res.method, "mode": res.mode, "solutions": res.solutions.tolist(),
                         "residuals": res.residuals.tolist(), "n_candidates": res.n_candidates,
                         "rejected": res.rejected.tolist(), "reason": res.reason, "notes": res.notes,
                         "max_residual": res.max_residual, "contains_q": found_q}

        # Jacobians
        J = kin.jacobian(robot, q)
        rows_used = slice(0, 3) if robot.nq <= 3 else slice(0, 6)
        sv = np.linalg.svd(J[rows_used], compute_uv=False)
        sigma_min = float(sv[min(J[rows_used].shape) - 1]) if sv.size else 0.0
        JA = kin.analytical_jacobian(robot, q)
        text.append("")
        text.append("geometric Jacobian J (rows ṗ [m/s], ω [rad/s]; base axes):")
        text.append(fmt_matrix(J))
        text.append("analytical Jacobian J_A (rows ṗ, ZYZ rates φ̇ ϑ̇ ψ̇):")
        text.append(fmt_matrix(JA))
        label = "position rows of J" if robot.nq <= 3 else "J"
        # Yoshikawa's √det(J Jᵀ) = product of the singular values (also when J has fewer columns than rows)
        manip = float(np.prod(sv))
        text.append(f"  smallest singular value of the {label}: {sigma_min:.4g}; manipulability "
                    f"(product of the singular values) {manip:.4g}")
        singular = sigma_min < SINGULAR_SIGMA
        if singular:
            warnings.warn(f"{robot.name}: J is singular at q = {fmt_vector(q)} (σ_min = {sigma_min:.2e})",
                          stacklevel=1)
        metrics["jacobian"] = J.tolist()
        metrics["analytical_jacobian"] = JA.tolist()
        metrics["sigma_min"] = sigma_min
        metrics["manipulability"] = manip
        metrics["singular"] = singular
        metrics["zyz_singular"] = bool(abs(math.sin(x[4])) < 1e-3)

        # the RRR's J = T_A J_A identity, shown (the report's §1.5.2)
        TA = np.eye(6)
        TA[3:, 3:] = kin.zyz_rate_matrix(x[3:])
        metrics["ta_ja_minus_j"] = float(np.abs(TA @ JA - J).max()) if not metrics["zyz_singular"] else None

        # seed 002
        if robot.definition is not None and robot.definition.name == "irb1600":
            text.append("")
            text.extend(_seed002_text(robot, out))
            metrics["seed002"] = out.results["seed002"]

        if opts.symbolic:
            text.append("")
            sym_text, sym = _symbolic_text(robot)
            text.append(sym_text)
            if sym:
                metrics["symbolic"] = sym

    warned = [str(w.message) for w in rec] + caught
    for msg in warned:  # re-issue so that the CLI prints them as one line each
        warnings.warn(msg, stacklevel=1)
    out.warnings = warned
    if not within(res.max_residual, IK_RESIDUAL_TOL):  # NaN included
        caught.append(f"IK residual {fmt_difference(res.max_residual)} above {IK_RESIDUAL_TOL:g}")
    metrics["status"] = "ok" if not caught else "IK check failed: " + "; ".join(caught)
    out.metrics = metrics
    out.text = "\n".join(text)
    return out


def _seed002_text(robot: Robot, out: Output) -> list[str]:
    study = seed002_goal_pose_study(robot)
    lines = ["seed 002 goal poses [x, y, z, π/3, π/6, π/4] (its task-space section) and its IK results q_i, q_f "
             "(its joint-space table):"]
    for key, e in study.items():
        lines.append(f"  {key}: pose {fmt_vector(e['pose'])}; report q = {fmt_vector(e['report_q'])}")
        lines.append(f"    FK of the report's q on acs's IRB1600: p = {fmt_vector(e['report_q_fk_position'])} m "
                     f"(error {e['report_q_position_error_m']:.3f} m); within acs's limits: "
                     f"{'yes' if e['report_q_within_limits'] else 'no'}")
        lines.append(f"    the report's q1 would need the flange {e['required_wrist_offset_m']:.3f} m off the wrist "
                     "centre (the IRB1600's is 0.065 m)")
        rows = []
        for axes, c in e["conventions"].items():
            rows.append([axes, EULER_CONVENTIONS[axes], str(c["n_candidates"]), str(c["n_within_limits"]),
                         fmt_num(c["nearest_distance_rad"]) if c["nearest_distance_rad"] is not None else "-"])
        lines.append(fmt_table(["Euler", "R =", "solutions", "in limits", "nearest to report [rad]"], rows,
                               indent="    "))
        for axes, c in e["conventions"].items():
            for s in c["solutions"]:
                lines.append(f"    {axes}: {fmt_vector(s)}")
        out.comparisons.append(Comparison(
            f"seed 002 q_{key[0]}: FK position error of the report's q on acs's kinematics [m]",
            round(e["report_q_position_error_m"], 4), 0.0,
            "the report's IK result does not reproduce its goal pose on ABB's kinematics (its own DH model or "
            "an unprinted pose; see docs/kinematics.md)"))
        zyx = e["conventions"]["zyx"]
        out.comparisons.append(Comparison(
            f"seed 002 q_{key[0]}: IK solutions within the joint limits (zyx Euler)", zyx["n_within_limits"], None,
            zyx["reason"] or "closed form, all solutions; the report gives one"))
    out.results["seed002"] = study
    return lines
