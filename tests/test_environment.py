"""acs.environment: the planar spring surface, its wrench convention, and the contact step sizing."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import acs
from acs import dynamics as dyn
from acs import environment as env
from acs import kinematics as kin
from acs.errors import InputValueError


def _pose(p):
    T = np.eye(4)
    T[:3, 3] = p
    return T


def test_floor_pushes_only_when_penetrated():
    s = env.PlanarSurface(2000.0, rest=0.5)
    assert np.all(s.wrench(0.0, _pose([0.1, 0.2, 0.6]), np.zeros(6)) == 0.0)
    assert np.all(s.wrench(0.0, _pose([0.1, 0.2, 0.5]), np.zeros(6)) == 0.0)  # touching, no penetration
    h = s.wrench(0.0, _pose([0.1, 0.2, 0.49]), np.zeros(6))
    np.testing.assert_allclose(h, [0, 0, 2000.0 * 0.01, 0, 0, 0], rtol=1e-12, atol=1e-12)
    assert s.penetration([0, 0, 0.49]) == pytest.approx(0.01, rel=1e-12)
    assert s.penetration([0, 0, 0.6]) == pytest.approx(-0.1, rel=1e-12)


def test_ceiling_pushes_down():
    s = env.PlanarSurface(1000.0, rest=1.0, side="above")
    np.testing.assert_array_equal(s.normal, [0, 0, -1])
    h = s.wrench(0.0, _pose([0, 0, 1.02]), np.zeros(6))
    np.testing.assert_allclose(h[:3], [0, 0, -20.0], rtol=1e-12)
    assert np.all(s.wrench(0.0, _pose([0, 0, 0.98]), np.zeros(6)) == 0.0)


def test_damping_acts_in_contact_and_never_pulls():
    s = env.PlanarSurface(1000.0, rest=0.0, damping=50.0)
    # moving into the surface (down) at 0.1 m/s, 1 cm deep: k δ + d δ̇ = 10 + 5
    h = s.wrench(0.0, _pose([0, 0, -0.01]), np.array([0, 0, -0.1, 0, 0, 0]))
    assert h[2] == pytest.approx(15.0, rel=1e-12)
    # leaving fast: k δ + d δ̇ = 10 − 50 < 0 → clipped to 0 (a spring-dashpot surface cannot pull)
    h = s.wrench(0.0, _pose([0, 0, -0.01]), np.array([0, 0, 1.0, 0, 0, 0]))
    assert h[2] == 0.0
    # no damping force outside contact
    assert np.all(s.wrench(0.0, _pose([0, 0, 0.01]), np.array([0, 0, -1.0, 0, 0, 0])) == 0.0)


@pytest.mark.parametrize("kw", [dict(stiffness=-1.0), dict(stiffness=1.0, damping=-2.0), dict(stiffness=float("nan")),
                                dict(stiffness=1.0, side="left"), dict(stiffness="stiff")])
def test_bad_surfaces_are_refused(kw):
    with pytest.raises(InputValueError):
        env.PlanarSurface(**kw)


def test_negative_stiffness_message_names_it():
    with pytest.raises(InputValueError, match="k_e must be ≥ 0"):
        env.PlanarSurface(-5.0)


def test_equilibrium_formula():
    s = env.PlanarSurface(1e4, rest=1.0)
    # z_d inside the material: (k_p z_d + k_e z_r)/(k_p + k_e)
    assert s.equilibrium(100.0, 0.5) == pytest.approx((100 * 0.5 + 1e4 * 1.0) / (1e4 + 100), rel=1e-14)
    # z_d outside: no contact, x = x_d
    assert s.equilibrium(100.0, 1.5) == 1.5


def test_effective_mass_against_forward_dynamics(rng):
    """m_n = 1/(nᵀ J_p B⁻¹ J_pᵀ n) equals f / (n · p̈) for a force f n applied at rest (ABA)."""
    for name in ("rrr", "irb1600"):
        robot = acs.load(name)
        q = robot.random_q(rng, 0.1)
        n = np.array([0.0, 0.0, 1.0])
        m = dyn.effective_mass(robot, q, n)
        f = 7.0
        J = kin.jacobian(robot, q)
        tau = dyn.gravity(robot, q) + J[:3].T @ (f * n)
        qdd = dyn.forward_dynamics(robot, q, np.zeros(robot.nv), tau)
        a_n = n @ (J[:3] @ qdd)  # J̇ q̇ = 0 at rest
        assert m == pytest.approx(f / a_n, rel=1e-9)


def test_step_sizing():
    k, m = 1e6, 2.5
    w = env.contact_frequency(k, m)
    assert w == pytest.approx(math.sqrt(k / m), rel=1e-14)
    h = env.safe_step(k, m)
    assert h == pytest.approx(env.STEP_FRACTION["rk4"] / w, rel=1e-14)
    s = env.choose_substeps(1e-3, h)
    assert 1e-3 / s <= h < 1e-3 / (s - 1)
    assert env.choose_substeps(1e-3, math.inf) == 1
    assert env.contact_frequency(10.0, 1.0, damping=50.0) == pytest.approx(50.0)
    with pytest.raises(InputValueError):
        env.contact_frequency(1.0, 0.0)
    with pytest.raises(InputValueError):
        env.safe_step(1.0, 1.0, method="leapfrog")


def test_check_step_warns_with_the_safe_step():
    s = env.PlanarSurface(1e6)
    h_safe = env.safe_step(1e6, 2.0)
    with pytest.warns(UserWarning, match=f"use a step ≤ {h_safe:.3g} s"):
        assert env.check_step(2e-3, s, 2.0) is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert env.check_step(0.9 * h_safe, s, 2.0) is True


@pytest.mark.slow  # ~2 s of CPU time
def test_stiff_contact_stable_up_to_1e6(rrr):
    """k_e = 1e6 N/m: with the planned substeps the contact settles at the spring/PD equilibrium (rrr, PD + g)."""
    from acs.control.interaction import ComplianceControl
    from acs.sim import Plant, simulate
    from acs.trajectory import pose_setpoint as setpoint

    robot = rrr
    q0 = np.array([0.0, math.pi / 2, -math.pi / 2 - 0.12])   # ee just above the floor
    x0 = kin.fk(robot, q0)[:3, 3]
    surface = env.PlanarSurface(1e6, rest=float(x0[2]) - 0.005)
    x_d = x0 - np.array([0.0, 0.0, 0.05])
    choice = env.plan_contact_steps(robot, q0, surface, 2e-3)
    assert choice.substeps > 1 and choice.h <= choice.h_safe
    assert "substeps" in choice.describe()
    kp = 1000.0
    res = simulate(Plant(robot, environment=surface), ComplianceControl(robot, kp, 300.0), q0=q0,
                   reference=setpoint(x_d), t_final=1.5, dt=choice.dt, substeps=choice.substeps)
    assert res.status == "ok"
    assert np.all(np.isfinite(res.wrench))
    z_eq = surface.equilibrium(kp, x_d[2])
    assert abs(res.x[-1, 2] - z_eq) < 1e-5
    # the logged wrench is the spring force at the logged pose
    assert res.wrench[-1, 2] == pytest.approx(1e6 * (surface.rest - res.x[-1, 2]), rel=1e-9)
