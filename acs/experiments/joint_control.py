"""Joint-space control: homeworks 6, 7, 8 (seed 000), seed 001 §4.1–4.2 and seed 002's first two sections.

Each experiment simulates the report's runs, prints the report's table (steady-state error per
joint, numerical beside the theoretical prediction), writes PNG plots (q and q_d, error and τ per
joint; θ̂ for adaptive control) and returns its metrics and the comparisons with the reports'
printed numbers (``published.json``).

=============  =======================================================================  ==========
name           what                                                                     seed
=============  =======================================================================  ==========
``hw6``        PD, PD + g(q), PD + g(q_d), PD + g with a noisy reference                000 §6
``hw7``        JS inverse dynamics: double integrators, wrong B/n, 0.95 g, ωn sweep      000 §7
``hw8``        Slotine–Li adaptive control (link1; an arm through the regressor)        000 §8
``seed001_joint``  the RPR's PD + g (g′, g(q_d), tracking), inverse dynamics (off)  001 §4.1–4.2
``seed002_ijc``    IRB1600: independent joint control vs PD + g, the report's states  002 (a)–(c)
``seed002_jsid``   IRB1600: IK of the goal poses; PD + g, quintic, inv. dyn., 0.95 g    002 (a)–(e)
=============  =======================================================================  ==========
"""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from .. import dynamics as dyn
from .. import plotting
from .. import trajectory as tr
from ..control.adaptive import ArmRegressor, Link1Regressor, SlotineLi, excitation
from ..control.base import Reference, State
from ..control.joint import (PD, IndependentJoint, InverseDynamics, NoisyReference, PDGravity, check_gain,
                             critically_damped_gains, inverse_dynamics_gravity_offset, pd_steady_state_error,
                             perturbed_robot, second_order_error)
from ..errors import InputValueError
from ..robot import Robot, load
from ..sim import MotorModel, Plant, Result, simulate
from . import Arg, Comparison, Options, Output, published, register


def _published() -> dict[str, Any]:
    return published()


# ----------------------------------------------------------------------------- helpers


def _names(robot: Robot) -> list[str]:
    return [f"J{i + 1}" for i in range(robot.nv)]


def _limit_warnings(robot: Robot, q: NDArray[np.float64], name: str, tol: float = 1e-6) -> list[str]:
    """One message per joint of ``q`` beyond its limits by more than ``tol`` (the reports print
    π as 3.1415927, a hair above the limit ±π: that is not a violation)."""
    out = []
    for i in np.flatnonzero((q < robot.lower - tol) | (q > robot.upper + tol)):
        out.append(f"{robot.name}: {name}[{i}] = {q[i]:.4f} is beyond joint {i + 1}'s limits "
                   f"[{robot.lower[i]:.4f}, {robot.upper[i]:.4f}] (the run does not stop there: Plant(limits=\"stop\") would)")
    return out


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]], *, width: int = 12) -> str:
    def cell(v: Any) -> str:
        if isinstance(v, str):
            return f"{v:>{width}}"
        if v is None:
            return f"{'—':>{width}}"
        v = float(v)
        if not math.isfinite(v):
            return f"{'—':>{width}}"
        if v == 0 or 1e-4 <= abs(v) < 1e5:
            return f"{v:>{width}.6f}" if abs(v) < 10 else f"{v:>{width}.2f}"
        return f"{v:>{width}.3e}"

    out = ["".join(f"{h:>{width}}" for h in headers)]
    out += ["".join(cell(v) for v in row) for row in rows]
    return "\n".join(out)


def _settling_time(res: Result, t_start: float, tol: float = 0.02) -> NDArray[np.float64]:
    """Per joint: the last time after ``t_start`` at which |e| exceeds ``tol`` × |e(t_start)|."""
    k0 = int(np.searchsorted(res.t, t_start - 1e-12))
    e = res.q_ref[k0:] - res.q[k0:]
    t = res.t[k0:]
    out = np.zeros(e.shape[1])
    for i in range(e.shape[1]):
        band = tol * abs(e[0, i])
        if band == 0:
            continue
        outside = np.flatnonzero(~(np.abs(e[:, i]) <= band))  # a NaN error is outside the band
        out[i] = (t[outside[-1] + 1] if outside[-1] + 1 < t.size else math.inf) - t_start if outside.size else 0.0
    return out


class _Diverged(Exception):
    """A run of the experiment diverged: the experiment stops and reports it (status "diverged")."""

    def __init__(self, run: "_Run") -> None:
        super().__init__(run.messages[-1])
        self.run = run


def _stops_on_divergence(func: Callable[[str, Options], Output]) -> Callable[[str, Options], Output]:
    """Wrap an experiment: a diverged run ends it with its table so far replaced by the message."""
    import functools

    @functools.wraps(func)
    def wrapper(robot_name: str, opts: Options) -> Output:
        try:
            return func(robot_name, opts)
        except _Diverged as exc:
            run = exc.run
            return run.finish([f"{run.out.name} ({run.robot.name}) stopped: a simulation diverged."])

    return wrapper


#: figures written by a --quick run (the first ones of the full run)
QUICK_FIGURES = 2


class _Run:
    """Collects the runs, figures and the divergence status of one experiment."""

    def __init__(self, name: str, robot: Robot, opts: Options, title: str) -> None:
        self.out = Output(name=name, robot=robot.name, title=title)
        self.opts = opts
        self.robot = robot
        self.status = "ok"
        self.messages: list[str] = []

    def sim(self, key: str, plant: Plant, controller: Any, **kw: Any) -> Result:
        res = simulate(plant, controller, name=key, **kw)
        self.out.results[key] = res
        if res.status != "ok":
            self.status = "diverged"
            msg = f"{key}: {res.message}"
            self.messages.append(msg)
            self.out.warnings.append(msg)
            warnings.warn(msg, stacklevel=2)
            _tracking_figures(self, key, [res], [key], f"{key} (diverged)")
            raise _Diverged(self)
        return res

    def figure(self, key: str, fig: Any) -> None:
        """Save ``fig`` (a Figure, or a zero-argument callable building one) as ``<out_dir>/<key>.png``;
        nothing is built when plots are off."""
        if not self.opts.plots or (self.opts.quick and len(self.out.figures) >= QUICK_FIGURES):
            return
        if callable(fig):
            fig = fig()
        self.out.figures[key] = fig
        out_dir = Path(self.opts.out_dir or Path("out") / self.out.name / self.robot.name)
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / f"{key}.png"
        plotting.save(fig, path)
        self.out.files.append(path)

    def finish(self, text: list[str]) -> Output:
        if self.messages:
            text = text + ["", "DIVERGED:"] + [f"  {m}" for m in self.messages]
        self.out.text = "\n".join(text)
        self.out.metrics["status"] = self.status
        if self.messages:
            self.out.metrics["message"] = "; ".join(self.messages)
            first = next(r for r in self.out.results.values() if isinstance(r, Result) and r.status != "ok")
            self.out.metrics["fail_time"] = first.fail_time
            self.out.metrics["fail_joint"] = None if first.fail_joint is None else first.fail_joint + 1
        if self.opts.plots:
            out_dir = Path(self.opts.out_dir or Path("out") / self.out.name / self.robot.name)
            out_dir.mkdir(parents=True, exist_ok=True)
            path = out_dir / "metrics.json"
            from ..cli import _jsonable
            from ..io import atomic_write_text

            atomic_write_text(path, json.dumps(_jsonable(self.out.metrics), indent=2))
            self.out.files.append(path)
        return self.out


# -- plotting (acs.plotting) ---------------------------------------------------------------


def _tracking_figures(run: "_Run", key: str, results: Sequence[Result], labels: Sequence[str], title: str) -> None:
    """One :func:`acs.plotting.joint_tracking` figure per run (q and q_d, e, τ per joint) and, for
    several runs, :func:`acs.plotting.compare` overlays of q and of the error."""
    if not run.opts.plots or (run.opts.quick and len(run.out.figures) >= QUICK_FIGURES):
        return
    title = plotting.run_title(run.out.name, run.robot.name, title)
    drawn = run.__dict__.setdefault("_tracked", set())  # a run already drawn on its own is not drawn again
    for res, lab in zip(results, labels):
        if id(res) in drawn:
            continue
        drawn.add(id(res))
        name = key if len(results) == 1 else f"{key}__{_slug(lab)}"
        run.figure(name, plotting.joint_tracking(res, title=f"{title}; this run: {lab}" if len(results) > 1 else title))
    if len(results) > 1:
        run.figure(f"{key}__compare_q", plotting.compare(list(results), list(labels), quantity="q", title=title))
        run.figure(f"{key}__compare_error", plotting.compare(list(results), list(labels), quantity="error",
                                                             reference=False, title=title))


def _slug(label: str) -> str:
    keep = [c if c.isalnum() else "_" for c in label]
    return "".join(keep).strip("_").lower() or "run"


#: units of the adaptive-control parameters by name prefix (link1's I, F, G; an arm's m_i, F_i, …)
_THETA_UNITS = {"I": "kg m²", "F": "N m s", "G": "N m", "m": "kg", "mc": "kg m"}


def _theta_unit(name: str) -> str:
    head = name.split("_")[0]
    return _THETA_UNITS.get(head) or _THETA_UNITS.get(head[:2]) or _THETA_UNITS.get(head[:1]) or ""


