"""Adaptive control (acs.control.adaptive): the Slotine–Li regressor against the dynamics, the law
against its formula, Lyapunov decrease, tracking, parameter convergence under persistent
excitation at the predicted rate, and the excitation of the report's sinusoid in closed form."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import jv

from acs import dynamics as dyn
from acs import trajectory as tr
from acs.control.adaptive import ArmRegressor, Excitation, Link1Regressor, SlotineLi, excitation
from acs.control.base import Reference, State
from acs.control.joint import perturbed_robot
from acs.errors import DimensionError, InputValueError
from acs.sim import Plant, simulate

KD, LAM, A, OMEGA = 100.0, 5.0, 1.0, 2.0


def _slotine_li_dynamics(robot, q, v, v_r, a_r):
    """B a_r + C(q, v) v_r + g + F v_r from acs.dynamics (Christoffel C)."""
    return (dyn.mass_matrix(robot, q) @ a_r + dyn.coriolis_matrix(robot, q, v) @ v_r + dyn.gravity(robot, q)
            + robot.damping * v_r)


@pytest.mark.parametrize("name", ["rrr", "rpr", "irb1600", "link1"])
def test_arm_regressor_times_theta_is_the_slotine_li_dynamics(robots, name, rng):
    robot = robots[name]
    reg = ArmRegressor(robot)
    theta = reg.parameters()
    assert reg.n_params == 10 * robot.nv + robot.nv
    for _ in range(5):
        q = robot.random_q(rng)
        v, v_r, a_r = rng.normal(size=(3, robot.nv)) * 2.0
        want = _slotine_li_dynamics(robot, q, v, v_r, a_r)
        got = reg(q, v, v_r, a_r) @ theta
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(want))))
        # v_r = v recovers Pinocchio's RNEA (the regressor of B a + C(q, v) v + g)
        np.testing.assert_allclose(reg(q, v, v, a_r)[:, : 10 * robot.nv] @ theta[: 10 * robot.nv],
                                   dyn.inverse_dynamics(robot, q, v, a_r), rtol=0,
                                   atol=1e-9 * max(1.0, np.max(np.abs(want))))


def test_arm_regressor_is_linear_in_the_parameters_of_another_robot(rrr, rng):
    """Same kinematics, other masses: W(q, …) θ' is the dynamics of the perturbed arm."""
    robot = rrr
    other = perturbed_robot(robot, mass_scale=[1.1, 1.3, 0.7])
    reg = ArmRegressor(robot)
    theta_other = reg.parameters(other)
    for _ in range(3):
        q = robot.random_q(rng)
        v, v_r, a_r = rng.normal(size=(3, 3))
        want = _slotine_li_dynamics(other, q, v, v_r, a_r)
        np.testing.assert_allclose(reg(q, v, v_r, a_r) @ theta_other, want, rtol=0,
                                   atol=1e-9 * max(1.0, np.max(np.abs(want))))


def test_link1_regressor(link1, rrr, rng):
    reg = Link1Regressor()
    theta = reg.parameters(link1)
    np.testing.assert_allclose(theta, [5.0, 10.0, -19.6], rtol=1e-12)  # the report's θ = (I, F, G)
    for _ in range(5):
        q, v, v_r, a_r = rng.normal(size=(4, 1)) * 2
        np.testing.assert_allclose(reg(q, v, v_r, a_r) @ theta, _slotine_li_dynamics(link1, q, v, v_r, a_r),
                                   rtol=1e-12, atol=1e-12)
    with pytest.raises(DimensionError):
        Link1Regressor.parameters(rrr)


