"""acs.linear: linearization of plant + controller, python-control systems, and the prediction
checked against the simulation.

Tolerances (each test says which applies):

* analytic derivative vs central differences (step 1e-6): 1e-6 of the Jacobian's largest entry
  (the differences' truncation and rounding are ~1e-9 relative);
* the sampled loop's map fitted to simulated ±1e-5 perturbation responses vs the linear ZOH model:
  1e-6 of its norm (RK4 with one step per period against the exact ZOH map: O((‖A_p‖ dt)⁵));
  its poles 2e-4 in z (a double pole of a defective matrix moves as √ of the matrix error);
* a small (1e-4 rad) reference step simulated vs the linear model's response: 1e-3 of the step
  (the nonlinearity is O(step²));
* divergence boundary: the largest simulated-stable ωn on a 1 % grid is the grid point just below
  the predicted boundary (within one grid step).
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import acs
from acs import dynamics as dyn
from acs import linear as lin
from acs.control import joint as jc
from acs.control import task as tc
from acs.control.base import PoseReference, Reference
from acs.sim import MotorModel, Plant, simulate

control = pytest.importorskip("control")


def _jref(q):
    n = len(q)
    return Reference(np.asarray(q, dtype=float), np.zeros(n), np.zeros(n))


def _close(a, b, rel):
    scale = max(1.0, float(np.max(np.abs(b))))
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


# ------------------------------------------------------------------------------ derivatives


def test_plant_jacobians_analytic_equal_central_differences(report_arm, rng):
    """ABA derivatives (armature, viscous and Coulomb friction included) = central differences, 1e-6."""
    robot = report_arm
    n = robot.nv
    motors = (MotorModel(np.full(n, 1e-4), np.full(n, 50.0), np.full(n, 1e-3), np.full(n, 0.5), coulomb_smoothing=0.5)
              if robot.motors is None else MotorModel.from_robot(robot, alpha=0.3, coulomb=np.full(n, 0.4)))
    plant = Plant(robot, motors=motors)
    for _ in range(2):
        q, v, tau = robot.random_q(rng, 0.2), 0.3 * rng.normal(size=n), 10 * rng.normal(size=n)
        for a, f in zip(lin.plant_jacobians(plant, q, v, tau), lin.plant_jacobians_fd(plant, q, v, tau)):
            _close(a, f, 1e-6)


def _joint_laws(robot, q_fixed):
    n = robot.nv
    kp, kd = 50.0 + 10 * np.arange(n), 5.0 + np.arange(n)
    return [jc.PD(robot, kp, kd), jc.PDGravity(robot, kp, kd), jc.PDGravity(robot, kp, kd, at="q_d", gravity_scale=0.9),
            jc.PDGravity(robot, kp, kd, at=q_fixed), jc.IndependentJoint(robot, wn=12.0),
            jc.IndependentJoint(robot, wn=12.0, inertia_at="q_d", viscous=0.01),
            jc.IndependentJoint(robot, wn=12.0, inertia_at=q_fixed), jc.InverseDynamics(robot, kp, kd),
            jc.InverseDynamics(robot, kp, kd, mass_matrix_scale=0.1, coriolis_scale=0.2, gravity_scale=0.3,
                               armature=np.full(n, 0.05), viscous=np.arange(n, dtype=float))]


def test_joint_law_derivatives_analytic_equal_central_differences(report_arm, rng):
    """Every joint-space law, at a random point off equilibrium (e ≠ 0, q̇ ≠ 0): ∂τ/∂q, ∂τ/∂q̇, ∂τ/∂q_d
    analytic = central differences of the callable, 1e-6."""
    robot = report_arm
    n = robot.nv
    q = robot.random_q(rng, 0.3)
    v = rng.normal(size=n)
    ref = Reference(q + 0.2 * rng.normal(size=n), rng.normal(size=n), rng.normal(size=n))
    for law in _joint_laws(robot, robot.random_q(rng, 0.3)):
        Kq, Kv, Kr, how = lin.controller_jacobians(law, q, v, ref, method="analytic")
        assert how == "analytic"
        for a, f in zip((Kq, Kv, Kr), lin.controller_jacobians_fd(law, q, v, ref)):
            _close(a, f, 1e-6)


@pytest.mark.parametrize("name,task", [("rrr", None), ("rpr", None), ("irb1600", None), ("irb1600", "position")])
def test_task_law_derivatives_analytic_equal_central_differences(robots, name, task, rng):
    """Task-space laws at rest at their set point (the analytic case) = central differences, 1e-6;
    off the set point acs falls back to central differences and says so."""
    robot = robots[name]
    n = robot.nv
    q = robot.random_q(rng, 0.3)
    laws = [tc.OperationalSpacePD(robot, 400.0, 40.0, task=task),
            tc.OperationalSpacePD(robot, 400.0, 40.0, gravity_compensation=False, task=task),
            tc.OperationalSpaceInverseDynamics(robot, 100.0, 20.0, task=task, armature=np.full(n, 0.05),
                                               joint_damping=np.full(n, 0.1))]
    if task is None:
        laws.append(tc.NonlinearDecoupling(robot, 100.0, 20.0))
    x = acs.kinematics.pose_vector(robot, q)
    ref = PoseReference(x, np.zeros(6), np.zeros(6))
    for law in laws:
        Kq, Kv, Kr, how = lin.controller_jacobians(law, q, np.zeros(n), ref, method="analytic")
        for a, f in zip((Kq, Kv, Kr), lin.controller_jacobians_fd(law, q, np.zeros(n), ref)):
            _close(a, f, 1e-6)
    moved = PoseReference(x + 0.01, np.zeros(6), np.zeros(6))
    assert lin.controller_jacobians(laws[0], q, np.zeros(n), moved)[3] == "central differences"
    with pytest.raises(lin.LinearizationError, match="no analytic derivative"):
        lin.controller_jacobians(laws[0], q, np.zeros(n), moved, method="analytic")


def test_adaptive_law_is_refused(rrr):
    """Slotine–Li changes θ̂ at every call: no frozen linearization of its callable."""
    from acs.control.adaptive import ArmRegressor, SlotineLi

    reg = ArmRegressor(rrr)
    law = SlotineLi(reg, np.zeros(len(reg.names)), kd=10.0, lam=5.0, gamma=1.0)
    with pytest.raises(lin.LinearizationError, match="SlotineLi"):
        lin.controller_jacobians(law, np.zeros(3), np.zeros(3), _jref(np.zeros(3)))


# ------------------------------------------------------------------------------ systems


def test_open_loop_is_a_named_statespace_with_the_gravity_stiffness(rrr):
    """At rest: A = [[0, I], [−B⁻¹ ∂g/∂q, 0]] (B from crba, ∂g/∂q by differences of g), B = [[0], [B⁻¹]];
    the ZOH discretization equals expm of the augmented matrix; names as documented."""
    from scipy.linalg import expm

    from acs.dynamics import gravity_stiffness

    q = np.array([0.3, 0.7, -0.4])
    plant = Plant(rrr)
    sys = lin.open_loop(plant, q)
    M = dyn.mass_matrix(rrr, q)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ gravity_stiffness(rrr, q), np.zeros((3, 3))]])
    _close(np.asarray(sys.A), A, 1e-7)
    _close(np.asarray(sys.B)[3:], Minv, 1e-9)
    assert sys.state_labels == ["dq1", "dq2", "dq3", "dv1", "dv2", "dv3"]
    assert sys.input_labels == ["tau1", "tau2", "tau3"] and sys.output_labels == ["q1", "q2", "q3"]
    dt = 1e-3
    sysd = lin.open_loop(plant, q, dt=dt)
    assert sysd.dt == dt
    E = expm(np.block([[np.asarray(sys.A), np.asarray(sys.B)], [np.zeros((3, 9))]]) * dt)
    _close(np.asarray(sysd.A), E[:6, :6], 1e-12)
    _close(np.asarray(sysd.B), E[:6, 6:], 1e-12)


def test_closed_loop_systems_and_names(rrr):
    """Continuous A = A_p + B_p K_x; discrete = Φ + Γ K_x of c2d(ZOH); inputs r…, w…; task outputs."""
    q_d = np.array([0.5, 0.8, -0.6])
    law = jc.PDGravity(rrr, 400.0, 40.0)
    L = lin.linearize(Plant(rrr), law, q=q_d, reference=_jref(q_d), dt=2e-3)
    M = dyn.mass_matrix(rrr, q_d)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-400.0 * Minv, -40.0 * Minv]])  # g compensated exactly
    _close(L.A, A, 1e-7)
    assert L.closed.input_labels == ["r1", "r2", "r3", "w1", "w2", "w3"]
    pd = control.c2d(L.plant, 2e-3, "zoh")
    _close(np.asarray(L.discrete.A), np.asarray(pd.A) + np.asarray(pd.B) @ np.hstack([L.K_q, L.K_v]), 1e-12)
    assert max(abs(np.max(np.abs(L.residual))), 0) < 1e-12
    # DC gain from r to q is I (type-1 loop with exact g)
    _close(np.asarray(control.dcgain(L.closed[:, :3])), np.eye(3), 1e-9)
    osl = tc.OperationalSpacePD(rrr, 1000.0, 300.0, task="position")
    x = acs.kinematics.pose_vector(rrr, q_d)
    Lt = lin.linearize(Plant(rrr), osl, q=q_d, reference=PoseReference(x, np.zeros(6), np.zeros(6)), dt=1e-3)
    assert Lt.closed.output_labels == ["q1", "q2", "q3", "x", "y", "z"]
    assert Lt.closed.input_labels[:3] == ["r1", "r2", "r3"]


def test_modes_of_a_known_pole_pair():
    """ωn = |p|, ζ = −Re p/|p|, t_s = ln 50 / σ."""
    m = lin.modes([complex(-3, 4)])[0]
    assert m.wn == pytest.approx(5.0, rel=1e-15)
    assert m.zeta == pytest.approx(0.6, rel=1e-15)
    assert m.settling == pytest.approx(math.log(50) / 3, rel=1e-15)


# ------------------------------------------------------------------------------ against the simulation


def _fit_case(plant, law, q, ref, dt, steps=150):
    L = lin.linearize(plant, law, q=q, reference=ref, dt=dt)
    F = lin.fit_sampled_model(plant, law, q=q, reference=ref, dt=dt, steps=steps)
    Ad = np.asarray(L.discrete.A)
    zf, zl = lin.match_poles(np.linalg.eigvals(F), L.discrete_poles)
    return L, F, Ad, zf, zl


FIT_CASES = [("hw6", "rrr", k) for k in ("pd_gravity", "pd", "pd_gravity_qd")] + \
    [("hw7", "rrr", k) for k in ("nominal", "wrong_matrices", "gravity_0.95")] + \
    [("hw9", "rrr", k) for k in ("pd_g", "pd_no_g")] + \
    [("hw10", "rrr", "setpoint"), ("hw10", "irb1600", "setpoint")] + \
    [("seed002_ijc", "irb1600", "independent_joint")] + \
    [("seed002_jsid", "irb1600", k) for k in ("pd_gravity", "inverse_dynamics", "inverse_dynamics_0.95g")] + \
    [("seed002_ts_pd", "irb1600", "alpha_0.1")]


@functools.lru_cache(maxsize=None)
def _analysis(exp, robot):
    from acs.experiments import linear as el

    return _ijc_cases(robot) if exp == "seed002_ijc" else el.analyse(exp, robot, quick=True)  # no pole spread


def _ijc_cases(robot_name):
    from acs.experiments.scenarios import irb_plant as _irb_plant

    robot = acs.load(robot_name)
    plant, _ = _irb_plant(robot)
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    ctrl = jc.IndependentJoint(robot, wn=10 * math.pi)
    e = ctrl.steady_state_error(q_f)
    an = lin.Analysis("seed002_ijc", robot.name)
    an.cases.append(lin.Case.linearize("independent_joint", "IJC", plant, ctrl, _jref(q_f), q_f - e, 1e-3))
    return an


@pytest.mark.parametrize("exp,robot,key", FIT_CASES, ids=["-".join(c) for c in FIT_CASES])
def test_poles_fitted_from_simulated_responses_agree_with_the_linear_model(exp, robot, key):
    """hw6, hw7, hw9, hw10 and seed 002's loops: the state map fitted (least squares) to the simulated
    responses to ±1e-5 steps of each state coordinate equals the linear sampled model to 1e-6 of its norm,
    and its poles agree to 2e-4 in z (see the module docstring)."""
    case = next(c for c in _analysis(exp, robot).cases if c.key == key)
    L, F, Ad, zf, zl = _fit_case(case.plant, case.controller, case.lin.q, case.reference, case.lin.dt)
    assert np.linalg.norm(F - Ad) <= 1e-6 * np.linalg.norm(Ad)
    assert np.max(np.abs(zf - zl)) <= 2e-4


def test_small_reference_step_response_matches_the_linear_model(rrr):
    """hw6's PD without g at its equilibrium: a 1e-4 rad step of q_d on each joint, simulated, against the
    linear sampled model's step response from the r inputs: 1e-3 of the step."""
    from acs.experiments import linear as el

    an = el.analyse("hw6", "rrr")
    case = next(c for c in an.cases if c.key == "pd")
    L = case.lin
    step = 1e-4
    dt, N = L.dt, 1500
    q_d = case.reference.q
    ref = _jref(q_d + step)
    res = simulate(case.plant, case.controller, q0=L.q, reference=ref, t_final=N * dt, dt=dt)
    Ad, Bd = np.asarray(L.discrete.A), np.asarray(L.discrete.B)[:, :3]
    x = np.zeros(6)
    pred = np.empty((N + 1, 3))
    for k in range(N + 1):
        pred[k] = x[:3]
        x = Ad @ x + Bd @ np.full(3, step)
    dev = np.max(np.abs((res.q - L.q) - pred))
    assert dev <= 1e-3 * step
    assert np.max(np.abs(res.q[-1] - L.q)) > 0.5 * step  # the step did move the arm


