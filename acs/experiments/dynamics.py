"""Homeworks 2–5: energies, the dynamic model B, C, g, RNEA vs Lagrangian, operational space.

``acs hw2 … hw5 --robot rrr|rpr|irb1600|<urdf> [--q Q…] [--v V…] [--json] [--symbolic]``

- **hw2** (seed 000 §2, seed 001 §3.1–3.2): link masses and CoMs, U(q) in closed form (DH arms),
  U and T at a state, the maximum of U (the RRR report's claim: at (0, π/2, 0)), the reports'
  U and T coefficients beside acs's.
- **hw3** (seed 000 §3, seed 001 §3.3): B, C, g at (q, q̇); the RRR's gravity table at the four
  configurations of §3.3 beside the printed torques; the RPR's g (16) and B (14) term by term.
- **hw4** (seed 000 §4): RNEA (Pinocchio) and Lagrangian (acs.lagrange, no Pinocchio) torques
  side by side with their difference at a few states.
- **hw5** (seed 000 §5): the operational-space model Λ ẍ + μ + η = F (the report's B_A, C_A ẋ,
  g_A) at (q, q̇), and the check τ = Jᵀ F = RNEA for a square Jacobian.
"""
from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np

from .. import dynamics as dyn
from ..lagrange import Lagrangian
from ..robot import Robot, load
from . import Arg, Comparison, Options, Output, register
from .kinematics import default_q, fmt_matrix, fmt_num, fmt_table, fmt_vector

G = 9.81
PI2 = math.pi / 2

#: seed 000 §3.3: configurations and printed gravity torques [N m]
RRR_GRAVITY_TABLE: tuple[tuple[str, tuple[float, float, float], tuple[float, float, float]], ...] = (
    ("1 (home)", (0.0, 0.0, 0.0), (0.0, 358.7, 148.8)),
    ("2", (0.0, 0.0, PI2), (0.0, 209.9, 0.0)),
    ("3", (0.0, PI2, 0.0), (0.0, 0.0, 0.0)),
    ("4", (0.0, PI2, PI2), (0.0, -148.8, -148.8)),
)
#: seed 000 §2.5: U(θ) = 148.8 sin(θ2 + θ3) + 209.9 sin θ2, maximal at (0, π/2, 0)
RRR_U_PRINTED = {"sin(θ2+θ3)": 148.8, "sin θ2": 209.9}
RRR_U_MAX_AT = (0.0, PI2, 0.0)
#: seed 001 (12), (13), (14)
RPR_U_PRINTED = {"sin q1": 9.81, "cos q3 sin q1": 0.7848, "1": 4.4145}
RPR_T_PRINTED = {"q̇1² cos² q3": 0.0063, "q̇1² cos q3": 0.0320, "q̇1²": 0.2653, "q̇2²": 1.0,
                 "q̇2 q̇3 cos q3": -0.0800, "q̇3²": 0.0128}
RPR_B_PRINTED = {"B11: 1": 0.5305, "B11: cos q3": 0.064, "B11: cos² q3": 0.0126, "B22": 2.0,
                 "B23: cos q3": -0.08, "B33": 0.0256}
RPR_B_REPRODUCED = ("B11: cos q3", "B22", "B23: cos q3")
RPR_GRAVITY_STATES: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.0), (PI2, 0.0, 0.0), (math.pi / 4, 0.1, math.pi / 3), (-math.pi / 3, -0.2, 2 * math.pi / 3))

V_ARG = Arg(("--v",), {"type": float, "nargs": "+", "default": None, "metavar": "V",
                       "help": "joint velocities [rad/s, m/s] (default 1 each)"})
A_ARG = Arg(("--a",), {"type": float, "nargs": "+", "default": None, "metavar": "A",
                       "help": "joint accelerations [rad/s², m/s²] (default 1 each)"})
KIND_ARG = Arg(("--kind",), {"choices": ("analytical", "geometric"), "default": "analytical",
                             "help": "Jacobian of the operational space: ZYZ analytical J_A or geometric J"})

RTOL = 1e-9
#: torque differences are relative to max(‖τ‖∞, TAU_FLOOR) [N m or N]: a τ that vanishes (the
#: link pointing up at rest) has no scale of its own
TAU_FLOOR = 1.0


# ---------------------------------------------------------------------------- helpers


