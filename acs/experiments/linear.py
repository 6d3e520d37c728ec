"""``acs linear EXPERIMENT --robot R``: the linear analysis of an experiment's closed loops.

Not a homework (it registers none): it rebuilds the loops of hw6, hw7, hw9, hw10 and seed 002's
studies with the experiments' own gains, set points and plants, linearizes each at its
equilibrium (:mod:`acs.linear`) and prints the poles, ωn, ζ, the predicted 2 % settling time and
the sampled loop's largest |λ|. For seed 002's independent-joint loops it adds the per-joint
transfer functions on the motor + link model, their gain and phase margins (continuous and
sampled), Bode plots and the spread of the poles over sampled configurations.

:func:`analyse` is the library entry point (the report's hook :func:`report_section` calls it);
:func:`add_parser` / :func:`main` are the command line.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .. import linear as lin
from ..errors import InputValueError, unknown_name

#: the experiments ``acs linear`` analyses, with the robots the report shows them for
ROBOTS: dict[str, tuple[str, ...]] = {
    "hw6": ("rrr", "rpr", "irb1600"), "hw7": ("rrr", "rpr", "irb1600"), "hw9": ("rrr", "rpr", "irb1600"),
    "hw10": ("rrr", "rpr", "irb1600"), "seed002_ijc": ("irb1600",), "seed002_jsid": ("irb1600",),
    "seed002_ts_pd": ("irb1600",), "seed002_motor_damping": ("irb1600",),
}


@dataclass
class Case:
    """One closed loop of an experiment at its equilibrium."""

    key: str
    label: str
    plant: Any
    controller: Any
    reference: Any
    lin: lin.Linearization
    note: str = ""


@dataclass
class Analysis:
    """What ``acs linear`` prints and plots for one experiment on one arm."""

    experiment: str
    robot: str
    cases: list[Case] = field(default_factory=list)
    loops: list[lin.JointLoop] = field(default_factory=list)
    spread: dict[str, Any] = field(default_factory=dict)
    boundary: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def metrics(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for c in self.cases:
            p = c.lin.poles
            ms = lin.modes(p)
            out[c.key] = {
                "label": c.label, "q": c.lin.q, "residual": float(np.max(np.abs(c.lin.residual))),
                "poles": [[float(z.real), float(z.imag)] for z in p],
                "wn": [m.wn for m in ms], "zeta": [m.zeta for m in ms],
                "max_real": float(np.max(p.real)), "stable": bool(lin.is_stable(c.lin, discrete=False)),
                "spectral_radius": c.lin.spectral_radius, "stable_sampled": bool(lin.is_stable(c.lin)),
                "settling_predicted": lin.settling_time(c.lin), "plant_derivative": c.lin.plant_method,
                "controller_derivative": c.lin.controller_method,
            }
        if self.loops:
            out["joint_loops"] = [{"joint": L.joint, "J_eff": L.J_eff, "K": L.K, "kp": L.kp, "kv": L.kv,
                                   "closed_poles": [[float(z.real), float(z.imag)] for z in _tf_poles(L.closed)],
                                   **{f"{k}": v for k, v in L.margins.items()},
                                   **{f"{k}_sampled": v for k, v in L.margins_d.items()}} for L in self.loops]
        if self.spread:
            out["pole_spread"] = {k: v for k, v in self.spread.items() if k != "poles"}
        if self.boundary:
            out["stability_boundary"] = self.boundary
        return out


def _tf_poles(sys: Any) -> NDArray[np.complex128]:
    return np.sort_complex(np.asarray(sys.poles(), dtype=complex))


def _fmt_pole(p: complex) -> str:
    if abs(p.imag) < 1e-6 * max(1.0, abs(p)):
        return f"{p.real:.5g}"
    return f"{p.real:.5g} {'+' if p.imag >= 0 else '−'} {abs(p.imag):.5g}j"


def zero_poles(L: lin.Linearization) -> int:
    """How many poles are zero to rounding (neutral directions, e.g. a redundant arm's null space)."""
    p = L.poles
    return int(np.sum(np.abs(p) < 1e-9 * max(1.0, float(np.max(np.abs(p))))))


def verdict(L: lin.Linearization, *, discrete: bool = True) -> str:
    """"stable", "marginal (k poles at 0)" or "NOT stable"."""
    if lin.is_stable(L, discrete=discrete):
        return "stable"
    k = zero_poles(L)
    rest = np.delete(L.poles, np.argsort(np.abs(L.poles))[:k])
    if k and (rest.size == 0 or np.max(rest.real) < 0):
        return f"marginal: {k} poles at 0"
    return "NOT stable"


def _ts(x: float) -> str:
    return "∞" if not math.isfinite(x) else f"{x:.4g}"


def pole_table(case: Case) -> str:
    """The table of one loop: each pole, ωn, ζ, 2 % settling of that mode; then the loop's numbers."""
    from .task_control import table

    L = case.lin
    ms = lin.modes(L.poles)
    rows = []
    scale = max(1.0, max(m.wn for m in ms))
    ms = [lin.Mode(0j, 0.0, math.nan, math.inf) if m.wn < 1e-9 * scale else m for m in ms]
    for m in ms:  # one row per conjugate pair (a ± bj); a defective double pole's ±1e-7j splitting shows as real
        tol = 1e-6 * max(1.0, m.wn)
        if m.pole.imag < -tol:
            continue
        p = m.pole if m.pole.imag > tol else complex(m.pole.real, 0.0)
        label = _fmt_pole(p).replace("+", "±")
        rows.append((label, f"{m.wn:.5g}", "—" if math.isnan(m.zeta) else f"{m.zeta:.4g}", _ts(m.settling)))
    head = [f"{case.label}  [{case.key}]",
            f"  equilibrium q* = {np.round(L.q, 5).tolist()}  (|q̈| there {np.max(np.abs(L.residual)):.1e} rad/s²)"
            + (f"; {case.note}" if case.note else ""),
            f"  derivatives: plant {L.plant_method}, controller {L.controller_method}"]
    tail = [f"  continuous: max Re λ = {np.max(L.poles.real):.5g} 1/s ({verdict(L, discrete=False)}); "
            f"sampled (dt = {L.dt:g} s, ZOH): max |λ| = {L.spectral_radius:.8f} ({verdict(L)}); "
            f"predicted 2 % settling {_ts(lin.settling_time(L))} s"]
    return "\n".join(head + ["  " + line for line in table(["pole [1/s]", "ωn [rad/s]", "ζ", "t_s mode [s]"], rows)
                             .splitlines()] + tail)


def text(an: Analysis) -> str:
    out = [f"Linear analysis of {an.experiment} on {an.robot}: x = (q − q*, q̇), τ held over dt (ZOH); "
           "t_s mode = ln 50 / σ; the loop's settling is the sampled model's response to a unit displacement", ""]
    for c in an.cases:
        out += [pole_table(c), ""]
    if an.loops:
        from .task_control import table

        out.append("Independent joint loops (joint i, other joints locked): P_i(s) = 1/(J_eff s² + B_eff s), "
                   "C_i(s) = K (Kp + Kv s), L = C P")
        rows = []
        for L in an.loops:
            cp = _tf_poles(L.closed)
            rows.append((f"J{L.joint}", f"{L.J_eff:.5g}", f"{L.K:.4g}", f"{L.kp:.5g}", f"{L.kv:.5g}",
                         ", ".join(_fmt_pole(p) for p in cp), _db(L.margins["gain_margin_db"]),
                         f"{L.margins['phase_margin_deg']:.2f}", f"{L.margins['gain_crossover']:.4g}",
                         _db(L.margins_d.get("gain_margin_db", math.nan)),
                         f"{L.margins_d.get('phase_margin_deg', math.nan):.2f}"))
        out.append(table(["joint", "J_eff [kg m²]", "K", "Kp", "Kv", "poles of L/(1+L)", "GM [dB]", "PM [°]",
                          "ω_gc [rad/s]", "GM sampled", "PM sampled"], rows))
        for L in an.loops[:1]:
            out.append(f"  e.g. J1: L(s) = {_tf_str(L.loop)}")
        out.append("")
    if an.spread:
        s = an.spread
        out.append(f"Pole spread over {s['samples']} sampled configurations (seed {s['seed']}):")
        out.append(f"  gains updated with d_ii(q) (the design), decoupled model: every pole at −ωn = {-s['wn']:.5g}")
        out.append(f"  gains fixed at q_f, decoupled model: Re λ in [{s['fixed_re'][0]:.4g}, {s['fixed_re'][1]:.4g}], "
                   f"ζ in [{s['fixed_zeta'][0]:.3g}, {s['fixed_zeta'][1]:.3g}]")
        out.append(f"  gains updated, full coupled linearization at each set point's equilibrium: Re λ in "
                   f"[{s['coupled_re'][0]:.4g}, {s['coupled_re'][1]:.4g}], |Im λ| ≤ {s['coupled_im']:.4g}")
        out.append("")
    if an.boundary:
        b = an.boundary
        out.append(f"Sampled-loop stability boundary: {b['what']} = {b['value']:.6g} (|λ| = 1 at dt = {b['dt']:g} s; "
                   f"ωn·dt = {b['value'] * b['dt']:.5g})")
        out.append("")
    out += an.notes
    return "\n".join(out).rstrip()


def _db(x: float) -> str:
    return "∞" if not math.isfinite(x) else f"{x:.2f}"


def _tf_str(sys: Any) -> str:
    num = np.asarray(sys.num[0][0], dtype=float)
    den = np.asarray(sys.den[0][0], dtype=float)

    def poly(c: NDArray) -> str:
        k = len(c) - 1
        terms = []
        for i, a in enumerate(c):
            p = k - i
            if a == 0:
                continue
            terms.append(f"{a:.5g}" + ("" if p == 0 else (" s" if p == 1 else f" s^{p}")))
        return " + ".join(terms) or "0"

    return f"({poly(num)}) / ({poly(den)})"


# ------------------------------------------------------------------------------ the experiments' loops


def _options(quick: bool = False):
    from . import Options

    return Options(quick=quick, plots=False)


def _hw6(robot_name: str, quick: bool) -> Analysis:
    from ..control.joint import PD, PDGravity, pd_steady_state_error
    from ..robot import load
    from ..sim import Plant
    from .scenarios import HW6_TARGETS, HW6_WN
    from .scenarios import pd_gains as _pd_gains

    robot = load(robot_name)
    q_d = robot.check_q(HW6_TARGETS.get(robot.name, robot.random_q(np.random.default_rng(6), margin=0.3)), "q_d")
    wn = HW6_WN.get(robot.name, 4.0)
    kp, kd = _pd_gains(robot, q_d, wn)
    plant = Plant(robot)
    dt = 1e-3
    ref = _jref(q_d)
    an = Analysis("hw6", robot.name)
    an.cases.append(_case("pd_gravity", "PD + g(q)", plant, PDGravity(robot, kp, kd), ref, q_d, dt))
    try:
        e = pd_steady_state_error(robot, kp, q_d)
        an.cases.append(_case("pd", "PD without g", plant, PD(robot, kp, kd), ref, q_d - e, dt,
                              note=f"at rest where Kp e = g(q_d − e), e = {np.round(e, 5).tolist()}"))
    except InputValueError as exc:
        an.notes.append(f"PD without g: no equilibrium near q_d ({exc})")
    an.cases.append(_case("pd_gravity_qd", "PD + g(q_d)", plant, PDGravity(robot, kp, kd, at="q_d"), ref, q_d, dt))
    from .joint_control import gravity_stiffness

    lam = float(np.linalg.eigvalsh(np.diag(kp) + gravity_stiffness(robot, q_d)).min())
    c = an.cases[-1].lin
    an.notes.append(f"hw6's condition: smallest eigenvalue of Kp + ∂g/∂q(q_d) = {lam:.5g} "
                    f"({'> 0' if lam > 0 else '< 0'}); the linear model of PD + g(q_d): max Re λ = "
                    f"{np.max(c.poles.real):.5g} ({'stable' if lin.is_stable(c, discrete=False) else 'unstable'})"
                    f"; ωn = {wn:g} rad/s, Kp = ωn² B_ii(q_d), Kd = 2 ωn B_ii(q_d), dt = {dt:g} s")
    return an


def _jref(q_d: NDArray) -> Any:
    from ..control.base import Reference

    n = q_d.size
    return Reference(np.asarray(q_d, dtype=float), np.zeros(n), np.zeros(n))


def _case(key: str, label: str, plant: Any, controller: Any, ref: Any, q: NDArray, dt: float, note: str = "") -> Case:
    L = lin.linearize(plant, controller, q=q, reference=ref, dt=dt, label=label)
    return Case(key, label, plant, controller, ref, L, note)


def id_boundary_wn(plant: Any, robot: Any, q_d: NDArray, dt: float, *, zeta: float = 1.0, viscous: Any = None,
                   lo: float = 1.0, hi: float | None = None) -> float:
    """The largest ωn [rad/s] of joint-space inverse dynamics (Kp = ωn², Kd = 2ζωn) whose sampled
    loop is stable at ``dt`` (|λ| < 1), by bisection on the linear model at ``q_d``."""
    from ..control.joint import InverseDynamics, critically_damped_gains

    n = robot.nv
    ref = _jref(q_d)

    def build(w: float) -> lin.Linearization:
        kp, kd = critically_damped_gains(np.full(n, w), zeta)
        return lin.linearize(plant, InverseDynamics(robot, kp, kd, viscous=viscous), q=q_d, reference=ref, dt=dt)

    return lin.stability_boundary(build, lo, hi if hi is not None else 4.0 / dt, tol=1e-6)


def _hw7(robot_name: str, quick: bool) -> Analysis:
    from ..control.joint import InverseDynamics, critically_damped_gains, inverse_dynamics_gravity_offset
    from ..robot import load
    from ..sim import Plant
    from .scenarios import HW6_TARGETS

    robot = load(robot_name)
    n = robot.nv
    q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    q_d = robot.check_q(HW6_TARGETS.get(robot.name, q0 + 0.3), "q_d")
    wn = 10.0
    kp, kd = critically_damped_gains(np.full(n, wn), 1.0)
    dt = 1e-3
    plant = Plant(robot)
    F = robot.damping
    ref = _jref(q_d)
    an = Analysis("hw7", robot.name)
    an.cases.append(_case("nominal", "inverse dynamics, exact model", plant, InverseDynamics(robot, kp, kd, viscous=F),
                          ref, q_d, dt))
    try:
        e = inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.2, mass_matrix_scale=0.1)
        wrong = InverseDynamics(robot, kp, kd, mass_matrix_scale=0.1, coriolis_scale=0.2, gravity_scale=0.2, viscous=0.2 * F)
        an.cases.append(_case("wrong_matrices", "inverse dynamics, B × 0.1, n × 0.2", plant, wrong, ref, q_d - e, dt,
                              note="at its offset equilibrium"))
    except InputValueError as exc:
        an.notes.append(f"wrong matrices: no equilibrium near q_d ({exc})")
    e95 = inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.95)
    an.cases.append(_case("gravity_0.95", "inverse dynamics, 0.95 g", plant,
                          InverseDynamics(robot, kp, kd, gravity_scale=0.95, viscous=F), ref, q_d - e95, dt,
                          note="at its offset equilibrium"))
    w_max = id_boundary_wn(plant, robot, q_d, dt, viscous=F)
    an.boundary = {"what": "largest stable ωn of the exact inverse dynamics", "value": w_max, "dt": dt}
    an.notes.append(f"ωn = {wn:g} rad/s, ζ = 1 (Kp = ωn², Kd = 2ωn): the exact model's poles are the double "
                    f"integrators' −ωn; the sampled loop is the ZOH double integrator with its boundary at "
                    f"ωn·dt = {w_max * dt:.5g}")
    return an


