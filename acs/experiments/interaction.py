"""Interaction control with a planar elastic surface: homeworks 11–14 (seed 000).

* ``hw11`` — compliance control, k_e ≫ k_p and k_e ≪ k_p; the rest position against
  ``x = (K_P + K_e)⁻¹ (K_P x_d + K_e x_r)`` along the constrained direction. On the RRR arm the
  report's scenario: the desired position beyond the surface, reached by moving joint 3 only.
* ``hw12`` — impedance control (M_d, K_D, K_P, measured wrench), both extremes, two contacts
  with different targets; a free-space step against the chosen impedance's response; the wrench
  in Cartesian and joint space (τ_ext = Jᵀ h).
* ``hw13`` — force control with inner position loop from q₀ = (0, π/2, −π/2).
* ``hw14`` — parallel force/position control: force along the normal, motion along the surface.

The contact set-ups per arm are `acs.experiments.scenarios.CONTACT_SETUPS`. Every run sizes
its integration step from k_e and the arm's effective mass along the normal
([`acs.environment.plan_contact_steps`][acs.environment.plan_contact_steps]) and prints the choice.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import environment as env
from .. import kinematics as kin
from .. import plotting
from ..control import interaction as ic
from ..control import task as tc
from ..control.base import PoseReference
from ..errors import SimulationError, UnreachableError
from ..ik import task_ik
from ..sim import Result, simulate, step_halving_deviation
from ..trajectory import PiecewiseTaskPath
from . import Run, Table, option, register
from ._run import settling_text, settling_time
from .scenarios import ContactScenario, contact_scenario, vec

GROUP = "interaction"
ROBOTS = ("rrr", "rpr", "irb1600")


@dataclass(frozen=True)
class ContactConfig:
    ke: tuple[float, ...] | None = option(None, "environment stiffness(es) k_e (default: one ≫ k_p and one ≪ k_p)",
                                          unit="N/m", nonnegative=True, metavar="KE")
    rest: float | None = option(None, "surface rest height z_r", unit="m")
    damping: float = option(0.0, "environment damping d_e", unit="N s/m", nonnegative=True)
    substeps: int | None = option(None, "integration substeps per control period (default: from k_e)", low=1,
                                  high=env.MAX_SUBSTEPS)


# ------------------------------------------------------------------------------ shared steps


def _scenario(run: Run, cfg: ContactConfig, title: str) -> ContactScenario:
    """The run's title; the arm's contact scenario with ``--q`` (the start) and ``--rest`` applied."""
    run.out.title = title
    sc = contact_scenario(run.robot)
    q = run.q
    if q is not None:
        sc.q0 = run.robot.check_q(q, "--q")
    if cfg.rest is not None:
        sc.rest = cfg.rest
    return sc


def _dt(run: Run) -> float:
    return 2e-3 if run.quick else 1e-3


def _cases(sc: ContactScenario, cfg: ContactConfig) -> list[tuple[str, float, float]]:
    """(label, k_e, k_p) per case: the two extremes, or the user's k_e values with the first k_p."""
    if cfg.ke:
        return [(f"ke={k:g}", float(k), sc.kp_hi) for k in cfg.ke]
    return [("ke>>kp", sc.ke_hi, sc.kp_hi), ("ke<<kp", sc.ke_lo, sc.kp_lo)]


def _contact_run(run: Run, sc: ContactScenario, cfg: ContactConfig, key: str, ke: float, controller: Any,
                 reference: Any, t_final: float) -> tuple[Result, env.PlanarSurface, env.StepChoice, bool]:
    """One run against a floor k_e at the scenario's z_r, the integration step sized at its
    ``q_contact`` (or ``--substeps``) and printed; warns when the end effector never touched the floor."""
    surface = env.PlanarSurface(ke, sc.rest, damping=cfg.damping)
    choice = env.plan_contact_steps(sc.robot, sc.q_contact, surface, _dt(run), substeps=cfg.substeps)
    run.print(f"[{key}] {choice.describe()}" if key != run.name else choice.describe())
    res = run.sim(key, sc.plant(run.robot, surface), controller, q0=sc.q0, reference=reference, t_final=t_final,
                  dt=choice.dt, substeps=choice.substeps, stop=False)
    pen = np.array([surface.penetration(p) for p in res.x[:, :3]])
    if np.max(pen) <= 0:
        run.warn(f"{key}: the end effector never reached the surface at z_r = {surface.rest:g} m (closest gap "
                 f"{-np.max(pen):.4g} m); the run is free motion and the contact prediction is x = x_d")
    return res, surface, choice, bool(np.max(pen) > 0)