def _state(robot: Robot, opts: Options) -> tuple[np.ndarray, np.ndarray]:
    q = robot.check_q(opts.q, "--q") if opts.q is not None else default_q(robot)
    v_in = opts.extra.get("v")
    v = robot.check_v(v_in, "--v") if v_in is not None else np.ones(robot.nv)
    robot.warn_limits(q, "--q")
    return q, v


def _arm(robot: Robot) -> str | None:
    """The shipped arm's name (``rrr``, ``rpr``, …) or None for a plain URDF (even one named rrr)."""
    return robot.definition.name if robot.definition is not None else None


def _symbolic_arm(robot: Robot):
    """The cached SymbolicArm of a shipped DH arm, or None (plain URDF)."""
    if robot.definition is None:
        return None
    from ..symbolic import symbolic_arm

    return symbolic_arm(robot.definition.name)


def _sstr(expr: Any) -> str:
    import sympy as sp

    return sp.sstr(expr)


def _matrix_lines(name: str, M: Any) -> list[str]:
    lines = []
    for i in range(M.rows):
        for j in range(M.cols):
            if M[i, j] != 0:
                lines.append(f"  {name}[{i + 1},{j + 1}] = {_sstr(M[i, j])}")
    return lines or [f"  {name} = 0"]


def _coefficients(expr: Any) -> dict[str, float]:
    """Term → coefficient of an expanded sympy expression (constant under ``"1"``)."""
    import sympy as sp

    return {("1" if k == 1 else _sstr(k)): float(v) for k, v in sp.expand(expr).as_coefficients_dict().items()}


def _body_table(robot: Robot, lag: Lagrangian) -> str:
    rows = []
    for name, m, pc, Iw, Jp, Jo in lag.com_jacobians(np.zeros(lag.n)):
        lk = next(lk for lk in lag._links if lk.name == name)
        rows.append([name, fmt_num(m, 3), fmt_vector(lk.com, 4), fmt_vector(np.diag(lk.inertia), 4)])
    return fmt_table(["link", "mass [kg]", "CoM in link frame [m]", "inertia diag about CoM [kg m²]"], rows)


def _u_maximum(robot: Robot, starts: int) -> tuple[np.ndarray, float]:
    """Maximum of U inside the joint limits (multi-start bounded quasi-Newton; exact gradient g)."""
    from scipy.optimize import minimize

    rng = np.random.default_rng(2)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    best_q, best_u = None, -np.inf
    for _ in range(starts):
        q0 = robot.random_q(rng)
        res = minimize(lambda q: -dyn.potential_energy(robot, q), q0, jac=lambda q: -dyn.gravity(robot, q),
                       method="L-BFGS-B", bounds=list(zip(lo, hi)), options={"gtol": 1e-12, "ftol": 1e-15})
        if -res.fun > best_u:
            best_q, best_u = res.x, -res.fun
    return np.asarray(best_q), float(best_u)


def _signed(x: float, digits: int = 4) -> str:
    """``x`` with a sign, without a ``-0.0000``."""
    return f"{(0.0 if abs(x) < 0.5 * 10.0 ** -digits else x):+.{digits}f}"


def comparison_table(comparisons: Sequence[Comparison]) -> str:
    """The report's numbers beside acs's: quantity, acs, published, deviation, note."""
    rows = []
    for c in comparisons:
        dev = c.deviation
        rows.append([c.quantity, str(c.acs), "-" if c.published is None else str(c.published),
                     "-" if dev is None else f"{dev:+.3g}", c.reason])
    return fmt_table(["quantity", "acs", "published", "deviation", "note"], rows)


def _wrap(x: np.ndarray) -> np.ndarray:
    return np.array([math.remainder(v, 2 * math.pi) for v in x])


def _finish(out: Output, text: list[str], metrics: dict[str, Any], rec: list[Any], problems: list[str]) -> Output:
    warned = [str(w.message) for w in rec]
    for msg in warned:
        warnings.warn(msg, stacklevel=1)
    out.warnings = warned
    metrics["status"] = "ok" if not problems else "; ".join(problems)
    out.metrics = metrics
    out.text = "\n".join(text)
    return out


# ---------------------------------------------------------------------------- hw2