def _task_setup(robot_name: str, quick: bool):
    from ..control import task as tc
    from ..robot import load
    from .task_control import scenario, target_of

    robot = load(robot_name)
    opts = _options(quick)
    sc = scenario(robot, opts)
    rows = tc.task_rows(robot, sc.task)
    warn: list[str] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        x_d, q_t = target_of(robot, sc, opts, rows, warn)
    return robot, sc, rows, x_d, q_t


def _pref(x_d: NDArray) -> Any:
    from ..control.base import PoseReference

    m = len(x_d)
    return PoseReference(np.asarray(x_d, dtype=float), np.zeros(m), np.zeros(m))


def _hw9(robot_name: str, quick: bool) -> Analysis:
    from ..control import task as tc

    robot, sc, rows, x_d, q_t = _task_setup(robot_name, False)
    plant = sc.plant(robot)
    ref = _pref(x_d)
    an = Analysis("hw9", robot.name)
    an.cases.append(_case("pd_g", "operational-space PD + g", plant,
                          tc.OperationalSpacePD(robot, sc.kp, sc.kd, gravity_compensation=True, task=rows), ref, q_t, sc.dt))
    try:
        q_eq = tc.pd_equilibrium_without_gravity(robot, x_d, sc.kp, q_t, task=rows)
        an.cases.append(_case("pd_no_g", "operational-space PD without g", plant,
                              tc.OperationalSpacePD(robot, sc.kp, sc.kd, gravity_compensation=False, task=rows), ref,
                              q_eq, sc.dt, note="at rest where J_Aᵀ K_P x̃ = g(q)"))
    except Exception as exc:  # noqa: BLE001 - UnreachableError: no rest configuration nearby
        an.notes.append(f"PD without g: {exc}")
    an.notes.append(f"task {sc.task}, K_P = {np.round(sc.kp, 4).tolist()}, K_D = {np.round(sc.kd, 4).tolist()}, "
                    f"dt = {sc.dt:g} s; {sc.note}")
    return an


