"""Homeworks 2–5: energies, the dynamic model B, C, g, Newton–Euler vs Pinocchio vs Lagrangian, operational space.

``acs hw2 … hw5 --robot rrr|rpr|irb1600|<urdf> [--q Q…] [--v V…] [--json] [--symbolic]``

- **hw2** (seed 000 §2, seed 001 §3.1–3.2): link masses and CoMs, U(q) in closed form (DH arms),
  U and T at a state, the maximum of U (the RRR report's claim: at (0, π/2, 0)), the reports'
  U and T coefficients beside acs's.
- **hw3** (seed 000 §3, seed 001 §3.3): B, C, g at (q, q̇); the RRR's gravity table at the four
  configurations of §3.3 beside the printed torques; the RPR's g (16) and B (14) term by term.
- **hw4** (seed 000 §4): the hand-written recursive Newton–Euler (acs.newton_euler) torques beside
  Pinocchio's RNEA and the Lagrangian at a few states; B, C q̇, g from RNE runs beside CRBA /
  Pinocchio and the Lagrangian; the per-link forward/backward quantities at the given state.
- **hw5** (seed 000 §5): the operational-space model Λ ẍ + μ + η = F (the report's B_A, C_A ẋ,
  g_A) at (q, q̇), and the check τ = Jᵀ F = RNEA for a square Jacobian.
"""
from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np