def test_slotine_li_law_and_euler_update():
    reg = Link1Regressor()
    th0 = np.array([1.0, 2.0, -3.0])
    gamma = np.array([0.5, 1.0, 2.0])
    law = SlotineLi(reg, th0, kd=7.0, lam=3.0, gamma=gamma)
    s1, r1 = State(np.array([0.2]), np.array([0.1])), Reference(np.array([0.5]), np.array([-0.3]), np.array([1.5]))
    e, de = 0.3, -0.4
    v_r, a_r, s = -0.3 + 3 * e, 1.5 + 3 * de, de + 3 * e
    W = np.array([a_r, v_r, math.sin(0.2)])
    np.testing.assert_allclose(law(0.0, s1, r1), [W @ th0 + 7.0 * s], rtol=1e-12)
    law(0.01, s1, r1)
    np.testing.assert_allclose(law.theta_hat, th0 + 0.01 * gamma * W * s, rtol=1e-12)
    t, TH = law.theta_log
    assert TH.shape == (2, 3) and t.tolist() == [0.0, 0.01]
    law.reset()
    np.testing.assert_array_equal(law.theta_hat, th0)
    assert law.theta_log[1].shape == (0, 3)


def test_slotine_li_bad_input():
    reg = Link1Regressor()
    with pytest.raises(DimensionError):
        SlotineLi(reg, np.zeros(2), kd=1, lam=1, gamma=1)
    with pytest.raises(InputValueError):
        SlotineLi(reg, np.zeros(3), kd=1, lam=1, gamma=-1)
    with pytest.raises(InputValueError):
        SlotineLi(reg, np.zeros(3), kd=np.nan, lam=1, gamma=1)


def test_excitation_of_the_reports_sinusoid_in_closed_form():
    """q_d = A sin ωt about q = 0 (up): W = [q̈_d, q̇_d, sin q_d] and, with Bessel functions,
    <q̈²> = A²ω⁴/2, <q̇²> = A²ω²/2, <sin² q> = (1 − J0(2A))/2, <q̈ sin q> = −Aω² J1(A), others 0."""
    F = 10.0
    ref = tr.sinusoid(A, OMEGA)
    ex = excitation(Link1Regressor(), ref, t0=0.0, period=2 * math.pi / OMEGA, samples=4000, kd=KD, lam=LAM,
                    gamma=1.0, friction=[F])
    R = np.array([[A**2 * OMEGA**4 / 2, 0, -A * OMEGA**2 * jv(1, A)],
                  [0, A**2 * OMEGA**2 / 2, 0],
                  [-A * OMEGA**2 * jv(1, A), 0, (1 - jv(0, 2 * A)) / 2]]) / (KD + F)
    np.testing.assert_allclose(ex.R, R, atol=1e-9)
    # persistently exciting in theory (det > 0) but barely: the I–G block is nearly singular,
    # det ∝ (1 − J0(2A))/4 − J1(A)² = Σ_{k≥1} J_{2k+1}(A)² (the harmonics 3ω, 5ω, … of sin q_d)
    assert ex.eigenvalues.min() > 0
    assert ex.condition > 1e3
    weakest = ex.eigenvectors[:, 0]
    assert abs(weakest[1]) < 1e-6  # the slow direction mixes I and G only
    # the offset reference q_d = π/2 + A sin ωt is well conditioned (E[sin q_d] ≠ 0)
    pe = excitation(Link1Regressor(), tr.sinusoid(A, OMEGA, offset=math.pi / 2), t0=0.0,
                    period=2 * math.pi / OMEGA, kd=KD, lam=LAM, gamma=1.0, friction=[F])
    assert pe.condition < 50
    sq = excitation(Link1Regressor(), tr.square_wave_acceleration(2.0, 4.0), t0=0.0, period=4.0, kd=KD, lam=LAM,
                    gamma=1.0, friction=[F])
    assert ex.condition > 10 * sq.condition > 10 * pe.condition


def _run_link1(link1, ref, theta0, gamma, t_final, q0=0.0, dt=2e-3):
    law = SlotineLi(Link1Regressor(), theta0, kd=KD, lam=LAM, gamma=gamma)
    res = simulate(Plant(link1), law, q0=[q0], reference=ref, t_final=t_final, dt=dt, log_pose=False)
    return res, law


