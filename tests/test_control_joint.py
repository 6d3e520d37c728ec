"""Joint-space control laws (acs.control.joint): each law against its formula, and each closed loop
against the theory that predicts it (steady-state errors, double integrators, 0.95 g offset)."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from acs import dynamics as dyn
from acs import linear as lin
from acs import trajectory as tr
from acs.control.base import PoseReference, Reference, State
from acs.control.joint import (
    PD,
    IndependentJoint,
    InverseDynamics,
    NoisyReference,
    PDGravity,
    check_gain,
    critically_damped_gains,
    decoupled_pd_gains,
    inverse_dynamics_gravity_offset,
    pd_steady_state_error,
    perturbed_robot,
    second_order_error,
)
from acs.errors import DimensionError, InputValueError
from acs.sim import MotorModel, Plant, simulate

RTOL = 1e-9


def _rand_state(robot, rng):
    q = robot.random_q(rng, margin=0.1)
    return State(q, rng.normal(size=robot.nv)), Reference(robot.random_q(rng, margin=0.1), rng.normal(size=robot.nv),
                                                           rng.normal(size=robot.nv))


# ------------------------------------------------------------------------------ gains


def test_check_gain_shapes_and_values():
    np.testing.assert_array_equal(check_gain(3.0, 3, "kp"), [3.0, 3.0, 3.0])
    np.testing.assert_array_equal(check_gain([1, 2, 3], 3, "kp"), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(check_gain(np.diag([1.0, 2.0]), 2, "kp"), [1.0, 2.0])
    with pytest.raises(DimensionError, match=r"kp: expected a scalar or shape \(3,\), got \(2,\)"):
        check_gain([1, 2], 3, "kp")
    with pytest.raises(InputValueError, match="non-negative"):
        check_gain([1, -2, 3], 3, "kd")
    with pytest.raises(InputValueError, match="finite"):
        check_gain([1, np.nan, 3], 3, "kd")
    with pytest.raises(InputValueError, match="finite"):
        check_gain(np.inf, 3, "kd")
    with pytest.raises(InputValueError, match="diagonal"):
        check_gain([[1, 1], [0, 1]], 2, "kp")
    with pytest.raises(InputValueError, match="positive"):
        check_gain(0.0, 2, "wn", positive=True)


@pytest.mark.parametrize("make", [
    lambda r: PD(r, -1.0, 1.0),
    lambda r: PD(r, 1.0, [1.0, -1.0, 1.0]),
    lambda r: PDGravity(r, 1.0, np.nan),
    lambda r: InverseDynamics(r, 1.0, -2.0),
    lambda r: InverseDynamics(r, 1.0, 2.0, gravity_scale=-0.95),
    lambda r: IndependentJoint(r, wn=-1.0),
    lambda r: IndependentJoint(r, zeta=-1.0),
    lambda r: NoisyReference(tr.constant([0, 0, 0]), -0.1, 3),
    lambda r: perturbed_robot(r, mass_scale=-1.0),
])
def test_bad_gains_raise_input_value_error(rrr, make):
    with pytest.raises(InputValueError):
        make(rrr)


@pytest.mark.parametrize("make", [
    lambda r: PD(r, [1.0, 2.0], 1.0),
    lambda r: InverseDynamics(r, 1.0, [1.0] * 4),
    lambda r: IndependentJoint(r, rotor_inertia=[1e-4] * 2),
])
def test_wrong_sizes_raise_dimension_error(rrr, make):
    with pytest.raises(DimensionError):
        make(rrr)


def test_joint_laws_refuse_a_pose_reference(rrr):
    ref = PoseReference(np.zeros(3), np.zeros(3), np.zeros(3))
    for law in (PD(rrr, 1, 1), PDGravity(rrr, 1, 1), InverseDynamics(rrr, 1, 1), IndependentJoint(rrr)):
        with pytest.raises(InputValueError, match="joint Reference"):
            law(0.0, State(np.zeros(3), np.zeros(3)), ref)


# ------------------------------------------------------------------------------ laws = formulas


def test_pd_and_pd_gravity_torques(rrr, rng):
    kp, kd = np.array([100.0, 200.0, 300.0]), np.array([10.0, 20.0, 30.0])
    for _ in range(3):
        s, r = _rand_state(rrr, rng)
        pd = kp * (r.q - s.q) + kd * (r.v - s.v)
        np.testing.assert_allclose(PD(rrr, kp, kd)(0.0, s, r), pd, rtol=RTOL)
        np.testing.assert_allclose(PDGravity(rrr, kp, kd)(0.0, s, r), pd + dyn.gravity(rrr, s.q), rtol=RTOL, atol=1e-9)
        np.testing.assert_allclose(PDGravity(rrr, kp, kd, at="q_d")(0.0, s, r), pd + dyn.gravity(rrr, r.q),
                                   rtol=RTOL, atol=1e-9)
        q_fix = np.array([0.1, 0.2, 0.3])
        np.testing.assert_allclose(PDGravity(rrr, kp, kd, at=q_fix)(0.0, s, r), pd + dyn.gravity(rrr, q_fix),
                                   rtol=RTOL, atol=1e-9)
        np.testing.assert_allclose(PDGravity(rrr, kp, kd, gravity_scale=0.95)(0.0, s, r),
                                   pd + 0.95 * dyn.gravity(rrr, s.q), rtol=RTOL, atol=1e-9)


def test_inverse_dynamics_torque_is_B_y_plus_n(irb1600, rng):
    n = irb1600.nv
    kp, kd = critically_damped_gains(np.full(n, 10 * math.pi))
    arm = MotorModel.from_robot(irb1600).reflected_inertia
    for _ in range(3):
        s, r = _rand_state(irb1600, rng)
        y = r.a + kd * (r.v - s.v) + kp * (r.q - s.q)
        B = dyn.mass_matrix(irb1600, s.q)
        C = dyn.coriolis_matrix(irb1600, s.q, s.v)
        g = dyn.gravity(irb1600, s.q)
        scale = np.max(np.abs(B @ y)) + np.max(np.abs(g))
        np.testing.assert_allclose(InverseDynamics(irb1600, kp, kd)(0.0, s, r), B @ y + C @ s.v + g,
                                   rtol=0, atol=RTOL * scale)
        np.testing.assert_allclose(InverseDynamics(irb1600, kp, kd, armature=arm)(0.0, s, r),
                                   (B + np.diag(arm)) @ y + C @ s.v + g, rtol=0, atol=RTOL * scale * 10)
        law = InverseDynamics(irb1600, kp, kd, mass_matrix_scale=0.1, coriolis_scale=0.2, gravity_scale=0.2)
        np.testing.assert_allclose(law(0.0, s, r), 0.1 * B @ y + 0.2 * (C @ s.v + g), rtol=0, atol=RTOL * scale)
        law = InverseDynamics(irb1600, kp, kd, gravity_scale=0.95, viscous=np.arange(n))
        np.testing.assert_allclose(law(0.0, s, r), B @ y + C @ s.v + 0.95 * g + np.arange(n) * s.v, rtol=0,
                                   atol=RTOL * scale)


def _independent_joint_loop(law, q_star, i, J_eff_i, step=1e-3, t_final=0.4, dt=1e-4):
    """Joint i of the seed-002 model, J_eff,i q̈_i = τ_i (the other joints held at q*), closed by
    ``law``: the law is only *called* (its gains are never read). Returns the 2×2 state matrix of
    the loop linearized numerically (central differences of the closed-loop vector field) and
    the simulated response (t, q_i − q*_i) to a reference step of ``step`` rad (RK4, fixed dt)."""
    n = q_star.size
    ref = Reference(q_star + step * np.eye(n)[i], np.zeros(n), np.zeros(n))

    def f(x):
        q, v = q_star.copy(), np.zeros(n)
        q[i], v[i] = x
        return np.array([x[1], law(0.0, State(q, v), ref)[i] / J_eff_i])

    x0, h = np.array([q_star[i] + step, 0.0]), 1e-4
    A = np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(2)])
    x, ts, ys = np.array([q_star[i], 0.0]), [0.0], [0.0]
    for k in range(round(t_final / dt)):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append((k + 1) * dt)
        ys.append(x[0] - q_star[i])
    return A, np.array(ts), np.array(ys) / step


def _fit_double_pole(t, y):
    """Least-squares fit of y = 1 − (1 + a t) e^(−a t) (a double pole at −a): (a, rms residual)."""
    from scipy.optimize import least_squares

    res = least_squares(lambda a: 1.0 - (1.0 + a[0] * t) * np.exp(-a[0] * t) - y, x0=[10.0])
    return float(res.x[0]), float(np.sqrt(np.mean(res.fun**2)))


@pytest.mark.slow  # ~4 s of CPU time
def test_independent_joint_gains_place_a_double_pole_at_minus_wn(irb1600, rng):
    """Measured, not recomputed: on each joint's model J_eff q̈ = τ (J_eff = r² J_m + d_ii(q) from the
    robot's motors and CRBA), the loop closed by the law has (1) a numerically linearized state
    matrix with both eigenvalues at −ωn (trace −2ωn, determinant ωn²), and (2) a simulated step
    response that the critically damped response 1 − (1 + ωn t) e^(−ωn t) fits with a = ωn."""
    wn = 10 * math.pi
    law = IndependentJoint(irb1600, wn=wn, zeta=1.0)
    J_m = np.array([m.rotor_inertia for m in irb1600.motors])
    r = np.array([m.gear_ratio for m in irb1600.motors])
    q_star = irb1600.random_q(rng, margin=0.1)
    J_eff = r**2 * J_m + np.diag(dyn.mass_matrix(irb1600, q_star))
    for i in range(irb1600.nv):
        A, t, y = _independent_joint_loop(law, q_star, i, J_eff[i])
        assert np.trace(A) == pytest.approx(-2 * wn, rel=1e-6), i
        assert np.linalg.det(A) == pytest.approx(wn**2, rel=1e-6), i
        np.testing.assert_allclose(np.linalg.eigvals(A).real, [-wn, -wn], rtol=1e-3)
        a, rms = _fit_double_pole(t, y)
        assert a == pytest.approx(wn, rel=1e-6), i
        assert rms < 1e-8, i
    # the torque is K (Kp e + Kv ė) with the seed's gains, at the state or at the reference
    s, ref = _rand_state(irb1600, rng)
    K = 10 * np.sqrt(J_m) / 1.0
    J_s = r**2 * J_m + np.diag(dyn.mass_matrix(irb1600, s.q))
    np.testing.assert_allclose(law(0.0, s, ref), wn**2 * J_s * (ref.q - s.q) + 2 * wn * J_s * (ref.v - s.v),
                               rtol=RTOL)
    J_ref = r**2 * J_m + np.diag(dyn.mass_matrix(irb1600, ref.q))
    np.testing.assert_allclose(IndependentJoint(irb1600, inertia_at="q_d")(0.0, s, ref),
                               K * (wn**2 * J_ref / K * (ref.q - s.q) + 2 * wn * J_ref / K * (ref.v - s.v)), rtol=RTOL)


def test_independent_joint_viscous_lowers_kv(rrr):
    law = IndependentJoint(rrr, wn=5.0, viscous=[1.0, 2.0, 3.0])
    q = np.array([0.1, 0.2, 0.3])
    kp, kv = law.gains(q)
    J = np.diag(dyn.mass_matrix(rrr, q))  # direct drive: J_m = 0, K = 1
    np.testing.assert_allclose(kv, 2 * 5.0 * J - [1.0, 2.0, 3.0], rtol=RTOL)
    with pytest.raises(InputValueError, match="Kv would be negative"):
        IndependentJoint(rrr, wn=5.0, viscous=1e6).gains(q)


# ------------------------------------------------------------------------------ helpers


def test_perturbed_robot_scales_gravity_and_leaves_the_original(rrr):
    q = np.array([0.2, 0.7, -0.4])
    g0 = dyn.gravity(rrr, q)
    heavy = perturbed_robot(rrr, mass_scale=1.3)
    np.testing.assert_allclose(dyn.gravity(heavy, q), 1.3 * g0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.mass_matrix(heavy, q), 1.3 * dyn.mass_matrix(rrr, q), rtol=1e-12, atol=1e-12)
    weak_g = perturbed_robot(rrr, gravity_scale=0.95)
    np.testing.assert_allclose(dyn.gravity(weak_g, q), 0.95 * g0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dyn.mass_matrix(weak_g, q), dyn.mass_matrix(rrr, q), rtol=1e-12)
    np.testing.assert_allclose(dyn.gravity(rrr, q), g0, rtol=0)  # untouched
    per_link = perturbed_robot(rrr, mass_scale=[1.0, 1.0, 2.0])
    # the last link's gravity torque on joint 3 doubles; it is the only contribution there
    np.testing.assert_allclose(dyn.gravity(per_link, q)[2], 2 * g0[2], rtol=1e-12)


def test_noisy_reference_is_seeded_held_and_has_sigma():
    base = tr.constant([0.1, 0.2])
    ref = NoisyReference(base, [0.01, 0.02], 2, seed=3, period=0.01)
    np.testing.assert_array_equal(ref(0.123).q, NoisyReference(base, [0.01, 0.02], 2, seed=3, period=0.01)(0.123).q)
    np.testing.assert_array_equal(ref(0.1201).q, ref(0.1299).q)  # held over one window
    assert not np.array_equal(ref(0.121).q, ref(0.131).q)
    assert not np.array_equal(ref(0.121).q, NoisyReference(base, [0.01, 0.02], 2, seed=4)(0.121).q)
    samples = np.array([ref(k * 0.01 + 0.005).q for k in range(4000)]) - [0.1, 0.2]
    np.testing.assert_allclose(samples.std(axis=0), [0.01, 0.02], rtol=0.05)
    np.testing.assert_allclose(samples.mean(axis=0), [0, 0], atol=4 * 0.02 / math.sqrt(4000))
    np.testing.assert_array_equal(ref(0.3).v, [0, 0])


def test_second_order_error_matches_an_ode_solver():
    t = np.linspace(0, 3, 301)
    e0, de0 = np.array([0.5, -0.2, 0.3]), np.array([0.1, 1.0, -0.5])
    kp, kd = np.array([16.0, 16.0, 16.0]), np.array([8.0, 2.0, 20.0])  # critical, under, over
    got = second_order_error(t, e0, de0, kp, kd)
    for i in range(3):
        sol = solve_ivp(lambda _t, x, k=kp[i], c=kd[i]: [x[1], -k * x[0] - c * x[1]], (0, 3), [e0[i], de0[i]], t_eval=t,
                        rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(got[:, i], sol.y[0], atol=1e-9)


# ------------------------------------------------------------------------------ closed loops vs theory

Q_D_RRR = np.array([0.5, 0.8, -0.6])


def _pd_gains(robot, q_d, wn):
    J = np.diag(dyn.mass_matrix(robot, q_d))
    return wn**2 * J, 2 * wn * J


def test_pd_without_gravity_settles_where_kp_e_equals_g(rrr):
    kp, kd = _pd_gains(rrr, Q_D_RRR, 6.0)
    res = simulate(Plant(rrr), PD(rrr, kp, kd), q0=np.zeros(3), reference=tr.constant(Q_D_RRR), t_final=8.0,
                   dt=2e-3, log_pose=False)
    e = res.final_error()
    e_theory = pd_steady_state_error(rrr, kp, Q_D_RRR)
    assert np.max(np.abs(e - e_theory)) < 1e-4
    assert np.max(np.abs(e)) > 0.05  # a real offset, not a vacuous match
    # independent of the Newton solver: the simulated rest state satisfies Kp e = g(q)
    np.testing.assert_allclose(kp * e, dyn.gravity(rrr, res.q[-1]), atol=1e-4 * np.max(kp))


@pytest.mark.parametrize("name, q_d, wn", [("rrr", Q_D_RRR, 6.0), ("rpr", np.array([0.6, 0.1, 0.8]), 10.0)])
def test_pd_gravity_and_constant_gravity_reach_zero_error_with_different_transients(robots, name, q_d, wn):
    robot = robots[name]
    kp, kd = _pd_gains(robot, q_d, wn)
    q0 = np.zeros(robot.nq)
    ref = tr.step(q0, q_d, 0.5)
    runs = [simulate(Plant(robot), law, q0=q0, reference=ref, t_final=8.0, dt=2e-3, log_pose=False)
            for law in (PDGravity(robot, kp, kd), PDGravity(robot, kp, kd, at="q_d"))]
    for res in runs:
        assert np.max(np.abs(res.final_error())) < 1e-6
    assert np.max(np.abs(runs[0].q - runs[1].q)) > 1e-3


def test_pd_gravity_qd_loses_the_target_when_kp_is_below_the_gravity_stiffness(rpr):
    """Kp + ∂g/∂q(q_d) must be positive definite for g(q_d) to hold q_d (the report's 'same limit'
    needs enough Kp): with ωn = 4 rad/s the RPR's wrist settles elsewhere, with g(q) it does not."""
    q_d = np.array([0.6, 0.1, 0.8])
    kp, kd = _pd_gains(rpr, q_d, 4.0)
    h = 1e-6
    G = np.array([(dyn.gravity(rpr, q_d + h * e) - dyn.gravity(rpr, q_d - h * e)) / (2 * h) for e in np.eye(3)]).T
    assert np.linalg.eigvalsh(np.diag(kp) + 0.5 * (G + G.T)).min() < 0
    ref = tr.step(np.zeros(3), q_d, 0.5)
    bad = simulate(Plant(rpr), PDGravity(rpr, kp, kd, at="q_d"), q0=np.zeros(3), reference=ref, t_final=10.0,
                   dt=2e-3, log_pose=False)
    good = simulate(Plant(rpr), PDGravity(rpr, kp, kd), q0=np.zeros(3), reference=ref, t_final=10.0, dt=2e-3,
                    log_pose=False)
    assert np.max(np.abs(bad.final_error())) > 0.1
    assert np.max(np.abs(good.final_error())) < 1e-6