def _theta_figure(t: NDArray[np.float64], theta_hat: NDArray[np.float64], theta: NDArray[np.float64],
                  names: Sequence[str], title: str, run: "_Run | None" = None) -> Any:
    units = [_theta_unit(nm) for nm in names]
    if run is not None:
        title = plotting.run_title(run.out.name, run.robot.name, title)
    return plotting.parameters(t, theta_hat, theta, list(names), units=units, title=title)


def _hw8_case(key: str) -> str:
    """A readable name of an hw8 case key (``sin_theta0_zero`` → ``sinusoid, θ̂(0) = 0``)."""
    refs = {"sin": "sinusoid q_d", "square": "square-wave q̈_d", "pe": "offset sinusoid (PE)"}
    head, _, th0 = key.partition("theta0_")
    ref = refs.get(head.rstrip("_"), head.rstrip("_"))
    start = "θ̂(0) = 0" if th0 == "zero" else f"θ̂(0) = {th0} θ"
    return f"{ref}, {start}" if ref else start


def _gain_override(opts: Options, key: str, n: int) -> NDArray[np.float64] | None:
    val = opts.extra.get(key)
    if val is None:
        return None
    return check_gain(val if len(val) > 1 else val[0], n, key)


def _wn(opts: Options, default: float) -> float:
    wn = opts.extra.get("wn")
    if wn is None:
        return default
    if not (math.isfinite(wn) and wn > 0):
        raise InputValueError(f"--wn: must be a positive number [rad/s], got {wn}")
    return float(wn)


_GAIN_ARGS = [
    Arg(("--wn",), {"type": float, "default": None, "help": "closed-loop natural frequency ωn [rad/s]"}),
    Arg(("--kp",), {"type": float, "nargs": "+", "default": None, "help": "proportional gains (one or per joint)"}),
    Arg(("--kd",), {"type": float, "nargs": "+", "default": None, "help": "derivative gains (one or per joint)"}),
]


# ============================================================================ hw6: PD laws

#: set points of hw6 / rpr_joint (the reports do not print theirs); --q overrides
HW6_TARGETS = {
    "rrr": (0.5, 0.8, -0.6),
    "rpr": (0.6, 0.1, 0.8),
    "irb1600": (0.5, 0.4, -0.3, 0.6, 0.5, 0.4),
    "link1": (0.5,),
}


#: hw6's low design frequency per arm [rad/s] (the RPR's light wrist needs more to hold g(q_d))
HW6_WN = {"rrr": 4.0, "rpr": 8.0, "irb1600": 4.0}


def gravity_stiffness(robot: Robot, q: NDArray[np.float64], h: float = 1e-6) -> NDArray[np.float64]:
    """``∂g/∂q`` (n×n) at ``q`` by central differences (the Hessian of the potential energy)."""
    n = robot.nv
    G = np.empty((n, n))
    for j in range(n):
        d = np.zeros(n)
        d[j] = h
        G[:, j] = (dyn.gravity(robot, q + d) - dyn.gravity(robot, q - d)) / (2 * h)
    return 0.5 * (G + G.T)


def _pd_gains(robot: Robot, q_d: NDArray[np.float64], wn: float, armature: NDArray[np.float64] | None = None
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Kp = ωn² B_ii(q_d)``, ``Kd = 2 ωn B_ii(q_d)``: each joint critically damped at ωn when
    linearised at the target and decoupled (B_ii includes the armature when given)."""
    J = np.diag(dyn.mass_matrix(robot, q_d)).copy()
    if armature is not None:
        J = J + armature
    return wn**2 * J, 2.0 * wn * J


def arm_plant(robot: Robot) -> tuple[Plant, NDArray[np.float64] | None]:
    """The plant of the joint-space homeworks and the armature the controllers use.

    An arm with motor data (the shipped IRB1600) runs with its rotors: the reflected inertia
    ``r² J_m`` on B's diagonal, motor friction zero (b_m = 0, seed 002's guideline); the
    controllers' models include the same armature. Other arms: the rigid body (+ URDF damping).
    """
    if robot.motors is None:
        return Plant(robot), None
    motors = MotorModel.from_robot(robot, alpha=0.0)
    return Plant(robot, motors=motors), motors.reflected_inertia


@register("hw6", "Joint-space PD: with g(q), without g, with constant g(q_d), with a noisy reference",
          robots=("rrr", "rpr", "irb1600"), group="joint control",
          arguments=[*_GAIN_ARGS,
                     Arg(("--noise",), {"type": float, "default": 0.01, "help": "σ of the reference noise [rad]"})])
@_stops_on_divergence
def hw6(robot_name: str, opts: Options) -> Output:
    """Seed 000 §6: step at t = 1 s from the home pose to a set point, PD gains from ``--wn``
    (default 4 rad/s, deliberately low as in the report) or ``--kp/--kd``."""
    robot = load(robot_name)
    n = robot.nv
    run = _Run("hw6", robot, opts, "Joint-space PD control with and without gravity compensation")
    q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    q_d = robot.check_q(opts.q if opts.q is not None else HW6_TARGETS.get(robot.name, robot.random_q(
        np.random.default_rng(6), margin=0.3)), "q_d")
    robot.warn_limits(q_d, "q_d")
    wn = _wn(opts, HW6_WN.get(robot.name, 4.0))
    plant, arm = arm_plant(robot)
    kp, kd = _pd_gains(robot, q_d, wn, armature=arm)
    kp = _gain_override(opts, "kp", n) if opts.extra.get("kp") is not None else kp
    kd = _gain_override(opts, "kd", n) if opts.extra.get("kd") is not None else kd
    t_step = 1.0
    t_final = 10.0 if opts.quick else 20.0
    dt = 2e-3 if opts.quick else 1e-3
    ref = tr.step(q0, q_d, t_step)
    common = dict(q0=q0, t_final=t_final, dt=dt)
    r_g = run.sim("pd_gravity", plant, PDGravity(robot, kp, kd), reference=ref, **common)
    r_pd = run.sim("pd", plant, PD(robot, kp, kd), reference=ref, **common)
    r_gd = run.sim("pd_gravity_qd", plant, PDGravity(robot, kp, kd, at="q_d"), reference=ref, **common)
    sigma = float(opts.extra.get("noise", 0.01) or 0.0)
    noisy = NoisyReference(ref, sigma, n, seed=6, period=0.01)
    r_noise = run.sim("pd_gravity_noise", plant, PDGravity(robot, kp, kd), reference=noisy, **common)

    try:
        e_pd_theory = pd_steady_state_error(robot, kp, q_d)
    except InputValueError as exc:  # no equilibrium near q_d (gains too low for the arm): the runs still stand
        warnings.warn(f"hw6: no steady-state prediction for the PD without g ({exc}); its column shows —")
        e_pd_theory = None
    e_g, e_pd, e_gd = r_g.final_error(), r_pd.final_error(), r_gd.final_error()
    k_after = int(np.searchsorted(r_noise.t, t_step + 3.0)) if r_noise.t[-1] > t_step + 3 else 0
    clean = r_g.q[k_after: len(r_noise.t)]
    dev = r_noise.q[k_after:] - clean[: r_noise.q[k_after:].shape[0]]
    rms_dev = np.sqrt(np.mean(dev**2, axis=0)) if dev.size else np.full(n, np.nan)
    rms_tau = (np.sqrt(np.mean((r_noise.tau[k_after:] - r_g.tau[k_after: len(r_noise.t)]) ** 2, axis=0))
               if dev.size else np.full(n, np.nan))
    # transient difference of g(q) vs g(q_d): the largest |q_g − q_gd| over the run
    m = min(len(r_g.t), len(r_gd.t))
    transient = np.max(np.abs(r_g.q[:m] - r_gd.q[:m]), axis=0)
    ts = _settling_time(r_g, t_step)
    ts_gd = _settling_time(r_gd, t_step)

    lam_qd = float(np.linalg.eigvalsh(np.diag(kp) + gravity_stiffness(robot, q_d)).min())
    names = _names(robot)
    b_txt = "(B_ii(q_d) + r²J_m)" if arm is not None else "B_ii(q_d)"
    text = [f"robot {robot.name}: step at t = {t_step:g} s from q0 = {np.round(q0, 4).tolist()} to "
            f"q_d = {np.round(q_d, 4).tolist()}; Kp = ωn² {b_txt}, Kd = 2 ωn {b_txt}, ωn = {wn:g} rad/s"
            if opts.extra.get("kp") is None else f"robot {robot.name}: Kp = {kp.tolist()}, Kd = {kd.tolist()}",
            f"dt = {dt:g} s (RK4, torque held), horizon {t_final:g} s; plant: "
            + ("rigid body + the motors' reflected inertia r²J_m, friction zero" if arm is not None else "rigid body"),
            "",
            "Steady-state error e = q_d − q(t_final) [rad | m]",
            _table(["joint", "Kp", "PD+g(q)", "theory", "PD (no g)", "theory*", "PD+g(q_d)", "theory"],
                   [[names[i], kp[i], e_g[i], 0.0, e_pd[i], None if e_pd_theory is None else e_pd_theory[i], e_gd[i], 0.0]
                    for i in range(n)]),
            "  * the solution of Kp e = g(q_d − e) (Newton)", "",
            f"PD + g(q_d) holds q_d iff Kp + ∂g/∂q(q_d) > 0: its smallest eigenvalue is {lam_qd:.4g} "
            f"({'stable' if lam_qd > 0 else 'NOT stable: the arm settles elsewhere'})", "",
            "Transient: max |q_g(q) − q_g(q_d)| and the 2 % settling time after the step",
            _table(["joint", "max diff", "t_s g(q)", "t_s g(q_d)"],
                   [[names[i], transient[i], ts[i], ts_gd[i]] for i in range(n)]), "",
            f"Noisy reference (σ = {sigma:g} rad, held 10 ms, seed 6): RMS deviation from the noise-free run "
            "and RMS extra torque after the transient",
            _table(["joint", "RMS dq", "RMS dtau"], [[names[i], rms_dev[i], rms_tau[i]] for i in range(n)]),
            "",
            "Before the step (t < 1 s) the PD without g lets the gravity-loaded joints fall (q_d = q0 there)."]
    run.out.metrics.update({
        "q_d": q_d, "kp": kp, "kd": kd, "wn": wn, "armature": arm,
        "error_pd_gravity": e_g, "error_pd": e_pd, "error_pd_theory": e_pd_theory, "error_pd_gravity_qd": e_gd,
        "max_abs_error_pd_vs_theory": None if e_pd_theory is None else float(np.max(np.abs(e_pd - e_pd_theory))),
        "transient_difference_g_vs_gqd": transient, "min_eig_kp_plus_dg": lam_qd, "settling_time_g": ts, "settling_time_gqd": ts_gd,
        "noise_sigma": sigma, "noise_rms_deviation": rms_dev, "noise_rms_torque": rms_tau,
    })
    _tracking_figures(run, "pd_gravity", [r_g], ["PD+g(q)"], "PD + g(q)")
    _tracking_figures(run, "pd_no_gravity", [r_pd], ["PD"], "PD without gravity compensation")
    _tracking_figures(run, "pd_g_vs_gqd", [r_g, r_gd], ["g(q)", "g(q_d)"], "PD + g(q) vs PD + g(q_d)")
    _tracking_figures(run, "pd_gravity_noise", [r_noise], ["noisy q_d"], "PD + g(q) with a noisy reference")
    return run.finish(text)


# ============================================================================ hw7: inverse dynamics


def zoh_double_integrator(t: NDArray[np.float64], e0: NDArray[np.float64], de0: NDArray[np.float64],
                          kp: NDArray[np.float64], kd: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Exact sampled response of ``ë = −y_k``, ``y_k = Kp e_k + Kd ė_k`` held over each period (set point)."""
    N = len(t)
    E = np.empty((N, e0.size))
    e, de = e0.astype(float).copy(), de0.astype(float).copy()
    for k in range(N):
        E[k] = e
        y = kp * e + kd * de
        e = e + dt * de - 0.5 * dt * dt * y
        de = de - dt * y
    return E