def test_lyapunov_function_decreases_and_tracking_error_vanishes(link1):
    """V = ½ I s² + ½ θ̃ᵀ Γ⁻¹ θ̃ is non-increasing (V̇ = −(K_D + F) s²); e → 0 although θ̂ ↛ θ."""
    theta = np.array([5.0, 10.0, -19.6])
    gamma = np.array([2.75, 11.0, 36.0])
    for theta0 in (np.zeros(3), 0.7 * theta):
        res, law = _run_link1(link1, tr.sinusoid(A, OMEGA), theta0, gamma, 20.0)
        _, TH = law.theta_log
        s = (res.v_ref - res.v)[:, 0] + LAM * (res.q_ref - res.q)[:, 0]
        V = 0.5 * 5.0 * s**2 + 0.5 * np.sum((TH - theta) ** 2 / gamma, axis=1)
        assert np.max(np.diff(V)) < 1e-5 * V[0]  # non-increasing up to the 2 ms hold (measured 5e-7)
        assert V[-1] < 0.5 * V[0]
        e = np.abs(res.q_ref - res.q)[:, 0]
        T = 2 * math.pi / OMEGA
        first, last = e[res.t <= T].max(), e[res.t >= res.t[-1] - T].max()
        assert last < 1e-3 and last < first / 50
        # the report's sinusoid does not identify θ: θ̂ stays away from it
        assert np.linalg.norm(TH[-1] - theta) / np.linalg.norm(theta) > 0.05


def test_persistent_excitation_gives_theta_hat_to_theta_at_the_predicted_rate(link1):
    """With q_d = π/2 + A sin ωt and Γ_i = ρ / R_ii the averaged error equation dθ̃/dt = −Γ R θ̃ has
    every rate equal to ρ = 0.2 1/s: measured 0.19 (within 15 %), θ̂ within 1 % of θ after 30 s."""
    theta = np.array([5.0, 10.0, -19.6])
    ref = tr.sinusoid(A, OMEGA, offset=math.pi / 2)
    T = 2 * math.pi / OMEGA
    ex1 = excitation(Link1Regressor(), ref, t0=0.0, period=T, kd=KD, lam=LAM, gamma=1.0, friction=[10.0])
    rho = 0.2
    gamma = rho / np.diag(ex1.R)
    ex = excitation(Link1Regressor(), ref, t0=0.0, period=T, kd=KD, lam=LAM, gamma=gamma, friction=[10.0])
    np.testing.assert_allclose(ex.rates, rho, rtol=0.05)  # R is nearly diagonal for this reference
    res, law = _run_link1(link1, ref, 0.7 * theta, gamma, 30.0, q0=math.pi / 2)
    t, TH = law.theta_log
    err = np.linalg.norm(TH - theta, axis=1) / np.linalg.norm(theta)
    k1, k2 = np.searchsorted(t, 5.0), np.searchsorted(t, 20.0)
    rate = -(math.log(err[k2]) - math.log(err[k1])) / (t[k2] - t[k1])
    assert abs(rate - ex.slowest_rate) < 0.15 * ex.slowest_rate
    assert err[-1] < 0.01
    assert np.abs(res.q_ref - res.q)[res.t > 25.0].max() < 2e-4


def test_arm_adaptive_tracking_error_decreases(rrr):
    robot = rrr
    reg = ArmRegressor(robot)
    theta = reg.parameters()
    q_c = np.full(3, 0.3)
    ref = tr.sinusoid(np.full(3, 0.5), 1.0 + 0.37 * np.arange(3), offset=q_c)
    kd = 10 * np.diag(dyn.mass_matrix(robot, q_c))
    ex = excitation(reg, ref, t0=0.0, period=20.0, samples=400, kd=kd, lam=5.0, gamma=1.0)
    d = np.diag(ex.R)
    law = SlotineLi(reg, 0.7 * theta, kd=kd, lam=5.0, gamma=1.0 / np.maximum(d, 1e-2 * d.max()))
    res = simulate(Plant(robot), law, q0=ref(0.0).q, v0=ref(0.0).v, reference=ref, t_final=16.0, dt=2e-3,
                   log_pose=False)
    e = np.abs(res.q_ref - res.q).max(axis=1)
    assert e[res.t >= 14.0].max() < 0.4 * e[res.t <= 2.0].max()