def _hw10(robot_name: str, quick: bool) -> Analysis:
    from ..control import task as tc
    from .task_control import pose_of

    robot, sc, rows, x_d, q_t = _task_setup(robot_name, False)
    m = len(rows)
    x_sp = pose_of(robot, sc.q0)[list(rows)] + sc.offset[list(rows)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        q_sp = tc.task_ik(robot, x_sp, sc.q0, task=rows)
    kp, kd = sc.wn**2, 2 * sc.zeta * sc.wn
    plant = sc.plant(robot)
    an = Analysis("hw10", robot.name)
    an.cases.append(_case("setpoint", "operational-space inverse dynamics (set point)", plant,
                          tc.OperationalSpaceInverseDynamics(robot, kp, kd, task=rows, armature=sc.armature(robot)),
                          _pref(x_sp), q_sp, sc.dt))
    an.notes.append(f"K_P = ωn² = {kp:g}, K_D = 2ζωn = {kd:g} (ωn = {sc.wn:g}, ζ = {sc.zeta:g}), dt = {sc.dt:g} s: "
                    f"the task error obeys x̃̈ + K_D x̃̇ + K_P x̃ = 0, {m} double poles at −ωn"
                    + (f" and {robot.nv - m} null-space modes" if m < robot.nv else ""))
    return an


def _irb(robot_name: str):
    from ..robot import load

    robot = load(robot_name)
    if robot.nv != 6 or robot.motors is None:
        raise InputValueError(f"seed 002's loops are for the 6-DoF IRB1600 with its motors; {robot.name} has "
                              f"{robot.nv} joints{'' if robot.motors else ' and no motor data'} (use --robot irb1600)")
    return robot


def _seed002_ijc(robot_name: str, quick: bool) -> Analysis:
    from ..control.joint import IndependentJoint, PDGravity
    from .scenarios import irb_plant as _irb_plant
    from .scenarios import seed002 as _seed002

    robot = _irb(robot_name)
    pub = _seed002().get("independent_joint", {})
    q_f = np.array(pub.get("q_final", [math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi]), dtype=float)
    plant, _ = _irb_plant(robot)
    wn = 10 * math.pi
    dt = 1e-3
    ctrl = IndependentJoint(robot, wn=wn, zeta=1.0)
    e = ctrl.steady_state_error(q_f)
    ref = _jref(q_f)
    an = Analysis("seed002_ijc", robot.name)
    an.cases.append(_case("independent_joint", "independent joint control (gains at q)", plant, ctrl, ref, q_f - e, dt,
                          note="at rest where K Kp(q) e = g(q)"))
    J_f = ctrl.effective_inertia(q_f)
    an.cases.append(_case("pd_gravity", "PD + g (Kp = ωn² J_eff(q_f), Kd = 2ωn J_eff(q_f))", plant,
                          PDGravity(robot, wn**2 * J_f, 2 * wn * J_f), ref, q_f, dt))
    an.loops = lin.joint_loops(plant, ctrl, q_f - e, dt=dt)
    an.spread = pole_spread(robot, plant, wn=wn, q_design=q_f, samples=12 if quick else 60, dt=dt)
    an.notes.append("The design: each joint's J_eff s² + K Kv s + K Kp = J_eff (s + ωn)², ωn = 10π; the full "
                    "linearization adds the inertia coupling, the gravity stiffness ∂g/∂q and ∂Kp/∂q · e (gains "
                    "updated at q while the arm sags by e).")
    return an


def pole_spread(robot: Any, plant: Any, *, wn: float, q_design: NDArray, samples: int, dt: float,
                seed: int = 2) -> dict[str, Any]:
    """Closed-loop poles of independent joint control over ``samples`` random set points.

    ``fixed``: gains designed at ``q_design`` (J_eff fixed) on the decoupled joint model at each
    configuration, poles of J_eff(q) s² + K Kv s + K Kp; ``coupled``: gains updated at q (the
    design), the full linearized arm at each set point's equilibrium. Returns the poles and their
    ranges.
    """
    from ..control.joint import IndependentJoint

    rng = np.random.default_rng(seed)
    design = IndependentJoint(robot, wn=wn, inertia_at=np.asarray(q_design, dtype=float))
    ctrl = IndependentJoint(robot, wn=wn)
    kp_f, kv_f = design._fixed
    K = design.motor_constant
    fixed, coupled, qs = [], [], []
    while len(qs) < samples:
        q = robot.random_q(rng, margin=0.2)
        try:
            e = ctrl.steady_state_error(q)
        except InputValueError:
            continue
        qs.append(q)
        J = ctrl.effective_inertia(q)
        for i in range(robot.nv):
            fixed.extend(np.roots([J[i], K[i] * kv_f[i], K[i] * kp_f[i]]))
        L = lin.linearize(plant, ctrl, q=q - e, reference=_jref(q), dt=dt)
        coupled.extend(L.poles)
    fixed_a, coupled_a = np.array(fixed, dtype=complex), np.array(coupled, dtype=complex)
    zf = -fixed_a.real / np.abs(fixed_a)
    return {"samples": samples, "seed": seed, "wn": wn, "fixed_re": [float(fixed_a.real.min()), float(fixed_a.real.max())],
            "fixed_zeta": [float(zf.min()), float(zf.max())],
            "coupled_re": [float(coupled_a.real.min()), float(coupled_a.real.max())],
            "coupled_im": float(np.max(np.abs(coupled_a.imag))),
            "poles": {"fixed": fixed_a, "coupled": coupled_a}}


def _seed002_jsid(robot_name: str, quick: bool) -> Analysis:
    from .. import dynamics as dyn
    from ..control.joint import InverseDynamics, PDGravity, critically_damped_gains, inverse_dynamics_gravity_offset
    from .scenarios import irb_plant as _irb_plant
    from .scenarios import seed002 as _seed002

    robot = _irb(robot_name)
    n = robot.nv
    pub = _seed002().get("joint_space_inverse_dynamics", {})
    q_f = np.array(pub.get("q_final", [-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357]), dtype=float)
    plant, motors = _irb_plant(robot)
    arm = motors.reflected_inertia
    wn = 10 * math.pi
    kp, kd = critically_damped_gains(np.full(n, wn))
    dt = 1e-3
    J_f = np.diag(dyn.mass_matrix(robot, q_f)) + arm
    ref = _jref(q_f)
    an = Analysis("seed002_jsid", robot.name)
    an.cases.append(_case("pd_gravity", "PD + g (Kp = ωn² J_eff(q_f), Kd = 2ωn J_eff(q_f))", plant,
                          PDGravity(robot, wn**2 * J_f, 2 * wn * J_f), ref, q_f, dt))
    an.cases.append(_case("inverse_dynamics", "inverse dynamics (r² J_m in B̂)", plant,
                          InverseDynamics(robot, kp, kd, armature=arm), ref, q_f, dt))
    e95 = inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=0.95, armature=arm)
    an.cases.append(_case("inverse_dynamics_0.95g", "inverse dynamics, 0.95 g", plant,
                          InverseDynamics(robot, kp, kd, armature=arm, gravity_scale=0.95), ref, q_f - e95, dt,
                          note="at its offset equilibrium"))
    return an


