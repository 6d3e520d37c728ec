"""Closed-loop simulation speed: acs.sim against a bare Pinocchio loop, MuJoCo and the Robotics Toolbox.

Not a test: run it as ``python benchmarks/sim_speed.py`` (``--horizon``, ``--repeat``, ``--rtb-horizon``,
``--markdown``). Every case is a closed loop at 1 kHz with classical RK4, the torque held over each
1 ms step, for 10 s of simulated time:

- PD + g(q):                   τ = Kp (q_d − q) + Kd (q̇_d − q̇) + g(q)
- joint-space inverse dynamics: τ = RNEA(q, q̇, q̈_d + Kd ė + Kp e)

with ``Kp = ωn² diag B(q0)``, ``Kd = 2 ωn diag B(q0)`` (PD) or ``Kp = ωn²``, ``Kd = 2 ωn`` (ID),
ωn = 10π, tracking a 2 s quintic between two configurations, on the IRB1600 (acs's URDF) and the UR5
(example-robot-data). Implementations:

``acs``            :func:`acs.sim.simulate` with acs's controllers (:mod:`acs.control.joint`), logs
                   t, q, v, a, τ and the reference; ``log_pose=False`` (the end-effector pose log is a
                   post-pass, timed separately as ``acs + pose log``).
``acs (minimal)``  the same simulator with the in-file controller the other rows use.
``bare loop``      a hand-written loop: the in-file controller, RK4 on ``pin.aba`` written as four
                   2×6 matrix products (the form acs.sim uses), q, v, τ logged — the floor for a
                   Python loop on Pinocchio. ``bare loop, vector RK4`` is the textbook form with ~23
                   vector operations per step (what acs.sim did first).
``+ ...``          the bare loop with what acs.sim adds to it, one cost after the other (cumulative):
                   the State record and a controller object, the reference and q̈ logged, the
                   divergence guard, and the checks after the run (step size, limits, energy
                   balance); the last of them does what ``acs.sim + minimal ctrl`` does.
``MuJoCo``         the same URDF loaded by MuJoCo (meshes, collisions stripped; contacts and limits
                   disabled), ``integrator = RK4``, ``timestep = 1 ms``, the in-file (Pinocchio)
                   controller called from Python before each ``mj_step``, τ through ``qfrc_applied``.
``RTB RK4``        roboticstoolbox-python's ``DHRobot`` built from the IRB1600's DH table and inertial
                   parameters, the same RK4 loop on ``robot.accel``; controller with ``gravload`` /
                   ``rne``. A shorter horizon, scaled.
``RTB fdyn``       ``robot.fdyn`` as the toolbox intends it (SciPy RK45, ``max_step = 1 ms``, the
                   torque function called at every stage — no zero-order hold). Shorter horizon, scaled.
``RTB pure-Python`` the RK4 loop with the toolbox's pure-Python ``rne_python`` (what it falls back to
                   without its C extension ``frne``). 20 ms horizon, scaled.

Each row reports CPU time (``time.process_time``: the machine is shared) per control step and the
real-time factor (simulated / wall time); the ``vs bare`` column is the ratio to the bare loop, ``vs acs``
to ``acs.sim + acs.control``; ``Δq`` is the final-configuration difference to the bare loop (the same
computation must give the same answer).
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import time
import warnings
from dataclasses import dataclass
from functools import partial

import numpy as np
import pinocchio as pin

from acs import trajectory as tr
from acs.control.joint import InverseDynamics, PDGravity
from acs.robot import load
from acs.sim import Plant, simulate

DT = 1e-3
WN = 10 * math.pi

STARTS = {
    "irb1600": (np.array([0.0, 0.2, -0.3, 0.0, 0.5, 0.0]), np.array([1.0, 0.6, -0.8, 1.2, -0.4, 2.0])),
    "ur5": (np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]), np.array([1.0, -1.0, 1.0, -1.0, -1.0, 1.0])),
}


@dataclass
class Case:
    robot_name: str
    law: str  # "pd_g" or "inverse_dynamics"


# ----------------------------------------------------------------------------- the in-file controller


def minimal_controller(robot, law: str, kp: np.ndarray, kd: np.ndarray):
    """``f(t, q, v, ref) -> τ`` with Pinocchio directly (one Data of its own)."""
    model, data = robot.model, robot.model.createData()
    if law == "pd_g":
        def f(q, v, qd, vd, ad):  # noqa: ARG001  the one f(q, q̇, q_d, q̇_d, q̈_d) form of both laws
            return kp * (qd - q) + kd * (vd - v) + pin.computeGeneralizedGravity(model, data, q)
    else:
        def f(q, v, qd, vd, ad):
            return pin.rnea(model, data, q, v, ad + kd * (vd - v) + kp * (qd - q))
    return f


class MinimalController:
    """The in-file controller behind acs's interface."""

    def __init__(self, f) -> None:
        self.f = f

    def reset(self) -> None:
        pass

    def __call__(self, t, state, ref):  # noqa: ARG002  acs's Controller protocol
        return self.f(state.q, state.v, ref.q, ref.v, ref.a)