from .. import dynamics as dyn
from ..checks import exceeds, fmt_difference, max_abs_difference, relative_difference, within, worst
from ..lagrange import Lagrangian
from ..newton_euler import NewtonEuler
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
#: why the other three differ (hw3 measures each statement; docs/dynamics.md)
RPR_B_REASONS = {
    "B11: 1": "depends on link 1's unprinted CoM (U fixes only c1x + c2x): 0.518 m from joint 1 gives 0.5305",
    "B11: cos² q3": "robust: I3yy − I3xx + m3 r3², all fixed by Table 1 and U (12); (14) lacks m3 r3²",
    "B33": "depends on Table 1's missing I3zz: 0.0192 gives 0.0256",
}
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
        # relative, with a floor of 1 J; a NaN energy fails (checks.relative_difference is inf then)
        if exceeds(worst(relative_difference(T_pin, T_lag, floor=1.0), relative_difference(U_pin, U_lag, floor=1.0)),
                   RTOL):
            problems.append("Pinocchio and Lagrangian energies disagree")
        if _arm(robot) == "rpr":
            T13 = _rpr_t13(q, v)
            out.comparisons.append(Comparison("T(q, q̇) at the state [J] vs (13)", round(T_lag, 6), round(T13, 6),
                                              "(13) = ½ q̇ᵀ B(14) q̇; B (14) differs from Table 1's B in three "
                                              "terms (hw3)"))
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
                       if within(abs(u_claim - u_max), 1e-6) else f"NOT confirmed: the search found {u_max:.4f} J")
            text.append(f"  seed 000 §2.5.1: maximal at q = (0, π/2, 0): U there = {u_claim:.4f} J, "
                        f"g there = {fmt_vector(dyn.gravity(robot, RRR_U_MAX_AT))} — {verdict}")
            metrics["U_max"]["report_claim_U"] = u_claim
            metrics["U_max"]["claim_confirmed"] = within(abs(u_claim - u_max), 1e-6)
            for i in (1, 2):
                out.comparisons.append(Comparison(f"argmax U: θ{i + 1} [rad]", round(float(_wrap(q_max)[i]), 6) or 0.0,
                                                  round(RRR_U_MAX_AT[i], 6), "fminsearch in the report", 1e-4))
            if exceeds(abs(u_claim - u_max), 1e-6):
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
        fit = rrr_link4_mass_fit()
        text.append(f"  link 4's mass fitted to the printed U on the model (least squares, {fit['states']} states, "
                    f"with a free constant): m4 = {fit['m4']:.4f} kg, rms residual {fit['rms']:.4f} J; the report's §2.3 "
                    f"prints 3.7 kg, which leaves an rms residual of {fit['rms_3_7']:.2f} J")
        metrics["m4_fit"] = fit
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
        agree = worst(relative_difference(B, lag.mass_matrix(q)),  # inf when any value is not finite
                      relative_difference(C, lag.coriolis_matrix(q, v), floor=np.abs(B).max() * np.abs(v).max()),
                      relative_difference(g, lag.gravity(q), floor=TAU_FLOOR))
        text.append(f"at q = {fmt_vector(q)}, q̇ = {fmt_vector(v)} (Pinocchio: CRBA, Christoffel C, generalized gravity):")
        text.append("B(q) =")
        text.append(fmt_matrix(B))
        text.append("C(q, q̇) =")
        text.append(fmt_matrix(C))
        text.append(f"g(q) = {fmt_vector(g)}")
        text.append(f"  B symmetric positive definite: eigenvalues {fmt_vector(eig, 5)}; "
                    f"Ḃ − 2C skew: max |N + Nᵀ| = {np.abs(N + N.T).max():.1e}; "
                    + (f"Lagrangian (acs.lagrange) agrees to {agree:.1e} relative" if within(agree, RTOL) else
                       f"Lagrangian (acs.lagrange) DIFFERS: {fmt_difference(agree)} relative"))
        metrics.update(q=q.tolist(), v=v.tolist(), B=B.tolist(), C=C.tolist(), g=g.tolist(),
                       B_eigenvalues=eig.tolist(), skew_residual=float(np.abs(N + N.T).max()),
                       lagrangian_relative_difference=agree)
        if not eig[0] > 0:  # NaN included
            problems.append("B is not positive definite")
        if exceeds(agree, RTOL):
            problems.append(f"Lagrangian and Pinocchio disagree: relative difference {fmt_difference(agree)}")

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
            if not abs(dev) < 0.1:  # NaN included
                problems.append(f"config {label} τ{j + 1}: {g[j]:.4f} vs printed {printed[j]}")
        if exceeds(relative_difference(g, g_lag, floor=1.0), RTOL):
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
        if exceeds(max_abs_difference(g, g16), 1e-9):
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
                                          "reproduced" if same else RPR_B_REASONS[k], 1e-9 if same else None))
    text.append(fmt_table(["term", "acs", "(14)", "difference", "reproduced"], brows))
    metrics["B_terms"] = {"acs": terms, "published": RPR_B_PRINTED}
    fam = rpr_b_family()
    metrics["B_terms_family"] = fam
    text.append("")
    c2, k0, b33 = fam["cos2"], fam["const"], fam["B33"]
    text.append("which differences are robust (the same for every parameter set consistent with Table 1 and U (12)) "
                "and which depend on what the report does not print (measured on variants of the model):")
    text.append(f"  B11 cos² q3: ROBUST. = I3yy − I3xx + m3 r3² = {fmt_num(c2['I3yy_minus_I3xx'])} (Table 1) + "
                f"{fmt_num(c2['m3_r3_squared'])} (r3 = {c2['r3']:.4f} m, fixed by U's 0.7848) = {fmt_num(c2['acs'])}; "
                f"no unprinted parameter enters (change over the family {c2['max_change_over_family']:.0e}). "
                "(14)'s 0.0126 is I3yy − I3xx alone: m3 r3² is missing")
    text.append(f"  B11 constant: NOT ROBUST. = I1zz + I2yy + I3xx + m1 u² + m2 (s − u)² + m3 a1², u = link 1's CoM "
                f"distance from joint 1 (unprinted; acs {k0['u_acs']:.4f} m, the link's middle), s = {k0['s']:.4f} m "
                f"(U fixes only m1 c1x + m2 c2x). Family reproducing 0.5305 (Table 1 inertias): u = "
                f"{k0['u_solutions'][0]:.4f} m or {k0['u_solutions'][1]:.4f} m (B11 constant there "
                f"{fmt_num(k0['at_solution'])})")
    text.append(f"  B33: NOT ROBUST. = I3zz + m3 r3², I3zz missing from Table 1's text (acs {fmt_num(b33['I3zz_acs'])}, "
                f"Table 2's estimate). Family reproducing 0.0256: I3zz = {fmt_num(b33['I3zz_solution'])} (B33 there "
                f"{fmt_num(b33['at_solution'])}); with Table 1's I3xx + I3yy = {fmt_num(b33['I3xx_plus_I3yy'])} that is "
                "not a physically valid tensor (triangle inequality)")
    text.append("  B11 cos q3, B22, B23: ROBUST and reproduced (masses and CoMs only, fixed by U (12))")
    if not fam["U_unchanged"]:
        problems.append("the RPR CoM family changes U (12)")