def _ts_pd_cases(robot: Any, alphas: list[float], dt: float) -> list[Case]:
    from ..control import task as tc
    from ..sim import MotorModel, Plant
    from .task_control import IRB_SEED_GOAL, SEED002_WN, SEED002_ZETA, irb_seed_start

    q0 = irb_seed_start(robot)
    goal = np.array(IRB_SEED_GOAL[:3])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        q_goal = tc.task_ik(robot, goal, q0, task="position")
    kp, kv = SEED002_WN**2, 2 * SEED002_ZETA * SEED002_WN
    out = []
    for a in alphas:
        plant = Plant(robot, motors=MotorModel.from_robot(robot, alpha=a))
        ctl = tc.OperationalSpacePD(robot, kp, kv, gravity_compensation=True, task="position")
        out.append(_case(f"alpha_{a:g}", f"task-space PD + g, α = {a:g}", plant, ctl, _pref(goal), q_goal, dt,
                         note="an equilibrium of the 3-dimensional set x(q) = x_goal (IK from q0)"))
    return out


def _seed002_ts_pd(robot_name: str, quick: bool) -> Analysis:
    robot = _irb(robot_name)
    an = Analysis("seed002_ts_pd", robot.name)
    an.cases = _ts_pd_cases(robot, [0.1], 2e-3)
    an.notes.append("Position task on a 6-joint arm: 3 null-space directions. Their positions are neutral (3 poles "
                    "at 0: any configuration with x(q) = x_goal is an equilibrium) and their velocities are damped "
                    "only by the motors' r² α J_m: the slow wrist motion of seed002_motor_damping.")
    return an