def test_independent_joint_steady_error_matches_the_formula(irb1600):
    """Seed 002's run: from q_initial with its initial velocities to q_final; at rest
    K Kp(q) e = g(q) with q = q_d − e (the coupling vanishes when q̇ = q̈ = 0)."""
    q0 = np.array([0, math.pi / 6, 0, math.pi / 2, math.pi / 2, math.pi / 2])
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    v0 = np.array([3.0, 0, 5, 6, 1, -5])
    plant = Plant(irb1600, motors=MotorModel.from_robot(irb1600, alpha=0.0), joint_friction=False)
    law = IndependentJoint(irb1600)
    res = simulate(plant, law, q0=q0, v0=v0, reference=tr.constant(q_f), t_final=2.0, dt=1e-3, log_pose=False)
    e = res.final_error()
    e_theory = law.steady_state_error(q_f)
    np.testing.assert_allclose(e, e_theory, atol=1e-8)
    assert np.max(np.abs(e)) > 1e-3  # gravity-loaded joints do have an error
    np.testing.assert_allclose(e[[0, 5]], 0.0, atol=1e-9)  # joints 1 and 6 carry no gravity load
    # independent of the solver: K Kp(q_ss) e = g(q_ss) at the simulated rest state
    q_ss = res.q[-1]
    J = np.array([m.gear_ratio**2 * m.rotor_inertia for m in irb1600.motors]) + np.diag(dyn.mass_matrix(irb1600, q_ss))
    np.testing.assert_allclose((10 * math.pi) ** 2 * J * e, dyn.gravity(irb1600, q_ss), atol=1e-6)
    # first-order formula g(q_d) / (K Kp(q_d)) is within 2 % on the loaded joints
    fo = law.first_order_error(q_f)
    loaded = np.abs(e) > 1e-4
    np.testing.assert_allclose(fo[loaded], e[loaded], rtol=0.02)