def _figures(run: Run, res: Result, tag: str, title: str, rows: tuple[int, ...]) -> None:
    """The task-tracking and the contact-wrench figures of one run (``<tag>_task``, ``<tag>_wrench``)."""
    robot = run.robot
    run.figure(f"{tag}_task", lambda: plotting.task_tracking(
        res, rows=rows, title=plotting.run_title(run.name, robot.name, title)))
    run.figure(f"{tag}_wrench", lambda: plotting.wrench(
        res, robot=robot, title=plotting.run_title(run.name, robot.name, f"{title}: contact wrench")))


def _case_names(kind: str, label: str) -> tuple[str, str]:
    """File tag and figure title of a case: ``ke>>kp`` → ``compliance_ke_gg_kp``, ``k_e ≫ k_p``."""
    pretty = label.replace("ke", "k_e").replace("kp", "k_p").replace(">>", " ≫ ").replace("<<", " ≪ ")
    return f"{kind.lower()}_{label.replace('>>', '_gg_').replace('<<', '_ll_')}", f"{kind} control, {pretty}"


def _rest_check(res: Result, surface: env.PlanarSurface, kp: NDArray, rows: tuple[int, ...], k: int
                ) -> tuple[NDArray, NDArray, NDArray, float, float]:
    """At sample ``k`` of a contact run: x_d, the predicted rest (``(K_P + K_e)⁻¹(K_P x_d + K_e x_r)`` on the
    position, x_d elsewhere), x, |z − z_eq| [m] and the predicted f_z [N]."""
    x_d, x = res.x_ref[k, list(rows)], res.x[k, list(rows)]
    pred = ic.surface_equilibrium(surface, kp, x_d)
    return x_d, pred, x, float(abs(x[2] - pred[2])), float(surface.force(pred[:3])[2])


# ------------------------------------------------------------------------------ hw11


@register("hw11", "Compliance control against an elastic surface (k_e ≫ k_p and k_e ≪ k_p)", robots=ROBOTS,
          group=GROUP, default_robot="rrr", config=ContactConfig)
def hw11(run: Run, cfg: ContactConfig) -> None:
    """Seed 000 §11: τ = g + J_Aᵀ(K_P x̃ − K_D J_A q̇) pushing into the surface."""
    sc = _scenario(run, cfg, "Compliance control")
    rows = sc.rows
    k_time = 0.5 if run.quick else 1.0   # quick: the same path, faster
    t_final = round(sc.t_single * k_time, 6)
    run.print(sc.note)
    cases: dict[str, Any] = {}
    table = []
    for label, ke, kp in _cases(sc, cfg):
        Kp = sc.gains(kp, sc.kp_rot)
        Kd = sc.gains(2.0 * math.sqrt(kp * sc.m_ref), sc.kd_rot)  # ≈ critically damped for a mass m_ref
        res, surface, choice, touched = _contact_run(run, sc, cfg, label, ke,
                                                     ic.ComplianceControl(run.robot, Kp, Kd, task=rows),
                                                     sc.single(k_time), t_final)
        x_d, pred, x_end, dz, f_pred = _rest_check(res, surface, Kp, rows, -1)
        f_end = float(res.wrench[-1, 2])
        table.append((label, ke, kp, x_d[2], pred[2], x_end[2], dz, f_pred, f_end))
        cases[label] = {"ke": ke, "kp": kp, "x_d": vec(x_d, 6), "predicted": vec(pred, 8),
                        "x_final": vec(x_end, 8), "max_deviation": float(np.max(np.abs(x_end - pred))),
                        "z_deviation": dz, "force_z_final": f_end, "force_z_predicted": f_pred, "contact": touched,
                        "substeps": choice.substeps, "h": choice.h, "h_safe": choice.h_safe,
                        "effective_mass": choice.mass, "status": res.status}
        run.compare(f"{label}: z(t_f) − z_eq [m]", dz, 0.0, "x = (K_P + K_e)⁻¹(K_P x_d + K_e x_r)", 1e-4)
        _figures(run, res, *_case_names("Compliance", label), rows)
    run.metrics.update({"task": sc.task, "rest": sc.rest, "t_final": t_final, "cases": cases})
    run.print("")
    run.table(Table.from_rows(["case", "k_e", "k_p", "z_d", "z_eq predicted", "z(t_f)", "|z − z_eq|", "f_z pred",
                               "f_z(t_f)"], table, units=["", "N/m", "N/m", "m", "m", "m", "m", "N", "N"]))
    run.print("Along the free directions (x, y) the frictionless surface exerts no force and x → x_d. Along z the task "
              "spring k_p (pulling to z_d) and the surface k_e (pushing to z_r) balance: with k_e ≫ k_p the end "
              "effector stops near the surface, far from z_d, with a force ≈ k_p (z_r − z_d); with k_e ≪ k_p it sinks "
              "almost to z_d with a force ≈ k_e (z_r − z_d).")