def test_regressor_units_name_each_parameter(rrr, rpr):
    reg1 = Link1Regressor()
    assert dict(zip(reg1.names, reg1.units)) == {"I": "kg m²", "F": "N m s", "G": "N m"}
    for robot in (rrr, rpr):
        reg = ArmRegressor(robot)
        assert len(reg.units) == len(reg.names) == reg.n_params
        unit = dict(zip(reg.names, reg.units))
        assert unit["m_1"] == "kg" and unit["mcy_2"] == "kg m" and unit["Iyz_3"] == "kg m²" and unit["Ixx_1"] == "kg m²"
    unit = dict(zip(ArmRegressor(rpr).names, ArmRegressor(rpr).units))
    assert (unit["F_1"], unit["F_2"], unit["F_3"]) == ("N m s", "N s/m", "N m s")  # the RPR's J2 is prismatic
    assert ArmRegressor(rrr, friction=False).units == ["kg", *["kg m"] * 3, *["kg m²"] * 6] * 3


def test_adaptation_gain_gives_every_parameter_the_rate_and_floors_the_weak_ones():
    """Γ_i = ρ / R_ii: the diagonal of Γ^½ R Γ^½ is ρ (so the rates, its eigenvalues, sum to p ρ), every rate
    is ρ for a diagonal R, and a floor caps the gain of the entries R_ii < floor · max R."""
    ex = excitation(Link1Regressor(), tr.sinusoid(A, OMEGA), t0=0.0, period=2 * math.pi / OMEGA, kd=KD, lam=LAM,
                    gamma=1.0, friction=[10.0])
    rho = 0.2
    gamma = ex.adaptation_gain(rho)
    S = np.sqrt(gamma)[:, None] * ex.R * np.sqrt(gamma)[None, :]
    np.testing.assert_allclose(np.diag(S), rho, rtol=1e-14, atol=0)
    ex_g = excitation(Link1Regressor(), tr.sinusoid(A, OMEGA), t0=0.0, period=2 * math.pi / OMEGA, kd=KD, lam=LAM,
                      gamma=gamma, friction=[10.0])
    assert np.sum(ex_g.rates) == pytest.approx(3 * rho, rel=1e-12)
    R = np.diag([4.0, 0.01, 1.0])
    diag = Excitation(R, *np.linalg.eigh(R), np.zeros(3))
    np.testing.assert_allclose(diag.adaptation_gain(0.5), [0.125, 50.0, 0.5], rtol=1e-15)
    np.testing.assert_allclose(diag.adaptation_gain(0.5, floor=0.1), [0.125, 0.5 / 0.4, 0.5], rtol=1e-15)
    with pytest.raises(InputValueError, match="floor"):
        diag.adaptation_gain(0.5, floor=2.0)
    with pytest.raises(InputValueError, match="rate"):
        diag.adaptation_gain(0.0)


def test_parameter_error_along_the_log(link1):
    theta = np.array([5.0, 10.0, -19.6])
    _, law = _run_link1(link1, tr.sinusoid(A, OMEGA), 0.7 * theta, np.array([2.75, 11.0, 36.0]), 2.0)
    err = law.parameter_error(theta)
    _, TH = law.theta_log
    assert err.shape == (len(TH),) and len(TH) > 100
    assert err[0] == pytest.approx(0.3, abs=1e-15)                       # θ̂(0) = 0.7 θ
    for k in (1, len(TH) // 2, len(TH) - 1):
        want = math.sqrt(sum((TH[k][i] - theta[i]) ** 2 for i in range(3))) / math.sqrt(sum(x * x for x in theta))
        assert err[k] == pytest.approx(want, rel=1e-14)
    with pytest.raises(DimensionError):
        law.parameter_error([1.0, 2.0])
