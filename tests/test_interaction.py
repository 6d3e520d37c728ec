"""acs.control.interaction: compliance, impedance, force control with inner position loop, parallel force/position."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acs import dynamics as dyn
from acs import environment as env
from acs import kinematics as kin
from acs.control import interaction as ic
from acs.control.base import PoseReference, State
from acs.errors import InputValueError
from acs.sim import Plant, simulate
from acs.trajectory import pose_setpoint

Q0 = np.array([0.0, math.pi / 2, -math.pi / 2])   # seed 000 §13's start: ee at (0, 4.9, 3)


def _target(rrr, dq3=-0.2):
    return kin.fk(rrr, Q0 + np.array([0.0, 0.0, dq3]))[:3, 3]


def test_compliance_equilibrium_formula():
    Kp = np.diag([100.0, 200.0, 300.0])
    Ke = 1e4 * np.outer([0, 0, 1], [0, 0, 1])
    x = ic.compliance_equilibrium(Kp, Ke, [1.0, 2.0, 0.0], [9.0, 9.0, 0.5])
    np.testing.assert_allclose(x, [1.0, 2.0, (300 * 0.0 + 1e4 * 0.5) / (300 + 1e4)], rtol=1e-14)


@pytest.mark.parametrize("ke, kp, kd", [(1e5, 1e3, 300.0), (1e2, 1e4, 900.0)], ids=["ke>>kp", "ke<<kp"])
def test_compliance_rests_at_the_analytic_equilibrium(rrr, ke, kp, kd):
    """x = (K_P + K_e)⁻¹(K_P x_d + K_e x_r) along z; x, y = x_d on the frictionless surface (< 1e-4 m)."""
    surface = env.PlanarSurface(ke, rest=2.6)
    x_d = _target(rrr)                      # z_d = 2.265 m: 0.335 m beyond the surface
    assert surface.penetration(x_d) > 0.3
    choice = env.plan_contact_steps(rrr, Q0 + [0, 0, -0.2], surface, 1e-3)
    res = simulate(Plant(rrr, environment=surface), ic.ComplianceControl(rrr, kp, kd), q0=Q0,
                   reference=pose_setpoint(x_d), t_final=4.0, dt=1e-3, substeps=choice.substeps)
    assert res.status == "ok"
    Ke = ke * np.outer([0, 0, 1], [0, 0, 1])
    x_eq = ic.compliance_equilibrium(kp * np.eye(3), Ke, x_d, [0.0, 0.0, 2.6])
    np.testing.assert_allclose(res.x[-1, :3], x_eq, atol=1e-4)
    # the force the surface carries is the task spring's pull: k_p (z_d − z) + f_z = 0
    assert res.wrench[-1, 2] == pytest.approx(kp * (res.x[-1, 2] - x_d[2]), rel=1e-3)


def test_impedance_law_gives_the_chosen_task_dynamics(rrr, rng):
    """With the measured wrench h in the plant and the controller, ẍ = ẍ_d + M_d⁻¹(K_D x̃̇ + K_P x̃ + h) exactly."""
    Md, Kd, Kp = np.diag([5.0, 6.0, 7.0]), np.diag([50.0, 60.0, 70.0]), np.diag([500.0, 600.0, 700.0])
    ctl = ic.ImpedanceControl(rrr, Md, Kd, Kp)
    q = Q0 + rng.normal(size=3) * 0.1
    v = rng.normal(size=3)
    h = np.array([3.0, -2.0, 40.0, 0.0, 0.0, 0.0])
    ref = PoseReference(kin.fk(rrr, q)[:3, 3] + [0.01, 0.02, -0.03], np.array([0.1, 0.0, -0.1]),
                        np.array([0.5, -0.5, 1.0]))
    tau = ctl(0.0, State(q, v, h), ref)
    J = kin.jacobian(rrr, q)
    qdd = dyn.forward_dynamics(rrr, q, v, tau + J.T @ h)        # B q̈ + n = τ + Jᵀ h
    xdd = J[:3] @ qdd + kin.jdot_v(rrr, q, v)[:3]
    e = ref.x - kin.fk(rrr, q)[:3, 3]
    ed = ref.xd - J[:3] @ v
    expected = ref.xdd + np.linalg.solve(Md, Kd @ ed + Kp @ e + h[:3])
    np.testing.assert_allclose(xdd, expected, rtol=1e-9, atol=1e-9)


def test_impedance_free_step_matches_the_impedance(rrr):
    """Free space: M_d x̃̈ + K_D x̃̇ + K_P x̃ = 0 (ζ = 0.7); Richardson over dt, dt/2 removes the hold's O(dt)."""
    md, kp, zeta = 10.0, 1000.0, 0.7
    kd = 2 * zeta * math.sqrt(kp * md)
    wn = math.sqrt(kp / md)
    wd = wn * math.sqrt(1 - zeta**2)
    step = np.array([0.01, -0.01, 0.01])
    ref = pose_setpoint(kin.fk(rrr, Q0)[:3, 3] + step)
    errs = []
    for dt in (1e-3, 5e-4):
        res = simulate(Plant(rrr), ic.ImpedanceControl(rrr, md, kd, kp), q0=Q0, reference=ref, t_final=1.0, dt=dt)
        errs.append(ref.x - res.x[:, :3])
    t = np.arange(errs[0].shape[0]) * 1e-3
    env_t = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    analytic = step[None, :] * env_t[:, None]
    assert np.max(np.abs(2 * errs[1][::2] - errs[0] - analytic)) < 1e-6
    assert np.min(errs[0][:, 0]) < -0.04 * step[0]  # the underdamped overshoot of ζ = 0.7 (4.6 %) is there