# ------------------------------------------------------------------------------ hw12


def _free_step(run: Run, sc: ContactScenario) -> dict[str, float]:
    """hw12 (0): a free-space step; the closed loop is the chosen impedance ``M_d x̃̈ + K_D x̃̇ + K_P x̃ = 0``,
    checked at dt and dt/2 and after Richardson extrapolation."""
    rows, m, dt = sc.rows, len(sc.rows), _dt(run)
    kp0, zeta0 = sc.kp_hi, 0.7
    kd0 = 2 * zeta0 * math.sqrt(kp0 * sc.md)
    Md, Kp0 = sc.gains(sc.md, sc.md_rot), sc.gains(kp0, sc.kp_rot)
    Kd0 = 2 * zeta0 * np.sqrt(Kp0 * Md)
    step = np.r_[0.01, -0.01, 0.01, np.zeros(m - 3)]
    ref = PoseReference.at_rest(kin.pose_vector(run.robot, sc.q0)[list(rows)] + step)
    errs = []
    for ddt in (dt, dt / 2):  # a numerical check of the run, not one of its results (not animated)
        ctl: Any = ic.ImpedanceControl(run.robot, Md, Kd0, Kp0, task=rows, armature=sc.armature(run.robot))
        r = simulate(sc.plant(run.robot), ctl, q0=sc.q0, reference=ref, t_final=0.6 if run.quick else 1.0, dt=ddt,
                     substeps=1, name="free step")
        if r.status != "ok":  # e.g. --q at a singular configuration: the two runs end at different times
            raise SimulationError(f"hw12: the free-space step from q0 = {np.round(sc.q0, 4).tolist()} failed "
                                  f"({r.message or r.status}); start away from singular configurations and "
                                  "joint limits (--q)")
        errs.append(tc.pose_error(ref.x, r.x[:, list(rows)], rows))
    wn0 = math.sqrt(kp0 / sc.md)
    ana = ic.impedance_free_response(Md, Kp0, zeta0, step, np.arange(errs[0].shape[0]) * dt)
    dev_raw, _, dev_rich = step_halving_deviation(errs[0], errs[1], ana)
    run.compare("free-space step: max |x̃ − x̃_impedance| (Richardson)", dev_rich, 0.0, "M_d x̃̈ + K_D x̃̇ + K_P x̃ = 0",
                1e-6)
    run.print(f"(0) free-space step of {vec(step[:3], 5)} m: M_d = {sc.md:g} kg, K_P = {kp0:g} N/m, K_D = "
              f"{kd0:.4g} N s/m (ω_n = {wn0:.4g} rad/s, ζ = {zeta0:g}): max |x̃ − analytic| = {dev_raw:.3g} at dt = "
              f"{dt:g} s, {dev_rich:.3g} after Richardson extrapolation (dt, dt/2)")
    return {"kp": kp0, "kd": kd0, "md": sc.md, "wn": wn0, "zeta": zeta0, "max_dev_dt": dev_raw,
            "max_dev_richardson": dev_rich}


