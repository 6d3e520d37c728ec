"""acs.control.task: task rows and errors, operational-space PD ± g, inverse dynamics, nonlinear decoupling."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import fsolve

from acs import dynamics as dyn
from acs import kinematics as kin
from acs.control import task as tc
from acs.control.base import PoseReference, Reference, State
from acs.errors import DimensionError, InputValueError, UnknownNameError, UnreachableError
from acs.ik import task_ik
from acs.sim import Plant, simulate
from acs.trajectory import pose_setpoint

Q0_RRR = np.array([0.0, math.pi / 2, -math.pi / 2])


# ------------------------------------------------------------------------------ tasks, errors, gains


def test_task_rows_defaults_and_refusals(rrr, irb1600):
    assert tc.task_rows(rrr) == (0, 1, 2)
    assert tc.task_rows(irb1600) == (0, 1, 2, 3, 4, 5)
    assert tc.task_rows(irb1600, "position") == (0, 1, 2)
    with pytest.raises(DimensionError, match="has only 3 joints"):
        tc.task_rows(rrr, "pose")
    with pytest.raises(UnknownNameError, match="position"):
        tc.task_rows(rrr, "everything")
    with pytest.raises(InputValueError):
        tc.task_rows(irb1600, [0, 0, 1])
    with pytest.raises(DimensionError):
        tc.OperationalSpacePD(rrr, 1.0, 1.0, task="pose")


def test_pose_error_wraps_angles():
    e = tc.pose_error([0, 0, 0, math.pi - 0.1, 0.5, -math.pi + 0.1], [0, 0, 0, -math.pi + 0.1, 0.4, math.pi - 0.1])
    np.testing.assert_allclose(e, [0, 0, 0, -0.2, 0.1, 0.2], atol=1e-12)
    # positions are not wrapped
    np.testing.assert_allclose(tc.pose_error([10.0, 0, 0], [0.0, 0, 0], (0, 1, 2)), [10.0, 0, 0])


def test_gains_must_be_nonnegative(rrr):
    with pytest.raises(InputValueError, match="≥ 0"):
        tc.OperationalSpacePD(rrr, [100.0, -1.0, 100.0], 10.0)
    with pytest.raises(DimensionError):
        tc.OperationalSpacePD(rrr, np.ones(6), 10.0)


def test_controller_needs_a_pose_reference(rrr):
    ctl = tc.OperationalSpacePD(rrr, 100.0, 10.0)
    ref = Reference(np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(InputValueError, match="PoseReference"):
        ctl(0.0, State(Q0_RRR, np.zeros(3)), ref)
    with pytest.raises(DimensionError):
        ctl(0.0, State(Q0_RRR, np.zeros(3)), PoseReference(np.zeros(4), np.zeros(4), np.zeros(4)))


def test_pd_torque_formula(rrr, rng):
    """τ = g + J_pᵀ(K_P x̃ − K_D J_p q̇) for the position task (J_A = J_p)."""
    q, v = rrr.random_q(rng, 0.1), rng.normal(size=3)
    x_d = kin.fk(rrr, q)[:3, 3] + rng.normal(size=3) * 0.1
    Kp, Kd = np.diag([100.0, 200.0, 300.0]), np.diag([10.0, 20.0, 30.0])
    J = kin.jacobian(rrr, q)[:3]
    expected = dyn.gravity(rrr, q) + J.T @ (Kp @ (x_d - kin.fk(rrr, q)[:3, 3]) - Kd @ (J @ v))
    for grav, add in ((True, 0.0), (False, 1.0)):
        tau = tc.OperationalSpacePD(rrr, Kp, Kd, gravity_compensation=grav)(0.0, State(q, v), pose_setpoint(x_d)(0.0))
        np.testing.assert_allclose(tau + add * dyn.gravity(rrr, q), expected, rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------------------------ closed loops


def _pd_run(robot, grav, x_d, kp, kd, t_final=4.0):
    ctl = tc.OperationalSpacePD(robot, kp, kd, gravity_compensation=grav)
    return simulate(Plant(robot), ctl, q0=Q0_RRR, reference=pose_setpoint(x_d), t_final=t_final, dt=1e-3)


def test_pd_with_gravity_reaches_the_target(rrr):
    x_d = kin.fk(rrr, [0.4, 0.8, -1.2])[:3, 3]
    res = _pd_run(rrr, True, x_d, 1000.0, 300.0)
    assert res.status == "ok"
    assert np.linalg.norm(res.x[-1, :3] - x_d) < 1e-4


def test_pd_without_gravity_offset_solves_the_static_equation(rrr):
    """At rest J_pᵀ K_P x̃ = g(q): solved here independently (fsolve on FK / Jacobian / gravity)."""
    x_d = kin.fk(rrr, [0.4, 0.8, -1.2])[:3, 3]
    kp = 1000.0
    res = _pd_run(rrr, False, x_d, kp, 300.0, t_final=4.0)
    assert res.status == "ok"

    def static(q):
        p = kin.fk(rrr, q)[:3, 3]
        return kin.jacobian(rrr, q)[:3].T @ (kp * (x_d - p)) - dyn.gravity(rrr, q)

    q_star = fsolve(static, np.array([0.4, 0.8, -1.2]), xtol=1e-13)
    assert np.linalg.norm(static(q_star)) < 1e-8
    offset_pred = x_d - kin.fk(rrr, q_star)[:3, 3]
    offset_sim = x_d - res.x[-1, :3]
    assert np.linalg.norm(offset_pred) > 0.05  # a real offset: gravity is not compensated
    np.testing.assert_allclose(offset_sim, offset_pred, atol=1e-5)
    # the library's own solver agrees
    q_lib = tc.pd_equilibrium_without_gravity(rrr, x_d, kp, [0.4, 0.8, -1.2])
    np.testing.assert_allclose(q_lib, q_star, atol=1e-9)


def test_inverse_dynamics_error_is_the_analytic_second_order_response(rrr):
    """x̃̈ + K_D x̃̇ + K_P x̃ = 0: the sampled loop converges to it as O(dt); two step sizes and Richardson
    extrapolation 2 x̃(dt/2) − x̃(dt) remove that term and match the closed form to < 1e-6 m."""
    wn, zeta = 10.0, 1.0
    x0 = kin.fk(rrr, Q0_RRR)[:3, 3]
    e0 = np.array([0.05, -0.04, 0.03])
    ref = pose_setpoint(x0 + e0)
    errs = []
    for dt in (1e-3, 5e-4):
        ctl = tc.OperationalSpaceInverseDynamics(rrr, wn**2, 2 * zeta * wn)
        res = simulate(Plant(rrr), ctl, q0=Q0_RRR, reference=ref, t_final=1.0, dt=dt)
        assert res.status == "ok"
        errs.append(ref.x - res.x[:, :3])
    t = np.arange(errs[0].shape[0]) * 1e-3
    analytic = e0[None, :] * ((1 + wn * t) * np.exp(-wn * t))[:, None]
    raw = np.max(np.abs(errs[0] - analytic))
    rich = np.max(np.abs(2 * errs[1][::2] - errs[0] - analytic))
    assert rich < 1e-6
    assert raw > 10 * rich  # the O(dt) hold error is really there and really removed


def test_inverse_dynamics_tracks_a_line_on_the_irb_full_pose(irb1600):
    """6-D pose task: with a matched model (armature included) the straight line is tracked closely."""
    from acs.sim import MotorModel
    from acs.trajectory import line

    q0 = np.array([0.3, 0.2, 0.1, 0.2, 0.8, 0.1])
    x0 = kin.pose_vector(irb1600, q0)
    x1 = kin.pose_vector(irb1600, q0 + np.array([-0.2, 0.1, 0.1, 0.1, -0.1, 0.2]))
    motors = MotorModel.from_robot(irb1600, alpha=0.0)
    ctl = tc.OperationalSpaceInverseDynamics(irb1600, 100.0, 20.0, armature=motors.reflected_inertia)
    res = simulate(Plant(irb1600, motors=motors), ctl, q0=q0, reference=line(x0, x1, 0.8), t_final=1.6, dt=2e-3)
    assert res.status == "ok"
    e = tc.pose_error(res.x_ref, res.x)
    assert np.max(np.abs(x1 - x0)) > 0.1
    assert np.max(np.abs(e)) < 1e-3       # only the zero-order hold's O(dt) lag while moving
    assert np.max(np.abs(e[-1])) < 1e-6   # and it decays as the chosen second-order response


def test_decoupling_equals_inverse_dynamics_on_the_irb(irb1600, rng):
    """Seed 002 (a): J_Aᵀ(Λ a_x + μ + η) = B J_A⁻¹(a_x − J̇_A q̇) + n at random non-singular states (< 1e-9 rel.)."""
    checked = 0
    while checked < 25:
        q, v, a = irb1600.random_q(rng, 0.02), rng.normal(size=6), rng.normal(size=6) * 3
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            if np.linalg.cond(kin.analytical_jacobian(irb1600, q, warn=False)) > 1e3:
                continue
        t_id = tc.task_inverse_dynamics_torque(irb1600, q, v, a)
        t_nd = tc.decoupling_torque(irb1600, q, v, a)
        assert np.max(np.abs(t_id - t_nd)) <= 1e-9 * np.max(np.abs(t_id))
        checked += 1
    # and the controllers built on them give the same torque
    q, v = np.array([0.3, 0.2, 0.1, 0.2, 0.8, 0.1]), rng.normal(size=6)
    ref = pose_setpoint(kin.pose_vector(irb1600, q) + 0.05)(0.0)
    t1 = tc.OperationalSpaceInverseDynamics(irb1600, 50.0, 10.0)(0.0, State(q, v), ref)
    t2 = tc.NonlinearDecoupling(irb1600, 50.0, 10.0)(0.0, State(q, v), ref)
    np.testing.assert_allclose(t1, t2, rtol=1e-9, atol=1e-9 * np.max(np.abs(t1)))


# ------------------------------------------------------------------------------ bad input


def test_singular_jacobian_gives_a_warning_and_a_finite_torque(rrr):
    q = np.zeros(3)  # arm stretched: the elbow singularity (θ3 = 0) and more
    ctl = tc.OperationalSpaceInverseDynamics(rrr, 100.0, 20.0)
    with pytest.warns(UserWarning, match="damped inverse"):
        tau = ctl(0.0, State(q, np.zeros(3)), pose_setpoint([0.0, 7.5, 1.0])(0.0))
    assert np.all(np.isfinite(tau))


def test_zyz_singularity_is_damped_with_a_warning(irb1600):
    q = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0])  # flange pointing straight down: ϑ = π
    assert kin.fk(irb1600, q)[2, 2] == pytest.approx(-1.0, abs=1e-12)
    ctl = tc.OperationalSpacePD(irb1600, 100.0, 10.0)
    with pytest.warns(UserWarning, match="ZYZ representation singular"):
        tau = ctl(0.0, State(q, np.ones(6)), pose_setpoint(kin.pose_vector(irb1600, q) + 0.01)(0.0))
    assert np.all(np.isfinite(tau))


def test_unreachable_target_is_named(rrr):
    with pytest.raises(UnreachableError, match="not reachable"):
        task_ik(rrr, [0.0, 50.0, 1.0], Q0_RRR)
    q = task_ik(rrr, kin.fk(rrr, [0.4, 0.8, -1.2])[:3, 3], Q0_RRR)
    np.testing.assert_allclose(kin.fk(rrr, q)[:3, 3], kin.fk(rrr, [0.4, 0.8, -1.2])[:3, 3], atol=1e-9)


def test_joint_path_pose_reference_is_consistent(rrr):
    """ẋ_d and ẍ_d of a joint-path reference equal finite differences of x_d."""
    from acs.trajectory import quintic

    ref = tc.JointPathPoseReference(rrr, quintic(Q0_RRR, Q0_RRR + [0.1, 0.2, -0.3], 1.0))
    t, h = 0.37, 1e-5
    xm, x0, xp = ref(t - h).x, ref(t).x, ref(t + h).x
    np.testing.assert_allclose(ref(t).xd[:3], (xp - xm)[:3] / (2 * h), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(ref(t).xdd[:3], (xp - 2 * x0 + xm)[:3] / h**2, rtol=1e-4, atol=1e-4)


def test_target_on_rows_takes_the_task_rows_of_a_pose_or_the_rows_themselves():
    x6 = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    np.testing.assert_array_equal(tc.target_on_rows(x6, (0, 1, 2)), x6[:3])
    np.testing.assert_array_equal(tc.target_on_rows(x6, (2, 5)), [0.3, 0.6])
    np.testing.assert_array_equal(tc.target_on_rows([0.3, 0.6], (2, 5)), [0.3, 0.6])
    np.testing.assert_array_equal(tc.target_on_rows(x6, range(6)), x6)
    with pytest.raises(DimensionError, match=r"^--target: expected 3 numbers \(x, y, z\) or 6, got 2$"):
        tc.target_on_rows([1.0, 2.0], (0, 1, 2), "--target")
    with pytest.raises(DimensionError, match=r"^x_d: expected 6 numbers \(x, y, z, phi, theta, psi\), got 3$"):
        tc.target_on_rows([1.0, 2.0, 3.0], range(6))
    with pytest.raises(InputValueError, match="x_d"):
        tc.target_on_rows([1.0, np.nan, 3.0], (0, 1, 2))
    with pytest.raises(InputValueError, match="rows"):
        tc.target_on_rows(x6, (0, 6))


def test_check_task_target_reaches_and_warns_at_a_singular_target(rrr):
    """The IK solution reaches the target; a target on the stretched-elbow singularity (q3 = 0:
    σ_min of the position Jacobian is zero, recomputed here) warns; an unreachable one raises."""
    q_ok = np.array([0.4, 0.8, -1.2])
    x_ok = kin.fk(rrr, q_ok)[:3, 3]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # a regular target: no warning
        q = tc.check_task_target(rrr, x_ok, Q0_RRR, task="position")
    np.testing.assert_allclose(kin.fk(rrr, q)[:3, 3], x_ok, atol=1e-9)
    q_sing = np.array([0.3, 0.5, 0.0])
    s = np.linalg.svd(kin.jacobian(rrr, q_sing)[:3], compute_uv=False)
    assert s[-1] < 1e-9 * s[0]
    with pytest.warns(UserWarning, match="at or near a singular configuration"):
        tc.check_task_target(rrr, kin.fk(rrr, q_sing)[:3, 3], q_sing, task="position")
    with pytest.raises(UnreachableError, match="not reachable"):
        tc.check_task_target(rrr, [0.0, 50.0, 1.0], Q0_RRR, task="position")
