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

The checks of the reports are tables keyed by the shipped arm's name (`HW2_REPORT`,
`HW3_REPORT`); any other arm gets the generic part only.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from ..checks import exceeds, fmt_difference, max_abs_difference, relative_difference, within, worst
from ..kinematics import wrap_angle
from ..lagrange import Lagrangian
from ..newton_euler import NewtonEuler
from ..robot import Robot
from ..robots import DEFINITIONS
from ..robots.dh import Inertial
from . import Column, Run, Table, option, register
from ._run import fmt_matrix, fmt_vector
from .scenarios import default_q

Vec = NDArray[np.float64]
PI2 = math.pi / 2
F4 = "{:.4f}"  # numbers of the printed text (the metrics keep every digit)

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
    "B11: cos² q3": "I3yy − I3xx + m3 r3², fixed by Table 1's link-3 entries and U (12): with them (14) lacks "
                    "m3 r3²; the physical I3 = diag(0.0070, 0.0132, 0.0192) (and I1zz = 0.1485) reproduces (14)",
    "B33": "depends on Table 1's missing I3zz: 0.0192 gives 0.0256",
}
RPR_GRAVITY_STATES: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.0), (PI2, 0.0, 0.0), (math.pi / 4, 0.1, math.pi / 3), (-math.pi / 3, -0.2, 2 * math.pi / 3))

RTOL = 1e-9
#: torque differences are relative to max(‖τ‖∞, TAU_FLOOR) [N m or N]: a τ that vanishes (the
#: link pointing up at rest) has no scale of its own
TAU_FLOOR = 1.0


@dataclass(frozen=True)
class StateConfig:
    """hw2 and hw3: the state (q from ``--q``, q̇ from ``--v``)."""

    v: tuple[float, ...] | None = option(None, "joint velocities (default 1 each)", unit="rad/s, m/s", metavar="V")


@dataclass(frozen=True)
class Hw4Config(StateConfig):
    a: tuple[float, ...] | None = option(None, "joint accelerations (default 1 each)", unit="rad/s², m/s²",
                                         metavar="A")


@dataclass(frozen=True)
class Hw5Config(StateConfig):
    kind: str = option("analytical", "Jacobian of the operational space: ZYZ analytical J_A or geometric J",
                       choices=("analytical", "geometric"))


# ---------------------------------------------------------------------------- helpers


def _state(run: Run, cfg: StateConfig, title: str) -> tuple[Vec, Vec]:
    """(q, q̇) of the run: ``--q`` (else [`default_q`][acs.experiments.scenarios.default_q]), ``--v`` (else ones)."""
    robot = run.robot
    run.out.title = title
    q = robot.check_q(run.q, "--q") if run.q is not None else default_q(robot)
    v = robot.check_v(cfg.v, "--v") if cfg.v is not None else np.ones(robot.nv)
    robot.warn_limits(q, "--q")
    run.results["pose"] = q  # the configuration printed: what --animate/--live show
    return q, v


def _arm(robot: Robot) -> str | None:
    """The shipped arm's name (``rrr``, ``rpr``, …) or None for a plain URDF (even one named rrr)."""
    return robot.definition.name if robot.definition is not None else None


def _symbolic_arm(robot: Robot) -> Any:
    """The cached SymbolicArm of a shipped DH arm, or None (plain URDF)."""
    if robot.definition is None:
        return None
    from ..symbolic import symbolic_arm

    return symbolic_arm(robot.definition.name)


# ---------------------------------------------------------------------------- hw2