def rrr_link4_mass_fit(states: int = 60) -> dict[str, float]:
    """Least-squares fit of the RRR's link-4 mass to seed 000 §2.5's printed U on the model.

    U(q; m4) = U_rest(q) + m4 u4(q) is affine in m4 (u4 measured on Lagrangians of the RRR with
    link 4 at 1 and 2 kg, every other parameter the definition's); (m4, c) minimise
    Σ (148.8 sin(θ2+θ3) + 209.9 sin θ2 + c − U(q; m4))² over seeded random q. Returns m4 [kg],
    the rms residual [J], and the rms residual with m4 = 3.7 kg and only c fitted [J].
    """
    import dataclasses
    import tempfile
    from pathlib import Path

    from ..robots import DEFINITIONS, write_urdf
    from ..robots.dh import Inertial

    d = DEFINITIONS["rrr"]
    l4 = d.links[3]
    q = np.random.default_rng(26).uniform(-math.pi, math.pi, (states, 3))
    with tempfile.TemporaryDirectory(prefix="acs_rrr_") as tmp:
        lags = []
        for m in (1.0, 2.0):
            path = Path(tmp) / f"rrr_m4_{m:g}.urdf"
            path.write_text(write_urdf(dataclasses.replace(d, links=d.links[:3] + (Inertial(m, l4.com, l4.inertia),))))
            lags.append(Lagrangian(path))
        u1 = np.array([lags[0].potential_energy(x) for x in q])
        u4 = np.array([lags[1].potential_energy(x) for x in q]) - u1
    rest = u1 - u4
    printed = RRR_U_PRINTED["sin(θ2+θ3)"] * np.sin(q[:, 1] + q[:, 2]) + RRR_U_PRINTED["sin θ2"] * np.sin(q[:, 1])
    A = np.column_stack([u4, np.ones(states)])
    (m4, c), *_ = np.linalg.lstsq(A, printed - rest, rcond=None)
    rms = float(np.sqrt(np.mean((A @ [m4, c] - printed + rest) ** 2)))
    r37 = printed - rest - 3.7 * u4
    return {"m4": float(m4), "rms": rms, "rms_3_7": float(np.sqrt(np.mean((r37 - r37.mean()) ** 2))), "states": states}


def _rpr_variant(folder: Any, tag: str, *, u: float | None = None, i3zz: float | None = None) -> Lagrangian:
    """The RPR's Lagrangian with link 1's CoM at ``u`` from joint 1 (link 2's CoM moved so that
    m1 c1x + m2 c2x, hence U (12) and g (16), stay as they are) and/or link 3's zz inertia ``i3zz``."""
    import dataclasses
    from pathlib import Path

    from ..robots import DEFINITIONS, write_urdf
    from ..robots.dh import Inertial

    d = DEFINITIONS["rpr"]
    links = list(d.links)
    if u is not None:
        l1, l2 = links[1], links[2]
        a1 = d.rows[1].a
        shift = (u - a1) - l1.com[0]
        links[1] = Inertial(l1.mass, (l1.com[0] + shift, l1.com[1], l1.com[2]), l1.inertia)
        links[2] = Inertial(l2.mass, (l2.com[0] - shift * l1.mass / l2.mass, l2.com[1], l2.com[2]), l2.inertia)
    if i3zz is not None:
        l3 = links[3]
        inertia = [list(r) for r in l3.inertia]
        inertia[2][2] = i3zz
        links[3] = Inertial(l3.mass, l3.com, tuple(tuple(r) for r in inertia))
    path = Path(folder) / f"rpr_{tag}.urdf"
    path.write_text(write_urdf(dataclasses.replace(d, links=tuple(links))))
    return Lagrangian(path)