@register("hw2", "Energies: link masses and CoMs, U(q) in closed form, U and T at a state, U's maximum",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", arguments=[V_ARG], seed="000")
def hw2(robot_name: str, opts: Options) -> Output:
    """Seed 000 §2 and seed 001 §3.1–3.2 for any arm."""
    robot = load(robot_name)
    out = Output("hw2", robot.name, title="Energies: U(q) and T(q, q̇)")
    text: list[str] = []
    metrics: dict[str, Any] = {}
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        q, v = _state(robot, opts)
        out.results["pose"] = q  # the configuration printed: what --animate/--live show
        lag = Lagrangian(robot)
        metrics.update(q=q.tolist(), v=v.tolist(), gravity=robot.gravity.tolist())
        text.append(f"bodies of {robot.name} (acs.lagrange reads them from {robot.urdf_path.name}; URDF link i is "
                    "DH frame i):")
        text.append(_body_table(robot, lag))
        text.append(f"gravity g₀ = {fmt_vector(robot.gravity, 2)} m/s² (world frame)")

        arm = _symbolic_arm(robot)
        if arm is not None:
            U = arm.closed_forms()["U"] if robot.nq <= 3 else arm.evaluate(arm.potential_energy())
            coeffs = _coefficients(U)
            metrics["U_closed_form"] = _sstr(U)
            metrics["U_coefficients"] = coeffs
            text.append("")
            text.append("U(q) = Σ m_i g₀ z_Ci (zero at the base frame's height), with the definition's values:")
            text.append(f"  U = {_sstr(U)}  [J]")
            if opts.symbolic:
                text.append("  parametric: U = " + _sstr(arm.potential_energy()))
                metrics["U_latex"] = arm.latex(U)
                if robot.nq <= 3:
                    T = arm.closed_forms()["T"]
                    text.append("  T(q, q̇) = " + _sstr(T))
                    metrics["T_closed_form"] = _sstr(T)
                    metrics["T_latex"] = arm.latex(T)
            _hw2_published(robot, arm, U, out, text, metrics)

        # U and T at the state
        U_pin, U_lag = dyn.potential_energy(robot, q), lag.potential_energy(q)
        fixed = sum(-m * float(lag.gravity_vector @ pc) for _, m, pc, _, Jp, Jo in lag.com_jacobians(q)
                    if not Jp.any() and not Jo.any())
        T_pin, T_lag = dyn.kinetic_energy(robot, q, v), lag.kinetic_energy(q, v)
        T_b = 0.5 * float(v @ dyn.mass_matrix(robot, q) @ v)
        text.append("")
        text.append(f"at q = {fmt_vector(q)}, q̇ = {fmt_vector(v)}:")
        text.append(fmt_table(["quantity", "Pinocchio", "Lagrangian", "difference"], [
            ["U [J]", f"{U_pin:.6f}", f"{U_lag:.6f}", f"{U_pin - U_lag:.1e}"],
            ["T [J]", f"{T_pin:.6f}", f"{T_lag:.6f}", f"{T_pin - T_lag:.1e}"],
            ["½ q̇ᵀ B q̇ [J]", f"{T_b:.6f}", f"{T_lag:.6f}", f"{T_b - T_lag:.1e}"],
        ]))
        if fixed:
            text.append(f"  (U includes {fixed:.4f} J of the bodies fixed to the base, a constant)")
        metrics.update(U=U_lag, U_pinocchio=U_pin, U_fixed_bodies=fixed, T=T_lag, T_pinocchio=T_pin)
        scale = max(abs(T_pin), 1.0)  # relative, with a floor of 1 J
        if abs(T_pin - T_lag) > RTOL * scale or abs(U_pin - U_lag) > RTOL * max(abs(U_pin), 1.0):
            problems.append("Pinocchio and Lagrangian energies disagree")
        if _arm(robot) == "rpr":
            T13 = _rpr_t13(q, v)
            out.comparisons.append(Comparison("T(q, q̇) at the state [J] vs (13)", round(T_lag, 6), round(T13, 6),
                                              "(13) = ½ q̇ᵀ B(14) q̇; (14) is not reproducible from Table 1 "
                                              "(docs/robots.md)"))
            text.append(f"  seed 001 (13) at this state: T = {T13:.6f} J (acs {T_lag:.6f} J; see hw3's B (14) analysis)")

        # maximum of U
        starts = 3 if opts.quick else 8
        q_max, u_max = _u_maximum(robot, starts)
        metrics["U_max"] = {"q": _wrap(q_max).tolist(), "U": u_max}
        text.append("")
        text.append(f"maximum of U inside the joint limits ({starts} starts): U = {u_max:.4f} J at q = "
                    f"{fmt_vector(_wrap(q_max))}")
        if _arm(robot) == "rrr":
            u_claim = dyn.potential_energy(robot, RRR_U_MAX_AT)
            verdict = ("confirmed; θ1 is free (U does not depend on it): a line of maxima"
                       if abs(u_claim - u_max) < 1e-6 else f"NOT confirmed: the search found {u_max:.4f} J")
            text.append(f"  seed 000 §2.5.1: maximal at q = (0, π/2, 0): U there = {u_claim:.4f} J, "
                        f"g there = {fmt_vector(dyn.gravity(robot, RRR_U_MAX_AT))} — {verdict}")
            metrics["U_max"]["report_claim_U"] = u_claim
            metrics["U_max"]["claim_confirmed"] = bool(abs(u_claim - u_max) < 1e-6)
            for i in (1, 2):
                out.comparisons.append(Comparison(f"argmax U: θ{i + 1} [rad]", round(float(_wrap(q_max)[i]), 6) or 0.0,
                                                  round(RRR_U_MAX_AT[i], 6), "fminsearch in the report", 1e-4))
            if abs(u_claim - u_max) > 1e-6:
                problems.append("U's maximum is not at (0, π/2, 0)")
        if out.comparisons:
            text.append("")
            text.append("against the report:")
            text.append(comparison_table(out.comparisons))
    return _finish(out, text, metrics, rec, problems)


def _rpr_t13(q: np.ndarray, v: np.ndarray) -> float:
    c = math.cos(q[2])
    return (0.0063 * v[0] ** 2 * c * c + 0.0320 * v[0] ** 2 * c + 0.2653 * v[0] ** 2 + v[1] ** 2
            - 0.0800 * v[1] * v[2] * c + 0.0128 * v[2] ** 2)


def _hw2_published(robot: Robot, arm: Any, U: Any, out: Output, text: list[str], metrics: dict[str, Any]) -> None:
    import sympy as sp

    if _arm(robot) == "rrr":
        t1, t2, t3 = arm.q
        acs_c = {"sin(θ2+θ3)": float(sp.expand(U).coeff(sp.sin(t2 + t3))), "sin θ2": float(sp.expand(U).coeff(sp.sin(t2)))}
        text.append("  seed 000 §2.5: U(θ) = 148.8 sin(θ2+θ3) + 209.9 sin θ2 (+ a constant: the report's zero is Σ1)")
        for k, p in RRR_U_PRINTED.items():
            out.comparisons.append(Comparison(f"U coefficient of {k} [J]", round(acs_c[k], 4), p,
                                              "link 4 = 8.2 kg (the printed 3.7 kg gives 67.2 and 121.6)", 0.05))
        m4_a = RRR_U_PRINTED["sin(θ2+θ3)"] / (G * 3.7 / 2)
        m4_b = (RRR_U_PRINTED["sin θ2"] / G - 5.0 * 2.0 / 2.0) / 2.0
        text.append(f"  the printed coefficients imply m4 = {m4_a:.3f} kg and {m4_b:.3f} kg (CoM at l4/2); the report's "
                    "§2.3 prints 3.7 kg, which would put the CoM "
                    f"{RRR_U_PRINTED['sin(θ2+θ3)'] / (3.7 * G):.2f} m from joint 3, beyond the 3.7 m link")
        metrics["m4_implied_kg"] = [m4_a, m4_b]
    elif _arm(robot) == "rpr":
        q1, q2, q3 = arm.q
        e = sp.expand(U)
        acs_c = {"sin q1": float(e.coeff(sp.sin(q1)).subs(sp.cos(q3), 0)),
                 "cos q3 sin q1": float(e.coeff(sp.sin(q1)).coeff(sp.cos(q3))),
                 "1": float(e.subs({q1: 0}))}
        text.append("  seed 001 (12): U = g sin q1 + 0.7848 cos q3 sin q1 + 4.4145")
        for k, p in RPR_U_PRINTED.items():
            out.comparisons.append(Comparison(f"U (12) coefficient of {k} [J]", round(acs_c[k], 6), p,
                                              "CoMs chosen to reproduce (12) and (16)", 1e-9))


# ---------------------------------------------------------------------------- hw3


@register("hw3", "Dynamic model: B, C, g at a state and the gravity table of the report",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", arguments=[V_ARG], seed="000")
def hw3(robot_name: str, opts: Options) -> Output:
    """Seed 000 §3 and seed 001 §3.3."""
    robot = load(robot_name)
    out = Output("hw3", robot.name, title="Dynamic model B(q) q̈ + C(q, q̇) q̇ + g(q) = τ")
    text: list[str] = []
    metrics: dict[str, Any] = {}
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        q, v = _state(robot, opts)
        out.results["pose"] = q  # the configuration printed: what --animate/--live show
        lag = Lagrangian(robot)
        B, C, g = dyn.mass_matrix(robot, q), dyn.coriolis_matrix(robot, q, v), dyn.gravity(robot, q)
        Bdot = dyn.mass_matrix_derivatives(robot, q) @ v
        N = Bdot - 2 * C
        eig = np.linalg.eigvalsh(B)
        agree = max(float(np.abs(lag.mass_matrix(q) - B).max() / np.abs(B).max()),
                    float(np.abs(lag.coriolis_matrix(q, v) - C).max() / max(np.abs(C).max(), np.abs(B).max() * np.abs(v).max())),
                    float(np.abs(lag.gravity(q) - g).max() / max(np.abs(g).max(), TAU_FLOOR)))
        text.append(f"at q = {fmt_vector(q)}, q̇ = {fmt_vector(v)} (Pinocchio: CRBA, Christoffel C, generalized gravity):")
        text.append("B(q) =")
        text.append(fmt_matrix(B))
        text.append("C(q, q̇) =")
        text.append(fmt_matrix(C))
        text.append(f"g(q) = {fmt_vector(g)}")
        text.append(f"  B symmetric positive definite: eigenvalues {fmt_vector(eig, 5)}; "
                    f"Ḃ − 2C skew: max |N + Nᵀ| = {np.abs(N + N.T).max():.1e}; "
                    f"Lagrangian (acs.lagrange) agrees to {agree:.1e} relative")
        metrics.update(q=q.tolist(), v=v.tolist(), B=B.tolist(), C=C.tolist(), g=g.tolist(),
                       B_eigenvalues=eig.tolist(), skew_residual=float(np.abs(N + N.T).max()),
                       lagrangian_relative_difference=agree)
        if eig[0] <= 0:
            problems.append("B is not positive definite")
        if agree > RTOL:
            problems.append(f"Lagrangian and Pinocchio disagree ({agree:.1e})")

        if opts.symbolic:
            arm = _symbolic_arm(robot)
            text.append("")
            if arm is None:
                text.append("symbolic: only for DH arms (rrr, rpr, irb1600, link1)")
            else:
                gs = arm.closed_forms()["g"] if robot.nq <= 3 else arm.evaluate(arm.gravity())
                text.append("g(q) closed form (definition's values):")
                text.extend(_matrix_lines("g", gs))
                sym: dict[str, Any] = {"g": [_sstr(e) for e in gs], "g_latex": arm.latex(gs)}
                if robot.nq <= 3:
                    Bs, Cs = arm.closed_forms()["B"], arm.closed_forms()["C"]
                    text.append("B(q) closed form:")
                    text.extend(_matrix_lines("B", Bs))
                    text.append("C(q, q̇) closed form (Christoffel symbols of the first kind):")
                    text.extend(_matrix_lines("C", Cs))
                    sym.update(B=[[_sstr(e) for e in Bs.row(i)] for i in range(Bs.rows)],
                               C=[[_sstr(e) for e in Cs.row(i)] for i in range(Cs.rows)],
                               B_latex=arm.latex(Bs), C_latex=arm.latex(Cs))
                else:
                    text.append("(B and C closed forms are printed for arms of at most 3 joints)")
                metrics["symbolic"] = sym

        text.append("")
        if _arm(robot) == "rrr":
            _hw3_rrr_table(robot, lag, out, text, metrics, problems)
        elif _arm(robot) == "rpr":
            _hw3_rpr(robot, lag, out, text, metrics, problems)
        else:
            poses = robot.named_poses or {"neutral": tuple(robot.neutral())}
            rows = [[name, fmt_vector(p), fmt_vector(dyn.gravity(robot, p), 3)] for name, p in poses.items()]
            text.append("gravity torques at the named poses [N m]:")
            text.append(fmt_table(["pose", "q", "g(q)"], rows))
            metrics["gravity_table"] = {name: dyn.gravity(robot, p).tolist() for name, p in poses.items()}
    return _finish(out, text, metrics, rec, problems)


def _hw3_rrr_table(robot: Robot, lag: Lagrangian, out: Output, text: list[str], metrics: dict[str, Any],
                   problems: list[str]) -> None:
    text.append("seed 000 §3.3: gravity torques τ = g(q) at q̇ = q̈ = 0 [N m]")
    rows, table = [], []
    for label, q, printed in RRR_GRAVITY_TABLE:
        g = dyn.gravity(robot, q)
        g_lag = lag.gravity(q)
        for j in range(3):
            dev = g[j] - printed[j]
            rows.append([label, fmt_vector(q, 4), f"τ{j + 1}", fmt_num(g[j]), f"{printed[j]:.1f}", _signed(dev)])
            reason = ("printed 358.7 = 209.9 + 148.8; 358.7517 rounds to 358.8" if printed[j] == 358.7
                      else "to the printed digits")
            out.comparisons.append(Comparison(f"config {label} τ{j + 1} [N m]", round(float(g[j]), 4), printed[j],
                                              reason, 0.1))
            if abs(dev) >= 0.1:
                problems.append(f"config {label} τ{j + 1}: {g[j]:.4f} vs printed {printed[j]}")
        if np.abs(g - g_lag).max() > RTOL * max(np.abs(g).max(), 1.0):
            problems.append(f"config {label}: Lagrangian gravity differs")
        table.append({"config": label, "q": list(q), "acs": g.tolist(), "lagrangian": g_lag.tolist(),
                      "published": list(printed)})
    text.append(fmt_table(["config", "q [rad]", "joint", "acs", "published", "deviation"], rows))
    text.append("  (link 4 = 8.2 kg: the report's 3.7 kg does not reproduce this table — docs/robots.md)")
    metrics["gravity_table"] = table


def _rpr_g16(q: Sequence[float]) -> np.ndarray:
    q1, _, q3 = q
    return np.array([0.3924 * math.cos(q1) * (2 * math.cos(q3) + 25), 0.0, -0.7848 * math.sin(q1) * math.sin(q3)])


def rpr_b_terms(lag: Lagrangian) -> dict[str, float]:
    """The RPR's B(q) as B11 = k0 + k1 cos q3 + k2 cos² q3, B22, B23 / cos q3, B33 (from the Lagrangian)."""
    qs = [np.array([0.3, 0.0, x]) for x in (0.0, PI2, math.pi, 1.0)]
    Bs = [lag.mass_matrix(q) for q in qs]
    A = np.array([[1.0, math.cos(q[2]), math.cos(q[2]) ** 2] for q in qs])
    k, *_ = np.linalg.lstsq(A, np.array([B[0, 0] for B in Bs]), rcond=None)
    return {"B11: 1": float(k[0]), "B11: cos q3": float(k[1]), "B11: cos² q3": float(k[2]), "B22": float(Bs[0][1, 1]),
            "B23: cos q3": float(Bs[0][1, 2]), "B33": float(Bs[0][2, 2])}


def _hw3_rpr(robot: Robot, lag: Lagrangian, out: Output, text: list[str], metrics: dict[str, Any],
             problems: list[str]) -> None:
    text.append("seed 001 (16): g(q) = [0.3924 cos q1 (2 cos q3 + 25), 0, −0.7848 sin q1 sin q3] [N m, N]")
    rows, table = [], []
    for q in RPR_GRAVITY_STATES:
        g, g16 = dyn.gravity(robot, q), _rpr_g16(q)
        rows.append([fmt_vector(q, 4), fmt_vector(g, 4), fmt_vector(g16, 4), f"{np.abs(g - g16).max():.1e}"])
        for j in (0, 2):
            out.comparisons.append(Comparison(f"g{j + 1} (16) at q = {fmt_vector(q, 3)}", round(float(g[j]), 6),
                                              round(float(g16[j]), 6), "exact (CoMs from (12), (16))", 1e-9))
        if np.abs(g - g16).max() > 1e-9:
            problems.append(f"g (16) not reproduced at {q}")
        table.append({"q": list(q), "acs": g.tolist(), "published": g16.tolist()})
    text.append(fmt_table(["q", "acs g(q)", "(16)", "max difference"], rows))
    metrics["gravity_table"] = table
    terms = rpr_b_terms(lag)
    text.append("")
    text.append("seed 001 (14): B(q) term by term (acs: Table 1 inertias; see docs/robots.md)")
    brows = []
    for k, p in RPR_B_PRINTED.items():
        same = k in RPR_B_REPRODUCED
        brows.append([k, fmt_num(terms[k]), fmt_num(p), _signed(terms[k] - p), "yes" if same else "no"])
        out.comparisons.append(Comparison(f"B (14) {k}", round(terms[k], 6), p,
                                          "reproduced" if same else "not reproducible from Table 1 (docs/robots.md)",
                                          1e-9 if same else None))
    text.append(fmt_table(["term", "acs", "(14)", "difference", "reproduced"], brows))
    metrics["B_terms"] = {"acs": terms, "published": RPR_B_PRINTED}


# ---------------------------------------------------------------------------- hw4


@register("hw4", "Newton–Euler (RNEA) vs Lagrangian torques, side by side",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", arguments=[V_ARG, A_ARG], seed="000")
def hw4(robot_name: str, opts: Options) -> Output:
    """Seed 000 §4: the same τ from the recursive Newton–Euler algorithm and from B q̈ + C q̇ + g."""
    robot = load(robot_name)
    out = Output("hw4", robot.name, title="RNEA (Pinocchio) vs Lagrangian (acs.lagrange) torques")
    text: list[str] = []
    metrics: dict[str, Any] = {}
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        q, v = _state(robot, opts)
        out.results["pose"] = q  # the configuration printed: what --animate/--live show
        a_in = opts.extra.get("a")
        a = robot.check_v(a_in, "--a") if a_in is not None else np.ones(robot.nv)
        lag = Lagrangian(robot)
        rng = np.random.default_rng(4)
        states = [("given", q, v, a), ("static", q, np.zeros(robot.nv), np.zeros(robot.nv))]
        for k in range(1 if opts.quick else 3):
            states.append((f"random {k + 1}", robot.random_q(rng), rng.standard_normal(robot.nv),
                           rng.standard_normal(robot.nv)))
        worst = 0.0
        results = []
        for label, qs, vs, as_ in states:
            t_rnea = dyn.inverse_dynamics(robot, qs, vs, as_)
            t_lag = lag.inverse_dynamics(qs, vs, as_)
            rel = float(np.abs(t_rnea - t_lag).max() / max(np.abs(t_rnea).max(), TAU_FLOOR))
            worst = max(worst, rel)
            text.append(f"state {label}: q = {fmt_vector(qs)}, q̇ = {fmt_vector(vs)}, q̈ = {fmt_vector(as_)}")
            rows = [[f"τ{j + 1}", f"{t_rnea[j]:.9f}", f"{t_lag[j]:.9f}", f"{t_rnea[j] - t_lag[j]:+.1e}"]
                    for j in range(robot.nv)]
            text.append(fmt_table(["joint", "RNEA", "Lagrangian", "difference"], rows))
            text.append(f"  max relative difference {rel:.1e}")
            text.append("")
            results.append({"label": label, "q": qs.tolist(), "v": vs.tolist(), "a": as_.tolist(),
                            "rnea": t_rnea.tolist(), "lagrangian": t_lag.tolist(), "relative_difference": rel})
        text.append(f"largest relative difference (to max(‖τ‖∞, 1 N m)) over {len(states)} states: {worst:.1e} "
                    f"(tolerance {RTOL:g}); "
                    "seed 000 §4.3: 'The output is the same'")
        out.comparisons.append(Comparison("max |τ_RNEA − τ_Lagrange| / max(‖τ‖∞, 1)", float(f"{worst:.3e}"), 0.0,
                                          "seed 000 §4.3: 'The output is the same'", RTOL))
        metrics.update(states=results, max_relative_difference=worst)
        if worst > RTOL:
            problems.append(f"RNEA and Lagrangian differ by {worst:.1e}")
    return _finish(out, text, metrics, rec, problems)


# ---------------------------------------------------------------------------- hw5


@register("hw5", "Operational-space dynamic model: Λ, μ, η",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", arguments=[V_ARG, KIND_ARG], seed="000")
def hw5(robot_name: str, opts: Options) -> Output:
    """Seed 000 §5: Λ(q) ẍ + μ(q, q̇) + η(q) = F with Λ = (J B⁻¹ Jᵀ)⁻¹, μ = Λ (J B⁻¹ C q̇ − J̇ q̇), η = Λ J B⁻¹ g."""
    robot = load(robot_name)
    kind = opts.extra.get("kind") or "analytical"
    out = Output("hw5", robot.name, title=f"Operational space ({kind} Jacobian): Λ ẍ + μ + η = F")
    text: list[str] = []
    metrics: dict[str, Any] = {}
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        q, v = _state(robot, opts)
        out.results["pose"] = q  # the configuration printed: what --animate/--live show
        op = dyn.operational_space(robot, q, v, kind=kind)
        m = op.J.shape[0]
        rows_name = "position (x, y, z)" if m == 3 else ("position + ZYZ angles" if kind == "analytical" else "[p; ω]")
        text.append(f"at q = {fmt_vector(q)}, q̇ = {fmt_vector(v)}; task coordinates: {rows_name} of {robot.ee_frame!r}")
        if m < 6:
            text.append(f"  ({robot.nv} joints: the operational space is the {m}-dimensional position task)")
        text.append(f"J ({kind}, {m}×{robot.nv}) =")
        text.append(fmt_matrix(op.J))
        text.append("Λ = (J B⁻¹ Jᵀ)⁻¹  (the report's B_A) =")
        text.append(fmt_matrix(op.Lambda))
        text.append(f"μ = Λ (J B⁻¹ C q̇ − J̇ q̇)  (C_A ẋ) = {fmt_vector(op.mu)}")
        text.append(f"η = Λ J B⁻¹ g  (g_A) = {fmt_vector(op.eta)}")
        text.append(f"J̇ q̇ = {fmt_vector(op.jdot_v)}")
        metrics.update(q=q.tolist(), v=v.tolist(), kind=kind, J=op.J.tolist(), Lambda=op.Lambda.tolist(),
                       mu=op.mu.tolist(), eta=op.eta.tolist(), jdot_v=op.jdot_v.tolist(), singular=op.singular)
        if op.singular:
            warnings.warn(f"{robot.name}: J B⁻¹ Jᵀ is ill conditioned at q = {fmt_vector(q)}: Λ uses a damped inverse",
                          stacklevel=1)
        # check: for a square J, τ = Jᵀ (Λ ẍ + μ + η) with ẍ = J q̈ + J̇ q̇ is RNEA's τ
        if m == robot.nv and not op.singular:
            a = np.random.default_rng(5).standard_normal(robot.nv)
            xdd = op.J @ a + op.jdot_v
            tau_os = op.J.T @ (op.Lambda @ xdd + op.mu + op.eta)
            tau = dyn.inverse_dynamics(robot, q, v, a)
            rel = float(np.abs(tau_os - tau).max() / max(np.abs(tau).max(), TAU_FLOOR))
            cond = float(np.linalg.cond(op.J))
            text.append(f"check: Jᵀ(Λ ẍ + μ + η) = RNEA τ for a random q̈: relative difference {rel:.1e} "
                        f"(cond J = {cond:.1f})")
            metrics["consistency"] = {"relative_difference": rel, "cond_J": cond}
            if rel > 1e-12 * max(cond, 1.0) ** 2:
                problems.append(f"operational-space model inconsistent with RNEA ({rel:.1e})")
        else:
            text.append("check: J is not square (redundant arm or singular): τ = Jᵀ F leaves the null space free; "
                        "no torque check")
        if opts.symbolic:
            arm = _symbolic_arm(robot)
            text.append("")
            if arm is None or robot.nq > 3:
                text.append("symbolic: J_A closed form printed for DH arms of at most 3 joints; "
                            "like the report, Λ, μ, η are too long to print")
            else:
                JA = arm.analytical_jacobian()
                text.append("J_A(q) closed form (φ, ϑ: ZYZ angles of the end effector):")
                text.extend(_matrix_lines("J_A", JA))
                metrics["symbolic"] = {"J_A": [[_sstr(e) for e in JA.row(i)] for i in range(JA.rows)],
                                       "J_A_latex": arm.latex(JA)}
    return _finish(out, text, metrics, rec, problems)
