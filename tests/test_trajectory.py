"""Trajectory generators: closed forms, boundary conditions, derivatives, seed 002's table, limits."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import acs.trajectory as tr
from acs.control.base import PoseReference, Reference
from acs.errors import AcsError, DimensionError, InputValueError
from acs.experiments import published
from acs.robot import load


def _seed002():
    d = published()["002_irb1600"]["joint_space_inverse_dynamics"]
    return np.array(d["q_initial"]), np.array(d["q_final"]), float(d["T"]), np.array(d["quintic_coefficients"]["rows"])


def _numeric_derivative(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


# ----------------------------------------------------------------------------- seed 002's quintic


def test_quintic_table_of_seed002_within_input_rounding():
    """With the printed (4-decimal) q's, each coefficient is off by at most its sensitivity to
    the inputs' rounding (|∂a_k/∂Δ| · 1e-4) plus the table's own rounding (0.5e-4)."""
    q0, qf, T, pub = _seed002()
    c = tr.quintic_coefficients(q0, qf, T)
    assert c.shape == (6, 6)
    np.testing.assert_allclose(c[:, 0], pub[:, 0], atol=0.5e-4, rtol=0)
    np.testing.assert_array_equal(c[:, 1:3], 0.0)
    sensitivity = np.array([10.0, 15.0, 6.0]) / np.array([T**3, T**4, T**5])
    bound = sensitivity * 1e-4 + 0.5e-4
    assert np.all(np.abs(c[:, 3:] - pub[:, 3:]) <= bound)


def test_quintic_table_of_seed002_to_its_printed_digits():
    """The report's q's are rounded to 1e-4; the Δ it used is pinned by its own a3, a4, a5.
    Intersect the three intervals that the printed a3, a4, a5 allow for Δ: it is non-empty,
    lies within the q's rounding (|Δ − (qf − q0)| ≤ 1e-4), and the table computed from it,
    rounded to 4 decimals, *is* the printed table."""
    q0, qf, T, pub = _seed002()
    h = 0.5e-4
    lo = np.max(np.column_stack([(pub[:, 3] - h) * T**3 / 10, -(pub[:, 4] + h) * T**4 / 15,
                                 (pub[:, 5] - h) * T**5 / 6]), axis=1)
    hi = np.min(np.column_stack([(pub[:, 3] + h) * T**3 / 10, -(pub[:, 4] - h) * T**4 / 15,
                                 (pub[:, 5] + h) * T**5 / 6]), axis=1)
    assert np.all(hi > lo)
    delta = 0.5 * (lo + hi)
    assert np.all(np.abs(delta - (qf - q0)) <= 1e-4)
    c = tr.quintic_coefficients(q0, q0 + delta, T)
    np.testing.assert_array_equal(np.round(c, 4) + 0.0, pub)


def test_quintic_of_seed002_warns_on_j1_with_minimum_duration():
    q0, qf, T, _ = _seed002()
    robot = load("irb1600")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = tr.quintic(q0, qf, T, robot=robot)
    vel = [w for w in caught if issubclass(w.category, tr.VelocityLimitWarning)]
    assert len(vel) == 1
    msg = str(vel[0].message)
    assert "J1" in msg and "J2" not in msg and "J6" not in msg
    expected = 15.0 / 8.0 * abs(qf[0] - q0[0]) / robot.velocity_limit[0]  # 1.875 |Δ1| / (π rad/s)
    assert traj.t_min == pytest.approx(expected, rel=1e-12)
    assert f"{expected:.4f}" in msg
    # the planned J1 speed at mid-motion is the peak 15Δ/(8T)
    assert traj(0.5).v[0] == pytest.approx(15 / 8 * (qf[0] - q0[0]) / T, rel=1e-12)
    # its final J3 (2.1561) is outside J3's range on acs's model (the report's zeros/signs are unknown): also warned
    assert any("joint 3" in str(w.message) for w in caught)
    # at the minimum duration no velocity warning remains
    with warnings.catch_warnings():
        warnings.simplefilter("error", tr.VelocityLimitWarning)
        warnings.simplefilter("ignore", UserWarning)
        tr.quintic(q0, qf, traj.t_min * (1 + 1e-9), robot=robot)


# ----------------------------------------------------------------------------- polynomials


@pytest.mark.parametrize("maker", [tr.cubic, tr.quintic])
def test_rest_to_rest_boundary_and_derivatives(maker, rng):
    q0, qf = rng.normal(size=4), rng.normal(size=4)
    T, t0 = 1.7, 0.3
    traj = maker(q0, qf, T, t0=t0)
    start, end = traj(t0), traj(t0 + T)
    np.testing.assert_allclose(start.q, q0, atol=1e-14)
    np.testing.assert_allclose(end.q, qf, atol=1e-12)
    np.testing.assert_allclose(start.v, 0.0, atol=1e-14)
    np.testing.assert_allclose(end.v, 0.0, atol=1e-12)
    # held outside the interval
    np.testing.assert_allclose(traj(-1.0).q, q0, atol=0)
    np.testing.assert_allclose(traj(10.0).q, qf, atol=1e-12)
    np.testing.assert_array_equal(traj(10.0).v, 0.0)
    # v and a are the derivatives of q and v
    ts = np.linspace(t0 + 0.05, t0 + T - 0.05, 7)
    q, v, a = traj.sample(ts)

    def qf_(t):
        return traj.sample(t)[0]

    def vf_(t):
        return traj.sample(t)[1]

    np.testing.assert_allclose(v, _numeric_derivative(qf_, ts), rtol=0, atol=1e-7)
    np.testing.assert_allclose(a, _numeric_derivative(vf_, ts), rtol=0, atol=1e-6)
    # the scalar call agrees with the vectorised sample
    r = traj(float(ts[3]))
    np.testing.assert_allclose(r.q, q[3], atol=1e-14)
    np.testing.assert_allclose(r.a, a[3], atol=1e-12)


def test_quintic_rest_accelerations_zero_and_closed_form(rng):
    q0, qf = rng.normal(size=3), rng.normal(size=3)
    T = 2.5
    c = tr.quintic_coefficients(q0, qf, T)
    d = qf - q0
    np.testing.assert_allclose(c[:, 3:], np.column_stack([10 * d / T**3, -15 * d / T**4, 6 * d / T**5]), rtol=1e-13)
    traj = tr.quintic(q0, qf, T)
    np.testing.assert_allclose(traj(0.0).a, 0.0, atol=1e-13)
    np.testing.assert_allclose(traj(T).a, 0.0, atol=1e-12)


def test_quintic_general_boundary_conditions(rng):
    q0, qf, v0, vf, a0, af = (rng.normal(size=2) for _ in range(6))
    T = 0.8
    traj = tr.quintic(q0, qf, T, v0=v0, vf=vf, a0=a0, af=af)
    for t, q, v, a in ((0.0, q0, v0, a0), (T, qf, vf, af)):
        r = traj(t)
        np.testing.assert_allclose(r.q, q, atol=1e-12)
        np.testing.assert_allclose(r.v, v, atol=1e-12)
        np.testing.assert_allclose(r.a, a, atol=1e-10)


def test_cubic_peak_speed_and_limit_warning():
    traj = tr.cubic([0.0, 0.0], [2.0, -1.0], 2.0)
    np.testing.assert_allclose(traj(1.0).v, [1.5, -0.75], rtol=1e-13)  # 1.5 Δ / T
    with pytest.warns(tr.VelocityLimitWarning, match="J1 .*minimum feasible duration is 3.0000 s"):
        t = tr.cubic([0.0, 0.0], [2.0, -1.0], 2.0, v_max=[1.0, 1.0])
    assert t.t_min == pytest.approx(3.0)


def test_trapezoidal_profile(rng):
    q0, qf = np.array([0.0, 1.0]), np.array([3.0, -1.0])
    T, blend = 3.0, 0.25
    traj = tr.trapezoidal(q0, qf, T, blend=blend)
    tb = blend * T
    vc = (qf - q0) / (T - tb)
    np.testing.assert_allclose(traj(T / 2).v, vc, rtol=1e-13)
    np.testing.assert_allclose(traj(0.1).a, vc / tb, rtol=1e-13)
    np.testing.assert_allclose(traj(T - 0.1).a, -vc / tb, rtol=1e-13)
    np.testing.assert_allclose(traj(T).q, qf, atol=1e-13)
    np.testing.assert_allclose(traj(T).v, 0.0, atol=1e-13)
    # position is the integral of velocity (trapezoid rule on a fine grid)
    ts = np.linspace(0, T, 30001)
    q, v, _ = traj.sample(ts)
    integral = q0 + np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(ts)[:, None], axis=0)
    np.testing.assert_allclose(integral, qf, atol=1e-6)
    assert np.diff(q[:, 0]).min() >= 0 and np.diff(q[:, 1]).max() <= 0  # monotone
    with pytest.warns(tr.VelocityLimitWarning, match="minimum feasible duration is 3.0000 s"):
        tr.trapezoidal([0.0], [1.5], 1.5, blend=0.5, v_max=1.0)  # triangular: peak 2Δ/T


# ----------------------------------------------------------------------------- periodic


def test_sinusoid_closed_form():
    traj = tr.sinusoid([0.5, 1.0], [2.0, 3.0], offset=[0.1, -0.2], phase=[0.0, 0.3])
    t = 0.7
    r = traj(t)
    A, w, off, ph = np.array([0.5, 1.0]), np.array([2.0, 3.0]), np.array([0.1, -0.2]), np.array([0.0, 0.3])
    np.testing.assert_allclose(r.q, off + A * np.sin(w * t + ph), rtol=1e-15)
    np.testing.assert_allclose(r.v, A * w * np.cos(w * t + ph), rtol=1e-15)
    np.testing.assert_allclose(r.a, -A * w**2 * np.sin(w * t + ph), rtol=1e-15)
    assert tr.sinusoid(1.0, 2.0, n=3)(0.1).q.shape == (3,)


def test_square_wave_acceleration_integrates_exactly():
    A, P = 2.0, 1.5
    traj = tr.square_wave_acceleration(A, P, q0=0.3)
    ts = np.linspace(0.0, 4 * P, 4 * 3000 + 1)
    q, v, a = traj.sample(ts)
    # acceleration is ±A, + on the first half-period
    assert set(np.unique(a)) == {-A, A}
    assert np.all(a[(ts % P) < 0.49 * P] == A)
    # periodic and bounded: q in q0 ± A P²/32, v in ±A P/4
    assert q.max() == pytest.approx(0.3 + A * P**2 / 32, abs=1e-7)
    assert q.min() == pytest.approx(0.3 - A * P**2 / 32, abs=1e-7)
    assert np.abs(v).max() == pytest.approx(A * P / 4, abs=1e-12)
    np.testing.assert_allclose(traj(3 * P + 0.2).q, traj(0.2).q, atol=1e-12)
    # v is the exact integral of a and q of v: central differences are exact on parabolas, so
    # away from the switches they reproduce v and a to rounding
    h = ts[1] - ts[0]
    inner = np.arange(1, ts.size - 1)
    phase = ts[inner] % (P / 2)
    away = (phase > 1.5 * h) & (phase < P / 2 - 1.5 * h)
    dq = (q[inner + 1] - q[inner - 1]) / (2 * h)
    dv = (v[inner + 1] - v[inner - 1]) / (2 * h)
    np.testing.assert_allclose(dq[away], v[inner][away], atol=1e-9)
    np.testing.assert_allclose(dv[away], a[inner][away], atol=1e-9)
    # q and v are continuous across the switches (steps of one grid interval only)
    assert np.abs(np.diff(v[:, 0])).max() <= A * h * (1 + 1e-9)
    assert np.abs(np.diff(q[:, 0])).max() <= A * P / 4 * h * (1 + 1e-6)


def test_square_wave_with_given_initial_velocity_drifts():
    A, P = 1.0, 2.0
    traj = tr.square_wave_acceleration(A, P, v0=0.0)
    # per period the position advances by v0 P + A P²/4
    np.testing.assert_allclose(traj(3 * P).q - traj(2 * P).q, A * P**2 / 4, rtol=1e-12)
    np.testing.assert_allclose(traj(P).v, 0.0, atol=1e-12)


def test_step_and_constant():
    s = tr.step([0.0, 1.0], [1.0, 2.0], 0.5)
    np.testing.assert_array_equal(s(0.49).q, [0.0, 1.0])
    np.testing.assert_array_equal(s(0.5).q, [1.0, 2.0])
    c = tr.constant([1.0, 2.0, 3.0])
    r = c(12.3)
    assert isinstance(r, Reference)
    np.testing.assert_array_equal(r.q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(r.v, 0.0)
    q, v, a = c.sample(np.arange(5.0))
    assert q.shape == v.shape == a.shape == (5, 3)


# ----------------------------------------------------------------------------- task space


def test_line_between_positions_is_straight_with_quintic_timing():
    p0, p1 = np.array([0.5, 0.0, 0.3]), np.array([0.2, 0.4, 0.6])
    traj = tr.line(p0, p1, 2.0, t0=1.0)
    r = traj(2.0)  # mid-way
    assert isinstance(r, PoseReference)
    np.testing.assert_allclose(r.x, 0.5 * (p0 + p1), atol=1e-15)
    np.testing.assert_allclose(r.xd, 15 / 8 * (p1 - p0) / 2.0, rtol=1e-13)
    ts = np.linspace(0.0, 4.0, 41)
    x, xd, _ = traj.sample(ts)
    # every point lies on the segment
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    off = (x - p0) - ((x - p0) @ d)[:, None] * d
    np.testing.assert_allclose(off, 0.0, atol=1e-15)
    np.testing.assert_allclose(traj(0.0).x, p0)
    np.testing.assert_allclose(traj(3.0).x, p1, atol=1e-15)
    np.testing.assert_allclose(traj(3.0).xd, 0.0, atol=1e-15)
    np.testing.assert_allclose(xd[1:-1], _numeric_derivative(lambda t: traj.sample(t)[0], ts[1:-1]), atol=1e-8)


def test_line_between_poses_picks_nearest_angle_branch():
    from acs.kinematics import rotation_from_zyz

    x0 = np.array([0.5, 0.0, 0.3, 3.0, 0.5, 0.1])
    T1 = np.eye(4)
    T1[:3, :3] = rotation_from_zyz([-3.0, 0.6, 0.2])  # −3.0 ≡ 3.283: the short way is +0.283
    T1[:3, 3] = [0.4, 0.1, 0.3]
    traj = tr.line(x0, T1, 1.0)
    np.testing.assert_allclose(traj(1.0).x[3:], [2 * math.pi - 3.0, 0.6, 0.2], atol=1e-12)
    np.testing.assert_allclose(rotation_from_zyz(traj(1.0).x[3:]), T1[:3, :3], atol=1e-12)


def test_pose_setpoint_with_force():
    ref = tr.pose_setpoint([0.1, 0.2, 0.3], force=[0, 0, -5.0])(4.0)
    np.testing.assert_array_equal(ref.x, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(ref.xd, 0.0)
    np.testing.assert_array_equal(ref.force, [0, 0, -5.0])


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("call", [
    lambda: tr.quintic([0, 0], [1, 1], 0.0),
    lambda: tr.quintic([0, 0], [1, 1], -1.0),
    lambda: tr.cubic([0, 0], [1, 1], float("nan")),
    lambda: tr.quintic_coefficients([0, 0], [1, 1, 1], 1.0),
    lambda: tr.quintic([0, 0], [1, 1], 1.0, v0=[1, 2, 3]),
    lambda: tr.trapezoidal([0], [1], 1.0, blend=0.7),
    lambda: tr.trapezoidal([0], [1], 0.0),
    lambda: tr.sinusoid([1, 2], [1, 2, 3]),
    lambda: tr.sinusoid(1.0, 0.0),
    lambda: tr.square_wave_acceleration(1.0, 0.0),
    lambda: tr.step([0, 0], [1], 0.0),
    lambda: tr.line([0, 0, 0], [1, 1], 1.0),
    lambda: tr.line([0, 0, 0], [1, 1, 1, 0, 0, 0], 1.0),
    lambda: tr.line([0, 0, 0], [1, 1, 1], 0.0),
    lambda: tr.quintic([0, 0], [1, 1], 1.0, robot=load("rpr")),
    lambda: tr.quintic([0.0], [float("inf")], 1.0),
])
def test_bad_input_raises_acs_error(call):
    with pytest.raises(AcsError):
        call()


def test_bad_input_error_types():
    with pytest.raises(InputValueError, match="T: must be"):
        tr.quintic([0], [1], 0.0)
    with pytest.raises(DimensionError, match=r"qf: expected shape \(2,\)"):
        tr.quintic([0, 0], [1, 1, 1], 1.0)


def test_polynomial_reference_is_the_power_series_bit_for_bit():
    """traj(t) of a quintic and a cubic: Σ c_k s^k with s^k by repeated products (the same bits as the
    generic loop), a frozen Reference whose fields pass Reference's own checks."""
    import dataclasses

    rng = np.random.default_rng(7)
    q0, qf = rng.normal(size=4), rng.normal(size=4)
    for traj in (tr.quintic(q0, qf, 1.3, t0=0.2), tr.cubic(q0, qf, 1.3, t0=0.2)):
        for t in rng.uniform(0.2, 1.5, 50):
            s = t - 0.2
            powers = [1.0]
            for _ in range(traj.coeffs.shape[1] - 1):
                powers.append(powers[-1] * s)
            p = np.array(powers)
            ref = traj(t)
            assert type(ref) is Reference
            for got, c in ((ref.q, traj.coeffs), (ref.v, traj._d1_full), (ref.a, traj._d2_full)):
                assert got.tobytes() == c.dot(p).tobytes()
            checked = Reference(ref.q.copy(), ref.v.copy(), ref.a.copy())
            assert vars(ref).keys() == vars(checked).keys()
            with pytest.raises(dataclasses.FrozenInstanceError):
                ref.q = q0