def rpr_b_family() -> dict[str, Any]:
    """Which terms of seed 001's B (14) are fixed by Table 1 and U (12), and the parameters that give the others.

    Every number is measured on Lagrangians of RPR variants (no formula is assumed): link 1's
    CoM distance ``u`` from joint 1 (the one CoM coordinate U (12) does not fix: it fixes only
    m1 c1x + m2 c2x), and link 3's zz inertia (missing from Table 1's text). Returns the terms
    of acs's model, the B11 constant as a function of ``u`` (a quadratic) and its solutions for
    0.5305, the I3zz that gives B33 = 0.0256, and whether U stays (12) across the family.
    """
    import tempfile

    from ..robots import DEFINITIONS

    d = DEFINITIONS["rpr"]
    a1 = d.rows[1].a
    u0 = a1 + d.links[1].com[0]
    m3 = d.links[3].mass
    I3 = np.asarray(d.links[3].inertia, dtype=float)
    states = [np.array(x) for x in ((0.3, 0.1, 0.7), (-1.1, -0.2, 2.5), (2.0, 0.05, -0.4))]
    with tempfile.TemporaryDirectory(prefix="acs_rpr_") as tmp:
        base = _rpr_variant(tmp, "base")
        t0 = rpr_b_terms(base)
        us = [u0, u0 + 0.15, u0 + 0.3]
        lags = [_rpr_variant(tmp, f"u{k}", u=x) for k, x in enumerate(us)]
        terms = [rpr_b_terms(lg) for lg in lags]
        same_u = all(abs(lg.potential_energy(q) - base.potential_energy(q)) < 1e-12 for lg in lags for q in states)
        k2, k1, k0 = np.polyfit(us, [t["B11: 1"] for t in terms], 2)
        roots = sorted(float(r.real) for r in np.roots([k2, k1, k0 - RPR_B_PRINTED["B11: 1"]]))
        at_root = rpr_b_terms(_rpr_variant(tmp, "root", u=roots[1]))["B11: 1"]
        robust_over_u = max(abs(t[k] - t0[k]) for t in terms for k in ("B11: cos q3", "B11: cos² q3", "B22",
                                                                        "B23: cos q3", "B33"))
        # B33 = I3zz + m3 r3²: measured with two zz values (affine in I3zz)
        zz = [I3[2, 2], I3[2, 2] + 0.01]
        b33 = [rpr_b_terms(_rpr_variant(tmp, f"zz{k}", i3zz=z))["B33"] for k, z in enumerate(zz)]
        slope = (b33[1] - b33[0]) / (zz[1] - zz[0])
        zz_sol = zz[0] + (RPR_B_PRINTED["B33"] - b33[0]) / slope
        zz_var = _rpr_variant(tmp, "zzsol", i3zz=zz_sol)
        at_zz = rpr_b_terms(zz_var)
        robust_over_zz = max(abs(at_zz[k] - t0[k]) for k in ("B11: 1", "B11: cos q3", "B11: cos² q3", "B22",
                                                             "B23: cos q3"))
        same_u = same_u and all(abs(zz_var.potential_energy(q) - base.potential_energy(q)) < 1e-12 for q in states)
        r3 = float(-t0["B23: cos q3"] / m3)  # link 3's CoM distance from joint 3 (B23 = −m3 r3 cos q3)
        steiner3 = float(b33[0] - slope * zz[0])  # B33 at I3zz = 0: link 3's point-mass term m3 r3²
    return {
        "cos2": {"acs": t0["B11: cos² q3"], "published": RPR_B_PRINTED["B11: cos² q3"],
                 "I3yy_minus_I3xx": float(I3[1, 1] - I3[0, 0]), "m3_r3_squared": steiner3, "r3": r3,
                 "max_change_over_family": max(robust_over_u, abs(at_zz["B11: cos² q3"] - t0["B11: cos² q3"]))},
        "const": {"acs": t0["B11: 1"], "published": RPR_B_PRINTED["B11: 1"], "u_acs": u0,
                  "s": float(-k1 / (2 * d.links[2].mass)), "quadratic": [k2, k1, k0],
                  "u_solutions": roots, "at_solution": at_root},
        "B33": {"acs": t0["B33"], "published": RPR_B_PRINTED["B33"], "I3zz_acs": float(I3[2, 2]),
                "slope": slope, "I3zz_solution": float(zz_sol), "at_solution": at_zz["B33"],
                "I3xx_plus_I3yy": float(I3[0, 0] + I3[1, 1])},
        "robust_terms_max_change": {"over_u": robust_over_u, "over_I3zz": robust_over_zz},
        "U_unchanged": bool(same_u),
    }


