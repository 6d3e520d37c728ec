"""``Robot.limit_excess`` (how far a configuration is beyond each joint's limits) and ``acs.ik.ik_branches``
(every branch of a target's kinematics, its limit excess and distance to a reference, and the choice
"inside the limits and nearest the reference, else nearest"), against configurations built by hand,
forward kinematics and a brute-force choice."""
from __future__ import annotations

import numpy as np
import pytest

from acs import kinematics as kin
from acs.errors import InputValueError, UnreachableError
from acs.ik import ik_branches


def test_limit_excess_of_a_configuration_built_to_cross_given_joints(irb1600):
    lo, hi = irb1600.lower, irb1600.upper
    q = 0.5 * (lo + hi)                          # mid-range: nothing beyond
    np.testing.assert_array_equal(irb1600.limit_excess(q), np.zeros(6))
    q[1] = lo[1] - 0.25                          # J2 below its lower limit by 0.25 rad
    q[4] = hi[4] + 1e-3                          # J5 above its upper limit by 1 mrad
    q[5] = hi[5]                                 # J6 on its limit: not beyond
    excess = irb1600.limit_excess(q)
    np.testing.assert_allclose(excess, [0.0, 0.25, 0.0, 0.0, 1e-3, 0.0], rtol=0, atol=1e-12)
    assert excess[5] == 0.0 and np.all(excess >= 0.0)
    # the joints beyond are exactly those within_limits(tol=0) rejects
    np.testing.assert_array_equal(excess > 0, ~irb1600.within_limits(q, tol=0.0))


def _brute_force_choice(qs, q_ref, inside):
    d = [float(np.max(np.abs(q - q_ref))) for q in qs]
    pool = [k for k in range(len(qs)) if inside[k]] or list(range(len(qs)))
    return min(pool, key=lambda k: d[k]), d


@pytest.mark.parametrize("q_true", [[0.4, 0.3, -0.2, 0.5, 0.7, -0.3], [2.0, -0.8, 0.9, -2.5, 1.2, 2.6]])
def test_ik_branches_of_the_irb1600_reproduce_the_pose_and_choose_the_nearest_inside(irb1600, q_true):
    T = kin.fk(irb1600, q_true)
    q_ref = np.array(q_true) + 0.05
    out = ik_branches(irb1600, T, q_ref, order=(0, 2, 4))
    assert len(out.branches) == out.result.n_candidates == len(out.result.solutions) + len(out.result.rejected) == 8
    qs = [b.q for b in out.branches]
    assert len({tuple(np.round(q, 6)) for q in qs}) == 8                   # eight distinct branches
    keys = [(round(q[0], 6), round(q[2], 6), round(q[4], 6)) for q in qs]
    assert keys == sorted(keys)                                           # ordered by (q1, q3, q5)
    for b in out.branches:
        Tb = kin.fk(irb1600, b.q)
        assert np.max(np.abs(Tb - T)) < 1e-9                              # each branch reproduces the pose
        # each revolute joint judged at its nearest turn q + 2πk (brute force over k)
        turned = b.q[:, None] + 2 * np.pi * np.arange(-3, 4)[None, :]
        lo, hi = irb1600.lower[:, None], irb1600.upper[:, None]
        np.testing.assert_allclose(b.excess, np.maximum(0.0, np.maximum(lo - turned, turned - hi)).min(axis=1),
                                   rtol=0, atol=1e-12)
        assert b.within_limits == bool(np.all(b.excess <= 1e-9))
        assert b.distance == pytest.approx(np.max(np.abs(b.q - q_ref)), abs=0)
    k, d = _brute_force_choice(qs, q_ref, [b.within_limits for b in out.branches])
    assert out.chosen == k
    assert out.n_within_limits == sum(b.within_limits for b in out.branches)
    if irb1600.within_limits(q_true).all():                               # the true configuration is one branch
        np.testing.assert_allclose(out.branches[out.chosen].q, q_true, atol=1e-9)
        assert d[out.chosen] == pytest.approx(0.05, abs=1e-9)


def test_ik_branches_of_an_rrr_position_in_the_default_order(rrr):
    q = np.array([0.3, 0.4, -0.6])
    p = kin.fk(rrr, q)[:3, 3]
    out = ik_branches(rrr, p, q + 0.01)
    assert len(out.branches) == out.result.n_candidates == 2             # elbow up and down
    for b in out.branches:
        assert np.max(np.abs(kin.fk(rrr, b.q)[:3, 3] - p)) < 1e-9
    keys = [tuple(round(x, 6) for x in b.q) for b in out.branches]
    assert keys == sorted(keys)                                           # default order: every joint
    k, _ = _brute_force_choice([b.q for b in out.branches], q + 0.01, [b.within_limits for b in out.branches])
    assert out.chosen == k
    np.testing.assert_allclose(out.branches[out.chosen].q, q, atol=1e-9)


def test_ik_branches_with_no_branch_inside_takes_the_nearest_and_says_why(irb1600):
    # seed 002's goal pose: every branch violates a limit (J2 beyond −90° on the nearest)
    T = kin.pose_from_position_euler((-0.5, 0.5, 0.5, np.pi / 3, np.pi / 6, np.pi / 4), "zyz")
    q_ref = np.array([-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357])
    out = ik_branches(irb1600, T, q_ref, order=(0, 2, 4))
    assert out.n_within_limits == 0 and len(out.branches) == 8
    assert out.result.reason.startswith("outside joint limits")
    d = [b.distance for b in out.branches]
    assert out.chosen == int(np.argmin(d))
    assert out.branches[out.chosen].excess[1] == pytest.approx(-np.pi / 2 - out.branches[out.chosen].q[1], abs=1e-12)


def test_ik_branches_unreachable_and_bad_order(rrr):
    with pytest.raises(UnreachableError, match="rrr IK: unreachable"):
        ik_branches(rrr, [10.0, 0.0, 0.0], np.zeros(3))
    with pytest.raises(InputValueError, match="order"):
        ik_branches(rrr, [0.5, 0.0, 0.5], np.zeros(3), order=(0, 3))