def test_inverse_dynamics_nominal_is_a_set_of_double_integrators(rrr):
    """Seed 000 §7.5 done numerically: with the exact model, e(t) is the response of
    ë + Kd ė + Kp e = 0. Sampled exactly (ZOH) to < 1e-6; the continuous response is met to O(dt)."""
    q0 = np.array([0.2, 0.3, -0.3])
    q_d = q0 + 0.05 * np.array([1.0, 1.0, -1.0])
    kp, kd = critically_damped_gains(np.full(3, 10.0))
    law = InverseDynamics(rrr, kp, kd)
    dev_cont = []
    for dt in (2e-4, 1e-4):
        res = simulate(Plant(rrr), law, q0=q0, reference=tr.constant(q_d), t_final=1.0, dt=dt, log_pose=False)
        e = res.q_ref - res.q
        # exact sampled double integrator: e_{k+1} = e_k + dt ė_k − dt²/2 y_k, ė_{k+1} = ė_k − dt y_k
        ez, dez, E = q_d - q0, np.zeros(3), []
        for _ in res.t:
            E.append(ez.copy())
            y = kp * ez + kd * dez
            ez, dez = ez + dt * dez - 0.5 * dt * dt * y, dez - dt * y
        if dt == 1e-4:
            assert np.max(np.abs(e - np.array(E))) < 1e-6
            # q̈ = y at every sample (the linearisation is exact at the control instants)
            y = kp * e + kd * (res.v_ref - res.v)
            np.testing.assert_allclose(res.a, y, atol=1e-9)
        dev_cont.append(np.max(np.abs(e - second_order_error(res.t, q_d - q0, np.zeros(3), kp, kd))))
    assert dev_cont[1] < 2e-5
    assert 1.8 < dev_cont[0] / dev_cont[1] < 2.2  # first order in dt: → 0 with the step