@register("hw2", "Energies: link masses and CoMs, U(q) in closed form, U and T at a state, U's maximum",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", seed="000", config=StateConfig)
def hw2(run: Run, cfg: StateConfig) -> None:
    """Seed 000 §2 and seed 001 §3.1–3.2 for any arm."""
    q, v = _state(run, cfg, "Energies: U(q) and T(q, q̇)")
    robot, lag, metrics = run.robot, Lagrangian(run.robot), run.metrics
    metrics.update(q=q.tolist(), v=v.tolist(), gravity=robot.gravity.tolist())
    bodies = lag.bodies
    run.table(Table([Column("link", [b.name for b in bodies]),
                     Column("mass", [b.mass for b in bodies], unit="kg", fmt="{:.3f}"),
                     Column("CoM in link frame", [b.com for b in bodies], unit="m"),
                     Column("inertia diag about CoM", [np.diag(b.inertia) for b in bodies], unit="kg m²")],
                    fmt=F4, title=f"bodies of {robot.name} (acs.lagrange reads them from {robot.urdf_path.name}; "
                    "URDF link i is DH frame i):"), blank=False)
    run.print(f"gravity g₀ = {fmt_vector(robot.gravity, '{:.2f}')} m/s² (world frame)")

    arm = _symbolic_arm(robot)
    if arm is not None:
        U = arm.closed_forms()["U"] if robot.nq <= 3 else arm.evaluate(arm.potential_energy())
        metrics.update(U_closed_form=arm.sstr(U), U_coefficients=arm.coefficients(U))
        run.print("", "U(q) = Σ m_i g₀ z_Ci (zero at the base frame's height), with the definition's values:",
                  f"  U = {arm.sstr(U)}  [J]")
        if run.opts.symbolic:
            run.print("  parametric: U = " + arm.sstr(arm.potential_energy()))
            metrics["U_latex"] = arm.latex(U)
            if robot.nq <= 3:
                T_sym = arm.closed_forms()["T"]
                run.print("  T(q, q̇) = " + arm.sstr(T_sym))
                metrics.update(T_closed_form=arm.sstr(T_sym), T_latex=arm.latex(T_sym))

    U_pin, U_lag = dyn.potential_energy(robot, q), lag.potential_energy(q)
    fixed = sum(-m * float(lag.gravity_vector @ pc) for _, m, pc, _, Jp, Jo in lag.com_jacobians(q)
                if not Jp.any() and not Jo.any())
    T_pin, T_lag = dyn.kinetic_energy(robot, q, v), lag.kinetic_energy(q, v)
    T_b = 0.5 * float(v @ dyn.mass_matrix(robot, q) @ v)
    pin_vals, lag_vals = [U_pin, T_pin, T_b], [U_lag, T_lag, T_lag]
    run.print("", f"at q = {fmt_vector(q, F4)}, q̇ = {fmt_vector(v, F4)}:")
    run.table(Table([Column("quantity", ["U [J]", "T [J]", "½ q̇ᵀ B q̇ [J]"]),
                     Column("Pinocchio", pin_vals, fmt="{:.6f}"), Column("Lagrangian", lag_vals, fmt="{:.6f}"),
                     Column("difference", np.subtract(pin_vals, lag_vals), fmt="{:.1e}")]), blank=False)
    if fixed:
        run.print(f"  (U includes {fixed:.4f} J of the bodies fixed to the base, a constant)")
    metrics.update(U=U_lag, U_pinocchio=U_pin, U_fixed_bodies=fixed, T=T_lag, T_pinocchio=T_pin)
    # relative, with a floor of 1 J; a NaN energy fails (checks.relative_difference is inf then)
    if exceeds(worst(relative_difference(T_pin, T_lag, floor=1.0), relative_difference(U_pin, U_lag, floor=1.0)),
               RTOL):
        run.fail("Pinocchio and Lagrangian energies disagree")

    starts = 3 if run.quick else 8
    q_max, u_max = dyn.potential_energy_maximum(robot, starts=starts)
    q_max = wrap_angle(q_max)
    metrics["U_max"] = {"q": q_max.tolist(), "U": u_max}
    run.print("", f"maximum of U inside the joint limits ({starts} starts): U = {u_max:.4f} J at q = "
              f"{fmt_vector(q_max, F4)}")
    report = HW2_REPORT.get(_arm(robot))
    if report is not None:
        run.print("", "against the report:")
        report(run)
        c = run.out.comparisons
        run.table(Table([Column("quantity", [x.quantity for x in c]), Column("acs", [x.acs for x in c], fmt="{:.10g}"),
                         Column("published", [x.published for x in c], fmt="{:.10g}"),
                         Column("deviation", [x.deviation for x in c], fmt="{:+.3g}"),
                         Column("note", [x.reason for x in c])]))


def _hw2_rrr(run: Run) -> None:
    coef = run.metrics["U_coefficients"]  # U's terms as acs.symbolic writes them
    acs_c = {"sin(θ2+θ3)": coef.get("sin(theta_2 + theta_3)", 0.0), "sin θ2": coef.get("sin(theta_2)", 0.0)}
    run.print("  seed 000 §2.5: U(θ) = 148.8 sin(θ2+θ3) + 209.9 sin θ2 (+ a constant: the report's zero is Σ1)")
    for k, p in RRR_U_PRINTED.items():
        run.compare(f"U coefficient of {k} [J]", round(acs_c[k], 4), p,
                    "link 4 = 8.2 kg (the printed 3.7 kg gives 67.2 and 121.6)", 0.05)
    fit = rrr_link4_mass_fit()
    run.print(f"  link 4's mass fitted to the printed U on the model (least squares, {fit['states']} states, with a "
              f"free constant): m4 = {fit['m4']:.4f} kg, rms residual {fit['rms']:.4f} J; the report's §2.3 prints "
              f"3.7 kg, which leaves an rms residual of {fit['rms_3_7']:.2f} J")
    run.metrics["m4_fit"] = fit
    robot = run.robot
    u_claim = dyn.potential_energy(robot, RRR_U_MAX_AT)
    q_max, u_max = run.metrics["U_max"]["q"], run.metrics["U_max"]["U"]  # as hw2 found them
    confirmed = within(abs(u_claim - u_max), 1e-6)
    verdict = ("confirmed; θ1 is free (U does not depend on it): a line of maxima" if confirmed
               else f"NOT confirmed: the search found {u_max:.4f} J")
    run.print(f"  seed 000 §2.5.1: maximal at q = (0, π/2, 0): U there = {u_claim:.4f} J, "
              f"g there = {fmt_vector(dyn.gravity(robot, RRR_U_MAX_AT), F4)} — {verdict}")
    run.metrics["U_max"].update(report_claim_U=u_claim, claim_confirmed=confirmed)
    for i in (1, 2):
        run.compare(f"argmax U: θ{i + 1} [rad]", round(q_max[i], 6) or 0.0, round(RRR_U_MAX_AT[i], 6),
                    "fminsearch in the report", 1e-4)
    if exceeds(abs(u_claim - u_max), 1e-6):
        run.fail("U's maximum is not at (0, π/2, 0)")


def _hw2_rpr(run: Run) -> None:
    coef = run.metrics["U_coefficients"]  # U's terms as acs.symbolic writes them
    acs_c = {"sin q1": coef.get("sin(q_1)", 0.0), "cos q3 sin q1": coef.get("sin(q_1)*cos(q_3)", 0.0),
             "1": coef.get("1", 0.0)}
    run.print("  seed 001 (12): U = g sin q1 + 0.7848 cos q3 sin q1 + 4.4145")
    for k, p in RPR_U_PRINTED.items():
        run.compare(f"U (12) coefficient of {k} [J]", round(acs_c[k], 6), p, "CoMs chosen to reproduce (12) and (16)",
                    1e-9)
    m = run.metrics  # the state and T there, as hw2 wrote them
    c, (v1, v2, v3) = math.cos(m["q"][2]), m["v"]
    t = RPR_T_PRINTED
    T13 = (t["q̇1² cos² q3"] * v1**2 * c * c + t["q̇1² cos q3"] * v1**2 * c + t["q̇1²"] * v1**2 + t["q̇2²"] * v2**2
           + t["q̇2 q̇3 cos q3"] * v2 * v3 * c + t["q̇3²"] * v3**2)
    run.compare("T(q, q̇) at the state [J] vs (13)", round(m["T"], 6), round(T13, 6),
                "(13) = ½ q̇ᵀ B(14) q̇; B (14) differs from Table 1's B in three terms (hw3)")
    run.print(f"  seed 001 (13) at this state: T = {T13:.6f} J (acs {m['T']:.6f} J; see hw3's B (14) analysis)")


#: hw2's checks against a report, per shipped arm
HW2_REPORT: dict[str | None, Callable[[Run], None]] = {"rrr": _hw2_rrr, "rpr": _hw2_rpr}


# ---------------------------------------------------------------------------- hw3


@register("hw3", "Dynamic model: B, C, g at a state and the gravity table of the report",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", seed="000", config=StateConfig)
def hw3(run: Run, cfg: StateConfig) -> None:
    """Seed 000 §3 and seed 001 §3.3."""
    q, v = _state(run, cfg, "Dynamic model B(q) q̈ + C(q, q̇) q̇ + g(q) = τ")
    robot, lag = run.robot, Lagrangian(run.robot)
    B, C, g = dyn.mass_matrix(robot, q), dyn.coriolis_matrix(robot, q, v), dyn.gravity(robot, q)
    N = dyn.mass_matrix_derivatives(robot, q) @ v - 2 * C
    eig = np.linalg.eigvalsh(B)
    agree = worst(relative_difference(B, lag.mass_matrix(q)),  # inf when any value is not finite
                  relative_difference(C, lag.coriolis_matrix(q, v), floor=np.abs(B).max() * np.abs(v).max()),
                  relative_difference(g, lag.gravity(q), floor=TAU_FLOOR))
    run.print(f"at q = {fmt_vector(q, F4)}, q̇ = {fmt_vector(v, F4)} (Pinocchio: CRBA, Christoffel C, generalized "
              "gravity):", "B(q) =", fmt_matrix(B), "C(q, q̇) =", fmt_matrix(C), f"g(q) = {fmt_vector(g, F4)}",
              f"  B symmetric positive definite: eigenvalues {fmt_vector(eig, '{:.5f}')}; "
              f"Ḃ − 2C skew: max |N + Nᵀ| = {np.abs(N + N.T).max():.1e}; "
              + (f"Lagrangian (acs.lagrange) agrees to {agree:.1e} relative" if within(agree, RTOL) else
                 f"Lagrangian (acs.lagrange) DIFFERS: {fmt_difference(agree)} relative"))
    run.metrics.update(q=q.tolist(), v=v.tolist(), B=B.tolist(), C=C.tolist(), g=g.tolist(), B_eigenvalues=eig.tolist(),
                       skew_residual=float(np.abs(N + N.T).max()), lagrangian_relative_difference=agree)
    if not eig[0] > 0:  # NaN included
        run.fail("B is not positive definite")
    if exceeds(agree, RTOL):
        run.fail(f"Lagrangian and Pinocchio disagree: relative difference {fmt_difference(agree)}")
    if run.opts.symbolic:
        _hw3_symbolic(run)
    run.print("")
    HW3_REPORT.get(_arm(robot), _hw3_named_poses)(run, lag)


def _hw3_symbolic(run: Run) -> None:
    robot = run.robot
    arm = _symbolic_arm(robot)
    if arm is None:
        run.print("", "symbolic: only for DH arms (rrr, rpr, irb1600, link1)")
        return
    gs = arm.closed_forms()["g"] if robot.nq <= 3 else arm.evaluate(arm.gravity())
    run.print("", "g(q) closed form (definition's values):", *arm.entry_lines("g", gs))
    sym: dict[str, Any] = {"g": [arm.sstr(e) for e in gs], "g_latex": arm.latex(gs)}
    if robot.nq <= 3:
        Bs, Cs = arm.closed_forms()["B"], arm.closed_forms()["C"]
        run.print("B(q) closed form:", *arm.entry_lines("B", Bs),
                  "C(q, q̇) closed form (Christoffel symbols of the first kind):", *arm.entry_lines("C", Cs))
        sym.update(B=arm.entries(Bs), C=arm.entries(Cs), B_latex=arm.latex(Bs), C_latex=arm.latex(Cs))
    else:
        run.print("(B and C closed forms are printed for arms of at most 3 joints)")
    run.metrics["symbolic"] = sym


def _hw3_named_poses(run: Run, _lag: Lagrangian) -> None:
    robot = run.robot
    poses = robot.named_poses or {"neutral": tuple(robot.neutral())}
    gs = {name: dyn.gravity(robot, p) for name, p in poses.items()}
    run.table(Table([Column("pose", list(poses)), Column("q", list(poses.values()), fmt=F4),
                     Column("g(q)", list(gs.values()), fmt="{:.3f}")],
                    title="gravity torques at the named poses [N m]:"))
    run.metrics["gravity_table"] = {name: g.tolist() for name, g in gs.items()}


def _hw3_rrr(run: Run, lag: Lagrangian) -> None:
    robot = run.robot
    rows, table = [], []
    for label, q, printed in RRR_GRAVITY_TABLE:
        g, g_lag = dyn.gravity(robot, q), lag.gravity(q)
        for j in range(3):
            rows.append((label, q, f"τ{j + 1}", g[j], printed[j], g[j] - printed[j]))
            reason = ("printed 358.7 = 209.9 + 148.8; 358.7517 rounds to 358.8" if printed[j] == 358.7
                      else "to the printed digits")
            run.compare(f"config {label} τ{j + 1} [N m]", round(float(g[j]), 4), printed[j], reason, 0.1)
            if not abs(g[j] - printed[j]) < 0.1:  # NaN included
                run.fail(f"config {label} τ{j + 1}: {g[j]:.4f} vs printed {printed[j]}")
        if exceeds(relative_difference(g, g_lag, floor=1.0), RTOL):
            run.fail(f"config {label}: Lagrangian gravity differs")
        table.append({"config": label, "q": list(q), "acs": g.tolist(), "lagrangian": g_lag.tolist(),
                      "published": list(printed)})
    label_, q_, joint, acs, pub, dev = zip(*rows)
    run.table(Table([Column("config", label_), Column("q", q_, unit="rad"), Column("joint", joint),
                     Column("acs", acs, unit="N m"), Column("published", pub, unit="N m", fmt="{:.1f}"),
                     Column("deviation", dev, unit="N m", fmt="{:+.4f}")], fmt=F4,
                    title="seed 000 §3.3: gravity torques τ = g(q) at q̇ = q̈ = 0 [N m]",
                    note="  (link 4 = 8.2 kg: the report's 3.7 kg does not reproduce this table — docs/robots.md)"),
              blank=False)
    run.metrics["gravity_table"] = table


def _hw3_rpr(run: Run, lag: Lagrangian) -> None:
    robot = run.robot
    table = []
    for q in RPR_GRAVITY_STATES:
        g, g16 = dyn.gravity(robot, q), _rpr_g16(q)
        for j in (0, 2):
            run.compare(f"g{j + 1} (16) at q = {fmt_vector(q, '{:.3f}')}", round(float(g[j]), 6),
                        round(float(g16[j]), 6), "exact (CoMs from (12), (16))", 1e-9)
        if exceeds(max_abs_difference(g, g16), 1e-9):
            run.fail(f"g (16) not reproduced at {q}")
        table.append({"q": list(q), "acs": g.tolist(), "published": g16.tolist()})
    acs, g16s = [np.array(t["acs"]) for t in table], [np.array(t["published"]) for t in table]
    run.table(Table([Column("q", RPR_GRAVITY_STATES), Column("acs g(q)", acs), Column("(16)", g16s),
                     Column("max difference", [np.abs(x - y).max() for x, y in zip(acs, g16s)], fmt="{:.1e}")], fmt=F4,
                    title="seed 001 (16): g(q) = [0.3924 cos q1 (2 cos q3 + 25), 0, −0.7848 sin q1 sin q3] [N m, N]"))
    run.metrics["gravity_table"] = table
    terms = rpr_b_terms(lag)
    keys = list(RPR_B_PRINTED)
    for k, p in RPR_B_PRINTED.items():
        same = k in RPR_B_REPRODUCED
        run.compare(f"B (14) {k}", round(terms[k], 6), p, "reproduced" if same else RPR_B_REASONS[k],
                    1e-9 if same else None)
    run.table(Table([Column("term", keys), Column("acs", [terms[k] for k in keys], fmt=F4),
                     Column("(14)", [RPR_B_PRINTED[k] for k in keys], fmt=F4),
                     Column("difference", [terms[k] - RPR_B_PRINTED[k] for k in keys], fmt="{:+.4f}"),
                     Column("reproduced", [k in RPR_B_REPRODUCED for k in keys])],
                    title="seed 001 (14): B(q) term by term (acs: Table 1 inertias; see docs/robots.md)"))
    run.metrics["B_terms"] = {"acs": terms, "published": RPR_B_PRINTED}
    fam = run.metrics["B_terms_family"] = rpr_b_family()
    c2, k0, b33, phys = fam["cos2"], fam["const"], fam["B33"], fam["physical_set"]
    run.print("which differences are robust (the same for every parameter set consistent with Table 1 and U (12)) "
              "and which depend on what the report does not print (measured on variants of the model):",
              f"  B11 cos² q3: fixed by Table 1's link-3 entries. = I3yy − I3xx + m3 r3² = "
              f"{c2['I3yy_minus_I3xx']:.4f} (Table 1) + {c2['m3_r3_squared']:.4f} (r3 = {c2['r3']:.4f} m, fixed by "
              f"U's 0.7848) = {c2['acs']:.4f}; no unprinted parameter enters (change over the family "
              f"{c2['max_change_over_family']:.0e}). With Table 1's I3xx, I3yy trusted, (14)'s 0.0126 is I3yy − I3xx "
              "alone (m3 r3² missing); with other link-3 entries it is reproducible",
              f"  B11 constant: NOT ROBUST. = I1zz + I2yy + I3xx + m1 u² + m2 (s − u)² + m3 a1², u = link 1's CoM "
              f"distance from joint 1 (unprinted; acs {k0['u_acs']:.4f} m, the link's middle), s = {k0['s']:.4f} m "
              f"(U fixes only m1 c1x + m2 c2x). Family reproducing 0.5305 (Table 1 inertias): u = "
              f"{k0['u_solutions'][0]:.4f} m or {k0['u_solutions'][1]:.4f} m (B11 constant there "
              f"{k0['at_solution']:.4f})",
              f"  B33: NOT ROBUST. = I3zz + m3 r3², I3zz missing from Table 1's text (acs {b33['I3zz_acs']:.4f}, "
              f"Table 2's estimate). Family reproducing 0.0256: I3zz = {b33['I3zz_solution']:.4f} (B33 there "
              f"{b33['at_solution']:.4f}); with Table 1's I3xx + I3yy = {b33['I3xx_plus_I3yy']:.4f} that is "
              "not a physically valid tensor (triangle inequality)",
              "  B11 cos q3, B22, B23: ROBUST and reproduced (masses and CoMs only, fixed by U (12))",
              f"  all of (14), measured: I1 = diag{phys['inertias']['link1']}, I3 = diag{phys['inertias']['link3']} "
              f"({'physical' if phys['physical'] else 'NOT physical'}: triangle inequalities; masses, CoMs, U (12) "
              f"{'unchanged' if phys['U_unchanged'] else 'CHANGED'}) give B = (14) to {phys['max_difference']:.0e}: "
              "(14) is irreproducible only if Table 1's link-3 entries are trusted")
    if not fam["U_unchanged"]:
        run.fail("the RPR CoM family changes U (12)")
    if not (phys["physical"] and phys["U_unchanged"] and phys["max_difference"] < 1e-9):
        run.fail(f"the parameter set {phys['inertias']} does not reproduce (14) (max difference "
                 f"{phys['max_difference']:.2g}) or is not physical")


#: hw3's table against a report, per shipped arm (any other arm: gravity at its named poses)
HW3_REPORT: dict[str | None, Callable[[Run, Lagrangian], None]] = {"rrr": _hw3_rrr, "rpr": _hw3_rpr}


def _rpr_g16(q: Sequence[float]) -> Vec:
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


def rrr_link4_mass_fit(states: int = 60) -> dict[str, float]:
    """Least-squares fit of the RRR's link-4 mass to seed 000 §2.5's printed U on the model.

    U(q; m4) = U_rest(q) + m4 u4(q) is affine in m4 (u4 measured on Lagrangians of the RRR with
    link 4 at 1 and 2 kg, every other parameter the definition's); (m4, c) minimise
    Σ (148.8 sin(θ2+θ3) + 209.9 sin θ2 + c − U(q; m4))² over seeded random q. Returns m4 [kg],
    the rms residual [J], and the rms residual with m4 = 3.7 kg and only c fitted [J].
    """
    d = DEFINITIONS["rrr"]
    l4 = d.links[3]
    assert l4 is not None
    q = np.random.default_rng(26).uniform(-math.pi, math.pi, (states, 3))
    lags = [Lagrangian.from_definition(dataclasses.replace(d, links=d.links[:3] + (Inertial(m, l4.com, l4.inertia),)))
            for m in (1.0, 2.0)]
    u1 = np.array([lags[0].potential_energy(x) for x in q])
    u4 = np.array([lags[1].potential_energy(x) for x in q]) - u1
    rest = u1 - u4
    printed = RRR_U_PRINTED["sin(θ2+θ3)"] * np.sin(q[:, 1] + q[:, 2]) + RRR_U_PRINTED["sin θ2"] * np.sin(q[:, 1])
    A = np.column_stack([u4, np.ones(states)])
    (m4, c), *_ = np.linalg.lstsq(A, printed - rest, rcond=None)
    rms = float(np.sqrt(np.mean((A @ [m4, c] - printed + rest) ** 2)))
    r37 = printed - rest - 3.7 * u4
    return {"m4": float(m4), "rms": rms, "rms_3_7": float(np.sqrt(np.mean((r37 - r37.mean()) ** 2))), "states": states}


#: a physical parameter set (positive, triangle inequalities hold; masses and CoMs as acs's, so U (12) and
#: g (16) hold) whose B is all of (14): the principal inertias of link 1 and of link 3 [kg m²]
RPR_14_INERTIAS = {1: (0.0002, 0.1485, 0.1485), 3: (0.0070, 0.0132, 0.0192)}


def _rpr_variant(*, u: float | None = None, i3zz: float | None = None,
                 inertias: dict[int, tuple[float, float, float]] | None = None) -> Lagrangian:
    """The RPR's Lagrangian with link 1's CoM at ``u`` from joint 1 (link 2's CoM moved so that
    m1 c1x + m2 c2x, hence U (12) and g (16), stay as they are), link 3's zz inertia ``i3zz`` and/or
    the principal inertias of some links (``inertias``: link index → (xx, yy, zz))."""
    d = DEFINITIONS["rpr"]
    links = list(d.links)
    for k, diag in (inertias or {}).items():
        lk = links[k]
        assert lk is not None
        xx, yy, zz = (float(x) for x in diag)
        links[k] = Inertial(lk.mass, lk.com, ((xx, 0.0, 0.0), (0.0, yy, 0.0), (0.0, 0.0, zz)))
    if u is not None:
        l1, l2 = links[1], links[2]
        assert l1 is not None and l2 is not None
        shift = (u - d.rows[1].a) - l1.com[0]
        links[1] = Inertial(l1.mass, (l1.com[0] + shift, l1.com[1], l1.com[2]), l1.inertia)
        links[2] = Inertial(l2.mass, (l2.com[0] - shift * l1.mass / l2.mass, l2.com[1], l2.com[2]), l2.inertia)
    if i3zz is not None:
        l3 = links[3]
        assert l3 is not None
        links[3] = Inertial(l3.mass, l3.com, tuple((r[0], r[1], i3zz if k == 2 else r[2])
                                                   for k, r in enumerate(l3.inertia)))
    return Lagrangian.from_definition(dataclasses.replace(d, links=tuple(links)))


def rpr_b_family() -> dict[str, Any]:
    """Which terms of seed 001's B (14) are fixed by Table 1 and U (12), and the parameters that give the others.

    Every number is measured on Lagrangians of RPR variants (no formula is assumed): link 1's
    CoM distance ``u`` from joint 1 (the one CoM coordinate U (12) does not fix: it fixes only
    m1 c1x + m2 c2x), and link 3's zz inertia (missing from Table 1's text). Returns the terms
    of acs's model, the B11 constant as a function of ``u`` (a quadratic) and its solutions for
    0.5305, the I3zz that gives B33 = 0.0256, and whether U stays (12) across the family.
    """
    d = DEFINITIONS["rpr"]
    l1, l2, l3 = d.links[1], d.links[2], d.links[3]
    assert l1 is not None and l2 is not None and l3 is not None
    u0 = d.rows[1].a + l1.com[0]
    I3 = np.asarray(l3.inertia, dtype=float)
    states = [np.array(x) for x in ((0.3, 0.1, 0.7), (-1.1, -0.2, 2.5), (2.0, 0.05, -0.4))]
    base = _rpr_variant()
    t0 = rpr_b_terms(base)

    def largest_change(variants: list[dict[str, float]], skip: str) -> float:
        """The largest change from acs's model of every term but ``skip`` over ``variants``."""
        return max(abs(t[k] - t0[k]) for t in variants for k in t0 if k != skip)

    us = [u0, u0 + 0.15, u0 + 0.3]
    lags = [_rpr_variant(u=x) for x in us]
    terms = [rpr_b_terms(lg) for lg in lags]
    k2, k1, k0 = np.polyfit(us, [t["B11: 1"] for t in terms], 2)
    roots = sorted(float(r.real) for r in np.roots([k2, k1, k0 - RPR_B_PRINTED["B11: 1"]]))
    # B33 = I3zz + m3 r3²: measured with two zz values (affine in I3zz)
    zz = [I3[2, 2], I3[2, 2] + 0.01]
    b33 = [rpr_b_terms(_rpr_variant(i3zz=z))["B33"] for z in zz]
    slope = (b33[1] - b33[0]) / (zz[1] - zz[0])
    zz_sol = zz[0] + (RPR_B_PRINTED["B33"] - b33[0]) / slope
    zz_var = _rpr_variant(i3zz=zz_sol)
    at_zz = rpr_b_terms(zz_var)
    robust_over_u, robust_over_zz = largest_change(terms, "B11: 1"), largest_change([at_zz], "B33")
    same_u = all(abs(lg.potential_energy(q) - base.potential_energy(q)) < 1e-12 for lg in [*lags, zz_var]
                 for q in states)
    r3 = float(-t0["B23: cos q3"] / l3.mass)  # link 3's CoM distance from joint 3 (B23 = −m3 r3 cos q3)
    steiner3 = float(b33[0] - slope * zz[0])  # B33 at I3zz = 0: link 3's point-mass term m3 r3²
    return {
        "cos2": {"acs": t0["B11: cos² q3"], "published": RPR_B_PRINTED["B11: cos² q3"],
                 "I3yy_minus_I3xx": float(I3[1, 1] - I3[0, 0]), "m3_r3_squared": steiner3, "r3": r3,
                 "max_change_over_family": max(robust_over_u, abs(at_zz["B11: cos² q3"] - t0["B11: cos² q3"]))},
        "const": {"acs": t0["B11: 1"], "published": RPR_B_PRINTED["B11: 1"], "u_acs": u0,
                  "s": float(-k1 / (2 * l2.mass)), "quadratic": [k2, k1, k0],
                  "u_solutions": roots, "at_solution": rpr_b_terms(_rpr_variant(u=roots[1]))["B11: 1"]},
        "B33": {"acs": t0["B33"], "published": RPR_B_PRINTED["B33"], "I3zz_acs": float(I3[2, 2]),
                "slope": slope, "I3zz_solution": float(zz_sol), "at_solution": at_zz["B33"],
                "I3xx_plus_I3yy": float(I3[0, 0] + I3[1, 1])},
        "robust_terms_max_change": {"over_u": robust_over_u, "over_I3zz": robust_over_zz},
        "physical_set": _rpr_physical_set(base),
        "U_unchanged": bool(same_u),
    }


def _rpr_physical_set(base: Lagrangian) -> dict[str, Any]:
    """`RPR_14_INERTIAS` measured: its B terms, their largest difference from (14), whether the tensors
    are physical (positive, triangle inequalities) and whether U (12) is unchanged."""
    lag = _rpr_variant(inertias=RPR_14_INERTIAS)
    terms = rpr_b_terms(lag)
    states = [np.array(x) for x in ((0.3, 0.1, 0.7), (-1.1, -0.2, 2.5), (2.0, 0.05, -0.4))]
    physical = all(min(I) > 0 and all(I[i] <= I[(i + 1) % 3] + I[(i + 2) % 3] for i in range(3))
                   for I in RPR_14_INERTIAS.values())
    return {"inertias": {f"link{k}": list(v) for k, v in RPR_14_INERTIAS.items()}, "terms": terms,
            "max_difference": max(abs(terms[k] - RPR_B_PRINTED[k]) for k in RPR_B_PRINTED), "physical": physical,
            "U_unchanged": all(abs(lag.potential_energy(q) - base.potential_energy(q)) < 1e-12 for q in states)}


# ---------------------------------------------------------------------------- hw4


#: hw4's torques compared pairwise: metric key → (printed label, the two torques)
HW4_PAIRS = {"rne_vs_pinocchio": ("NE−Pin", "ne", "pin"), "rne_vs_lagrangian": ("NE−Lag", "ne", "lag"),
             "pinocchio_vs_lagrangian": ("Pin−Lag", "pin", "lag")}


def _pairs_text(rel: dict[str, float]) -> str:
    """``NE−Pin 1.2e-16, NE−Lag …, Pin−Lag …`` of hw4's pairwise differences."""
    return ", ".join(f"{label} {fmt_difference(rel[key])}" for key, (label, _, _) in HW4_PAIRS.items())


@register("hw4", "Newton–Euler: RNE torques and B, C q̇, g from RNE runs beside Pinocchio and the Lagrangian",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", seed="000", config=Hw4Config)
def hw4(run: Run, cfg: Hw4Config) -> None:
    """Seed 000 §4: the recursive Newton–Euler algorithm (acs.newton_euler, by hand), its τ and the
    B(q), C(q, q̇) q̇, g(q) it gives (§4.2), beside Pinocchio (RNEA, CRBA) and the Lagrangian."""
    q, v = _state(run, cfg, "Newton–Euler (acs.newton_euler) vs Pinocchio vs Lagrangian")
    robot = run.robot
    a = robot.check_v(cfg.a, "--a") if cfg.a is not None else np.ones(robot.nv)
    lag, ne = Lagrangian(robot), NewtonEuler(robot)
    rng = np.random.default_rng(4)
    states = [("given", q, v, a), ("static", q, np.zeros(robot.nv), np.zeros(robot.nv))]
    states += [(f"random {k + 1}", robot.random_q(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv))
               for k in range(1 if run.quick else 3)]
    results = []
    run.print("τ = RNE(q, q̇, q̈): acs.newton_euler (Siciliano §7.5, by hand), Pinocchio's RNEA, and the "
              "Lagrangian B q̈ + C q̇ + g (acs.lagrange)")
    for label, qs, vs, as_ in states:
        tau = {"ne": ne.inverse_dynamics(qs, vs, as_), "pin": dyn.inverse_dynamics(robot, qs, vs, as_),
               "lag": lag.inverse_dynamics(qs, vs, as_)}
        # inf on a non-finite torque, so a NaN can never pass the check
        rel = {key: relative_difference(tau[x], tau[y], scale=tau["pin"], floor=TAU_FLOOR)
               for key, (_, x, y) in HW4_PAIRS.items()}
        run.print(f"state {label}: q = {fmt_vector(qs, F4)}, q̇ = {fmt_vector(vs, F4)}, q̈ = {fmt_vector(as_, F4)}")
        run.table(Table([Column("joint", [f"τ{j + 1}" for j in range(robot.nv)]),
                         Column("Newton–Euler", tau["ne"]), Column("Pinocchio RNEA", tau["pin"]),
                         Column("Lagrangian", tau["lag"]), Column("NE − Pin", tau["ne"] - tau["pin"], fmt="{:+.1e}"),
                         Column("NE − Lag", tau["ne"] - tau["lag"], fmt="{:+.1e}")], fmt="{:.9f}",
                        note="  max relative difference: " + _pairs_text(rel)))
        results.append({"label": label, "q": qs.tolist(), "v": vs.tolist(), "a": as_.tolist(),
                        "newton_euler": tau["ne"].tolist(), "rnea": tau["pin"].tolist(),
                        "lagrangian": tau["lag"].tolist(), "relative_difference": rel})
    largest = {key: worst(*(r["relative_difference"][key] for r in results)) for key in HW4_PAIRS}
    overall = worst(*largest.values())
    run.print(f"largest relative difference (to max(‖τ‖∞, 1 N m)) over {len(states)} states: "
              f"{_pairs_text(largest)} (tolerance {RTOL:g}): "
              + ("the same, as seed 000 §4.3 says ('The output is the same')" if within(overall, RTOL) else
                 "they DIFFER (seed 000 §4.3 says 'The output is the same')"))
    run.metrics.update(states=results, max_relative_difference=overall, max_relative_differences=largest)
    matrices = run.metrics["from_rne"] = _hw4_matrices(run, ne, lag, q, v)
    terms_worst = worst(*(m["max_relative_difference"] for m in matrices.values()))
    _hw4_links(run, ne, q, v, a)
    for what, key in (("τ_NE − τ_Pinocchio", "rne_vs_pinocchio"), ("τ_NE − τ_Lagrange", "rne_vs_lagrangian")):
        run.compare(f"max |{what}| / max(‖τ‖∞, 1)", float(f"{largest[key]:.3e}"), 0.0,
                    "seed 000 §4.3: 'The output is the same'", RTOL)
    run.compare("B, C q̇, g from RNE runs vs CRBA/Lagrangian (max relative)", float(f"{terms_worst:.3e}"), 0.0,
                "seed 000 §4.2 (the report prints no numbers)", RTOL)
    if exceeds(overall, RTOL):
        run.fail(f"Newton–Euler, Pinocchio and Lagrangian torques differ by {fmt_difference(overall)}")
    if exceeds(terms_worst, RTOL):
        run.fail(f"B, C q̇, g from RNE runs differ from CRBA/Lagrangian by {fmt_difference(terms_worst)}")


def _hw4_matrices(run: Run, ne: NewtonEuler, lag: Lagrangian, q: Vec, v: Vec) -> dict[str, Any]:
    """B, C q̇, g from RNE runs at (q, q̇) beside Pinocchio and the Lagrangian."""
    robot = run.robot
    B_ne, g_ne, cv_ne = ne.mass_matrix(q), ne.gravity(q), ne.coriolis_vector(q, v)
    B_pin, g_pin = dyn.mass_matrix(robot, q), dyn.gravity(robot, q)
    cv_pin = dyn.nonlinear_effects(robot, q, v) - g_pin
    B_lag, g_lag, cv_lag = lag.mass_matrix(q), lag.gravity(q), lag.coriolis_matrix(q, v) @ v
    b_scale = float(np.abs(B_pin).max())
    scales = {"B": b_scale, "g": max(float(np.abs(g_pin).max()), TAU_FLOOR),
              "Cv": max(float(np.abs(cv_pin).max()), b_scale * float(np.abs(v).max()) ** 2, TAU_FLOOR)}
    F6 = "{:.6f}"
    run.print("", f"seed 000 §4.2 — B, C q̇, g from RNE runs at q = {fmt_vector(q, F4)}, q̇ = {fmt_vector(v, F4)}:",
              "  g(q) = RNE(q, 0, 0);  column i of B(q) = RNE(q, 0, e_i) − g(q);  C(q, q̇) q̇ = RNE(q, q̇, 0) − g(q)",
              "B(q) from RNE runs =", fmt_matrix(B_ne, F6))
    out: dict[str, Any] = {}
    for key, name, x_ne, x_pin, x_lag, ref in (
            ("B", "B(q)", B_ne, B_pin, B_lag, "CRBA"),
            ("Cv", "C(q, q̇) q̇", cv_ne, cv_pin, cv_lag, "nonLinearEffects − g"),
            ("g", "g(q)", g_ne, g_pin, g_lag, "computeGeneralizedGravity")):
        d_pin = relative_difference(x_ne, x_pin, scale=scales[key])  # inf on a non-finite entry
        d_lag = relative_difference(x_ne, x_lag, scale=scales[key])
        if key == "B":
            run.print(f"B(q) Pinocchio ({ref}) =", fmt_matrix(x_pin, F6),
                      "B(q) Lagrangian (Σ m Jpᵀ Jp + Joᵀ R I Rᵀ Jo) =", fmt_matrix(x_lag, F6))
        else:
            run.print(f"{name} from RNE = {fmt_vector(x_ne, F6)}",
                      f"  Pinocchio ({ref}) {fmt_vector(x_pin, F6)}; Lagrangian {fmt_vector(x_lag, F6)}")
        run.print(f"  {name}: max relative difference NE−Pin {fmt_difference(d_pin)}, NE−Lag {fmt_difference(d_lag)}")
        out[key] = {"newton_euler": np.asarray(x_ne).tolist(), "pinocchio": np.asarray(x_pin).tolist(),
                    "lagrangian": np.asarray(x_lag).tolist(), "vs_pinocchio": d_pin, "vs_lagrangian": d_lag,
                    "max_relative_difference": worst(d_pin, d_lag)}
    return out


def _hw4_links(run: Run, ne: NewtonEuler, q: Vec, v: Vec, a: Vec) -> None:
    """The forward-pass (ω, ω̇, p̈, p̈_C) and backward-pass (f, μ) quantities of RNE(q, q̇, q̈)."""
    res = ne.run(q, v, a)
    run.metrics["links"] = [{"link": lk.name, "joint": lk.joint, "mass": lk.mass, "omega": lk.omega.tolist(),
                             "omega_dot": lk.omega_dot.tolist(), "p_ddot": lk.p_ddot.tolist(),
                             "pc_ddot": lk.pc_ddot.tolist(), "force": lk.force.tolist(), "moment": lk.moment.tolist()}
                            for lk in res.links]
    moving = [lk for lk in res.links if lk.mass > 0.0]
    run.print("", "Newton–Euler passes at the given state, each vector in its link's own frame (URDF link frame; for "
              "a DH arm link i is DH frame i); gravity enters as p̈₀ = −g₀ = "
              f"{fmt_vector(-ne.gravity_vector, '{:.2f}')}:")
    run.table(Table([Column("link", [lk.name for lk in moving]), Column("m", [lk.mass for lk in moving], unit="kg"),
                     *[Column(h, [getattr(lk, attr) for lk in moving], unit=u) for h, attr, u in (
                         ("ω", "omega", "rad/s"), ("ω̇", "omega_dot", "rad/s²"), ("p̈ origin", "p_ddot", "m/s²"),
                         ("p̈_C", "pc_ddot", "m/s²"), ("f", "force", "N"), ("μ about origin", "moment", "N m"))]],
                    fmt="{:.3f}"), blank=False)
    joints = sorted((lk for lk in res.links if lk.joint_index >= 0), key=lambda lk: lk.joint_index)
    idx = [lk.joint_index for lk in joints]
    run.table(Table([Column("joint", [lk.joint for lk in joints]),
                     Column("z", [ne.joint_axes[i] for i in idx], fmt="{:.3f}"),
                     Column("f", [lk.force for lk in joints], unit="N"),
                     Column("μ", [lk.moment for lk in joints], unit="N m"),
                     Column("τ =", ["μᵀz" if ne.joint_kinds[i] == "revolute" else "fᵀz" for i in idx]),
                     Column("τ", [res.tau[i] for i in idx], unit="N m or N", fmt="{:.6f}")], fmt=F4,
                    title="joint torques from the backward pass (f, μ: what the parent exerts through the joint, in "
                    "the joint frame, origin on the axis):"), blank=False)


# ---------------------------------------------------------------------------- hw5


@register("hw5", "Operational-space dynamic model: Λ, μ, η",
          robots=("rrr", "rpr", "irb1600"), group="dynamics", seed="000", config=Hw5Config)
def hw5(run: Run, cfg: Hw5Config) -> None:
    """Seed 000 §5: Λ(q) ẍ + μ(q, q̇) + η(q) = F with Λ = (J B⁻¹ Jᵀ)⁻¹, μ = Λ (J B⁻¹ C q̇ − J̇ q̇), η = Λ J B⁻¹ g."""
    robot, kind = run.robot, cfg.kind
    q, v = _state(run, cfg, f"Operational space ({kind} Jacobian): Λ ẍ + μ + η = F")
    op = dyn.operational_space(robot, q, v, kind=kind)
    m = op.J.shape[0]
    rows_name = "position (x, y, z)" if m == 3 else ("position + ZYZ angles" if kind == "analytical" else "[p; ω]")
    run.print(f"at q = {fmt_vector(q, F4)}, q̇ = {fmt_vector(v, F4)}; task coordinates: {rows_name} of "
              f"{robot.ee_frame!r}")
    if m < 6:
        run.print(f"  ({robot.nv} joints: the operational space is the {m}-dimensional position task)")
    run.print(f"J ({kind}, {m}×{robot.nv}) =", fmt_matrix(op.J), "Λ = (J B⁻¹ Jᵀ)⁻¹  (the report's B_A) =",
              fmt_matrix(op.Lambda), f"μ = Λ (J B⁻¹ C q̇ − J̇ q̇)  (C_A ẋ) = {fmt_vector(op.mu, F4)}",
              f"η = Λ J B⁻¹ g  (g_A) = {fmt_vector(op.eta, F4)}", f"J̇ q̇ = {fmt_vector(op.jdot_v, F4)}")
    run.metrics.update(q=q.tolist(), v=v.tolist(), kind=kind, J=op.J.tolist(), Lambda=op.Lambda.tolist(),
                       mu=op.mu.tolist(), eta=op.eta.tolist(), jdot_v=op.jdot_v.tolist(), singular=op.singular)
    if op.singular:
        run.warn(f"{robot.name}: J B⁻¹ Jᵀ is ill conditioned at q = {fmt_vector(q, F4)}: Λ uses a damped inverse")
    # check: for a square J, τ = Jᵀ (Λ ẍ + μ + η) with ẍ = J q̈ + J̇ q̇ is RNEA's τ
    if m == robot.nv and not op.singular:
        a = np.random.default_rng(5).standard_normal(robot.nv)
        tau_os = op.J.T @ (op.Lambda @ (op.J @ a + op.jdot_v) + op.mu + op.eta)
        rel = relative_difference(dyn.inverse_dynamics(robot, q, v, a), tau_os, floor=TAU_FLOOR)  # inf if not finite
        cond = float(np.linalg.cond(op.J))
        run.print(f"check: Jᵀ(Λ ẍ + μ + η) = RNEA τ for a random q̈: relative difference {fmt_difference(rel)} "
                  f"(cond J = {cond:.1f})")
        run.metrics["consistency"] = {"relative_difference": rel, "cond_J": cond}
        if exceeds(rel, 1e-12 * max(cond, 1.0) ** 2):  # a NaN cond makes the tolerance NaN: fails too
            run.fail(f"operational-space model inconsistent with RNEA: relative difference {fmt_difference(rel)}")
    else:
        run.print("check: J is not square (redundant arm or singular): τ = Jᵀ F leaves the null space free; "
                  "no torque check")
    if run.opts.symbolic:
        arm = _symbolic_arm(robot)
        if arm is None or robot.nq > 3:
            run.print("", "symbolic: J_A closed form printed for DH arms of at most 3 joints; like the report, Λ, μ, η "
                      "are too long to print")
        else:
            JA = arm.analytical_jacobian()
            run.print("", "J_A(q) closed form (φ, ϑ: ZYZ angles of the end effector):", *arm.entry_lines("J_A", JA))
            run.metrics["symbolic"] = {"J_A": arm.entries(JA), "J_A_latex": arm.latex(JA)}