def _seed002_motor_damping(robot_name: str, quick: bool) -> Analysis:
    robot = _irb(robot_name)
    an = Analysis("seed002_motor_damping", robot.name)
    an.cases = _ts_pd_cases(robot, [0.1, 1.0, 10.0, 100.0], 2e-3)
    an.notes.append("α moves only the velocity poles: viscous damping vanishes at rest, so the equilibrium and the 3 "
                    "neutral null-space positions (poles at 0) are the same for every α.")
    return an


ANALYSES: dict[str, Callable[[str, bool], Analysis]] = {
    "hw6": _hw6, "hw7": _hw7, "hw9": _hw9, "hw10": _hw10, "seed002_ijc": _seed002_ijc, "seed002_jsid": _seed002_jsid,
    "seed002_ts_pd": _seed002_ts_pd, "seed002_motor_damping": _seed002_motor_damping,
}


def analyse(experiment: str, robot_name: str | None = None, *, quick: bool = False) -> Analysis:
    """The linear analysis of ``experiment``'s loops on ``robot_name`` (default its first robot)."""
    if experiment not in ANALYSES:
        raise unknown_name("experiment for 'acs linear'", experiment, ANALYSES)
    robot_name = robot_name or ROBOTS[experiment][0]
    return ANALYSES[experiment](robot_name, quick)