@pytest.mark.parametrize("ke, kp", [(1e5, 1e3), (1e2, 1e4)], ids=["ke>>kp", "ke<<kp"])
def test_impedance_contact_equilibrium(rrr, ke, kp):
    md = 10.0
    surface = env.PlanarSurface(ke, rest=2.6)
    x_d = _target(rrr)
    choice = env.plan_contact_steps(rrr, Q0 + [0, 0, -0.2], surface, 1e-3)
    ctl = ic.ImpedanceControl(rrr, md, 2 * math.sqrt(kp * md), kp)
    res = simulate(Plant(rrr, environment=surface), ctl, q0=Q0, reference=pose_setpoint(x_d), t_final=3.0, dt=1e-3,
                   substeps=choice.substeps)
    assert res.status == "ok"
    z_eq = (kp * x_d[2] + ke * 2.6) / (kp + ke)
    assert abs(res.x[-1, 2] - z_eq) < 1e-4
    np.testing.assert_allclose(res.x[-1, :2], x_d[:2], atol=1e-4)


def test_external_torque_is_jt_h(rrr, rng):
    """τ_ext = Jᵀ h: the plant with the wrench on the ee accelerates as with Jᵀ h added at the joints."""
    q, v, tau = rrr.random_q(rng, 0.1), rng.normal(size=3), rng.normal(size=3) * 10
    h = np.array([5.0, -3.0, 20.0, 1.0, 2.0, -1.0])
    plant = Plant(rrr, external_wrench=lambda t: h)
    a_plant = plant.acceleration(0.0, q, v, tau)
    a_joint = dyn.forward_dynamics(rrr, q, v, tau + kin.jacobian(rrr, q).T @ h)
    np.testing.assert_allclose(a_plant, a_joint, rtol=1e-9, atol=1e-9)
    from acs.dynamics import joint_wrench_torques as joint_wrench

    np.testing.assert_allclose(joint_wrench(rrr, q[None, :], h[None, :])[0], kin.jacobian(rrr, q).T @ h, rtol=1e-12)


def _force_setup(rrr, ke=1e4):
    x0 = kin.fk(rrr, Q0)[:3, 3]
    surface = env.PlanarSurface(ke, rest=float(x0[2]) - 0.05)
    md, wn = 10.0, 10.0
    return x0, surface, md, md * wn**2, 2 * md * wn, 0.2 / ke, 4.0 / ke


@pytest.mark.slow  # ~3 s of CPU time
def test_force_control_with_inner_position_loop_regulates_the_force(rrr):
    x0, surface, md, kp, kd, kf, ki = _force_setup(rrr)
    h_d = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
    ctl = ic.ForceControlInnerPosition(rrr, md, kd, kp, kf, ki, force_rows=(2,))
    res = simulate(Plant(rrr, environment=surface), ctl, q0=Q0,
                   reference=PoseReference(x0, np.zeros(3), np.zeros(3), h_d), t_final=5.0, dt=1e-3)
    assert res.status == "ok"
    assert abs(res.wrench[-1, 2] - 100.0) < 0.01 * 100.0
    assert res.x[-1, 2] == pytest.approx(surface.rest - 100.0 / 1e4, abs=1e-5)   # f = k_e δ
    np.testing.assert_allclose(res.x[-1, :2], x0[:2], atol=1e-6)                 # nothing pushes sideways
    assert res.wrench[0, 2] == 0.0                                               # started without contact


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_parallel_force_position_tracks_along_the_surface(rrr):
    from acs.experiments.interaction import PiecewiseTaskPath

    x0, surface, md, kp, kd, kf, ki = _force_setup(rrr)
    h_d = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
    x_c = np.array([x0[0], x0[1], surface.rest])
    x_e = x_c + np.array([0.3, -0.4, 0.0])
    ref = PiecewiseTaskPath([x0, x_c, x_e], [(0.0, 1.0), (1.5, 3.5)], force=h_d)
    ctl = ic.ParallelForcePosition(rrr, md, kd, kp, kf, ki, force_rows=(2,))
    res = simulate(Plant(rrr, environment=surface), ctl, q0=Q0, reference=ref, t_final=5.0, dt=1e-3)
    assert res.status == "ok"
    assert abs(res.wrench[-1, 2] - 100.0) < 0.01 * 100.0
    np.testing.assert_allclose(res.x[-1, :2], x_e[:2], atol=1e-5)
    sliding = (res.t > 2.0) & (res.t < 3.5)
    assert np.all(res.wrench[sliding, 2] > 50.0)                          # in contact while sliding
    assert np.max(np.abs(res.x_ref[sliding, :2] - res.x[sliding, :2])) < 1e-3


