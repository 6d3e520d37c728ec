"""Joint ranges judged as a revolute joint is: a pose ``q`` is inside when some ``q + 2πk`` is (the angles
are one pose), a continuous path ``q(t)`` is inside only if it stays in one turn of the range (a joint
with a limited range cannot wrap). Checked against a brute force over the turns k, the IRB1600's
J3 (−245° … +65°), a quintic whose crossing time is solved for, and prismatic and unlimited joints."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

import acs
from acs import trajectory as tr
from acs.robot import nearest_turn, path_in_limits
from acs.sim import LimitViolations

TWO_PI = 2 * math.pi


def _brute_force_excess(robot, q):
    """min over k ∈ [−6, 6] of max(0, lower − q', q' − upper), q' = q + 2πk, for the revolute joints with
    finite limits; k = 0 only for the others."""
    lo, hi = robot.lower, robot.upper
    out = np.empty(len(q))
    for i, qi in enumerate(q):
        ks = range(-6, 7) if robot.joint_types[i] == "revolute" and abs(lo[i]) < 1e10 and abs(hi[i]) < 1e10 else [0]
        out[i] = min(max(0.0, lo[i] - (qi + TWO_PI * k), (qi + TWO_PI * k) - hi[i]) for k in ks)
    return out


def test_irb1600_j3_is_judged_modulo_two_pi(irb1600):
    lo, hi = irb1600.lower[2], irb1600.upper[2]
    assert lo == pytest.approx(math.radians(-245), abs=1e-9) and hi == pytest.approx(math.radians(65), abs=1e-9)
    q = np.zeros(6)
    q[2] = 2.1561                                  # seed 002's q_f[2]: 2.1561 − 2π = −4.1271 ∈ [−4.2761, 1.1345]
    assert irb1600.within_limits(q, tol=0.0).all()
    np.testing.assert_array_equal(irb1600.limit_excess(q), np.zeros(6))
    assert irb1600.in_limits(q)[2] == pytest.approx(2.1561 - TWO_PI, abs=1e-15)
    q[2] = math.pi                                 # seed002_ijc's J3 = π: −π is inside
    assert irb1600.within_limits(q, tol=0.0)[2]
    q[2] = 2.0                                     # 2.0 − 2π = −4.2832: 6.9 mrad below −245°, nearer than +65°
    assert irb1600.limit_excess(q)[2] == pytest.approx(lo - (2.0 - TWO_PI), abs=1e-12)
    assert not irb1600.within_limits(q)[2]
    q[1] = math.pi                                 # J2 ∈ [−90°, 120°]: π is 60° above, −π 90° below
    assert irb1600.limit_excess(q)[1] == pytest.approx(math.pi - math.radians(120), abs=1e-12)


def test_limit_excess_equals_a_brute_force_over_the_turns(irb1600, rpr, rng):
    for robot in (irb1600, rpr):
        span = np.where(np.abs(robot.lower) < 1e10, robot.upper - robot.lower, TWO_PI)
        for _ in range(200):
            q = robot.lower + (rng.random(robot.nq) * 3.0 - 1.0) * span + rng.integers(-2, 3, robot.nq) * TWO_PI
            np.testing.assert_allclose(robot.limit_excess(q), _brute_force_excess(robot, q), rtol=0, atol=1e-12)
            q_in = robot.in_limits(q)
            turns = (q_in - q) / TWO_PI
            np.testing.assert_allclose(turns, np.round(turns), rtol=0, atol=1e-9)   # a whole number of turns
            np.testing.assert_allclose(np.maximum(0, np.maximum(robot.lower - q_in, q_in - robot.upper)),
                                       robot.limit_excess(q), rtol=0, atol=1e-12)


def test_prismatic_and_unlimited_joints_do_not_wrap(rpr, tmp_path):
    assert rpr.joint_types[1] == "prismatic" and not rpr.wraps[1]
    q = 0.5 * (rpr.lower + rpr.upper)
    q[1] = rpr.upper[1] + TWO_PI - 1e-3           # a turn of a prismatic joint is no configuration of it
    assert rpr.limit_excess(q)[1] == pytest.approx(TWO_PI - 1e-3, abs=1e-12)
    # the IRB1600's J6 spans ±400° (wider than 2π): any angle has a turn inside, the smallest |k| is taken
    irb = acs.load("irb1600")
    q6 = np.zeros(6)
    q6[5] = 20.0
    assert irb.limit_excess(q6)[5] == 0.0
    assert irb.in_limits(q6)[5] == pytest.approx(20.0 - 3 * TWO_PI, abs=1e-12)  # 20 − 4π = 7.43 > 6.98
    q6[5] = 6.0                                   # inside as it is: unchanged
    assert irb.in_limits(q6)[5] == 6.0
    # infinite limits: no turn at all
    w = np.array([True, False])
    np.testing.assert_array_equal(nearest_turn([9.0, 9.0], [-np.inf, 0.0], [np.inf, 1.0], w), [9.0, 9.0])


def test_a_path_stays_in_one_turn(irb1600):
    lo, hi = irb1600.lower, irb1600.upper
    t = np.linspace(0.0, 1.0, 101)
    Q = np.zeros((t.size, 6))
    V = np.zeros_like(Q)
    # from 2.1561 (= −4.1271 inside) on to 2.5 (= −3.7832): inside all along, in the turn k = −1
    Q[:, 2] = 2.1561 + (2.5 - 2.1561) * t
    viol = LimitViolations.from_log(t, Q, V, lo, hi, irb1600.velocity_limit, wraps=irb1600.wraps)
    assert not viol.any()
    np.testing.assert_allclose(path_in_limits(Q, lo, hi, irb1600.wraps)[:, 2], Q[:, 2] - TWO_PI, atol=1e-15)
    # from 0 to 2.1561: the path crosses +65° (no turn keeps it inside), first beyond at the sample after
    # t* = 1.1345 / 2.1561, and goes 2.1561 − 1.1345 beyond
    Q[:, 2] = 2.1561 * t
    viol = LimitViolations.from_log(t, Q, V, lo, hi, irb1600.velocity_limit, wraps=irb1600.wraps)
    assert viol.position_joints == [2] and viol.side[2] == 1
    t_star = hi[2] / 2.1561
    assert viol.position_time[2] == pytest.approx(math.ceil(t_star / 0.01) * 0.01, abs=1e-12)
    assert viol.position_excess[2] == pytest.approx(2.1561 - hi[2], abs=1e-12)


@pytest.mark.filterwarnings("ignore::acs.sim.StepSizeWarning")  # a still arm: the energy scale is ~0
def test_simulate_judges_the_run_in_the_turn_of_its_start(irb1600):
    """A held pose whose J3 = 2.1561 (−4.1271 in its range): no violation of a still arm."""
    from acs.control.joint import PDGravity, decoupled_pd_gains
    from acs.sim import JointLimitWarning, Plant, simulate

    q0 = np.array([0.1, 0.2, 2.1561, 0.0, 0.3, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", JointLimitWarning)
        res = simulate(Plant(irb1600), PDGravity(irb1600, *decoupled_pd_gains(irb1600, q0, 5.0)), q0=q0,
                       reference=tr.constant(q0), t_final=0.05, dt=1e-3)
    np.testing.assert_allclose(res.q[-1], q0, atol=1e-9)
    assert not res.violations.any() and res.metrics["limit_violations"] == 0


def test_a_planned_quintic_that_crosses_plus_65_degrees_warns_with_the_crossing_time(irb1600):
    """Seed 002's printed q_i → q_f: J3 goes from 1.0618 to 2.1561 over T = 1 s; it leaves the range where
    q0 + Δ (10τ³ − 15τ⁴ + 6τ⁵) = 65° (solved here by Brent's method), though 2.1561 − 2π is inside."""
    q_i = np.array([2.1845, -0.5092, 1.0618, 0.1590, 0.3621, -1.0926])
    q_f = np.array([-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tr.quintic(q_i, q_f, 1.0, robot=irb1600)
    path = [w.message for w in caught if isinstance(w.message, tr.PathLimitWarning)]
    assert [p.joint for p in path] == [2]
    d = q_f[2] - q_i[2]
    t_star = brentq(lambda s: q_i[2] + d * (10 * s**3 - 15 * s**4 + 6 * s**5) - irb1600.upper[2], 0.0, 1.0)
    t_first = math.ceil(t_star * 2000) / 2000      # the first of the 2001 samples beyond
    assert f"at t = {t_first:.4g} s" in str(path[0]) and "through the upper limit" in str(path[0])
    assert f"up to {q_f[2] - irb1600.upper[2]:.4f} rad beyond" in str(path[0])
    # the same goal reached in the other turn, from a start there: no warning
    q_i2 = q_i.copy()
    q_i2[2] = 2.5
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tr.quintic(q_i2, q_f, 1.0, robot=irb1600)
    assert not [w for w in caught if isinstance(w.message, tr.PathLimitWarning)]
    assert not [w for w in caught if "limits" in str(w.message)]


def test_a_path_of_the_wrong_size_is_refused(rrr):
    from acs.errors import DimensionError

    with pytest.raises(DimensionError, match="trajectory has 2 joints but robot 'rrr' has 3"):
        tr.quintic([0.0, 0.0], [1.0, 1.0], 1.0, robot=rrr, v_max=[1.0, 1.0])