# ------------------------------------------------------------------------------ figures


def pole_map_figure(an: Analysis, title: str | None = None):
    """The continuous poles of every loop of the analysis in the complex plane."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    ax = fig.subplots()
    markers = "oxs^vD+*"
    for k, c in enumerate(an.cases):
        p = c.lin.poles
        ax.plot(p.real, p.imag, markers[k % len(markers)], label=c.label, markersize=7, fillstyle="none")
    ax.axvline(0, color="k", linewidth=0.8)
    ax.axhline(0, color="k", linewidth=0.5, alpha=0.5)
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [rad/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or f"{an.experiment} ({an.robot}): closed-loop poles at the equilibrium")
    return fig


def bode_figure(an: Analysis, title: str | None = None):
    """Bode plots of every joint's loop L_i = C_i P_i (continuous, and sampled at dt)."""
    from matplotlib.figure import Figure

    ct = lin._control()
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    w = np.logspace(0, math.log10(math.pi / 1e-3) - 1e-3, 500)
    for L in an.loops:
        resp = ct.frequency_response(L.loop, w)
        mag, ph = np.abs(resp.complex).ravel(), np.unwrap(np.angle(resp.complex).ravel())
        line, = ax_m.semilogx(w, 20 * np.log10(mag), label=f"J{L.joint}")
        ax_p.semilogx(w, np.degrees(ph), color=line.get_color())
        if L.loop_d is not None:
            rd = ct.frequency_response(L.loop_d, w)
            ax_m.semilogx(w, 20 * np.log10(np.abs(rd.complex).ravel()), "--", color=line.get_color(), linewidth=0.9)
            ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(rd.complex).ravel())), "--", color=line.get_color(),
                          linewidth=0.9)
    ax_m.axhline(0, color="k", linewidth=0.8)
    ax_p.axhline(-180, color="k", linewidth=0.8)
    ax_m.set_ylabel("|L(jω)| [dB]")
    ax_p.set_ylabel("∠L(jω) [°]")
    ax_p.set_xlabel("ω [rad/s]")
    for a in (ax_m, ax_p):
        a.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small", ncol=3, title="solid: continuous, dashed: sampled (ZOH, 1 ms)")
    fig.suptitle(title or f"{an.experiment} ({an.robot}): independent joint loops L_i = K_i (Kp_i + Kv_i s) / (J_eff,i s²)")
    return fig


def spread_figure(an: Analysis, title: str | None = None):
    """The pole spread of independent joint control over sampled configurations."""
    from matplotlib.figure import Figure

    s = an.spread
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    pf, pc = s["poles"]["fixed"], s["poles"]["coupled"]
    ax1.plot(pf.real, pf.imag, ".", alpha=0.5, label="gains fixed at q_f")
    ax1.plot([-s["wn"]], [0], "k*", markersize=12, label="design: −ωn (double)")
    ax2.plot(pc.real, pc.imag, ".", alpha=0.5, color="C2", label="gains updated, coupled arm")
    ax2.plot([-s["wn"]], [0], "k*", markersize=12, label="design: −ωn (double)")
    for a, t in ((ax1, "decoupled joint model, gains designed at q_f"),
                 (ax2, "full linearization, gains updated at q (the design)")):
        a.set_xlabel("Re λ [1/s]")
        a.set_ylabel("Im λ [rad/s]")
        a.grid(True, alpha=0.3)
        a.legend(fontsize="small")
        a.set_title(t, fontsize="medium")
    fig.suptitle(title or f"{an.experiment} ({an.robot}): closed-loop poles over {s['samples']} random configurations")
    return fig