HW7_WN_SWEEP = (2.0, 5.0, 10.0, 20.0, 50.0)


@register("hw7", "Joint-space inverse dynamics: double integrators, wrong B and n, 0.95 g, settling time vs torque",
          robots=("rrr", "rpr", "irb1600"), group="joint control",
          arguments=[Arg(("--wn",), {"type": float, "default": None, "help": "ωn of the outer loop [rad/s]"}),
                     Arg(("--zeta",), {"type": float, "default": 1.0, "help": "damping ratio"})])
@_stops_on_divergence
def hw7(robot_name: str, opts: Options) -> Output:
    """Seed 000 §7 (+ seed 002 (e)): a step from home to the hw6 set point at t = 0."""
    robot = load(robot_name)
    n = robot.nv
    run = _Run("hw7", robot, opts, "Joint-space inverse dynamics control")
    q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    q_d = robot.check_q(opts.q if opts.q is not None else HW6_TARGETS.get(robot.name, q0 + 0.3), "q_d")
    robot.warn_limits(q_d, "q_d")
    wn = _wn(opts, 10.0)
    zeta = float(opts.extra.get("zeta", 1.0) if opts.extra.get("zeta") is not None else 1.0)
    kp, kd = critically_damped_gains(np.full(n, wn), zeta)
    dt = 2e-3 if opts.quick else 1e-3
    t_final = 2.0 if opts.quick else 4.0
    plant, arm = arm_plant(robot)  # the IRB1600 with its rotors (r²J_m); the controllers model them too
    F = robot.damping  # the URDF's viscous friction is part of the nominal model (link1 has F = 10)
    ref = tr.constant(q_d)
    common = dict(q0=q0, reference=ref, dt=dt)
    r_nom = run.sim("nominal", plant, InverseDynamics(robot, kp, kd, viscous=F, armature=arm), t_final=t_final, **common)
    e_sim = r_nom.q_ref - r_nom.q
    e_cont = second_order_error(r_nom.t, q_d - q0, np.zeros(n), kp, kd)
    e_zoh = zoh_double_integrator(r_nom.t, q_d - q0, np.zeros(n), kp, kd, dt)
    dev_cont = np.max(np.abs(e_sim - e_cont), axis=0)
    dev_zoh = np.max(np.abs(e_sim - e_zoh), axis=0)
    # y = q̈ at every sample (seed 000 §7.5's check of the double integrators)
    ctrl = InverseDynamics(robot, kp, kd, viscous=F, armature=arm)
    y = np.array([ctrl.outer_loop(_state(r_nom, k), Reference(r_nom.q_ref[k], r_nom.v_ref[k], r_nom.a_ref[k]))
                  for k in range(len(r_nom.t))])
    acc_dev = float(np.max(np.abs(r_nom.a - y)))

    # wrong matrices (seed 000 §7.4) and the 5 % gravity underestimate (seed 002 (e))
    t_long = 6.0 if opts.quick else 30.0
    wrong = InverseDynamics(robot, kp, kd, mass_matrix_scale=0.1, coriolis_scale=0.2, gravity_scale=0.2,
                            viscous=0.2 * F, armature=arm)
    r_wrong = run.sim("wrong_matrices", plant, wrong, t_final=t_long, **common)
    e_wrong = r_wrong.final_error()
    try:
        e_wrong_th = inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.2, mass_matrix_scale=0.1,
                                                     armature=arm)
        wrong_note = "  the offset is 8 (B Kp)⁻¹ g at q_ss: B × 0.1 divides the loop gain by 10."
    except InputValueError:
        e_wrong_th = np.full(n, np.nan)
        wrong_note = ("  no equilibrium near q_d: Kp e = 8 B⁻¹ g(q_d − e) has no solution close to the target "
                      "(the arm is not held there; compare the plot)")
    r_95 = run.sim("gravity_0.95", plant, InverseDynamics(robot, kp, kd, gravity_scale=0.95, viscous=F, armature=arm),
                   t_final=t_final, **common)
    e_95 = r_95.final_error()
    e_95_exact = inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.95, armature=arm)
    e_95_first = inverse_dynamics_gravity_offset(robot, kp, q_d, gravity_scale=0.95, exact=False, armature=arm)

    # settling time vs peak torque (seed 000 §7.1, last question)
    sweep = []
    t_sweep = 1.0 if opts.quick else 2.0
    for w in HW7_WN_SWEEP:
        if w * dt > 0.5:
            continue
        kp_w, kd_w = critically_damped_gains(np.full(n, w), 1.0)
        t_end = max(t_sweep, round(10.0 / w / dt) * dt)
        r = simulate(plant, InverseDynamics(robot, kp_w, kd_w, viscous=F, armature=arm), t_final=t_end,
                     name=f"wn={w:g}", **common)
        ts = _settling_time(r, 0.0)
        sweep.append((w, 5.8339 / w, float(np.max(ts)), np.max(np.abs(r.tau), axis=0)))

    names = _names(robot)
    text = [f"robot {robot.name}: step from q0 = {np.round(q0, 4).tolist()} to q_d = {np.round(q_d, 4).tolist()}, "
            f"Kp = ωn² = {kp[0]:g}, Kd = 2 ζ ωn = {kd[0]:g} (ωn = {wn:g} rad/s, ζ = {zeta:g}), dt = {dt:g} s",
            ("plant and controller model: rigid body + the motors' reflected inertia r²J_m, friction zero"
             if arm is not None else "plant: rigid body (+ URDF damping, modelled by the controller)"), "",
            "Nominal model: simulated e(t) vs the double integrators ë + Kd ė + Kp e = 0",
            _table(["joint", "max|Δ| cont.", "max|Δ| ZOH"],
                   [[names[i], dev_cont[i], dev_zoh[i]] for i in range(n)], width=15),
            f"  continuous: differs by O(dt) (the torque is held over each period); ZOH: the exact sampled "
            f"double integrator. At every sample q̈ = y to {acc_dev:.1e}.", "",
            "Wrong matrices (B × 0.1, n = C q̇ + g × 0.2): steady offset vs Kp e = (0.8 / 0.1) B⁻¹ g",
            _table(["joint", "e sim", "e theory"], [[names[i], e_wrong[i], e_wrong_th[i]] for i in range(n)]),
            wrong_note, "",
            "Gravity underestimated by 5 % (ĝ = 0.95 g): steady offset vs (B Kp)⁻¹ · 0.05 g",
            _table(["joint", "e sim", "exact", "1st order", "rel. diff"],
                   [[names[i], e_95[i], e_95_exact[i], e_95_first[i],
                     (e_95[i] - e_95_first[i]) / e_95_first[i] if abs(e_95_first[i]) > 1e-12 else 0.0]
                    for i in range(n)]),
            "  not zero: 0.95 g leaves the offset above, small because Kp = ωn² is large.", "",
            "Settling time (2 %) vs peak torque, critically damped, step of the same size",
            _table(["ωn", "t_s theory", "t_s sim", *[f"max|τ{i + 1}|" for i in range(n)]],
                   [[w, tth, tsim, *tau] for (w, tth, tsim, tau) in sweep]),
            "  t_s = 5.83 / ωn; the peak torque grows as ωn² (B Kp e0 at t = 0): halving t_s costs 4× the torque."]
    run.out.metrics.update({
        "q_d": q_d, "wn": wn, "zeta": zeta, "dt": dt, "armature": arm,
        "max_dev_continuous": dev_cont, "max_dev_zoh": dev_zoh, "max_acc_minus_y": acc_dev,
        "error_wrong_matrices": e_wrong, "error_wrong_matrices_theory": e_wrong_th,
        "error_0.95g": e_95, "error_0.95g_exact": e_95_exact, "error_0.95g_first_order": e_95_first,
        "sweep": [{"wn": w, "settling_theory": tth, "settling_sim": tsim, "peak_tau": tau} for (w, tth, tsim, tau) in sweep],
    })
    _tracking_figures(run, "nominal", [r_nom], ["nominal"], "Inverse dynamics, nominal model")
    _tracking_figures(run, "wrong_matrices", [r_nom, r_wrong], ["nominal", "B×0.1, n×0.2"],
                                                  "Inverse dynamics with wrong matrices")
    _tracking_figures(run, "gravity_095", [r_nom, r_95], ["nominal", "0.95 g"], "Inverse dynamics, 0.95 g")
    run.figure("double_integrator", lambda: _double_integrator_figure(
        r_nom.t, e_sim, e_cont, e_zoh, plotting.run_title(run.out.name, robot.name, "inverse dynamics = double "
                                                          "integrators (simulated error vs the closed-loop model)"),
        ["m" if k == "prismatic" else "rad" for k in robot.joint_types]))
    return run.finish(text)