def test_inverse_dynamics_095g_offset_is_BKp_inverse_times_005g_not_zero(irb1600):
    """Seed 002 (e) claims zero error with ĝ = 0.95 g. At rest q̈ = 0 and the plant gives
    B Kp e = 0.05 g, so e = (B Kp)⁻¹ · 0.05 g evaluated at the rest state: refuted with numbers."""
    pub_i = np.array([2.1845, -0.5092, 1.0618, 0.159, 0.3621, -1.0926])
    pub_f = np.array([-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357])
    motors = MotorModel.from_robot(irb1600, alpha=0.0)
    plant = Plant(irb1600, motors=motors, joint_friction=False)
    kp, kd = critically_damped_gains(np.full(6, 10 * math.pi))
    law = InverseDynamics(irb1600, kp, kd, armature=motors.reflected_inertia, gravity_scale=0.95)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traj = tr.quintic(pub_i, pub_f, 1.0)
    res = simulate(plant, law, q0=pub_i, reference=traj, t_final=2.5, dt=1e-3, log_pose=False)
    e = res.final_error()
    q_ss = res.q[-1]
    B = dyn.mass_matrix(irb1600, q_ss) + np.diag(motors.reflected_inertia)
    predicted = np.linalg.solve(B @ np.diag(kp), 0.05 * dyn.gravity(irb1600, q_ss))
    big = np.abs(predicted) > 1e-5
    np.testing.assert_allclose(e[big], predicted[big], rtol=0.02)
    np.testing.assert_allclose(e[~big], predicted[~big], atol=2e-7)
    assert np.max(np.abs(e)) > 1e-4  # not zero
    # the library's offset (Newton at q_ss) and its first-order value at q_d agree with it
    np.testing.assert_allclose(inverse_dynamics_gravity_offset(irb1600, kp, pub_f, armature=motors.reflected_inertia),
                               e, atol=1e-8)
    fo = inverse_dynamics_gravity_offset(irb1600, kp, pub_f, armature=motors.reflected_inertia, exact=False)
    np.testing.assert_allclose(fo[big], e[big], rtol=0.02)