def figures(an: Analysis) -> dict[str, Any]:
    """The analysis' figures by file stem (``linear_poles``, and for seed002_ijc ``linear_bode``,
    ``linear_pole_spread``)."""
    out = {"linear_poles": pole_map_figure(an)}
    if an.loops:
        out["linear_bode"] = bode_figure(an)
    if an.spread:
        out["linear_pole_spread"] = spread_figure(an)
    return out


# ------------------------------------------------------------------------------ report hook and CLI


def report_section(experiment: str, robot_name: str, out: Any = None, out_dir: Path | None = None, *,
                   quick: bool = True) -> str:
    """The report's hook: the pole table (and margins) of ``experiment`` on ``robot_name``, or "".

    With ``out`` (an :class:`~acs.experiments.Output`) the text is appended to ``out.text``, the
    numbers go to ``out.metrics["linear"]`` and, with ``out_dir``, the figures are written there and
    listed in ``out.files``. Never raises: a failure becomes one line of the section.
    """
    if experiment not in ANALYSES or Path(str(robot_name)).stem not in ROBOTS[experiment]:
        return ""
    try:
        an = analyse(experiment, robot_name, quick=quick)
        body = text(an)
        metrics = an.metrics()
        figs = figures(an) if out_dir is not None else {}
    except Exception as exc:  # noqa: BLE001 - the report shows the failure and goes on
        body, metrics, figs = f"(linear analysis failed: {type(exc).__name__}: {exc})", {}, {}
    section = "\n\nLinear analysis (acs linear " + experiment + f" --robot {robot_name})\n" + body
    if out is not None:
        out.text = (out.text or "") + section
        if isinstance(out.metrics, dict):
            out.metrics["linear"] = metrics
        if out_dir is not None:
            from .. import plotting

            for stem, fig in figs.items():
                out.files.append(plotting.save(fig, Path(out_dir) / f"{stem}.png"))
    return section


def check(an: Analysis, *, steps: int = 150) -> dict[str, Any]:
    """Prediction against simulation for each loop of ``an``.

    Poles: :func:`acs.linear.fit_sampled_model` (least squares on simulated ±1e-5 responses) against
    the linear sampled model; the largest |Δz| and |Δs| = |ln z_fit − ln z_lin| / dt. Boundary (hw6's
    PD + g, hw7's inverse dynamics): the largest ωn whose simulated small response decays, on a 1 %
    grid around the predicted |λ| = 1 boundary, against that boundary.
    """
    out: dict[str, Any] = {}
    for c in an.cases:
        L = c.lin
        F = lin.fit_sampled_model(c.plant, c.controller, q=L.q, reference=c.reference, dt=L.dt, steps=steps)
        zf, zl = lin.match_poles(np.linalg.eigvals(F), L.discrete_poles)
        sf, sl = lin.discrete_to_continuous(zf, L.dt), lin.discrete_to_continuous(zl, L.dt)
        ds = np.abs(sf - sl)
        out[c.key] = {"max_dz": float(np.max(np.abs(zf - zl))), "max_ds": float(np.max(ds)),
                      "max_ds_relative": float(np.max(ds / np.maximum(np.abs(sl), 1e-9 * max(1.0, np.max(np.abs(sl)))))),
                      "map_error": float(np.linalg.norm(F - np.asarray(L.discrete.A)) / np.linalg.norm(np.asarray(L.discrete.A)))}
    if an.experiment in ("hw6", "hw7", "seed002_ijc"):
        out["boundary"] = boundary_check(an)
    return out