def _state(res: Result, k: int) -> State:
    return State(res.q[k], res.v[k])


def _double_integrator_figure(t, e_sim, e_cont, e_zoh, title: str = "Inverse dynamics = double integrators",
                              units: Sequence[str] | None = None) -> Any:
    """Simulated error vs the continuous and the sampled double integrators (seed 000 Fig. 13's check);
    ``units`` per joint (rad or m)."""
    from matplotlib.figure import Figure

    n = e_sim.shape[1]
    units = list(units) if units is not None else ["rad"] * n
    fig = Figure(figsize=(max(9.0, 3.4 * n), 5.6), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False, sharex=True)
    for i in range(n):
        axes[0, i].plot(t, e_sim[:, i], linewidth=2.2, alpha=0.55, label="simulated")
        axes[0, i].plot(t, e_cont[:, i], "k--", linewidth=1.1, label="ë + Kd ė + Kp e = 0")
        d_cont = np.abs(e_sim[:, i] - e_cont[:, i])
        d_zoh = np.abs(e_sim[:, i] - e_zoh[:, i])
        axes[1, i].semilogy(t, np.maximum(d_cont, 1e-16), label="vs continuous")
        axes[1, i].semilogy(t, np.maximum(d_zoh, 1e-16), label="vs sampled (ZOH)")
        top = max(float(d_cont.max()), float(d_zoh.max()), 1e-15)
        axes[1, i].set_ylim(bottom=max(1e-16, 1e-9 * top))  # the zero at t = 0 would stretch it to 1e-16
        axes[0, i].set_title(f"joint {i + 1}")
        axes[0, i].set_ylabel(f"e{i + 1} = q_d − q [{units[i]}]")
        axes[1, i].set_ylabel(f"|difference| [{units[i]}]")
        axes[1, i].set_xlabel("t [s]")
        for a in axes[:, i]:
            a.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[1, 0].legend(fontsize="small")
    fig.suptitle(title)
    return fig


# ============================================================================ hw8: adaptive control

#: seed 000 hw8 does not print A, ω, nor the gains: acs's choices
HW8 = {"A": 1.0, "omega": 2.0, "kd": 100.0, "lam": 5.0, "rate": 0.2, "square_A": 2.0, "square_P": 4.0,
       "pe_offset": math.pi / 2}