def gains(robot, law: str, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if law == "pd_g":
        M = pin.crba(robot.model, robot.model.createData(), q0)
        d = np.diag(M).copy()
        return WN**2 * d, 2 * WN * d
    n = robot.nv
    return np.full(n, WN**2), np.full(n, 2 * WN)


# ----------------------------------------------------------------------------- implementations


def run_acs(robot, law, traj, q0, T, *, minimal: bool, log_pose: bool = False):
    kp, kd = gains(robot, law, q0)
    if minimal:
        ctrl = MinimalController(minimal_controller(robot, law, kp, kd))
    elif law == "pd_g":
        ctrl = PDGravity(robot, kp, kd)
    else:
        ctrl = InverseDynamics(robot, kp, kd)
    plant = Plant(robot, joint_friction=False)
    t0 = time.process_time()
    res = simulate(plant, ctrl, q0=q0, reference=traj, t_final=T, dt=DT, log_pose=log_pose)
    wall = time.process_time() - t0
    if res.status != "ok":
        raise RuntimeError(res.message)
    return wall, res.q[-1]


#: what acs.sim adds to the bare loop, one cost at a time (the rows "+ ..." add them cumulatively)
ADDED_COSTS = (
    ("state", "+ State, Controller call", "the State record and a controller object called as law(t, state, ref)"),
    ("log", "+ q_d, q̇_d, q̈_d, q̈ logged", "the reference and the acceleration written to the log"),
    ("guard", "+ divergence guard", "|q̇|² against v_max² (NaN included) after each period"),
    ("checks", "+ step, limits, energy", "after the run: the fastest mode at the start, the limit record "
                                         "and the energy balance at ≤ 1001 samples"),
)


def run_bare_matrix(robot, law, traj, q0, T, extras: frozenset[str] = frozenset()):
    """The Python floor: RK4 on pin.aba as four 2×6 products on Z = [q, v, a1..a4] (acs.sim's form),
    ZOH, the in-file controller, q, v, τ logged. ``extras`` adds acs.sim's costs (:data:`ADDED_COSTS`)."""
    from acs.control.base import State
    from acs.sim import LimitViolations, _check_step_size, _energy_balance, _rk4_tables

    kp, kd = gains(robot, law, q0)
    f = minimal_controller(robot, law, kp, kd)
    ctrl = MinimalController(f)
    model, data = robot.model, robot.model.createData()
    aba = pin.aba
    steps = int(round(T / DT))
    n = robot.nv
    Q = np.empty((steps + 1, n))
    V = np.empty((steps + 1, n))
    TAU = np.empty((steps + 1, n))
    A, Q_REF, V_REF, A_REF = (np.zeros((steps + 1, n)) for _ in range(4))
    q, v = q0.copy(), np.zeros(n)
    C2, C3, C4, CF = _rk4_tables(DT)
    Z = np.zeros((6, n))
    with_state, with_log, with_guard = "state" in extras, "log" in extras, "guard" in extras
    zero6 = np.zeros(6)
    plant = Plant(robot, joint_friction=False) if "checks" in extras else None
    t0 = time.process_time()
    for k in range(steps + 1):
        t = k * DT
        ref = traj(t)
        tau = ctrl(t, State(q, v, zero6), ref) if with_state else f(q, v, ref.q, ref.v, ref.a)
        Q[k] = q
        V[k] = v
        TAU[k] = tau
        if with_log:
            Q_REF[k] = ref.q
            V_REF[k] = ref.v
            A_REF[k] = ref.a
        if k == steps:
            break
        Z[0] = q
        Z[1] = v
        Z[2] = aba(model, data, q, v, tau)
        S = C2.dot(Z)
        Z[3] = aba(model, data, S[0], S[1], tau)
        S = C3.dot(Z)
        Z[4] = aba(model, data, S[0], S[1], tau)
        S = C4.dot(Z)
        Z[5] = aba(model, data, S[0], S[1], tau)
        S = CF.dot(Z)
        if with_log:
            A[k] = Z[2]
        q = S[0]
        v = S[1]
        if with_guard:
            vv = float(v.dot(v))
            if vv > 1e6 or vv != vv:
                raise RuntimeError(f"diverged at t = {t:.3f} s")
    if plant is not None:
        tt = np.arange(steps + 1) * DT
        _check_step_size(plant._fast_acceleration(), Q[0], V[0], TAU[0], "rk4")
        LimitViolations.from_log(tt, Q, V, plant.lower, plant.upper, plant.velocity_limit)
        _energy_balance(plant, tt, Q, V, TAU)
    wall = time.process_time() - t0
    return wall, q


def run_bare(robot, law, traj, q0, T):
    """A plain hand-written loop: RK4 on pin.aba with vector operations, ZOH, the in-file controller,
    q, v, τ logged."""
    kp, kd = gains(robot, law, q0)
    f = minimal_controller(robot, law, kp, kd)
    model, data = robot.model, robot.model.createData()
    aba = pin.aba
    steps = int(round(T / DT))
    n = robot.nv
    Q = np.empty((steps + 1, n))
    V = np.empty((steps + 1, n))
    TAU = np.empty((steps + 1, n))
    q, v = q0.copy(), np.zeros(n)
    h = DT
    hh, h6, hh6 = 0.5 * h, h / 6.0, h * h / 6.0
    t0 = time.process_time()
    for k in range(steps + 1):
        ref = traj(k * h)
        tau = f(q, v, ref.q, ref.v, ref.a)
        Q[k] = q
        V[k] = v
        TAU[k] = tau
        if k == steps:
            break
        # classical RK4 with the fewest numpy operations (the same form acs.sim uses)
        a1 = aba(model, data, q, v, tau)
        v2 = v + hh * a1
        a2 = aba(model, data, q + hh * v, v2, tau)
        v3 = v + hh * a2
        a3 = aba(model, data, q + hh * v2, v3, tau)
        v4 = v + h * a3
        a4 = aba(model, data, q + h * v3, v4, tau)
        s123 = a1 + a2 + a3
        q = q + h * v + hh6 * s123
        v = v + h6 * (s123 + a2 + a3 + a4)
    wall = time.process_time() - t0
    return wall, q


def mujoco_model(robot):
    """The robot's URDF for MuJoCo: visuals and collisions stripped (the UR5's meshes), fixed links
    fused, the URDF inertials used as given; contacts, limits and constraints disabled."""
    import mujoco

    text = robot.urdf_path.read_text()
    text = re.sub(r"<collision.*?</collision>", "", text, flags=re.S)
    text = re.sub(r"<visual.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler discardvisual="true" fusestatic="true" '
                  r'balanceinertia="false" inertiafromgeom="false"/></mujoco>', text, count=1)
    m = mujoco.MjModel.from_xml_string(text)
    m.opt.timestep = DT
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.disableflags |= (mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
                           | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return m


def check_mujoco(robot, m) -> float:
    """max |q̈_MuJoCo − q̈_Pinocchio| at a random state (the two load the same arm)."""
    import mujoco

    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q, v, tau = robot.random_q(rng), rng.normal(size=robot.nv), 10 * rng.normal(size=robot.nv)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, tau
    mujoco.mj_forward(m, d)
    return float(np.abs(d.qacc - pin.aba(robot.model, robot.model.createData(), q, v, tau)).max())


def run_mujoco(robot, law, traj, q0, T, m):
    import mujoco

    kp, kd = gains(robot, law, q0)
    f = minimal_controller(robot, law, kp, kd)
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    d.qvel[:] = 0.0
    steps = int(round(T / DT))
    n = robot.nv
    Q = np.empty((steps + 1, n))
    V = np.empty((steps + 1, n))
    TAU = np.empty((steps + 1, n))
    step = mujoco.mj_step
    t0 = time.process_time()
    for k in range(steps + 1):
        q = d.qpos.copy()
        v = d.qvel.copy()
        ref = traj(k * DT)
        tau = f(q, v, ref.q, ref.v, ref.a)
        Q[k] = q
        V[k] = v
        TAU[k] = tau
        if k == steps:
            break
        d.qfrc_applied[:] = tau
        step(m, d)
    wall = time.process_time() - t0
    return wall, d.qpos.copy()


def rtb_robot(robot):
    """An RTB ``DHRobot`` from the arm's DH table and inertials (link i's CoM and inertia about the
    CoM in DH frame i: RTB's convention too); motors off (Jm = 0, G = 1, B = 0, Tc = 0)."""
    import roboticstoolbox as rtb

    D = robot.definition
    links = [rtb.RevoluteDH(d=row.d, a=row.a, alpha=row.alpha, offset=row.theta, m=L.mass, r=list(L.com),
                            I=L.inertia_matrix, Jm=0.0, G=1.0, B=0.0, Tc=[0.0, 0.0])
             for row, L in zip(D.rows, D.links)]
    return rtb.DHRobot(links, name=robot.name)


def check_rtb(robot, bot) -> float:
    rng = np.random.default_rng(0)
    q, v, tau = robot.random_q(rng), rng.normal(size=robot.nv), 10 * rng.normal(size=robot.nv)
    return float(np.abs(bot.accel(q, v, tau) - pin.aba(robot.model, robot.model.createData(), q, v, tau)).max())


def rtb_controller(bot, law, kp, kd):
    if law == "pd_g":
        return lambda q, v, qd, vd, ad: kp * (qd - q) + kd * (vd - v) + bot.gravload(q)  # noqa: ARG005  one form
    return lambda q, v, qd, vd, ad: bot.rne(q, v, ad + kd * (vd - v) + kp * (qd - q))


def run_rtb_rk4(robot, law, traj, q0, T, bot):
    kp, kd = gains(robot, law, q0)
    f = rtb_controller(bot, law, kp, kd)
    steps = int(round(T / DT))
    q, v, h = q0.copy(), np.zeros(robot.nv), DT
    t0 = time.process_time()
    for k in range(steps):
        ref = traj(k * h)
        tau = f(q, v, ref.q, ref.v, ref.a)
        a1 = bot.accel(q, v, tau)
        v2 = v + 0.5 * h * a1
        a2 = bot.accel(q + 0.5 * h * v, v2, tau)
        v3 = v + 0.5 * h * a2
        a3 = bot.accel(q + 0.5 * h * v2, v3, tau)
        v4 = v + h * a3
        a4 = bot.accel(q + h * v3, v4, tau)
        q = q + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return time.process_time() - t0, q


def run_rtb_fdyn(robot, law, traj, q0, T, bot):
    kp, kd = gains(robot, law, q0)
    f = rtb_controller(bot, law, kp, kd)

    def torque(_robot, t, q, qd):
        ref = traj(t)
        return f(q, qd, ref.q, ref.v, ref.a)

    t0 = time.process_time()
    out = bot.fdyn(T, q0, torque, qd0=np.zeros(robot.nv), solver="RK45", solver_args={"max_step": DT})
    return time.process_time() - t0, np.asarray(out.q)[-1]


# ----------------------------------------------------------------------------- where the time goes


def breakdown(robot, m=None, number: int = 20000) -> list[tuple[str, float]]:
    """CPU µs per call of the pieces of one control step (IRB1600-sized arrays)."""
    import timeit

    from acs.control.base import State

    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q, v, tau = robot.random_q(rng), rng.normal(size=robot.nv), rng.normal(size=robot.nv)
    q0, qf = STARTS[robot.name]
    traj = tr.quintic(q0, qf, 2.0)
    kp, kd = gains(robot, "pd_g", q0)
    f = minimal_controller(robot, "pd_g", kp, kd)
    ctrl = PDGravity(robot, kp, kd)
    ref = traj(0.7)
    h, hh, h6, hh6 = DT, 0.5 * DT, DT / 6, DT * DT / 6
    aba = pin.aba

    def rk4_arith():
        a1 = a2 = a3 = a4 = tau
        v2 = v + hh * a1
        _ = q + hh * v
        v3 = v + hh * a2
        _ = q + hh * v2
        _ = v + h * a3
        _ = q + h * v3
        s = a1 + a2 + a3
        _ = q + h * v + hh6 * s
        _ = v + h6 * (s + a2 + a3 + a4)
        return v3

    from acs.sim import _rk4_tables

    C2, C3, C4, CF = _rk4_tables(DT)
    Z = np.zeros((6, robot.nv))

    def rk4_matrix():
        Z[0] = q
        Z[1] = v
        Z[2] = tau
        S = C2.dot(Z)
        Z[3] = S[1]
        S = C3.dot(Z)
        Z[4] = S[1]
        S = C4.dot(Z)
        Z[5] = S[1]
        S = CF.dot(Z)
        return S[0], S[1]

    g = {"aba": aba, "model": model, "data": data, "q": q, "v": v, "tau": tau, "traj": traj, "f": f, "ref": ref,
         "ctrl": ctrl, "State": State, "rk4_arith": rk4_arith, "rk4_matrix": rk4_matrix}
    items = [("pin.aba (one call)", "aba(model, data, q, v, tau)"),
             ("RK4 numpy arithmetic (23 ops)", "rk4_arith()"),
             ("RK4 as four 2x6 products (acs.sim)", "rk4_matrix()"),
             ("reference traj(t) (quintic)", "traj(0.7)"),
             ("minimal PD+g controller", "f(q, v, ref.q, ref.v, ref.a)"),
             ("acs PDGravity controller", "ctrl(0.0, State(q, v), ref)"),
             ("State(q, v, w) record", "State(q, v, tau)")]
    if m is not None:
        import mujoco

        d = mujoco.MjData(m)
        d.qpos[:] = q
        g.update({"mujoco": mujoco, "m": m, "d": d})
        items.append(("mujoco.mj_step (RK4: 4 stages in C)", "mujoco.mj_step(m, d); d.qpos[:] = q; d.qvel[:] = v"))
    out = []
    for label, stmt in items:
        t = min(timeit.repeat(stmt, globals=g, number=number, repeat=3, timer=time.process_time)) / number * 1e6
        out.append((label, t))
    return out


# ----------------------------------------------------------------------------- driver


def best_of(fn, repeat: int):
    best, last = math.inf, None
    for _ in range(repeat):
        wall, q = fn()
        if wall < best:
            best, last = wall, q
    return best, last


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--horizon", type=float, default=10.0, help="simulated time per run [s] (default 10)")
    p.add_argument("--rtb-horizon", type=float, default=0.2, help="simulated time of the RTB runs [s] (scaled)")
    p.add_argument("--rtb-python-horizon", type=float, default=0.02,
                   help="simulated time of the pure-Python RTB run [s] (scaled)")
    p.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    p.add_argument("--robots", nargs="+", default=["irb1600", "ur5"])
    p.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    args = p.parse_args(argv)
    T = args.horizon
    steps = int(round(T / DT))
    rows = []
    notes = []
    try:
        import mujoco  # noqa: F401

        have_mujoco = True
    except ImportError as exc:
        have_mujoco = False
        notes.append(f"MuJoCo not run: {exc}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import roboticstoolbox  # noqa: F401
        have_rtb = True
    except ImportError as exc:
        have_rtb = False
        notes.append(f"roboticstoolbox-python not run: {exc}")

    for robot_name in args.robots:
        robot = load(robot_name)
        q0, qf = STARTS[robot_name]
        traj = tr.quintic(q0, qf, 2.0)
        m = None
        if have_mujoco:
            m = mujoco_model(robot)
            notes.append(f"MuJoCo {robot_name}: max |q̈_MuJoCo − q̈_Pinocchio| = {check_mujoco(robot, m):.1e} rad/s²")
        bot = None
        if have_rtb and robot.definition is not None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                bot = rtb_robot(robot)
            notes.append(f"RTB {robot_name}: max |q̈_RTB − q̈_Pinocchio| = {check_rtb(robot, bot):.1e} rad/s²")
        elif have_rtb:
            notes.append(f"RTB {robot_name}: not run (no DH table and inertials in acs for this arm; RTB's own "
                         "models.DH.UR5 has different inertial parameters)")
        for law in ("pd_g", "inverse_dynamics"):
            label = f"{robot_name} {'PD+g' if law == 'pd_g' else 'inv. dyn.'}"
            bare_wall, q_bare = best_of(partial(run_bare_matrix, robot, law, traj, q0, T), args.repeat)
            entries = [("bare loop (the floor)", bare_wall, steps, q_bare)]
            extras: frozenset[str] = frozenset()
            for key, row, _ in ADDED_COSTS:
                extras = extras | {key}
                w, q = best_of(partial(run_bare_matrix, robot, law, traj, q0, T, extras), args.repeat)
                entries.append((row, w, steps, q))
            w, q = best_of(partial(run_bare, robot, law, traj, q0, T), args.repeat)
            entries.append(("bare loop, vector RK4", w, steps, q))
            w, q = best_of(partial(run_acs, robot, law, traj, q0, T, minimal=False), args.repeat)
            entries.append(("acs.sim + acs.control", w, steps, q))
            w, q = best_of(partial(run_acs, robot, law, traj, q0, T, minimal=True), args.repeat)
            entries.append(("acs.sim + minimal ctrl", w, steps, q))
            w, q = best_of(partial(run_acs, robot, law, traj, q0, T, minimal=False, log_pose=True), 1)
            entries.append(("acs.sim + pose log", w, steps, q))
            if m is not None:
                w, q = best_of(partial(run_mujoco, robot, law, traj, q0, T, m), args.repeat)
                entries.append(("MuJoCo RK4 + Python ctrl", w, steps, q))
            if bot is not None:
                Tr = args.rtb_horizon
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    w, q = run_rtb_rk4(robot, law, traj, q0, Tr, bot)
                    _, q_ref_short = run_bare(robot, law, traj, q0, Tr)
                    entries.append(("RTB accel, RK4 loop", w, int(round(Tr / DT)), q - q_ref_short + q_bare))
                    w, q = run_rtb_fdyn(robot, law, traj, q0, Tr, bot)
                    entries.append(("RTB fdyn (RK45)", w, int(round(Tr / DT)), q - q_ref_short + q_bare))
                    # without its C extension (frne): the toolbox's pure-Python RNE
                    Tp = args.rtb_python_horizon
                    slow = rtb_robot(robot)
                    slow.rne = slow.rne_python
                    w, q = run_rtb_rk4(robot, law, traj, q0, Tp, slow)
                    _, q_short = run_bare(robot, law, traj, q0, Tp)
                    entries.append(("RTB pure-Python rne, RK4", w, int(round(Tp / DT)), q - q_short + q_bare))
            acs_per = next(e[1] / e[2] for e in entries if e[0] == "acs.sim + acs.control")
            for impl, wall, n_steps, q_end in entries:
                per = wall / n_steps
                rows.append((label, impl, per * 1e6, DT / per, per / (bare_wall / steps), per / acs_per,
                             float(np.abs(q_end - q_bare).max())))
            sys.stdout.flush()

    robot = load(args.robots[0])
    parts = breakdown(robot, mujoco_model(robot) if have_mujoco else None)
    hdr = ("case", "implementation", "µs / step", "real-time ×", "vs bare", "vs acs", "Δq [rad]")
    if args.markdown:
        print("| " + " | ".join(hdr) + " |")
        print("|" + "---|" * len(hdr))
        for r in rows:
            print(f"| {r[0]} | {r[1]} | {r[2]:.1f} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | {r[6]:.1e} |")
    else:
        print(f"{hdr[0]:20} {hdr[1]:26} {hdr[2]:>10} {hdr[3]:>12} {hdr[4]:>8} {hdr[5]:>8} {hdr[6]:>10}")
        for r in rows:
            print(f"{r[0]:20} {r[1]:26} {r[2]:10.1f} {r[3]:12.2f} {r[4]:8.2f} {r[5]:8.2f} {r[6]:10.1e}")
    print()
    print(f"1 kHz control, RK4 at 1 ms, {T:g} s per run (RTB: {args.rtb_horizon:g} s, scaled per step), "
          f"best of {args.repeat}. Δq: final q minus the bare loop's (RTB: its short run minus the bare "
          "loop's short run).")
    for n in notes:
        print(n)
    print()
    print(f"where the time goes ({robot.name}, CPU µs per call):")
    for label, t in parts:
        print(f"  {label:40} {t:7.2f}")
    import platform

    print(f"python {platform.python_version()}, pinocchio {pin.__version__}, numpy {np.__version__}"
          + (f", mujoco {__import__('mujoco').__version__}" if have_mujoco else "")
          + (f", roboticstoolbox {__import__('roboticstoolbox').__version__}" if have_rtb else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