def _decays(plant: Any, law: Any, q: NDArray, dt: float, steps: int = 1500, delta: float = 1e-4,
            ref: NDArray | None = None) -> bool:
    from ..sim import simulate

    res = simulate(plant, law, q0=q + delta, reference=_jref(q if ref is None else ref), t_final=steps * dt, dt=dt)
    return res.status == "ok" and bool(np.max(np.abs(res.q[-steps // 10:] - q)) < 0.1 * delta)


def boundary_check(an: Analysis) -> dict[str, Any]:
    """hw7: exact inverse dynamics, hw6: PD + g(q), seed002_ijc: independent joint control (at its sagged
    equilibrium for each ωn) — the predicted largest stable ωn at dt against the simulation."""
    from ..control.joint import InverseDynamics, PDGravity, critically_damped_gains
    from .scenarios import pd_gains as _pd_gains

    c = an.cases[0]
    robot, q_d, dt, plant = c.controller.robot, c.lin.q, c.lin.dt, c.plant
    n = robot.nv
    if an.experiment == "seed002_ijc":
        q_d = np.asarray(c.reference.q, dtype=float)  # the set point; the loop rests below it

    def equilibrium(w: float) -> NDArray:  # independent joints: the sag K Kp(q) e = g(q) shrinks as 1/ωn²
        return q_d - law(w).steady_state_error(q_d) if an.experiment == "seed002_ijc" else q_d

    if an.experiment == "hw7":
        def law(w: float) -> Any:
            kp, kd = critically_damped_gains(np.full(n, w))
            return InverseDynamics(robot, kp, kd, viscous=robot.damping)
    elif an.experiment == "seed002_ijc":
        from ..control.joint import IndependentJoint

        def law(w: float) -> Any:
            return IndependentJoint(robot, wn=w, zeta=1.0)
    else:
        def law(w: float) -> Any:
            kp, kd = _pd_gains(robot, q_d, w)
            return PDGravity(robot, kp, kd)
    w_star = lin.stability_boundary(lambda w: lin.linearize(plant, law(w), q=equilibrium(w), reference=_jref(q_d),
                                                            dt=dt), 1.0, 4.0 / dt, tol=1e-7)
    grid = w_star * (1 + 0.01 * np.arange(-4, 5) + 0.005)
    stable = [_decays(plant, law(w), equilibrium(w), dt, ref=q_d) for w in grid]
    last = max((i for i, s in enumerate(stable) if s), default=-1)
    # the simulated boundary itself: bisection on "the envelope shrinks" (last 10 % vs 10–20 %)
    a, b = float(grid[0]), float(grid[-1])
    grows = lambda w: _grows(plant, law(w), equilibrium(w), dt, ref=q_d)  # noqa: E731
    if grows(a) or not grows(b):
        w_sim = math.nan
    else:
        while b - a > 1e-5 * w_star:
            mid = 0.5 * (a + b)
            a, b = (a, mid) if grows(mid) else (mid, b)
        w_sim = 0.5 * (a + b)
    return {"law": c.label, "predicted_wn": w_star, "dt": dt, "grid_step": 0.01 * w_star,
            "largest_simulated_stable_wn": float(grid[last]) if last >= 0 else None,
            "smallest_simulated_unstable_wn": float(grid[last + 1]) if last + 1 < len(grid) else None,
            "difference": float(abs(grid[last] - w_star)) if last >= 0 else None,
            "simulated_wn": w_sim, "simulated_difference": abs(w_sim - w_star)}


def _grows(plant: Any, law: Any, q: NDArray, dt: float, steps: int = 4000, delta: float = 1e-6,
           ref: NDArray | None = None) -> bool:
    """The simulated small response's envelope grows: max |q − q*| over the last 10 % of the run above
    its max over 10–20 %, or above 1000 δ anywhere (or the run diverged)."""
    from ..sim import simulate

    res = simulate(plant, law, q0=q + delta, reference=_jref(q if ref is None else ref), t_final=steps * dt, dt=dt)
    if res.status != "ok":
        return True
    d = np.max(np.abs(res.q - q), axis=1)
    if np.max(d) > 1e3 * delta:  # left the small-signal range: a stable loop's response stays near delta
        return True
    k = len(d) // 10
    return bool(np.max(d[-k:]) > np.max(d[k:2 * k]))


def check_text(checks: dict[str, Any]) -> str:
    from .task_control import table

    rows = [(k, f"{v['max_dz']:.3g}", f"{v['max_ds']:.3g}", f"{v['max_ds_relative']:.3g}", f"{v['map_error']:.3g}")
            for k, v in checks.items() if k != "boundary"]
    out = ["Prediction vs simulation: poles fitted (least squares) to simulated ±1e-5 responses of each state",
           table(["loop", "max |Δz|", "max |Δs| [1/s]", "max |Δs|/|s|", "‖F − A_d‖/‖A_d‖"], rows)]
    b = checks.get("boundary")
    if b:
        out.append(f"Divergence boundary ({b['law']}, dt = {b['dt']:g} s): predicted ωn = {b['predicted_wn']:.6g} rad/s; "
                   f"simulated on a 1 % grid: stable up to {b['largest_simulated_stable_wn']:.6g}, diverging from "
                   f"{b['smallest_simulated_unstable_wn']:.6g}; difference {b['difference']:.4g} rad/s "
                   f"(grid step {b['grid_step']:.4g}); simulated boundary by bisection {b['simulated_wn']:.7g} rad/s, "
                   f"{b['simulated_difference']:.3g} rad/s from the prediction")
    return "\n".join(out)


def add_parser(sub: Any) -> None:
    """Add the ``linear`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("linear", help="poles, ωn, ζ, settling, margins of an experiment's closed loops",
                       description="Linearize an experiment's closed loops at their equilibria (acs.linear)")
    p.add_argument("experiment", metavar="EXPERIMENT", help=f"one of: {', '.join(ANALYSES)}")
    p.add_argument("--robot", default=None, help="robot name or URDF path (default the experiment's first)")
    p.add_argument("--out", type=Path, default=None, help="folder of the plots (default out/linear/<exp>/<robot>)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--quick", action="store_true", help="fewer sampled configurations for the pole spread")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--check", action="store_true",
                   help="also simulate: poles fitted from small-step responses (and, for hw6/hw7, the divergence "
                        "boundary on a 1 %% grid) against the linear model")


def main(args: Any) -> int:
    """Run ``acs linear``; returns the exit code."""
    import json

    from . import jsonable

    an = analyse(args.experiment, args.robot, quick=args.quick)
    checks = check(an) if getattr(args, "check", False) else {}
    files = []
    if not args.no_plots:
        from .. import plotting

        out_dir = args.out or Path("out") / "linear" / an.experiment / Path(an.robot).stem
        for stem, fig in figures(an).items():
            files.append(plotting.save(fig, Path(out_dir) / f"{stem}.png"))
    if args.json:
        print(json.dumps(jsonable({"experiment": an.experiment, "robot": an.robot, "metrics": an.metrics(),
                                   "check": checks, "files": files}), indent=2))
    else:
        print(f"== linear {an.experiment} ({an.robot})")
        print(text(an))
        if checks:
            print("")
            print(check_text(checks))
        for f in files:
            print(f"wrote {f}")
    return 0