def _kp_plus_g_min(robot, kp, q):
    from acs.dynamics import gravity_stiffness

    return float(np.linalg.eigvalsh(np.diag(kp) + gravity_stiffness(robot, q)).min())


def test_hw6_condition_is_the_sign_of_the_linear_models_eigenvalues(rpr):
    """PD + g(q_d) holds q_d iff Kp + ∂g/∂q(q_d) ≻ 0 (hw6): on both sides of the boundary (Kp = s Kp0,
    s 3 % above and below the value where the smallest eigenvalue crosses 0) the linear model is stable
    exactly when the matrix is positive definite, has as many right-half-plane poles as the matrix has
    negative eigenvalues, and the simulation agrees (the arm returns to q_d, or leaves it)."""
    from acs.control.joint import decoupled_pd_gains as _pd_gains
    from acs.experiments.scenarios import HW6_TARGETS

    q_d = np.array(HW6_TARGETS["rpr"])
    kp0, kd0 = _pd_gains(rpr, q_d, 4.0)
    # the boundary scale s* by bisection on the smallest eigenvalue (independent of acs.linear)
    lo, hi = 1e-3, 10.0
    assert _kp_plus_g_min(rpr, lo * kp0, q_d) < 0 < _kp_plus_g_min(rpr, hi * kp0, q_d)
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if _kp_plus_g_min(rpr, mid * kp0, q_d) < 0 else (lo, mid)
    s_star = math.sqrt(lo * hi)
    plant = Plant(rpr)
    from acs.dynamics import gravity_stiffness

    for s in (0.9 * s_star, 1.1 * s_star):
        kp, kd = s * kp0, kd0
        law = jc.PDGravity(rpr, kp, kd, at="q_d")
        L = lin.linearize(plant, law, q=q_d, reference=_jref(q_d), dt=1e-3)
        negative = int(np.sum(np.linalg.eigvalsh(np.diag(kp) + gravity_stiffness(rpr, q_d)) < 0))
        assert lin.is_stable(L, discrete=False) == (negative == 0)
        assert int(np.sum(L.poles.real > 0)) == negative
        res = simulate(plant, law, q0=q_d + 1e-4, reference=_jref(q_d), t_final=12.0, dt=2e-3)
        dev = np.linalg.norm(res.q - q_d, axis=1)
        assert (dev[-1] < 0.5 * dev[0]) == (negative == 0) and (dev[-1] > 2 * dev[0]) == (negative > 0)
        # the slowest (or the unstable) pole is the simulated decay (growth) rate of |q − q_d|, 2 %
        late = res.t >= 6.0
        rate = np.polyfit(res.t[late], np.log(dev[late]), 1)[0]
        assert rate == pytest.approx(float(np.max(L.poles.real)), rel=0.02)