# ---------------------------------------------------------------------------- hw4


@register("hw4", "Newton–Euler: RNE torques and B, C q̇, g from RNE runs beside Pinocchio and the Lagrangian",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", arguments=[V_ARG, A_ARG], seed="000")
def hw4(robot_name: str, opts: Options) -> Output:
    """Seed 000 §4: the recursive Newton–Euler algorithm (acs.newton_euler, by hand), its τ and the
    B(q), C(q, q̇) q̇, g(q) it gives (§4.2), beside Pinocchio (RNEA, CRBA) and the Lagrangian."""
    robot = load(robot_name)
    out = Output("hw4", robot.name, title="Newton–Euler (acs.newton_euler) vs Pinocchio vs Lagrangian")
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
        ne = NewtonEuler(robot)
        rng = np.random.default_rng(4)
        states = [("given", q, v, a), ("static", q, np.zeros(robot.nv), np.zeros(robot.nv))]
        for k in range(1 if opts.quick else 3):
            states.append((f"random {k + 1}", robot.random_q(rng), rng.standard_normal(robot.nv),
                           rng.standard_normal(robot.nv)))
        largest = {"rne_vs_pinocchio": 0.0, "rne_vs_lagrangian": 0.0, "pinocchio_vs_lagrangian": 0.0}
        results = []
        text.append("τ = RNE(q, q̇, q̈): acs.newton_euler (Siciliano §7.5, by hand), Pinocchio's RNEA, and the "
                    "Lagrangian B q̈ + C q̇ + g (acs.lagrange)")
        for label, qs, vs, as_ in states:
            t_ne = ne.inverse_dynamics(qs, vs, as_)
            t_pin = dyn.inverse_dynamics(robot, qs, vs, as_)
            t_lag = lag.inverse_dynamics(qs, vs, as_)
            # inf on a non-finite torque, so a NaN can never pass the check
            rel = {"rne_vs_pinocchio": relative_difference(t_ne, t_pin, scale=t_pin, floor=TAU_FLOOR),
                   "rne_vs_lagrangian": relative_difference(t_ne, t_lag, scale=t_pin, floor=TAU_FLOOR),
                   "pinocchio_vs_lagrangian": relative_difference(t_pin, t_lag, scale=t_pin, floor=TAU_FLOOR)}
            for key, x in rel.items():
                largest[key] = worst(largest[key], x)
            text.append(f"state {label}: q = {fmt_vector(qs)}, q̇ = {fmt_vector(vs)}, q̈ = {fmt_vector(as_)}")
            rows = [[f"τ{j + 1}", _f9(t_ne[j]), _f9(t_pin[j]), _f9(t_lag[j]),
                     f"{t_ne[j] - t_pin[j]:+.1e}", f"{t_ne[j] - t_lag[j]:+.1e}"] for j in range(robot.nv)]
            text.append(fmt_table(["joint", "Newton–Euler", "Pinocchio RNEA", "Lagrangian", "NE − Pin", "NE − Lag"],
                                  rows))
            text.append(f"  max relative difference: NE−Pin {fmt_difference(rel['rne_vs_pinocchio'])}, "
                        f"NE−Lag {fmt_difference(rel['rne_vs_lagrangian'])}, "
                        f"Pin−Lag {fmt_difference(rel['pinocchio_vs_lagrangian'])}")
            text.append("")
            results.append({"label": label, "q": qs.tolist(), "v": vs.tolist(), "a": as_.tolist(),
                            "newton_euler": t_ne.tolist(), "rnea": t_pin.tolist(), "lagrangian": t_lag.tolist(),
                            "relative_difference": rel})
        overall = worst(*largest.values())
        text.append(f"largest relative difference (to max(‖τ‖∞, 1 N m)) over {len(states)} states: "
                    f"NE−Pin {fmt_difference(largest['rne_vs_pinocchio'])}, "
                    f"NE−Lag {fmt_difference(largest['rne_vs_lagrangian'])}, "
                    f"Pin−Lag {fmt_difference(largest['pinocchio_vs_lagrangian'])} (tolerance {RTOL:g}): "
                    + ("the same, as seed 000 §4.3 says ('The output is the same')" if within(overall, RTOL) else
                       "they DIFFER (seed 000 §4.3 says 'The output is the same')"))
        metrics.update(states=results, max_relative_difference=overall, max_relative_differences=largest)

        # §4.2: B, C q̇, g from RNE runs, beside CRBA / Pinocchio and the Lagrangian
        matrices = _hw4_matrices(robot, ne, lag, q, v, text)
        metrics["from_rne"] = matrices
        terms_worst = worst(*(m["max_relative_difference"] for m in matrices.values()))
        # the forward and backward passes at the given state
        text.append("")
        _hw4_links(ne, q, v, a, text, metrics)

        out.comparisons.append(Comparison("max |τ_NE − τ_Pinocchio| / max(‖τ‖∞, 1)",
                                          float(f"{largest['rne_vs_pinocchio']:.3e}"), 0.0,
                                          "seed 000 §4.3: 'The output is the same'", RTOL))
        out.comparisons.append(Comparison("max |τ_NE − τ_Lagrange| / max(‖τ‖∞, 1)",
                                          float(f"{largest['rne_vs_lagrangian']:.3e}"), 0.0,
                                          "seed 000 §4.3: 'The output is the same'", RTOL))
        out.comparisons.append(Comparison("B, C q̇, g from RNE runs vs CRBA/Lagrangian (max relative)",
                                          float(f"{terms_worst:.3e}"), 0.0,
                                          "seed 000 §4.2 (the report prints no numbers)", RTOL))
        if exceeds(overall, RTOL):
            problems.append(f"Newton–Euler, Pinocchio and Lagrangian torques differ by {fmt_difference(overall)}")
        if exceeds(terms_worst, RTOL):
            problems.append(f"B, C q̇, g from RNE runs differ from CRBA/Lagrangian by {fmt_difference(terms_worst)}")
    return _finish(out, text, metrics, rec, problems)


def _f9(x: float) -> str:
    """``x`` to 9 decimals without a ``-0.000000000``."""
    return f"{(0.0 if abs(x) < 5e-10 else x):.9f}"


def _hw4_matrices(robot: Robot, ne: NewtonEuler, lag: Lagrangian, q: np.ndarray, v: np.ndarray,
                  text: list[str]) -> dict[str, Any]:
    """B, C q̇, g from RNE runs at (q, q̇) beside Pinocchio and the Lagrangian."""
    B_ne, g_ne, cv_ne = ne.mass_matrix(q), ne.gravity(q), ne.coriolis_vector(q, v)
    B_pin, g_pin = dyn.mass_matrix(robot, q), dyn.gravity(robot, q)
    cv_pin = dyn.nonlinear_effects(robot, q, v) - g_pin
    B_lag, g_lag, cv_lag = lag.mass_matrix(q), lag.gravity(q), lag.coriolis_matrix(q, v) @ v
    b_scale = float(np.abs(B_pin).max())
    scales = {"B": b_scale, "g": max(float(np.abs(g_pin).max()), TAU_FLOOR),
              "Cv": max(float(np.abs(cv_pin).max()), b_scale * float(np.abs(v).max()) ** 2, TAU_FLOOR)}
    out: dict[str, Any] = {}
    text.append("")
    text.append(f"seed 000 §4.2 — B, C q̇, g from RNE runs at q = {fmt_vector(q)}, q̇ = {fmt_vector(v)}:")
    text.append("  g(q) = RNE(q, 0, 0);  column i of B(q) = RNE(q, 0, e_i) − g(q);  C(q, q̇) q̇ = RNE(q, q̇, 0) − g(q)")
    text.append("B(q) from RNE runs =")
    text.append(fmt_matrix(B_ne, 6))
    for key, name, x_ne, x_pin, x_lag, ref in (
            ("B", "B(q)", B_ne, B_pin, B_lag, "CRBA"),
            ("Cv", "C(q, q̇) q̇", cv_ne, cv_pin, cv_lag, "nonLinearEffects − g"),
            ("g", "g(q)", g_ne, g_pin, g_lag, "computeGeneralizedGravity")):
        d_pin = relative_difference(x_ne, x_pin, scale=scales[key])  # inf on a non-finite entry
        d_lag = relative_difference(x_ne, x_lag, scale=scales[key])
        if key != "B":
            text.append(f"{name} from RNE = {fmt_vector(x_ne, 6)}")
            text.append(f"  Pinocchio ({ref}) {fmt_vector(x_pin, 6)}; Lagrangian {fmt_vector(x_lag, 6)}")
        else:
            text.append(f"B(q) Pinocchio ({ref}) =")
            text.append(fmt_matrix(x_pin, 6))
            text.append("B(q) Lagrangian (Σ m Jpᵀ Jp + Joᵀ R I Rᵀ Jo) =")
            text.append(fmt_matrix(x_lag, 6))
        text.append(f"  {name}: max relative difference NE−Pin {fmt_difference(d_pin)}, NE−Lag {fmt_difference(d_lag)}")
        out[key] = {"newton_euler": np.asarray(x_ne).tolist(), "pinocchio": np.asarray(x_pin).tolist(),
                    "lagrangian": np.asarray(x_lag).tolist(), "vs_pinocchio": d_pin, "vs_lagrangian": d_lag,
                    "max_relative_difference": worst(d_pin, d_lag)}
    return out


def _hw4_links(ne: NewtonEuler, q: np.ndarray, v: np.ndarray, a: np.ndarray, text: list[str],
               metrics: dict[str, Any]) -> None:
    """The forward-pass (ω, ω̇, p̈, p̈_C) and backward-pass (f, μ) quantities of RNE(q, q̇, q̈)."""
    res = ne.run(q, v, a)
    text.append(f"Newton–Euler passes at the given state, each vector in its link's own frame (URDF link frame; "
                f"for a DH arm link i is DH frame i); gravity enters as p̈₀ = −g₀ = {fmt_vector(-ne.gravity_vector, 2)}:")
    rows, js = [], []
    for lk in res.links:
        if lk.mass > 0.0:
            rows.append([lk.name, fmt_num(lk.mass, 3), fmt_vector(lk.omega, 3), fmt_vector(lk.omega_dot, 3),
                         fmt_vector(lk.p_ddot, 3), fmt_vector(lk.pc_ddot, 3), fmt_vector(lk.force, 3),
                         fmt_vector(lk.moment, 3)])
        js.append({"link": lk.name, "joint": lk.joint, "mass": lk.mass, "omega": lk.omega.tolist(),
                   "omega_dot": lk.omega_dot.tolist(), "p_ddot": lk.p_ddot.tolist(), "pc_ddot": lk.pc_ddot.tolist(),
                   "force": lk.force.tolist(), "moment": lk.moment.tolist()})
    text.append(fmt_table(["link", "m [kg]", "ω [rad/s]", "ω̇ [rad/s²]", "p̈ origin [m/s²]", "p̈_C [m/s²]",
                           "f [N]", "μ about origin [N m]"], rows))
    text.append("joint torques from the backward pass (f, μ: what the parent exerts through the joint, in the joint "
                "frame, origin on the axis):")
    jrows = []
    for lk in sorted((lk for lk in res.links if lk.joint_index >= 0), key=lambda lk: lk.joint_index):
        kind = "μᵀz" if ne.joint_kinds[lk.joint_index] == "revolute" else "fᵀz"
        z = ne.joint_axes[lk.joint_index]
        jrows.append([lk.joint, fmt_vector(z, 3), fmt_vector(lk.force, 4), fmt_vector(lk.moment, 4), kind,
                      f"{res.tau[lk.joint_index]:.6f}"])
    text.append(fmt_table(["joint", "z", "f [N]", "μ [N m]", "τ =", "τ [N m or N]"], jrows))
    metrics["links"] = js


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
            rel = relative_difference(tau, tau_os, floor=TAU_FLOOR)  # inf on a non-finite value
            cond = float(np.linalg.cond(op.J))
            text.append(f"check: Jᵀ(Λ ẍ + μ + η) = RNEA τ for a random q̈: relative difference {fmt_difference(rel)} "
                        f"(cond J = {cond:.1f})")
            metrics["consistency"] = {"relative_difference": rel, "cond_J": cond}
            if exceeds(rel, 1e-12 * max(cond, 1.0) ** 2):  # a NaN cond makes the tolerance NaN: fails too
                problems.append(f"operational-space model inconsistent with RNEA: relative difference {fmt_difference(rel)}")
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