def test_force_gains_and_rows_are_checked(rrr):
    with pytest.raises(InputValueError):
        ic.ParallelForcePosition(rrr, 1.0, 1.0, 1.0, -1.0, 1.0)
    with pytest.raises(InputValueError):
        ic.ParallelForcePosition(rrr, 1.0, 1.0, 1.0, 1.0, 1.0, force_rows=(4,))
    with pytest.raises(InputValueError, match="positive definite"):
        ic.ImpedanceControl(rrr, 0.0, 1.0, 1.0)


def _own_continuous_force_loop(t_end=6.0, md=10.0, wn=10.0, ke=1e4, h_d=100.0, z0=3.0, gap=0.05):
    """hw13's z row without the hold, written here: M_d z̈ + K_D ż + K_P (z − z_ref) = 0, z_ref = z₀ − (K_F e + K_I ∫e),
    e = f_d − k_e max(0, z_r − z), k_e K_F = 0.2, k_e K_I = 4 /s; a fine fixed-step RK4 (1e-4 s)."""
    kp, kd, kf, ki, zr = md * wn**2, 2 * md * wn, 0.2 / ke, 4.0 / ke, z0 - gap

    def f(s):
        z, zd, integ = s
        e = h_d - ke * max(0.0, zr - z)
        return np.array([zd, (-kd * zd + kp * (z0 - (kf * e + ki * integ) - z)) / md, e])

    h = 1e-4
    n = int(round(t_end / h))
    s = np.array([z0, 0.0, 0.0])
    force = np.empty(n + 1)
    for k in range(n + 1):
        force[k] = ke * max(0.0, zr - s[0])
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = np.arange(n + 1) * h
    outside = np.flatnonzero(np.abs(force - h_d) / h_d > 0.01)
    return t, force, float(t[outside[-1] + 1])


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_hw13_force_settling_time_depends_on_the_zero_order_hold():
    """hw13 (rrr, full length): 'within 1 % from 2.92 s' holds with the torque held over dt = 1 ms;
    the same law in continuous time settles at 2.40 s (own RK4 of the reduced loop)."""
    import warnings

    from acs import experiments
    from acs.experiments import Options

    t_c, f_c, ts_c = _own_continuous_force_loop()
    assert ts_c == pytest.approx(2.398, abs=2e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        full = experiments.get("hw13").run("rrr", Options(quick=False, plots=False, extra={}))
        quick = experiments.get("hw13").run("rrr", Options(quick=True, plots=False, extra={}))
    m = full.metrics
    assert m["dt"] == 1e-3 and m["force_settling_1pct"] == pytest.approx(2.92, abs=1e-9)          # with the hold
    assert m["force_settling_1pct_continuous"] == pytest.approx(ts_c, abs=2e-3)                 # without
    # the simulated force converges to the continuous one: the difference halves with dt (first order)
    res = full.results["hw13"]
    f_own = np.interp(res.t, t_c, f_c)
    d1 = float(np.max(np.abs(res.wrench[:, 2] - f_own)))
    rq = quick.results["hw13"]
    d2 = float(np.max(np.abs(rq.wrench[:, 2] - np.interp(rq.t, t_c, f_c))))
    assert quick.metrics["dt"] == 2e-3 and 1.6 < d2 / d1 < 2.4
    assert m["max_force_difference_zoh_vs_continuous"] == pytest.approx(d1, rel=2e-2)
    # why the settling time jumps: the post-overshoot dip is below 99 N with the hold, above it without
    assert m["undershoot_min_force_zoh"] < 99.0 < m["undershoot_min_force_continuous"]
    assert "continuous time" in full.text and "depends on the hold" in full.text