@register("hw12", "Impedance control: both extremes, two contacts, wrench in Cartesian and joint space",
          robots=ROBOTS, group=GROUP, default_robot="rrr", config=ContactConfig)
def hw12(run: Run, cfg: ContactConfig) -> None:
    """Seed 000 §12: M_d x̃̈ + K_D x̃̇ + K_P x̃ = −h_A, with the measured wrench."""
    sc = _scenario(run, cfg, "Impedance control")
    rows = sc.rows
    dt = _dt(run)
    k_time = 0.5 if run.quick else 1.0   # quick: the same schedule, faster
    t_final = round(sc.t_double * k_time, 6)
    run.print(sc.note)
    free_step = _free_step(run, sc)
    Md = sc.gains(sc.md, sc.md_rot)
    cases: dict[str, Any] = {}
    table = []
    for label, ke, kp in _cases(sc, cfg):  # (1) two contacts, both extremes
        Kp = sc.gains(kp, sc.kp_rot)
        Kd = 2 * np.sqrt(Kp * Md)  # critically damped in free space
        res, surface, choice, _ = _contact_run(run, sc, cfg, label, ke, ic.ImpedanceControl(
            run.robot, Md, Kd, Kp, task=rows, armature=sc.armature(run.robot)), sc.double(k_time), t_final)
        contacts = []
        for i, t_hold in enumerate((3.0 * k_time, t_final)):
            k = min(int(round(t_hold / dt)), res.t.size - 1)
            x_d, pred, x_k, dz, f_pred = _rest_check(res, surface, Kp, rows, k)
            contacts.append({"t": float(res.t[k]), "x_d": vec(x_d, 6), "predicted": vec(pred, 8),
                             "x": vec(x_k, 8), "z_deviation": dz, "force_z": float(res.wrench[k, 2]),
                             "force_z_predicted": f_pred})
            table.append((label, i + 1, ke, kp, x_d[2], pred[2], x_k[2], dz, f_pred, float(res.wrench[k, 2])))
            run.compare(f"{label}, contact {i + 1}: |z − z_eq| [m]", dz, 0.0, "K_P x̃ = −h at rest", 1e-4)
        cases[label] = {"ke": ke, "kp": kp, "substeps": choice.substeps, "h_safe": choice.h_safe,
                        "status": res.status, "contacts": contacts}
        _figures(run, res, *_case_names("Impedance", label), rows)
    run.metrics.update({"task": sc.task, "rest": sc.rest, "md": sc.md, "cases": cases, "free_step": free_step})
    run.print("")
    run.table(Table.from_rows(["case", "contact", "k_e", "k_p", "z_d", "z_eq predicted", "z", "|z − z_eq|",
                               "f_z pred", "f_z"], table,
                              units=["", "", "N/m", "N/m", "m", "m", "m", "m", "N", "N"]))
    run.print("The wrench plots show h (Cartesian, on the end effector) and τ_ext = Jᵀ h (joint space).")


# ------------------------------------------------------------------------------ hw13, hw14


def _band_text(f_min: float | None, h_d: float) -> str:
    if f_min is None:
        return "—"
    lo = 0.99 * h_d
    return f"{f_min:.3f} N ({'inside' if f_min >= lo else 'outside'} the 1 % band, ≥ {lo:g} N)"