def test_wrong_matrices_offset(rrr):
    """B̂ = 0.1 B, n̂ = 0.2 n (seed 000 §7.4): at rest 0.1 B Kp e = 0.8 g."""
    kp, kd = critically_damped_gains(np.full(3, 10.0))
    law = InverseDynamics(rrr, kp, kd, mass_matrix_scale=0.1, coriolis_scale=0.2, gravity_scale=0.2)
    res = simulate(Plant(rrr), law, q0=np.zeros(3), reference=tr.constant(Q_D_RRR), t_final=20.0, dt=2e-3,
                   log_pose=False)
    q_ss = res.q[-1]
    predicted = np.linalg.solve(0.1 * dyn.mass_matrix(rrr, q_ss) @ np.diag(kp), 0.8 * dyn.gravity(rrr, q_ss))
    np.testing.assert_allclose(res.final_error(), predicted, atol=1e-5)
    assert np.max(np.abs(predicted)) > 0.1


# ------------------------------------------------------------------------------ decoupled_pd_gains


def test_decoupled_pd_gains_are_wn_squared_and_2_wn_times_the_inertia_diagonal(irb1600):
    """Kp = ωn² (B_ii(q_d) + a_i), Kd = 2 ωn (B_ii(q_d) + a_i) with B from Pinocchio's CRBA directly and the
    armature a = r² J_m of the arm's motors (to 1e-12 relative)."""
    q_d = np.array([0.5, 0.4, -0.3, 0.6, 0.5, 0.4])
    wn = 4.0
    B = pin.crba(irb1600.model, irb1600.model.createData(), q_d)
    arm = MotorModel.from_robot(irb1600, alpha=0.0).reflected_inertia
    assert np.all(arm > 0)
    kp, kd = decoupled_pd_gains(irb1600, q_d, wn, armature=arm)
    J = np.array([B[i, i] for i in range(6)]) + arm
    np.testing.assert_allclose(kp, wn**2 * J, rtol=1e-12, atol=0)
    np.testing.assert_allclose(kd, 2 * wn * J, rtol=1e-12, atol=0)
    kp0, kd0 = decoupled_pd_gains(irb1600, q_d, wn)  # without armature: the link inertias alone
    np.testing.assert_allclose(kp0, wn**2 * (J - arm), rtol=1e-12, atol=0)
    np.testing.assert_allclose(kd0, 2 * wn * (J - arm), rtol=1e-12, atol=0)
    with pytest.raises(InputValueError, match="wn"):
        decoupled_pd_gains(irb1600, q_d, 0.0)
    with pytest.raises(InputValueError, match="armature"):
        decoupled_pd_gains(irb1600, q_d, wn, armature=-arm)
    with pytest.raises(DimensionError, match="armature"):
        decoupled_pd_gains(irb1600, q_d, wn, armature=arm[:3])