def _theta_error(TH: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.linalg.norm(TH - theta, axis=1) / np.linalg.norm(theta)


def _measured_rate(t: NDArray[np.float64], err: NDArray[np.float64], t1: float, t2: float) -> float:
    k1, k2 = int(np.searchsorted(t, t1)), int(np.searchsorted(t, t2))
    k2 = min(k2, len(t) - 1)
    if k2 <= k1 or err[k1] <= 0 or err[k2] <= 0:
        return float("nan")
    return float(-(math.log(err[k2]) - math.log(err[k1])) / (t[k2] - t[k1]))


@register("hw8", "Adaptive control (Slotine–Li): 1-DoF link with θ̂₀ = 0, 0.7 θ, sinusoid and square wave; an arm "
          "through the regressor", robots=("link1", "rrr"), group="joint control", default_robot="link1")
@_stops_on_divergence
def hw8(robot_name: str, opts: Options) -> Output:
    robot = load(robot_name)
    if robot.nv == 1:
        return _hw8_link(robot, opts)
    return _hw8_arm(robot, opts)


def _hw8_link(robot: Robot, opts: Options) -> Output:
    run = _Run("hw8", robot, opts, "Adaptive control of the 1-DoF link (Slotine–Li)")
    reg = Link1Regressor()
    theta = reg.parameters(robot)
    kd, lam = HW8["kd"], HW8["lam"]
    F = robot.damping
    A, w = HW8["A"], HW8["omega"]
    T = 2 * math.pi / w
    dt = 2e-3
    t_final = 6.0 if opts.quick else 40.0
    plant = Plant(robot)
    sin_ref = tr.sinusoid(A, w)
    sq_ref = tr.square_wave_acceleration(HW8["square_A"], HW8["square_P"])
    pe_ref = tr.sinusoid(A, w, offset=HW8["pe_offset"])
    # Γ from the excitation of the PE reference so that every direction converges at `rate`
    ex_pe1 = excitation(reg, pe_ref, t0=0.0, period=T, kd=kd, lam=lam, gamma=1.0, friction=F)
    gamma = HW8["rate"] / np.diag(ex_pe1.R)
    ex = {
        "sinusoid": excitation(reg, sin_ref, t0=0.0, period=T, kd=kd, lam=lam, gamma=gamma, friction=F),
        "square": excitation(reg, sq_ref, t0=0.0, period=HW8["square_P"], kd=kd, lam=lam, gamma=gamma, friction=F),
        "pe": excitation(reg, pe_ref, t0=0.0, period=T, kd=kd, lam=lam, gamma=gamma, friction=F),
    }
    cases = [
        ("sin_theta0_zero", sin_ref, np.zeros(3), "sinusoid", 0.0),
        ("sin_theta0_0.7", sin_ref, 0.7 * theta, "sinusoid", 0.0),
        ("square_theta0_0.7", sq_ref, 0.7 * theta, "square", 0.0),
        ("pe_theta0_0.7", pe_ref, 0.7 * theta, "pe", HW8["pe_offset"]),
        ("pe_theta0_zero", pe_ref, np.zeros(3), "pe", HW8["pe_offset"]),
    ]
    rows, metrics = [], {}
    for key, ref, th0, exk, q_start in cases:
        ctrl = SlotineLi(reg, th0, kd=kd, lam=lam, gamma=gamma)
        res = run.sim(key, plant, ctrl, q0=[q_start], reference=ref, t_final=t_final, dt=dt)
        tt, TH = ctrl.theta_log
        err = _theta_error(TH, theta)
        last = res.t >= res.t[-1] - T
        e_last = float(np.max(np.abs(res.q_ref[last] - res.q[last])))
        e_first = float(np.max(np.abs(res.q_ref[res.t <= T] - res.q[res.t <= T])))
        rate = _measured_rate(tt, err, 0.25 * t_final, 0.75 * t_final)
        rows.append([key, e_first, e_last, err[0], err[-1], ex[exk].slowest_rate, rate])
        metrics[key] = {"theta_hat_final": TH[-1], "theta_error_final": float(err[-1]), "max_error_first_period": e_first,
                        "max_error_last_period": e_last, "predicted_slowest_rate": ex[exk].slowest_rate,
                        "measured_rate": rate}
        _tracking_figures(run, key, [res], [key], f"Slotine–Li adaptive control, {_hw8_case(key)}")
        run.figure(f"{key}_theta", lambda: _theta_figure(tt, TH, theta, reg.names,
                                                         f"θ̂ of Slotine–Li, {_hw8_case(key)}", run))
    ev = {k: v.eigenvalues for k, v in ex.items()}
    text = [f"link1: I q̈ + F q̇ + G sin q = τ, θ = (I, F, G) = {np.round(theta, 4).tolist()} (q = 0 up)",
            f"Slotine–Li: K_D = {kd:g}, Λ = {lam:g}, Γ = diag({', '.join(f'{g:.4g}' for g in gamma)}) "
            f"(designed for an averaged rate {HW8['rate']:g} 1/s on the PE reference), dt = {dt:g} s, "
            f"horizon {t_final:g} s", "",
            f"references: sinusoid q_d = {A:g} sin({w:g} t); square-wave q̈_d = ±{HW8['square_A']:g} rad/s², period "
            f"{HW8['square_P']:g} s; PE: q_d = π/2 + {A:g} sin({w:g} t)", "",
            _table(["case", "max|e| 1st", "max|e| last", "|θ̃|/|θ| 0", "|θ̃|/|θ| end", "rate pred", "rate meas"],
                   rows, width=19), "",
            "Persistent excitation: eigenvalues of R = <Wᵀ (K_D + F)⁻¹ W> over one period (Γ = 1)",
            _table(["reference", "λ1", "λ2", "λ3", "λmax/λmin"],
                   [[k, *(ex_unit := excitation(reg, r, t0=0.0, period=P, kd=kd, lam=lam, gamma=1.0,
                                               friction=F)).eigenvalues, ex_unit.condition]
                    for k, r, P in (("sinusoid", sin_ref, T), ("square", sq_ref, HW8["square_P"]),
                                    ("pe", pe_ref, T))], width=16),
            "  The report's sinusoid about q = 0 is exciting only through the odd harmonics of sin(A sin ωt)",
            "  (2 J3(A) sin 3ωt + …): I and G are nearly collinear (q̈_d = −Aω² sin ωt, sin q_d ≈ 2 J1(A) sin ωt),",
            "  so one direction of θ is learnt ~10³–10⁴ times slower: in practice not persistently exciting — θ̂",
            "  stops short of θ while the tracking error still goes to zero (as the report saw with 0.7 θ). The",
            "  offset sinusoid makes R nearly diagonal (E[sin q_d] ≠ 0) and θ̂ → θ at the designed rate; the",
            "  residual bias ~0.1–0.3 % comes from the 2 ms zero-order hold."]
    run.out.metrics.update({"theta": theta, "gamma": gamma, "kd": kd, "lam": lam, "cases": metrics,
                            "excitation_eigenvalues": ev})
    return run.finish(text)


def _hw8_arm(robot: Robot, opts: Options) -> Output:
    run = _Run("hw8", robot, opts, f"Adaptive control of {robot.name} through Pinocchio's regressor (Slotine–Li)")
    n = robot.nv
    reg = ArmRegressor(robot, friction=True)
    theta = reg.parameters()
    q_c = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    amp = np.full(n, 0.5)
    omega = 1.0 + 0.37 * np.arange(n)
    ref = tr.sinusoid(amp, omega, offset=q_c + 0.3)
    B = dyn.mass_matrix(robot, q_c + 0.3)
    kd = 10.0 * np.diag(B)
    lam = 5.0
    dt = 2e-3
    t_final = 6.0 if opts.quick else 30.0
    # Γ_i = ρ / R_ii from the excitation of the reference over 20 s (floored at 1 % of the largest R_ii,
    # so unexcited parameters adapt at a bounded gain)
    ex = excitation(reg, ref, t0=0.0, period=20.0, samples=1000, kd=kd, lam=lam, gamma=1.0)
    d = np.diag(ex.R)
    rho = 1.0
    gamma = rho / np.maximum(d, 1e-2 * d.max())
    plant = Plant(robot)
    q0 = ref(0.0).q
    rows, met = [], {}
    for key, th0 in (("theta0_0.7", 0.7 * theta), ("theta0_zero", np.zeros_like(theta))):
        ctrl = SlotineLi(reg, th0, kd=kd, lam=lam, gamma=gamma)
        res = run.sim(key, plant, ctrl, q0=q0, v0=ref(0.0).v, reference=ref, t_final=t_final, dt=dt)
        tt, TH = ctrl.theta_log
        last = res.t >= res.t[-1] - 2.0
        e_last = np.max(np.abs(res.q_ref[last] - res.q[last]), axis=0)
        e_first = np.max(np.abs(res.q_ref[res.t <= 2.0] - res.q[res.t <= 2.0]), axis=0)
        # the torque the estimate predicts along the reference vs the true one (what adaptation learns)
        k_idx = np.flatnonzero(last)[:: max(1, int(0.05 / dt))]
        tau_err = float(np.max([np.max(np.abs(reg(res.q_ref[k], res.v_ref[k], res.v_ref[k], res.a_ref[k]) @ (TH[k] - theta)))
                                for k in k_idx])) if k_idx.size else float("nan")  # np.max keeps a NaN
        rows.append([key, float(np.max(e_first)), float(np.max(e_last)), float(_theta_error(TH[:1], theta)[0]),
                     float(_theta_error(TH[-1:], theta)[0]), tau_err])
        met[key] = {"max_error_first_2s": e_first, "max_error_last_2s": e_last, "theta_hat_final": TH[-1],
                    "max_torque_prediction_error_last_2s": tau_err}
        _tracking_figures(run, key, [res], [key], f"Slotine–Li adaptive control, {_hw8_case(key)}")
        sel = [i for i, nm in enumerate(reg.names) if nm.startswith("m_") or nm.startswith("F_")]
        run.figure(f"{key}_theta", lambda: _theta_figure(tt, TH[:, sel], theta[sel], [reg.names[i] for i in sel],
                                                 f"θ̂ (masses and friction) of Slotine–Li, {_hw8_case(key)}",
                                                 run))
    text = [f"{robot.name}: θ = 10 inertial parameters per body + viscous friction per joint ({reg.n_params} in all);",
            "W = Y(q, 0, q̈_r) + ¼ [Y(q, q̇+q̇_r, 0) − Y(q, q̇−q̇_r, 0)] from Pinocchio's joint torque regressor",
            f"q_d = q_c + 0.3 + 0.5 sin(ω_i t), ω = {np.round(omega, 2).tolist()} rad/s; K_D = 10 B_ii, Λ = {lam:g}, "
            f"Γ_i = {rho:g} / max(R_ii, 0.01 max R), dt = {dt:g} s, horizon {t_final:g} s", "",
            _table(["case", "max|e| 2s", "max|e| last", "|θ̃|/|θ| 0", "|θ̃|/|θ| end", "max|Wθ̃| last"], rows, width=15),
            "", "Per joint: max |e| over the first and the last 2 s [rad]",
            _table(["joint", *[f"{k} first" for k in met], *[f"{k} last" for k in met]],
                   [[f"J{i + 1}", *[met[k]["max_error_first_2s"][i] for k in met],
                     *[met[k]["max_error_last_2s"][i] for k in met]] for i in range(n)], width=18),
            "", "The tracking error decreases with either θ̂₀ (V̇ = −sᵀ(K_D + F)s); θ̂ itself need not approach θ: "
            f"{int(np.sum(ex.eigenvalues < 1e-9 * ex.eigenvalues.max()))} of the {reg.n_params} directions of θ are "
            "not excited by this reference (only base-parameter combinations enter W θ)."]
    run.out.metrics.update({"cases": met, "n_params": reg.n_params, "gamma": gamma,
                            "excitation_eigenvalues": ex.eigenvalues})
    return run.finish(text)


# ============================================================================ seed 001: RPR


@register("seed001_joint", "RPR (seed 001 §4.1–4.2): PD + g, wrong g′, g(q_d), tracking; inverse dynamics, matrices off",
          robots=("rpr",), group="joint control", seed="001",
          arguments=[Arg(("--wn",), {"type": float, "default": None, "help": "ωn [rad/s]"})])
@_stops_on_divergence
def rpr_joint(robot_name: str, opts: Options) -> Output:
    """Seed 001 prints figures only: acs chooses the set point, gains and the "off" models
    (g′: masses × 0.8; inverse dynamics with every mass × 1.5)."""
    robot = load(robot_name)
    n = robot.nv
    if n != 3:
        raise InputValueError(f"seed001_joint: seed 001's study is for the 3-DoF RPR arm, {robot.name} has {n} joints")
    run = _Run("seed001_joint", robot, opts, "RPR joint-space control (seed 001 §4.1–4.2)")
    q0 = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    q_d = robot.check_q(opts.q if opts.q is not None else HW6_TARGETS.get(robot.name, q0 + 0.2), "q_d")
    robot.warn_limits(q_d, "q_d")
    wn = _wn(opts, 10.0)
    kp, kd = _pd_gains(robot, q_d, wn)
    dt = 2e-3 if opts.quick else 1e-3
    t_final = 3.0 if opts.quick else 6.0
    plant = Plant(robot)
    step = tr.step(q0, q_d, 0.5)
    wrong = perturbed_robot(robot, mass_scale=0.8, name="rpr (masses × 0.8)")
    c = dict(q0=q0, dt=dt, t_final=t_final)
    r_g = run.sim("pd_gravity", plant, PDGravity(robot, kp, kd), reference=step, **c)
    r_gw = run.sim("pd_gravity_wrong", plant, PDGravity(wrong, kp, kd), reference=step, **c)
    r_gd = run.sim("pd_gravity_qd", plant, PDGravity(robot, kp, kd, at="q_d"), reference=step, **c)
    track = tr.sinusoid([0.3, 0.1, 0.4], [1.0, 1.5, 2.0], offset=q0)
    r_tr = run.sim("pd_gravity_tracking", plant, PDGravity(robot, kp, kd), reference=track, **c)
    kp_id, kd_id = critically_damped_gains(np.full(n, wn))
    r_id = run.sim("inverse_dynamics", plant, InverseDynamics(robot, kp_id, kd_id), reference=track, **c)
    off = perturbed_robot(robot, mass_scale=1.5, name="rpr (masses × 1.5)")
    r_off = run.sim("inverse_dynamics_off", plant, InverseDynamics(off, kp_id, kd_id), reference=track, **c)

    # predictions: wrong g′ leaves Kp e = g(q) − g′(q) = 0.2 g(q) (masses × 0.8)
    e_gw_th = pd_steady_state_error(robot, kp, q_d, residual_gravity=0.2)
    last = r_tr.t >= r_tr.t[-1] - 2.0
    rms = lambda r: np.sqrt(np.mean((r.q_ref[last] - r.q[last]) ** 2, axis=0))  # noqa: E731
    names = _names(robot)
    text = [f"rpr: step at 0.5 s to q_d = {np.round(q_d, 4).tolist()}; PD: Kp = ωn² B_ii(q_d), Kd = 2 ωn B_ii(q_d), "
            f"ωn = {wn:g} rad/s; inverse dynamics Kp = ωn², Kd = 2 ωn; dt = {dt:g} s", "",
            "Set point: steady-state error [rad | m]",
            _table(["joint", "PD+g", "theory", "PD+g′", "theory*", "PD+g(q_d)", "theory"],
                   [[names[i], r_g.final_error()[i], 0.0, r_gw.final_error()[i], e_gw_th[i], r_gd.final_error()[i], 0.0]
                    for i in range(n)]),
            "  * g′ = g with masses × 0.8: Kp e = 0.2 g(q_d − e)", "",
            "Tracking q_d = q0 + (0.3, 0.1, 0.4) sin((1, 1.5, 2) t): RMS error over the last 2 s",
            _table(["joint", "PD+g", "inv. dyn.", "inv. dyn. off"],
                   [[names[i], rms(r_tr)[i], rms(r_id)[i], rms(r_off)[i]] for i in range(n)], width=14),
            "  PD + g lags a moving reference (no feed-forward); inverse dynamics tracks it to the sampling error;",
            "  with every mass × 1.5 in the controller the error grows but stays bounded."]
    run.out.metrics.update({"q_d": q_d, "kp": kp, "kd": kd, "error_pd_gravity": r_g.final_error(),
                            "error_pd_gravity_wrong": r_gw.final_error(), "error_pd_gravity_wrong_theory": e_gw_th,
                            "error_pd_gravity_qd": r_gd.final_error(), "rms_tracking_pd_gravity": rms(r_tr),
                            "rms_tracking_inverse_dynamics": rms(r_id), "rms_tracking_inverse_dynamics_off": rms(r_off)})
    _tracking_figures(run, "pd_gravity", [r_g, r_gw, r_gd], ["g(q)", "g′(q)", "g(q_d)"], "PD + g (seed 001 Fig. 6–8)")
    _tracking_figures(run, "pd_gravity_tracking", [r_tr], ["PD+g"], "PD + g, tracking (Fig. 9)")
    _tracking_figures(run, "inverse_dynamics", [r_id, r_off], ["exact", "masses × 1.5"],
                                                    "Inverse dynamics (Fig. 11–12)")
    return run.finish(text)


# ============================================================================ seed 002: IRB1600


def _seed002() -> dict[str, Any]:
    return _published().get("002_irb1600", {})


#: the report's joint vectors come from a model whose zeros and signs are unknown: limit statements about them
#: hold on acs's model (ABB's zeros, signs and ranges) only
REPORT_Q_LIMIT_CAVEAT = ("on acs's model (ABB's joint zeros, signs and ranges) only; the report's joint values come "
                         "from its own model, whose zeros and signs are unknown (its IK results miss its printed poses "
                         "by 1.03 m and 0.64 m on acs's kinematics), so a violation of the real arm's limits is not "
                         "established")


def _irb_plant(robot: Robot) -> tuple[Plant, MotorModel]:
    """Seed 002's guideline 1: motor and link friction zero; the rotors' reflected inertia stays."""
    motors = MotorModel.from_robot(robot, alpha=0.0)
    return Plant(robot, motors=motors, joint_friction=False), motors


def report_ijc_table_consistency(rows: Sequence[Sequence[float]]) -> dict[str, Any]:
    """Check seed 002's independent-joint table (rows q_desired, q_final, numerical error, theoretical
    error) against itself: ``q_d − q_final`` beside the printed error, and the relative error
    ``(q_final − q_d)/q_d`` that the printed column resembles."""
    a = np.asarray(rows, dtype=float)
    qd, qf, err = a[:, 0], a[:, 1], a[:, 2]
    diff = qd - qf
    rel = (qf - qd) / qd
    digits = [len(np.format_float_positional(float(e), trim="-").partition(".")[2]) for e in err]  # printed decimals
    same = [round(float(r), d) == float(e) for r, e, d in zip(rel, err, digits)]
    mag = [not s_ and round(abs(float(r)), d) == abs(float(e)) for s_, r, e, d in zip(same, rel, err, digits)]
    names = [f"J{i + 1}" for i in range(len(err))]
    return {"q_d_minus_q_final": diff, "printed_error": err, "relative_error": rel,
            "max_mismatch_absolute": float(min(np.max(np.abs(diff - err)), np.max(np.abs(-diff - err)))),
            "consistent": bool(np.all(np.abs(diff - err) <= 1e-3) or np.all(np.abs(-diff - err) <= 1e-3)),
            "relative_matches": [n for n, s_ in zip(names, same) if s_],
            "relative_magnitude_only": [n for n, m in zip(names, mag) if m],
            "relative_mismatch": [n for n, s_, m in zip(names, same, mag) if not s_ and not m]}


@register("seed002_ijc", "IRB1600: independent joint control vs PD + g from seed 002's states (ωn = 10π, ζ = 1)",
          robots=("irb1600",), group="joint control", seed="002")
@_stops_on_divergence
def ijc(robot_name: str, opts: Options) -> Output:
    robot = load(robot_name)
    n = robot.nv
    run = _Run("seed002_ijc", robot, opts, "Independent joint control vs PD + g (seed 002 (a)–(c))")
    pub = _seed002().get("independent_joint", {})
    q0 = np.array(pub.get("q_initial", [0, math.pi / 6, 0, math.pi / 2, math.pi / 2, math.pi / 2]), dtype=float)
    q_f = np.array(pub.get("q_final", [math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi]), dtype=float)
    v0 = np.array(pub.get("qd_initial", [3, 0, 5, 6, 1, -5]), dtype=float)
    if robot.nv != 6:
        raise InputValueError(f"seed002_ijc: seed 002's study is for the 6-DoF IRB1600, {robot.name} has {robot.nv} joints")
    for msg in _limit_warnings(robot, q0, "q_initial") + _limit_warnings(robot, q_f, "q_final"):
        msg = f"{msg} — this holds {REPORT_Q_LIMIT_CAVEAT}"
        run.out.warnings.append(msg)
        warnings.warn(msg, stacklevel=2)
    plant, motors = _irb_plant(robot)
    wn = 10 * math.pi
    ctrl = IndependentJoint(robot, wn=wn, zeta=1.0)
    dt = 1e-3
    t_final = 1.0 if opts.quick else 3.0
    ref = tr.constant(q_f)
    r_ijc = run.sim("independent_joint", plant, ctrl, q0=q0, v0=v0, reference=ref, t_final=t_final, dt=dt)
    J_f = ctrl.effective_inertia(q_f)
    kp_pd, kd_pd = wn**2 * J_f, 2 * wn * J_f
    r_pd = run.sim("pd_gravity", plant, PDGravity(robot, kp_pd, kd_pd), q0=q0, v0=v0, reference=ref,
                   t_final=t_final, dt=dt)
    e_ijc, e_pd = r_ijc.final_error(), r_pd.final_error()
    e_exact = ctrl.steady_state_error(q_f)
    e_first = ctrl.first_order_error(q_f)
    kp_f, _ = ctrl.gains(q_f)
    g_f = dyn.gravity(robot, q_f)
    e_seed_formula = g_f / kp_f  # the report's R · gravload(q_final) / Kp with R = 1 Ω
    ts_ijc, ts_pd = _settling_time(r_ijc, 0.0), _settling_time(r_pd, 0.0)
    names = _names(robot)
    text = [f"IRB1600 (assumed masses, docs/robots.md), plant: rigid body + rotor inertia r² J_m, friction zero",
            f"from q0 = {np.round(q0, 4).tolist()}, v0 = {v0.tolist()} rad/s to q_f = {np.round(q_f, 4).tolist()}, "
            f"horizon {t_final:g} s, dt = {dt:g} s",
            "Independent joint: τ = K u, u = Kp e − Kv q̇, Kp = ωn² J_eff / K, Kv = 2 ωn J_eff / K, "
            "J_eff = r² J_m + d_ii(q) (updated each period), K = 10 √J_m / R", "",
            "Steady-state error e = q_d − q [rad]",
            _table(["joint", "q_d", "e IJC sim", "e theory", "1st order", "seed formula", "e PD+g sim"],
                   [[names[i], q_f[i], e_ijc[i], e_exact[i], e_first[i], e_seed_formula[i], e_pd[i]] for i in range(n)],
                   width=13),
            "  theory: K Kp(q) e = g(q), q = q_d − e (coupling vanishes at rest: only g(q_ss) and d_ii(q_ss) enter);",
            "  1st order: g(q_d) / (K Kp(q_d)); seed formula: R g(q_d) / Kp (the report's: it omits K).", "",
            _table(["joint", "K", "J_eff(q_d)", "Kp(q_d)", "t_s IJC", "t_s PD+g", "max|τ| IJC"],
                   [[names[i], ctrl.motor_constant[i], J_f[i], kp_f[i], ts_ijc[i], ts_pd[i],
                     float(np.max(np.abs(r_ijc.tau[:, i])))] for i in range(n)], width=13)]
    if run.out.warnings:
        text += ["", *[f"warning: {w}" for w in run.out.warnings]]
    pub_ijc = pub.get("ijc_table", {}).get("rows")
    pub_pd = pub.get("pd_gravity_table", {}).get("rows")
    comps = []
    consistency = report_ijc_table_consistency(pub_ijc) if pub_ijc else None
    if consistency:
        text += ["", "The report's independent-joint table is internally inconsistent: its q_desired − q_final is",
                 f"  {np.round(consistency['q_d_minus_q_final'], 4).tolist()} rad, its 'numerical error' column",
                 f"  {consistency['printed_error'].tolist()} — neither q_d − q nor q − q_d (largest mismatch "
                 f"{consistency['max_mismatch_absolute']:.4f} rad).",
                 f"  The column matches the relative error (q_final − q_d)/q_d = "
                 f"{np.round(consistency['relative_error'], 4).tolist()}",
                 f"  to its digits on {', '.join(consistency['relative_matches'])}, in magnitude only on "
                 f"{', '.join(consistency['relative_magnitude_only']) or '—'}, not on "
                 f"{', '.join(consistency['relative_mismatch']) or '—'} (a reading, not established).",
                 "  acs compares its error with the printed error column and its final q with the q_final column."]
    if pub_ijc:
        for i in range(n):
            why = ("the report's run had not settled (joint carries no gravity load, any error is transient)"
                   if abs(e_exact[i]) < 1e-9 else
                   "acs's IRB1600 masses and motor data are assumed (ABB does not publish them); the report's "
                   "theoretical column used R g / Kp, without the motor constant K")
            comps.append(Comparison(f"IJC steady error J{i + 1} [rad]", float(e_ijc[i]), pub_ijc[i][2], why))
            comps.append(Comparison(f"IJC theoretical error J{i + 1} [rad]", float(e_exact[i]), pub_ijc[i][3],
                                    "acs: K Kp e = g(q_d − e) solved exactly; report: R gravload(q_final) / Kp"))
            comps.append(Comparison(f"IJC final q J{i + 1} [rad]", float(r_ijc.q[-1, i]), pub_ijc[i][1],
                                    f"the report's q_final column; its q_d − q_final = "
                                    f"{consistency['q_d_minus_q_final'][i]:.4f} disagrees with its own error column "
                                    f"({pub_ijc[i][2]:g}): the table is internally inconsistent"))
    if pub_pd:
        for i in range(n):
            comps.append(Comparison(f"PD+g steady error J{i + 1} [rad]", float(e_pd[i]), pub_pd[i][2],
                                    "PD + exact g(q) has zero steady-state error; the report's nonzero values "
                                    "mean its run had not settled (its gains were by trial and error)"))
    run.out.comparisons = comps
    run.out.metrics.update({"q_initial": q0, "q_final": q_f, "v_initial": v0, "error_ijc": e_ijc,
                            "error_ijc_theory": e_exact, "error_ijc_first_order": e_first,
                            "error_seed_formula": e_seed_formula, "error_pd_gravity": e_pd,
                            "max_abs_ijc_vs_theory": float(np.max(np.abs(e_ijc - e_exact))),
                            "settling_ijc": ts_ijc, "settling_pd": ts_pd, "K": ctrl.motor_constant,
                            "J_eff_final": J_f, "kp_final": kp_f, "joint_limit_warnings": list(run.out.warnings),
                            "report_table_consistency": consistency})
    _tracking_figures(run, "ijc_vs_pd", [r_ijc, r_pd], ["independent joint", "PD+g"],
                                             "independent joint control vs PD + g")
    return run.finish(text)


def _limit_excess(robot: Robot, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per joint, how far ``q`` lies beyond its limits [rad] (0 inside)."""
    return np.maximum(0.0, np.maximum(robot.lower - q, q - robot.upper))


def seed002_ik_configurations(robot: Robot, axes: str = "zyz") -> dict[str, Any]:
    """q_i and q_f of seed 002 (b)–(e) from the report's printed goal poses, with acs's closed-form IK.

    The poses are the ones the report prints (its task-space section): ``(0.5, 1, 0.5, π/3, π/6, π/4)``
    and ``(−0.5, 0.5, 0.5, π/3, π/6, π/4)`` (position [m], Euler angles [rad], ``axes`` convention,
    default ZYZ as everywhere in acs). Every solution of the kinematics is listed; the chosen one is
    the solution inside the joint limits nearest the report's joint vector (max-norm |Δq|∞, the
    2π turn of J4/J6 nearest it); when no solution is inside the limits, the solution nearest the
    report's vector, with its violation named.

    Returns
    -------
    dict
        Per ``"initial"``/``"final"``: ``pose``, ``report_q``, ``solutions`` (list of dicts: ``name``,
        ``q``, ``within_limits``, ``excess`` [rad], ``distance_to_report`` [rad]), ``chosen`` (one of
        them), ``rule`` (how it was chosen).
    """
    from .. import kinematics as kin
    from ..ik import ik
    from .kinematics import SEED002_POSES, SEED002_Q

    out: dict[str, Any] = {}
    for key in ("initial", "final"):
        x, q_rep = SEED002_POSES[key], np.array(SEED002_Q[key])
        T = kin.pose_from_position_euler(x, axes)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            res = ik(robot, T, q_ref=q_rep)
        cands = [q for q in res.solutions] + [q for q in res.rejected]
        # a stable name per branch: ordered by (q1, q3, q5)
        order = sorted(range(len(cands)), key=lambda k: (round(cands[k][0], 6), round(cands[k][2], 6),
                                                          round(cands[k][4], 6)))
        sols = []
        for rank, k in enumerate(order):
            q = np.asarray(cands[k], dtype=float)
            exc = _limit_excess(robot, q)
            sols.append({"name": f"{axes.upper()} IK solution {rank + 1}/{len(cands)} (q1 = {q[0]:+.4f}, "
                                 f"q3 = {q[2]:+.4f}, q5 {'>' if q[4] > 0 else '<'} 0)",
                         "q": q, "within_limits": bool(np.all(exc <= 1e-9)), "excess": exc,
                         "distance_to_report": float(np.max(np.abs(q - q_rep)))})
        inside = [s for s in sols if s["within_limits"]]
        if inside:
            chosen = min(inside, key=lambda s: s["distance_to_report"])
            rule = "inside the joint limits and nearest the report's vector (|Δq|∞)"
        else:
            chosen = min(sols, key=lambda s: s["distance_to_report"])
            viol = ", ".join(f"J{j + 1} by {chosen['excess'][j]:.4f} rad" for j in np.flatnonzero(chosen["excess"] > 1e-9))
            rule = (f"no solution is inside the joint limits ({res.reason or 'all violate them'}): the one nearest "
                    f"the report's vector (|Δq|∞), beyond the limits ({viol})")
        out[key] = {"pose": list(x), "axes": axes, "report_q": q_rep, "solutions": sols, "chosen": chosen,
                    "rule": rule, "n_within_limits": len(inside)}
    return out


def _jsid_case(run: _Run, robot: Robot, case: str, q_i: NDArray[np.float64], q_f: NDArray[np.float64], T: float,
               opts: Options, *, limit_note: str = "") -> dict[str, Any]:
    """One start/goal pair of seed 002 (b)–(e): PD + g, quintic + inverse dynamics, and 0.95 g."""
    n = robot.nv
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = tr.quintic(q_i, q_f, T, robot=robot)  # warns: the 1 s motion is too fast for J1
    messages = _limit_warnings(robot, q_i, f"{case}: q_initial") + _limit_warnings(robot, q_f, f"{case}: q_final")
    if limit_note:
        messages = [f"{m} — this holds {limit_note}" for m in messages]
    messages += [f"{case}: {w.message}" for w in caught if "limits" not in str(w.message)]
    for msg in messages:
        run.out.warnings.append(msg)
        warnings.warn(msg, stacklevel=3)
    plant, motors = _irb_plant(robot)
    arm = motors.reflected_inertia
    wn = 10 * math.pi
    kp, kd = critically_damped_gains(np.full(n, wn))
    dt = 1e-3
    t_final = 2.0 if opts.quick else 3.0
    J_f = np.diag(dyn.mass_matrix(robot, q_f)) + arm
    c = dict(q0=q_i, t_final=t_final, dt=dt)
    r_pd = run.sim(f"{case}_pd_gravity", plant, PDGravity(robot, wn**2 * J_f, 2 * wn * J_f), reference=tr.constant(q_f), **c)
    r_id = run.sim(f"{case}_inverse_dynamics", plant, InverseDynamics(robot, kp, kd, armature=arm), reference=traj, **c)
    r_95 = run.sim(f"{case}_inverse_dynamics_0.95g", plant,
                   InverseDynamics(robot, kp, kd, armature=arm, gravity_scale=0.95), reference=traj, **c)
    e_pd, e_id, e_95 = r_pd.final_error(), r_id.final_error(), r_95.final_error()
    e_95_exact = inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=0.95, armature=arm)
    e_95_first = inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=0.95, armature=arm, exact=False)
    k_T = int(round(T / dt))
    e_id_T = r_id.q_ref[k_T] - r_id.q[k_T]
    e_95_T = r_95.q_ref[k_T] - r_95.q[k_T]
    track_id = np.max(np.abs(r_id.q_ref - r_id.q), axis=0)
    track_95 = np.max(np.abs(r_95.q_ref - r_95.q), axis=0)
    coeffs = tr.quintic_coefficients(q_i, q_f, T)
    names = _names(robot)
    text = [f"q_i = {np.round(q_i, 4).tolist()}, q_f = {np.round(q_f, 4).tolist()}", "",
            "Quintic coefficients (a0 … a5)",
            _table(["joint", "a0", "a1", "a2", "a3", "a4", "a5"],
                   [[names[i], *np.asarray(coeffs)[i]] for i in range(n)]), "",
            "Final q [rad] (t = horizon)",
            _table(["joint", "q_d", "PD+g", "inv. dyn.", "0.95 g"],
                   [[names[i], q_f[i], r_pd.q[-1, i], r_id.q[-1, i], r_95.q[-1, i]] for i in range(n)]), "",
            "Errors e = q_d − q [rad]",
            _table(["joint", "PD+g end", "ID at T", "ID end", "0.95g at T", "0.95g end", "(BKp)⁻¹.05g", "exact"],
                   [[names[i], e_pd[i], e_id_T[i], e_id[i], e_95_T[i], e_95[i], e_95_first[i], e_95_exact[i]]
                    for i in range(n)]), "",
            "Largest tracking error over the run [rad]",
            _table(["joint", "max|e| ID", "max|e| 0.95g"], [[names[i], track_id[i], track_95[i]] for i in range(n)],
                   width=14)]
    metrics = {"q_initial": q_i, "q_final": q_f, "T": T, "kp": kp, "kd": kd, "t_final": t_final, "dt": dt,
               "error_pd_gravity": e_pd, "error_inverse_dynamics": e_id, "error_inverse_dynamics_at_T": e_id_T,
               "error_0.95g": e_95, "error_0.95g_at_T": e_95_T, "error_0.95g_first_order": e_95_first,
               "error_0.95g_exact": e_95_exact, "max_tracking_error_id": track_id,
               "max_tracking_error_0.95g": track_95, "quintic_coefficients": np.asarray(coeffs),
               "warnings": messages}
    return {"text": text, "metrics": metrics, "results": (r_pd, r_id, r_95), "coeffs": np.asarray(coeffs)}


@register("seed002_jsid", "IRB1600: PD + g vs quintic + inverse dynamics, exact and with 0.95 g, from the IK of the "
          "report's goal poses and from its printed joint vectors (seed 002 (a)–(e))",
          robots=("irb1600",), group="joint control", seed="002")
@_stops_on_divergence
def jsid(robot_name: str, opts: Options) -> Output:
    """Seed 002 (a)–(e). (a): q_i, q_f by acs's closed-form IK from the report's printed goal poses
    (:func:`seed002_ik_configurations`: every solution, the chosen one named); the study (b)–(e) runs
    from them (case ``ik``) and, labelled as a second case, from the report's printed joint vectors
    (case ``report``, which the report's tables are compared with)."""
    robot = load(robot_name)
    n = robot.nv
    if n != 6:
        raise InputValueError(f"seed002_jsid: seed 002's study is for the 6-DoF IRB1600, {robot.name} has {n} joints")
    run = _Run("seed002_jsid", robot, opts, "IK of the goal poses, PD + g and joint-space inverse dynamics "
               "(seed 002 (a)–(e))")
    pub = _seed002().get("joint_space_inverse_dynamics", {})
    q_i_rep = np.array(pub.get("q_initial", [2.1845, -0.5092, 1.0618, 0.159, 0.3621, -1.0926]), dtype=float)
    q_f_rep = np.array(pub.get("q_final", [-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357]), dtype=float)
    T = float(pub.get("T", 1.0))
    iks = seed002_ik_configurations(robot)
    q_i_ik, q_f_ik = iks["initial"]["chosen"]["q"], iks["final"]["chosen"]["q"]
    names = _names(robot)

    text = ["IRB1600 (assumed masses), plant: rigid body + r² J_m, friction zero; quintic from q_i to q_f in "
            f"T = {T:g} s; ωn = 10π, ζ = 1: Kp = ωn², Kd = 2ζωn; PD + g: Kp = ωn² J_eff(q_f), Kd = 2 ωn J_eff(q_f)",
            "", "(a) inverse kinematics of the report's printed goal poses (closed form, ZYZ Euler angles; "
            "acs hw1 --robot irb1600 lists the zyx and xyz conventions too)"]
    for key, e in iks.items():
        text.append(f"  {key} pose {np.round(e['pose'], 4).tolist()}: {len(e['solutions'])} solutions, "
                    f"{e['n_within_limits']} inside the joint limits; the report's vector "
                    f"{np.round(e['report_q'], 4).tolist()}")
        text.append(_table(["solution", "q1", "q2", "q3", "q4", "q5", "q6", "in limits", "|Δq|∞ report"],
                           [[f"{k + 1}", *s["q"], "yes" if s["within_limits"] else
                             "no: " + ",".join(f"J{j + 1}" for j in np.flatnonzero(s["excess"] > 1e-9)),
                             s["distance_to_report"]] for k, s in enumerate(e["solutions"])], width=10))
        text.append(f"  chosen: {e['chosen']['name']} — {e['rule']}")
    text.append("")
    cases = {}
    for case, qi, qf, label, note in (
            ("ik", q_i_ik, q_f_ik, "case ik: from acs's IK of the report's goal poses", ""),
            ("report", q_i_rep, q_f_rep, "case report: from the report's printed joint vectors q_i, q_f (the report's "
             "tables are compared with this case)", REPORT_Q_LIMIT_CAVEAT)):
        cases[case] = _jsid_case(run, robot, case, qi, qf, T, opts, limit_note=note)
        text += ["", f"== {label}", *cases[case]["text"]]
    rep, ikc = cases["report"]["metrics"], cases["ik"]["metrics"]
    e_95_first = rep["error_0.95g_first_order"]
    text += ["",
             "Verdict on seed 002's claim (\"with 5 % error in g the controller follows with zero error\"): refuted in "
             "principle —",
             f"the offset is (B Kp)⁻¹ · 0.05 g = {np.round(e_95_first, 6).tolist()} rad (case report), max "
             f"{np.max(np.abs(rep['error_0.95g'])):.2e} rad simulated; case ik: max "
             f"{np.max(np.abs(ikc['error_0.95g'])):.2e} rad;",
             "it rounds to 0 at the report's 4 decimals on most joints because Kp = ωn² ≈ 987 s⁻² is stiff."]
    if run.out.warnings:
        text += ["", *[f"warning: {w}" for w in run.out.warnings]]
    comps = []
    r_pd, r_id, r_95 = cases["report"]["results"]
    coeffs = cases["report"]["coeffs"]
    pub_coef = pub.get("quintic_coefficients", {}).get("rows")
    if pub_coef:
        for i in range(n):
            for j, lab in ((3, "a3"), (4, "a4"), (5, "a5")):
                # the report printed q_i, q_f to 4 decimals: |ΔΔ| ≤ 1e-4 moves a3, a4, a5 = (10, −15, 6) Δ / T^k
                tol = {3: 10.0, 4: 15.0, 5: 6.0}[j] * 1e-4 / T**j
                comps.append(Comparison(f"quintic {lab} J{i + 1} (case report)", float(coeffs[i][j]), pub_coef[i][j],
                                        "from the printed (4-decimal) q_i, q_f; the report used unrounded ones",
                                        tolerance=tol))
    rows = pub.get("final_q_table", {}).get("rows")
    if rows:
        for i in range(n):
            comps.append(Comparison(f"final q PD+g J{i + 1} [rad] (case report)", float(r_pd.q[-1, i]), rows[i][1],
                                    "PD + exact g(q) converges to q_d; the report's residuals mean its run had not "
                                    "settled"))
            comps.append(Comparison(f"final q inverse dynamics J{i + 1} [rad] (case report)", float(r_id.q[-1, i]),
                                    rows[i][2], "", tolerance=5e-5))
            comps.append(Comparison(f"final q inverse dynamics 0.95 g J{i + 1} [rad] (case report)",
                                    float(r_95.q[-1, i]), rows[i][3],
                                    "offset (B Kp)⁻¹ 0.05 g with acs's assumed masses; the report rounds to 4 decimals",
                                    tolerance=5e-4))
        for i in range(n):  # the IK case ends elsewhere: its 0.95 g error beside the report's q_d − q(0.95 g)
            comps.append(Comparison(f"0.95 g error q_d − q J{i + 1} [rad] (case ik)", float(ikc["error_0.95g"][i]),
                                    round(rows[i][0] - rows[i][3], 4),
                                    "acs's IK configuration q_f differs from the report's: (B Kp)⁻¹ 0.05 g there",
                                    tolerance=5e-4))
    comps.append(Comparison("0.95 g steady offset, max over joints [rad] (case report)",
                            float(np.max(np.abs(rep["error_0.95g"]))), 0.0,
                            "seed 002 claims zero error; acs: (B Kp)⁻¹ · 0.05 g ≠ 0"))
    run.out.comparisons = comps
    run.out.metrics.update({
        "ik": {key: {"pose": e["pose"], "axes": e["axes"], "report_q": e["report_q"], "rule": e["rule"],
                     "chosen": e["chosen"]["name"], "chosen_q": e["chosen"]["q"],
                     "n_within_limits": e["n_within_limits"],
                     "solutions": [{"name": s["name"], "q": s["q"], "within_limits": s["within_limits"],
                                    "excess": s["excess"], "distance_to_report": s["distance_to_report"]}
                                   for s in e["solutions"]]} for key, e in iks.items()},
        "cases": {k: v["metrics"] for k, v in cases.items()},
        "warnings": list(run.out.warnings)})
    for case in ("ik", "report"):
        _tracking_figures(run, f"{case}_pd_vs_inverse_dynamics", list(cases[case]["results"]),
                          ["PD+g", "inv. dyn.", "0.95 g"], f"case {case}: PD + g vs inverse dynamics")
    return run.finish(text)