def _continuous(run: Run, res: Result, surface: env.PlanarSurface, t_final: float, h_d: float,
                **loop: float) -> dict[str, float]:
    """hw13's law in continuous time beside the simulation (whose torque is held over each period)."""
    z_c, f_c = ic.continuous_force_loop(ke=surface.stiffness, de=surface.damping, rest=surface.rest, h_d=h_d,
                                        t=res.t, **loop)
    cont = {"force_settling_1pct_continuous": float(settling_time(res.t, np.abs(f_c - h_d) / h_d, 0.01)),
            "max_force_difference_zoh_vs_continuous": float(np.max(np.abs(res.wrench[:, 2] - f_c))),
            "dt": _dt(run)}
    touch = np.flatnonzero(f_c > 0)
    if touch.size:  # the undershoot after the force overshoot, which decides the 1 % settling time
        k_peak = touch[0] + int(np.argmax(f_c[touch[0]:]))
        k_peak_s = touch[0] + int(np.argmax(res.wrench[touch[0]:, 2]))
        cont["undershoot_min_force_zoh"] = float(np.min(res.wrench[k_peak_s:, 2]))
        cont["undershoot_min_force_continuous"] = float(np.min(f_c[k_peak:]))
    run.print(f"the same law in continuous time (no hold; M_d z̈ + K_D ż + K_P (z − z_ref) = 0 with the PI force loop, "
              f"solve_ivp): within 1 % from t = {settling_text(cont['force_settling_1pct_continuous'], t_final)} s; "
              f"max |f_z(ZOH) − f_z(continuous)| = {cont['max_force_difference_zoh_vs_continuous']:.3g} N.",
              "The 1 % settling time is the figure here that depends on the hold (and is ill-conditioned): after its "
              f"overshoot the force dips to {_band_text(cont.get('undershoot_min_force_zoh'), h_d)} with the hold "
              f"and to {_band_text(cont.get('undershoot_min_force_continuous'), h_d)} without; a dip just below the "
              "band postpones the settling time to the next crossing.")
    return cont