@pytest.mark.parametrize("wn", [2.0, 6.0, 25.0])
def test_decoupled_pd_gains_make_a_one_joint_loop_critically_damped_at_wn(link1, wn):
    """One joint (B = I = 5 kg m², no friction), PD + g(q) with these gains, linearised by acs.linear at
    the set point: characteristic polynomial s² + 2 ωn s + ωn² (trace −2ωn, determinant ωn², 1e-9), a
    double pole at −ωn (a defective pair: to √eps)."""
    q_d = np.array([0.5])
    kp, kd = decoupled_pd_gains(link1, q_d, wn)
    np.testing.assert_allclose([kp[0], kd[0]], [5.0 * wn**2, 10.0 * wn], rtol=1e-12)
    L = lin.linearize(Plant(link1, joint_friction=False), PDGravity(link1, kp, kd), q=q_d,
                      reference=Reference(q_d, np.zeros(1), np.zeros(1)))
    assert abs(np.trace(L.A) + 2 * wn) <= 1e-9 * wn
    assert abs(np.linalg.det(L.A) - wn**2) <= 1e-9 * wn**2
    np.testing.assert_allclose(L.poles, [-wn, -wn], atol=1e-6 * wn)


def test_lean_call_is_feedback_plus_gravity_bit_for_bit_and_respects_overrides(irb1600, rng):
    """PDGravity and InverseDynamics write their pieces out in __call__; the torque is the documented
    composition exactly (feedback + gravity_term, rnea of outer_loop), and a subclass that overrides
    a piece gets its override."""
    n = irb1600.nv
    kp, kd = rng.uniform(10, 100, n), rng.uniform(1, 10, n)
    for _ in range(20):
        state = State(irb1600.random_q(rng), rng.normal(size=n))
        ref = Reference(irb1600.random_q(rng), rng.normal(size=n), rng.normal(size=n))
        for law in (PDGravity(irb1600, kp, kd), PDGravity(irb1600, kp, kd, at="q_d", gravity_scale=0.9),
                    PDGravity(irb1600, kp, kd, at=irb1600.home())):
            expected = law.feedback(state, ref) + law.gravity_term(state, ref)
            assert law(0.0, state, ref).tobytes() == expected.tobytes()
        law = InverseDynamics(irb1600, kp, kd)
        y = law.outer_loop(state, ref)
        expected = np.asarray(pin.rnea(law.model, law.data, state.q, state.v, y))
        assert law(0.0, state, ref).tobytes() == expected.tobytes()

    class NoGravity(PDGravity):
        def gravity_term(self, state, ref):
            return np.zeros(self.n)

    class NoFeedforward(InverseDynamics):
        def outer_loop(self, state, ref):
            return self.kd * (ref.v - state.v) + self.kp * (ref.q - state.q)

    state, ref = State(irb1600.home(), np.zeros(n)), Reference.at_rest(irb1600.home())
    np.testing.assert_array_equal(NoGravity(irb1600, kp, kd)(0.0, state, ref), np.zeros(n))
    a_ref = Reference(irb1600.home(), np.zeros(n), np.ones(n))
    g = np.asarray(pin.computeGeneralizedGravity(irb1600.model, irb1600.new_data(), irb1600.home()))
    np.testing.assert_allclose(NoFeedforward(irb1600, kp, kd)(0.0, state, a_ref), g, rtol=0, atol=1e-12)
    # a reference of the wrong size is still refused by name
    with pytest.raises(DimensionError, match="PDGravity on 6 joints"):
        PDGravity(irb1600, kp, kd)(0.0, state, Reference.at_rest(np.zeros(3)))
