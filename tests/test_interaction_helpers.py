"""The helpers hw11–hw14 moved into the library: acs.trajectory's piecewise paths and
acs.control.interaction.continuous_force_loop, surface_equilibrium and impedance_free_response,
acs.environment.plan_contact_steps with a given substep count, each against an independent computation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acs.control.interaction import continuous_force_loop, impedance_free_response, surface_equilibrium
from acs.environment import PlanarSurface, plan_contact_steps
from acs.errors import DimensionError, InputValueError
from acs.trajectory import PiecewiseJointPath, PiecewiseTaskPath


def _s(tau: float) -> tuple[float, float, float]:
    """Rest-to-rest quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two derivatives in τ."""
    return (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
            60 * tau - 180 * tau**2 + 120 * tau**3)


def test_piecewise_joint_path_holds_waypoints_and_blends_with_quintics():
    a, b, c = np.array([0.0, 1.0]), np.array([0.5, 0.0]), np.array([-0.5, 2.0])
    path = PiecewiseJointPath([a, b, c], [(1.0, 3.0), (4.0, 5.0)])
    for t, q in ((0.0, a), (0.999, a), (3.5, b), (6.0, c)):  # before, between and after the segments: at rest
        r = path(t)
        np.testing.assert_array_equal(r.q, q)
        np.testing.assert_array_equal(r.v, 0.0)
        np.testing.assert_array_equal(r.a, 0.0)
    for t, (q0, q1, t0, T) in ((1.7, (a, b, 1.0, 2.0)), (4.25, (b, c, 4.0, 1.0))):
        s, sd, sdd = _s((t - t0) / T)
        r = path(t)
        np.testing.assert_allclose(r.q, q0 + s * (q1 - q0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.v, sd / T * (q1 - q0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.a, sdd / T**2 * (q1 - q0), rtol=0, atol=1e-12)


def test_piecewise_task_path_moves_along_lines_and_carries_the_force():
    p0, p1, p2 = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 0.8]), np.array([0.3, -0.4, 0.8])
    h_d = np.array([0.0, 0.0, 50.0, 0.0, 0.0, 0.0])
    path = PiecewiseTaskPath([p0, p1, p2], [(0.5, 1.5), (2.0, 4.0)], force=h_d)
    for t, x in ((0.0, p0), (1.8, p1), (9.0, p2)):
        r = path(t)
        np.testing.assert_allclose(r.x, x, rtol=0, atol=1e-15)
        np.testing.assert_allclose(r.xd, 0.0, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(r.force, h_d)
    s, sd, _ = _s((3.0 - 2.0) / 2.0)
    r = path(3.0)
    np.testing.assert_allclose(r.x, p1 + s * (p2 - p1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.xd, sd / 2.0 * (p2 - p1), rtol=0, atol=1e-12)
    assert PiecewiseTaskPath([p0, p1], [(0.0, 1.0)])(0.5).force is None


@pytest.mark.parametrize("path", [PiecewiseJointPath, PiecewiseTaskPath])
def test_piecewise_paths_want_one_point_more_than_segments(path):
    p = np.zeros(3)
    with pytest.raises(DimensionError, match="one more than the 2"):
        path([p, p], [(0.0, 1.0), (1.0, 2.0)])
    with pytest.raises(DimensionError, match="at least 2"):
        path([p], [])


def _rk4_force_loop(t_end, *, md, kp, kd, ke, rest, z0, h_d, kf, ki, h=1e-4):
    """The same z row written out independently: fixed-step RK4 of (z, ż, ∫e), f = k_e max(0, z_r − z)."""
    def f(s):
        z, zd, _ = s
        e = h_d - ke * max(0.0, rest - z)
        return np.array([zd, (-kd * zd + kp * (z0 - (kf * e + ki * s[2]) - z)) / md, e])

    n = int(round(t_end / h))
    s = np.array([z0, 0.0, 0.0])
    z = np.empty(n + 1)
    for k in range(n + 1):
        z[k] = s[0]
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.arange(n + 1) * h, z


def test_continuous_force_loop_against_an_own_rk4_and_the_equilibrium():
    md, wn, ke, h_d, z0 = 10.0, 10.0, 1e4, 100.0, 3.0
    loop = dict(md=md, kp=md * wn**2, kd=2 * md * wn, ke=ke, rest=z0 - 0.05, z0=z0, h_d=h_d, kf=0.2 / ke, ki=4.0 / ke)
    t_own, z_own = _rk4_force_loop(3.0, **loop)
    t = t_own[::100]
    z, f = continuous_force_loop(de=0.0, t=t, **loop)
    np.testing.assert_allclose(z, z_own[::100], rtol=0, atol=1e-9)     # [m] (measured 2e-11)
    np.testing.assert_allclose(f, ke * np.maximum(0.0, loop["rest"] - z), rtol=0, atol=1e-12)  # f = k_e δ [N]
    assert f[0] == 0.0 and f.max() > h_d                                 # starts free, overshoots f_d
    z_end, f_end = continuous_force_loop(de=0.0, t=np.linspace(0.0, 10.0, 11), **loop)
    assert f_end[-1] == pytest.approx(h_d, abs=1e-6)                     # the PI settles on f_d …
    assert z_end[-1] == pytest.approx(loop["rest"] - h_d / ke, abs=1e-12)  # … at the penetration f_d/k_e


@pytest.mark.parametrize("side", ["below", "above"])
def test_surface_equilibrium_is_the_spring_balance(side):
    """The rest of a task spring K_P pulling to x_d against the surface: along the normal the two forces
    cancel, k_p (z_d − z) + f_z(z) = 0, i.e. z = (k_p z_d + k_e z_r)/(k_p + k_e); elsewhere x = x_d."""
    ke, rest, sign = 2e4, 0.3, 1.0 if side == "below" else -1.0
    surface = PlanarSurface(ke, rest, side=side)
    kp = np.array([300.0, 400.0, 500.0, 20.0, 30.0, 40.0])
    x_d = np.array([0.1, -0.2, rest - sign * 0.05, 0.4, 1.0, -0.3])         # 5 cm inside the material
    x = surface_equilibrium(surface, kp, x_d)
    z = (kp[2] * x_d[2] + ke * rest) / (kp[2] + ke)
    np.testing.assert_allclose(x, [*x_d[:2], z, *x_d[3:]], rtol=0, atol=1e-15)
    assert kp[2] * (x_d[2] - x[2]) + surface.force(x[:3])[2] == pytest.approx(0.0, abs=1e-10)   # [N]
    assert sign * (rest - x[2]) == pytest.approx(0.05 * kp[2] / (kp[2] + ke), abs=1e-15)      # the penetration
    assert surface_equilibrium(surface, kp[:3], x_d[:3])[2] == x[2]         # a position task: the same z
    x_free = x_d.copy()
    x_free[2] = rest + sign * 0.01                                           # outside: no contact, x = x_d
    np.testing.assert_array_equal(surface_equilibrium(surface, kp, x_free), x_free)
    with pytest.raises(DimensionError):
        surface_equilibrium(surface, kp, x_d[:2])


def test_plan_contact_steps_takes_a_given_substep_count_and_warns_when_too_large(rrr):
    q = np.array([0.0, np.pi / 2, -np.pi / 2 - 0.12])
    surface = PlanarSurface(1e6, 0.0)
    plan = plan_contact_steps(rrr, q, surface, 2e-3)
    assert plan.substeps == math.ceil(2e-3 / plan.h_safe - 1e-9) > 2          # the fewest with dt/s ≤ h_safe
    more = plan_contact_steps(rrr, q, surface, 2e-3, substeps=plan.substeps + 3)
    assert (more.substeps, more.h) == (plan.substeps + 3, 2e-3 / (plan.substeps + 3))
    assert (more.h_safe, more.mass, more.omega) == (plan.h_safe, plan.mass, plan.omega)
    with pytest.warns(UserWarning, match=f"use a step ≤ {plan.h_safe:.3g} s"):
        few = plan_contact_steps(rrr, q, surface, 2e-3, substeps=2)
    assert (few.substeps, few.h) == (2, 1e-3)


@pytest.mark.parametrize("zeta", [0.7, 1.0, 1.5])
def test_impedance_free_response_solves_the_impedance_ode(zeta):
    """Each row of the released impedance m_d x̃̈ + k_d x̃̇ + k_p x̃ = 0, k_d = 2ζ√(k_p m_d), solved by solve_ivp."""
    from scipy.integrate import solve_ivp

    md, kp, e0 = np.array([2.0, 0.5, 4.0]), np.array([200.0, 8.0, 50.0]), np.array([0.01, -0.2, 0.0])
    t = np.linspace(0.0, 2.0, 201)
    got = impedance_free_response(md, kp, zeta, e0, t)
    assert got.shape == (201, 3)
    for i in range(3):
        kd = 2 * zeta * math.sqrt(kp[i] * md[i])
        sol = solve_ivp(lambda _t, s, i=i, kd=kd: [s[1], -(kd * s[1] + kp[i] * s[0]) / md[i]], (0.0, 2.0),
                        [e0[i], 0.0], t_eval=t, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(got[:, i], sol.y[0], rtol=0, atol=1e-10)     # [m] or [rad]
    np.testing.assert_array_equal(got[0], e0)
    with pytest.raises(InputValueError):
        impedance_free_response(md, -kp, zeta, e0, t)