def _force_run(run: Run, cfg: ContactConfig, *, parallel: bool) -> None:
    title = "Parallel force/position control" if parallel else "Force control with inner position loop"
    sc = _scenario(run, cfg, title)
    robot, rows, idx, m = run.robot, sc.rows, list(sc.rows), len(sc.rows)
    dt, t_final = _dt(run), 4.0 if run.quick else 6.0
    x0 = kin.pose_vector(robot, sc.q0)[idx]
    if cfg.rest is None:
        sc.rest = float(x0[2] - sc.gap)
    rest = sc.rest
    ke = float((cfg.ke or (sc.ke_force,))[0])
    h_d = np.array([0.0, 0.0, sc.h_d, 0.0, 0.0, 0.0])
    z_eq = rest - sc.h_d / ke if ke > 0 else -math.inf
    x_c = np.r_[x0[:2], rest, x0[3:]]  # the contact point under the start
    sc.q_contact = task_ik(robot, x_c, sc.q0, task=rows)
    if ke > 0:  # the force equilibrium z_r − f_d/k_e must be reachable, or the force loop winds up without end
        try:
            task_ik(robot, np.r_[x_c[:2], z_eq, x_c[3:]], sc.q_contact, task=rows)
        except UnreachableError as exc:
            raise UnreachableError(f"f_d = {sc.h_d:g} N against k_e = {ke:g} N/m needs a penetration f_d/k_e = "
                                   f"{sc.h_d / ke:.3g} m: {exc}; use a stiffer surface (--ke)") from None
    Md = sc.gains(sc.md, sc.md_rot)
    wn = 10.0
    Kp, Kd = Md * wn**2, 2 * Md * wn
    kf, ki = (0.2 / ke, 4.0 / ke) if ke > 0 else (0.0, 0.0)  # k_e K_F = 0.2, k_e K_I = 4 /s: below the inner ω_n
    law = ic.ParallelForcePosition if parallel else ic.ForceControlInnerPosition
    ctl = law(robot, Md, Kd, Kp, kf, ki, force_rows=(2,), task=rows, armature=sc.armature(robot))
    if parallel:
        slide = np.r_[sc.slide, np.zeros(m - 3)]
        ref: Any = PiecewiseTaskPath([x0, x_c, x_c + slide], [(0.0, 1.0), (1.5, 3.5)], force=h_d)
    else:
        ref = PoseReference(x0, np.zeros(m), np.zeros(m), h_d)
    run.print(sc.force_note or sc.note,
              f"surface z_r = {rest:g} m ({x0[2] - rest:.3g} m below the start), k_e = {ke:g} N/m; desired contact "
              f"force f_d = {sc.h_d:g} N (the surface pushing the end effector up)",
              f"inner loop: M_d = {sc.md:g} kg, ω_n = {wn:g} rad/s (K_P = {Kp[0]:g}, K_D = {Kd[0]:g}); force PI K_F = "
              f"{kf:.3g} m/N, K_I = {ki:.3g} m/(N s) (k_e K_F = 0.2, k_e K_I = 4 /s)",
              f"x_ref = x_d + x_F: x_d along the surface (approach to the contact point, then a slide of "
              f"{vec(sc.slide, 5)} m), x_F = −(K_F e + K_I ∫e) along z" if parallel
              else "x_ref = x₀ + x_F (the outer PI force controller makes the whole position reference)")
    res, surface, choice, touched = _contact_run(run, sc, cfg, run.name, ke, ctl, ref, t_final)
    f_end = float(res.wrench[-1, 2])
    f_err = abs(f_end - sc.h_d) / sc.h_d
    free = [i for i in range(m) if rows[i] != 2]
    x_ref_end = res.x_ref[-1, idx] if parallel else x0
    pos_err = tc.pose_error(x_ref_end, res.x[-1, idx], rows)
    t_f = float(settling_time(res.t, np.abs(res.wrench[:, 2] - sc.h_d) / sc.h_d, 0.01))
    track = float(np.max(np.abs(tc.pose_error(res.x_ref[:, idx], res.x[:, idx], rows)[:, free]))) if parallel else None
    z_end = float(res.x[-1, 2])
    run.print("")
    run.table(Table.from_rows(["quantity", "desired / predicted", "at t_f", "error"],
                              [("f_z [N]", sc.h_d, f_end, f_err), ("z [m]", z_eq, z_end, abs(z_end - z_eq))]
                              + [(tc.ROW_NAMES[rows[i]], x_ref_end[i], float(res.x[-1, rows[i]]), abs(pos_err[i]))
                                 for i in free]))
    with_hold = not parallel and ke > 0 and res.status == "ok"
    run.print((f"force within 1 % of f_d from t = {t_f:.3g} s" if math.isfinite(t_f)
               else f"force not within 1 % of f_d by t_f = {t_final:g} s")
              + (f" (with the torque held over each control period, dt = {dt:g} s)" if with_hold else "")
              + (f"; max tracking error along the surface {track:.3g} m" if track is not None else ""))
    cont = (_continuous(run, res, surface, t_final, sc.h_d, md=float(Md[2]), kp=float(Kp[2]), kd=float(Kd[2]),
                        z0=float(x0[2]), kf=kf, ki=ki) if with_hold else {})
    run.metrics.update({"ke": ke, "rest": rest, "h_d": sc.h_d, "force_final": f_end, "force_relative_error": f_err,
                        "force_settling_1pct": t_f, **cont, "z_final": z_end, "z_predicted": z_eq,
                        "free_direction_error_final": float(np.max(np.abs(pos_err[free]))),
                        "free_direction_max_tracking_error": track, "kf": kf, "ki": ki, "md": sc.md, "wn_inner": wn,
                        "substeps": choice.substeps, "h_safe": choice.h_safe, "contact": touched})
    run.compare("steady-state force error |f_z − f_d|/f_d", f_err, 0.0, "PI force loop", 0.01)
    run.compare("z(t_f) − (z_r − f_d/k_e) [m]", z_end - z_eq, 0.0, "f = k_e δ", None)
    _figures(run, res, run.name, title, rows)


@register("hw13", "Force control with inner position loop", robots=ROBOTS, group=GROUP, default_robot="rrr",
          config=ContactConfig)
def hw13(run: Run, cfg: ContactConfig) -> None:
    """Seed 000 §13: the outer PI force loop makes the inner position loop's reference."""
    _force_run(run, cfg, parallel=False)


@register("hw14", "Parallel force/position control", robots=ROBOTS, group=GROUP, default_robot="rrr",
          config=ContactConfig)
def hw14(run: Run, cfg: ContactConfig) -> None:
    """Seed 000 §14: x_ref = x_d + C_F(f_d − f); force along the normal, position along the surface."""
    _force_run(run, cfg, parallel=True)