def _simulated_stable(plant, law, q, dt, steps=1500, delta=1e-4, ref=None):
    """A small displacement's response decays (max |q − q*| over the last 10 % below delta / 10)."""
    res = simulate(plant, law, q0=q + delta, reference=_jref(q if ref is None else ref), t_final=steps * dt, dt=dt)
    if res.status != "ok":
        return False
    tail = np.abs(res.q[-steps // 10:] - q)
    return bool(np.max(tail) < 0.1 * delta)


@pytest.mark.parametrize("law_kind", ["inverse_dynamics", "pd_gravity", "independent_joint"])
def test_largest_stable_wn_predicted_by_the_sampled_model_matches_the_simulation(rrr, irb1600, law_kind):
    """hw7's inverse dynamics (Kp = ωn², Kd = 2ωn) and hw6's PD + g (Kp = ωn² B_ii(q_d), Kd = 2ωn B_ii(q_d))
    on the rrr, and seed 002's independent joint control on the IRB1600 (at its sagged equilibrium for
    each ωn), at dt = 1 ms: the largest ωn with |λ| < 1 (bisection on the linear model) and the largest
    ωn whose simulated small response decays on a 1 % grid differ by less than one grid step. For
    inverse dynamics the boundary is also the closed form ωn·dt = 1 of the ZOH double integrator (1e-5)."""
    from acs.control.joint import decoupled_pd_gains as _pd_gains
    from acs.experiments.scenarios import irb_plant as _irb_plant

    dt = 1e-3
    if law_kind == "independent_joint":
        robot = irb1600
        plant, _ = _irb_plant(irb1600)
        q_d = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    else:
        robot = rrr
        plant = Plant(rrr)
        q_d = np.array([0.5, 0.8, -0.6])
    n = robot.nv

    def law(w):
        if law_kind == "inverse_dynamics":
            kp, kd = jc.critically_damped_gains(np.full(n, w))
            return jc.InverseDynamics(robot, kp, kd)
        if law_kind == "independent_joint":
            return jc.IndependentJoint(robot, wn=w)
        kp, kd = _pd_gains(robot, q_d, w)
        return jc.PDGravity(robot, kp, kd)

    def equilibrium(w):
        return q_d - law(w).steady_state_error(q_d) if law_kind == "independent_joint" else q_d

    w_star = lin.stability_boundary(lambda w: lin.linearize(plant, law(w), q=equilibrium(w), reference=_jref(q_d),
                                                            dt=dt), 1.0, 4.0 / dt, tol=1e-7)
    if law_kind == "inverse_dynamics":
        assert w_star * dt == pytest.approx(1.0, abs=1e-5)
    grid = w_star * (1 + 0.01 * np.arange(-4, 5) + 0.005)  # no grid point on the boundary itself
    stable = [_simulated_stable(plant, law(w), equilibrium(w), dt, ref=q_d) for w in grid]
    assert stable[0] and not stable[-1]
    last_stable = max(i for i, s in enumerate(stable) if s)
    assert all(stable[: last_stable + 1]) and not any(stable[last_stable + 1:])
    step = 0.01 * w_star
    assert abs(grid[last_stable] - w_star) <= step


# ------------------------------------------------------------------------------ seed 002's independent joints


def test_independent_joint_gains_give_the_designed_double_pole_on_the_motor_link_model(irb1600, rng):
    """Seed 002 (a): on the plant's linearized motor + link model of each joint (J_eff = B(q)_ii of the
    plant's Pinocchio model with the MotorModel's r² J_m as armature — not the controller's own
    J_eff), the gains Kp = ωn² J_eff / K, Kv = 2ωn J_eff / K of IndependentJoint put the double pole at
    −ωn (1e-6 relative); the plant's J_eff is 1/(B⁻¹ of the ABA derivatives) with other joints locked,
    i.e. inv(∂f/∂τ)_ii; the continuous phase margin is atan(2u), u² = 2 + √5 (1e-6), gain margin ∞."""
    from acs.experiments.scenarios import irb_plant as _irb_plant

    plant, _ = _irb_plant(irb1600)
    wn = 10 * math.pi
    law = jc.IndependentJoint(irb1600, wn=wn, zeta=1.0)
    for _ in range(3):
        q = irb1600.random_q(rng, 0.2)
        loops = lin.joint_loops(plant, law, q, dt=1e-3)
        Minv = lin.plant_jacobians(plant, q, np.zeros(6), np.zeros(6))[2]
        Mq = np.linalg.inv(Minv)
        for L in loops:
            assert L.J_eff == pytest.approx(Mq[L.joint - 1, L.joint - 1], rel=1e-9)
            np.testing.assert_allclose(np.sort_complex(np.asarray(L.closed.poles())), [-wn, -wn], rtol=1e-6)
            u = math.sqrt(2 + math.sqrt(5))
            assert L.margins["phase_margin_deg"] == pytest.approx(math.degrees(math.atan(2 * u)), rel=1e-6)
            assert L.margins["gain_crossover"] == pytest.approx(u * wn, rel=1e-6)
            assert math.isinf(L.margins["gain_margin_db"])
            # the sampled loop: finite gain margin, the phase margin reduced by about the ZOH's ω dt / 2
            assert math.isfinite(L.margins_d["gain_margin_db"]) and L.margins_d["gain_margin_db"] > 0
            lag = math.degrees(u * wn * 1e-3 / 2)
            assert L.margins_d["phase_margin_deg"] == pytest.approx(L.margins["phase_margin_deg"] - lag, abs=0.05)


def test_sampled_gain_margin_is_the_gain_where_the_sampled_joint_loop_goes_unstable(irb1600):
    """The sampled gain margin k: the loop with gains × k·(1 − 1e-3) has max |λ| < 1 and × k·(1 + 1e-3) not."""
    from acs.experiments.scenarios import irb_plant as _irb_plant

    plant, _ = _irb_plant(irb1600)
    q = np.array([0.2, 0.5, -0.3, 0.4, 0.6, 0.1])
    law = jc.IndependentJoint(irb1600, wn=10 * math.pi)
    L = lin.joint_loops(plant, law, q, dt=1e-3)[0]
    k = 10 ** (L.margins_d["gain_margin_db"] / 20)
    Pd = control.c2d(control.ss([[0, 1], [0, 0]], [[0], [1 / L.J_eff]], np.eye(2), np.zeros((2, 1))), 1e-3, "zoh")
    for f, stable in ((1 - 1e-3, True), (1 + 1e-3, False)):
        A = np.asarray(Pd.A) - f * k * np.asarray(Pd.B) @ (L.K * np.array([[L.kp, L.kv]]))
        assert (np.max(np.abs(np.linalg.eigvals(A))) < 1) == stable


def test_inverse_dynamics_and_task_inverse_dynamics_poles_are_minus_wn(irb1600, rrr):
    """The exact-model inverse dynamics (seed002_jsid) and task-space inverse dynamics (hw10) loops:
    every continuous pole at −ωn (double integrators), 1e-4 relative (a defective eigenvalue)."""
    from acs.experiments import linear as el

    for exp, robot, wn in (("seed002_jsid", "irb1600", 10 * math.pi), ("hw10", "rrr", 10.0), ("hw10", "irb1600", 10.0)):
        an = el.analyse(exp, robot, quick=True)
        case = next(c for c in an.cases if c.key in ("inverse_dynamics", "setpoint"))
        np.testing.assert_allclose(case.lin.poles, -wn, rtol=1e-4)


def test_pole_spread_of_the_design_and_of_fixed_gains(irb1600):
    """Gains fixed at q_f spread the decoupled poles (ζ < 1 somewhere, Re λ off −ωn); the coupled
    linearization's poles are all stable."""
    from acs.experiments.scenarios import irb_plant as _irb_plant

    plant, _ = _irb_plant(irb1600)
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    s = lin.pole_spread(irb1600, plant, wn=10 * math.pi, q_design=q_f, samples=4, dt=1e-3)
    assert s["fixed_zeta"][0] < 0.99 and s["fixed_re"][0] < -10 * math.pi < s["fixed_re"][1]
    assert s["coupled_re"][1] < 0


# ------------------------------------------------------------------------------ command line, report, errors


def test_cli_linear_prints_the_pole_table(capsys):
    from acs.cli import main

    assert main(["linear", "hw7", "--robot", "rrr", "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "inverse dynamics, exact model" in out and "-10 " in out and "ωn·dt = 1" in out
    assert main(["linear", "hw99", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("acs: error:") and "hw6" in err and len(err.strip().splitlines()) == 1
    assert main(["linear", "seed002_jsid", "--robot", "rrr", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("acs: error:") and "IRB1600" in err and len(err.strip().splitlines()) == 1
    import json

    assert main(["linear", "hw10", "--robot", "rrr", "--no-plots", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(np.array(payload["metrics"]["setpoint"]["poles"])[:, 0], -10.0, rtol=1e-4)


def test_report_section_adds_the_table_metrics_and_figures(tmp_path):
    from acs.experiments import Output
    from acs.experiments import linear as el

    out = Output("hw6", "rrr", text="run table")
    el.report_section("hw6", "rrr", out, tmp_path)
    assert out.text.startswith("run table") and "Linear analysis (acs linear hw6" in out.text
    assert out.metrics["linear"]["pd_gravity"]["stable"] is True
    assert any(p.name == "linear_poles.png" and p.exists() for p in out.files)
    assert el.report_section("hw1", "rrr") == ""


def test_bad_arguments_are_acs_errors(rrr):
    plant = Plant(rrr)
    law = jc.PD(rrr, 10.0, 1.0)
    with pytest.raises(acs.errors.InputValueError, match="dt"):
        lin.linearize(plant, law, q=np.zeros(3), reference=_jref(np.zeros(3)), dt=-1.0)
    with pytest.raises(acs.errors.DimensionError):
        lin.linearize(plant, law, q=np.zeros(2), reference=_jref(np.zeros(3)))
    with pytest.raises(acs.errors.InputValueError, match="method"):
        lin.controller_jacobians(law, np.zeros(3), np.zeros(3), _jref(np.zeros(3)), method="magic")
    with pytest.raises(acs.errors.InputValueError, match="both ends"):
        lin.stability_boundary(lambda w: lin.linearize(plant, jc.InverseDynamics(rrr, w * w, 2 * w), q=np.zeros(3),
                                                       reference=_jref(np.zeros(3)), dt=1e-3), 1.0, 2.0)


def test_linearization_along_a_trajectory_point(irb1600):
    """Exact inverse dynamics along seed 002's quintic: at t = 0.4 s on the nominal motion
    (q, q̇) = (q_d, q̇_d)(t) with q̈_d ≠ 0, the deviation obeys ë + Kd ė + Kp e = 0 whatever the point:
    every pole at −ωn (1e-4, defective); the residual q̈ there is q̈_d(t) (1e-9 relative)."""
    from acs import trajectory as tr
    from acs.experiments.scenarios import irb_plant as _irb_plant

    plant, motors = _irb_plant(irb1600)
    q_i = np.array([2.1845, -0.5092, 1.0618, 0.159, 0.3621, -1.0926])
    q_f = np.array([-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357])
    traj = tr.quintic(q_i, q_f, 1.0)
    wn = 10 * math.pi
    kp, kd = jc.critically_damped_gains(np.full(6, wn))
    law = jc.InverseDynamics(irb1600, kp, kd, armature=motors.reflected_inertia)
    r = traj(0.4)
    L = lin.linearize(plant, law, q=r.q, v=r.v, reference=traj, t=0.4, dt=1e-3)
    assert L.controller_method == "analytic"
    np.testing.assert_allclose(L.residual, r.a, rtol=0, atol=1e-9 * np.max(np.abs(r.a)))
    np.testing.assert_allclose(L.poles, -wn, rtol=1e-4)
    Kq, Kv, Kr = lin.controller_jacobians_fd(law, r.q, r.v, r, t=0.4)
    _close(L.K_q, Kq, 1e-6)
    _close(L.K_v, Kv, 1e-6)


@pytest.mark.slow  # ~2 s of CPU time
def test_impedance_control_in_contact_linearizes_through_the_measured_wrench(rrr):
    """Impedance control (hw12's law) pressing on an elastic plane k_e: differentiated through the
    measured wrench (the plant's environment), its poles are those of the designed impedance,
    M_d s² + K_D s + K_P in x and y and M_d s² + K_D s + (K_P + k_e) along the normal (1e-5 relative;
    the plant with contact is differentiated by central differences); the simulated responses fit the
    sampled model to 1e-5."""
    import warnings

    from scipy.optimize import root

    from acs import environment as env
    from acs.control import interaction as ic
    from acs.control.base import State

    q0 = np.array([0.0, math.pi / 2, -math.pi / 2])
    x0 = acs.kinematics.pose_vector(rrr, q0)
    ke, md, kd, kp = 2e4, 10.0, 300.0, 1000.0
    plant = Plant(rrr, environment=env.PlanarSurface(ke, x0[2] - 0.01))
    law = ic.ImpedanceControl(rrr, md, kd, kp)
    ref = PoseReference(x0[:3] + [0.0, 0.0, -0.05], np.zeros(3), np.zeros(3))
    zero = np.zeros(3)

    def qdd(q):
        law.reset()
        return plant.acceleration(0.0, q, zero, law(0.0, State(q, zero, plant.wrench(0.0, q, zero)), ref))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        q = root(qdd, q0, tol=1e-13).x
    assert np.max(np.abs(qdd(q))) < 1e-9 and plant.wrench(0.0, q, zero)[2] > 0  # at rest, in contact
    L = lin.linearize(plant, law, q=q, reference=ref, dt=1e-3)
    assert L.controller_method.startswith("central differences") and L.plant_method == "central differences"
    expected = np.concatenate([np.roots([md, kd, kp]), np.roots([md, kd, kp]), np.roots([md, kd, kp + ke])])
    a, b = lin.match_poles(L.poles, expected)
    np.testing.assert_allclose(a, b, rtol=1e-5)
    F = lin.fit_sampled_model(plant, law, q=q, reference=ref, dt=1e-3)
    assert np.linalg.norm(F - np.asarray(L.discrete.A)) <= 1e-5 * np.linalg.norm(np.asarray(L.discrete.A))
    with pytest.raises(lin.LinearizationError, match="measured wrench"):
        lin.linearize(plant, law, q=q, reference=ref, method="analytic")
