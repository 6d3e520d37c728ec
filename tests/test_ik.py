"""Inverse kinematics: round trips, solution counts, singular and unreachable targets, the reports.

Every solution is checked here by Pinocchio FK (the closed forms are derived from the DH
algebra); the expected number of solutions is computed independently from the geometry
(which shoulder branches the planar 2-link problem can reach).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import acs
from acs import kinematics as kin
from acs.errors import DimensionError, InputValueError, UnknownNameError
from acs.ik import CLOSED_FORM_TOL, IKResult, ik, ik_numeric

N_TARGETS = 100


def quiet_ik(*args, **kwargs) -> IKResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return ik(*args, **kwargs)


def pose_error(robot: acs.Robot, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Position error [m] and rotation angle of R*ᵀ R(q) [rad] (atan2 form: accurate near 0)."""
    F = kin.fk(robot, q)
    R = T[:3, :3].T @ F[:3, :3]
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    angle = math.atan2(s, 0.5 * (np.trace(R) - 1.0))
    return float(np.linalg.norm(F[:3, 3] - T[:3, 3])), angle


def contains(solutions: np.ndarray, q: np.ndarray, atol: float = 1e-7) -> bool:
    return any(np.max(np.abs(s - q)) < atol for s in solutions)


def check_solutions(robot: acs.Robot, res: IKResult, target_p: np.ndarray, T: np.ndarray | None,
                    q_ref: np.ndarray | None = None) -> None:
    """FK residuals, limits, distinctness, ordering, finite values."""
    assert res.solutions.shape == (len(res), robot.nq)
    assert np.all(np.isfinite(res.solutions))
    for s, r in zip(res.solutions, res.residuals):
        ep = np.linalg.norm(kin.fk(robot, s)[:3, 3] - target_p)
        assert ep < CLOSED_FORM_TOL
        if T is not None:
            assert max(pose_error(robot, s, T)) < CLOSED_FORM_TOL
        assert r < CLOSED_FORM_TOL
        assert np.all(robot.within_limits(s))
    for i in range(len(res)):
        for j in range(i):
            assert np.max(np.abs(res.solutions[i] - res.solutions[j])) > 1e-6
    ref = np.zeros(robot.nq) if q_ref is None else q_ref
    d = np.linalg.norm(res.solutions - ref, axis=1)
    assert np.all(np.diff(d) >= -1e-12)


# ------------------------------------------------------------------------------ RRR


def rrr_expected_count(p: np.ndarray, l1=1.0, l2=1.2, l3=2.0, l4=3.7) -> int:
    """2 per shoulder branch (r = ±√(x²+y²)) whose distance to joint 2 lies in [|l3−l4|, l3+l4]."""
    rho, h = math.hypot(p[0], p[1]), p[2] - l1
    n = 0
    for r in (rho, -rho):
        d = math.hypot(r - l2, h)
        if abs(l3 - l4) < d < l3 + l4:
            n += 2
    return n


def test_rrr_round_trips_and_counts(robots, rng):
    robot = robots["rrr"]
    counts = {2: 0, 4: 0}
    for _ in range(N_TARGETS):
        q = robot.random_q(rng)
        p = kin.fk(robot, q)[:3, 3]
        res = quiet_ik(robot, p, q_ref=q)
        check_solutions(robot, res, p, None, q)
        assert contains(res.solutions, q)
        assert res.solutions[0] == pytest.approx(q, abs=1e-9)  # nearest to q_ref first
        expected = rrr_expected_count(p)
        assert len(res) == res.n_candidates == expected
        counts[expected] += 1
        assert res.mode == "position" and res.reason == ""
    assert counts[4] >= 30 and counts[2] >= 10  # both cases exercised


def test_rrr_generic_four_solutions_explicit(rrr):
    """A target both shoulder branches reach: 4 solutions, two with θ1 and two with θ1 + π."""
    robot = rrr
    q = np.array([0.5, 0.3, 2.0])
    p = kin.fk(robot, q)[:3, 3]
    res = ik(robot, p)
    assert rrr_expected_count(p) == 4 and len(res) == 4
    t1 = sorted({round(float(v), 9) for v in res.solutions[:, 0]})
    assert len(t1) == 2 and abs(abs(t1[1] - t1[0]) - math.pi) < 1e-9
    # the elbow pair of each shoulder branch has θ3 of opposite signs
    for v in t1:
        pair = res.solutions[np.isclose(res.solutions[:, 0], v)]
        assert pair[0, 2] == pytest.approx(-pair[1, 2], abs=1e-9)


def test_rrr_target_on_joint1_axis_is_singular_but_solved(robots):
    robot = robots["rrr"]
    with pytest.warns(UserWarning, match="axis of joint 1"):
        res = ik(robot, [0.0, 0.0, 3.0], q_ref=[0.7, 0.0, 0.0])
    assert len(res) == 2
    assert np.all(res.solutions[:, 0] == 0.7)  # the free θ1 takes q_ref's value
    check_solutions(robot, res, np.array([0.0, 0.0, 3.0]), None, np.array([0.7, 0.0, 0.0]))


def test_rrr_reach_boundary_merges_the_elbow_pair(robots):
    """Arm stretched (θ3 = 0): that branch's elbow-up and elbow-down solutions coincide (one solution)."""
    robot = robots["rrr"]
    q = np.array([0.2, 0.4, 0.0])
    p = kin.fk(robot, q)[:3, 3]
    res = quiet_ik(robot, p, q_ref=q)
    assert contains(res.solutions, q)
    rho, h = math.hypot(p[0], p[1]), p[2] - 1.0
    other = math.hypot(-rho - 1.2, h)  # the θ1 + π branch
    assert len(res) == 1 + (2 if 1.7 < other < 5.7 else 0)
    assert np.sum(np.isclose(res.solutions[:, 0], q[0])) == 1


# ------------------------------------------------------------------------------ RPR


def test_rpr_round_trips_and_counts(robots, rng):
    robot = robots["rpr"]
    n_two = 0
    for _ in range(N_TARGETS):
        q = robot.random_q(rng)
        T = kin.fk(robot, q)
        p = T[:3, 3]
        res = quiet_ik(robot, p, q_ref=q)
        check_solutions(robot, res, p, None, q)
        assert contains(res.solutions, q)
        assert res.n_candidates == 2
        # the mirror solution q3 → −q3 has q2' = q2 − 0.32 sin q3: inside the limits or not
        mirror = np.array([q[0], q[1] - 0.32 * math.sin(q[2]), -q[2]])
        assert len(res) == (2 if abs(mirror[1]) <= 0.25 else 1)
        n_two += len(res) == 2
    assert n_two >= 10


def rpr_report_ik(p: np.ndarray) -> np.ndarray:
    """Seed 001 (9)–(11), as printed: q1 = arctan((z − 0.15)/x), q3 = arccos(…/(0.16 sin q1))."""
    x, y, z = p
    with np.errstate(all="ignore"):
        q1 = np.arctan((z - 0.15) / x)
        q3 = np.arccos((z - 0.15 - 0.4 * np.sin(q1)) / (0.16 * np.sin(q1)))
        q2 = 0.16 * np.sin(q3) - 0.3 - y
    return np.array([q1, q2, q3])


def test_rpr_report_formulas_fail_for_negative_x_where_ours_are_right(robots):
    robot = robots["rpr"]
    q = np.array([2.3, 0.1, 0.6])  # x = cos(2.3)(0.4 + 0.16 cos 0.6) < 0
    p = kin.fk(robot, q)[:3, 3]
    assert p[0] < 0
    theirs = rpr_report_ik(p)
    # arctan puts q1 in (−π/2, π/2): off by π; then the arccos argument is < −1: NaN
    assert theirs[0] == pytest.approx(q[0] - math.pi, abs=1e-12)
    assert not np.all(np.isfinite(theirs)) or np.linalg.norm(kin.fk(robot, theirs)[:3, 3] - p) > 0.1
    ours = ik(robot, p, q_ref=q)
    assert contains(ours.solutions, q)
    assert ours.max_residual < 1e-12


def test_rpr_report_formulas_fail_at_sin_q1_zero_where_ours_are_right(robots):
    robot = robots["rpr"]
    q = np.array([0.0, 0.1, 0.3])  # z = 0.15: the report's (10) divides by sin q1 = 0
    p = np.array([0.4 + 0.16 * math.cos(0.3), 0.16 * math.sin(0.3) - 0.1 - 0.3, 0.15])  # (6)–(8), exact z
    np.testing.assert_allclose(kin.fk(robot, q)[:3, 3], p, atol=1e-15)
    theirs = rpr_report_ik(p)
    assert not np.isfinite(theirs[2])
    ours = ik(robot, p, q_ref=q)
    assert contains(ours.solutions, q) and len(ours) == 2
    assert ours.max_residual < 1e-12


def test_rpr_report_formulas_agree_where_valid(robots):
    """For x > 0, sin q1 ≠ 0 and q3 > 0 the report's formulas are right: our test is fair."""
    robot = robots["rpr"]
    q = np.array([0.6, 0.05, 0.8])
    theirs = rpr_report_ik(kin.fk(robot, q)[:3, 3])
    np.testing.assert_allclose(theirs, q, atol=1e-12)


# ------------------------------------------------------------------------------ IRB1600


def irb_expected_geometric_count(q: np.ndarray) -> int:
    """4 per shoulder branch whose wrist centre lies within [a2 − d4, a2 + d4] of joint 2's axis."""
    robot = acs.load("irb1600")
    pw = kin.dh_frames(robot, q)[4][:3, 3]  # frame 4's origin is the wrist centre
    rho = math.hypot(pw[0], pw[1])
    n = 0
    for r in (rho, -rho):
        d = math.hypot(r - 0.150, pw[2] - 0.4865)
        if 0.1 < d < 1.3:
            n += 4
    return n


def test_irb1600_round_trips_and_counts(robots, rng):
    robot = robots["irb1600"]
    counts = {4: 0, 8: 0}
    for _ in range(N_TARGETS):
        q = robot.random_q(rng)
        T = kin.fk(robot, q)
        res = quiet_ik(robot, T, q_ref=q)
        check_solutions(robot, res, T[:3, 3], T, q)
        assert contains(res.solutions, q)
        np.testing.assert_allclose(res.solutions[0], q, atol=1e-9)
        expected = irb_expected_geometric_count(q)
        assert res.n_candidates == expected
        assert len(res) + len(res.rejected) == expected
        counts[expected] += 1
        for rej in res.rejected:  # a rejected candidate satisfies the kinematics but not the limits
            assert max(pose_error(robot, rej, T)) < 1e-9
            wrapped_ok = [any(lo - 1e-9 <= v + k * 2 * math.pi <= hi + 1e-9 for k in (-2, -1, 0, 1, 2))
                          for v, lo, hi in zip(rej, robot.lower, robot.upper)]
            assert not all(wrapped_ok)
    assert counts[8] >= 30 and counts[4] >= 5


def test_irb1600_all_turns_lists_every_multiple_of_j4_and_j6(robots, rng):
    robot = robots["irb1600"]
    for _ in range(20):
        q = robot.random_q(rng)
        T = kin.fk(robot, q)
        one = quiet_ik(robot, T, q_ref=q)
        every = quiet_ik(robot, T, q_ref=q, all_turns=True)
        assert contains(every.solutions, q)
        assert len(every) >= len(one)
        for s in every.solutions:
            assert max(pose_error(robot, s, T)) < 1e-9
            for j in (3, 5):  # the multiples of J4 (±200°) and J6 (±400°) inside the limits are all there
                for k in (-2, -1, 1, 2):
                    t = s.copy()
                    t[j] += 2 * math.pi * k
                    if robot.lower[j] <= t[j] <= robot.upper[j]:
                        assert contains(every.solutions, t)


def test_irb1600_wrist_singularity(robots):
    robot = robots["irb1600"]
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.0, 0.7])
    T = kin.fk(robot, q)
    with pytest.warns(UserWarning, match="wrist singular"):
        res = ik(robot, T, q_ref=q)
    assert contains(res.solutions, q)  # q4 takes q_ref's value, q6 the rest of q4 + q6
    check_solutions(robot, res, T[:3, 3], T, q)


@pytest.mark.filterwarnings("ignore:irb1600 IK. 2 of 4")
def test_irb1600_shoulder_singularity(robots):
    robot = robots["irb1600"]
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # flange pointing down
    T[:3, 3] = [0.0, 0.0, 1.3 - 0.065]  # wrist centre on axis 1
    with pytest.warns(UserWarning, match="axis of joint 1"):
        res = ik(robot, T, q_ref=np.array([0.4, 0, 0, 0, 0, 0]))
    assert len(res) >= 1 and np.all(res.solutions[:, 0] == 0.4)
    check_solutions(robot, res, T[:3, 3], T, np.array([0.4, 0, 0, 0, 0, 0]))


@pytest.mark.filterwarnings("ignore:irb1600 IK. wrist centre on the axis")
def test_irb1600_outside_joint_limits_gives_reason_and_warning(robots):
    robot = robots["irb1600"]
    T = np.eye(4)  # flange at the base origin: reachable only with J2, J5 out of range
    with pytest.warns(UserWarning, match="outside joint limits"):
        res = ik(robot, T)
    assert len(res) == 0 and res.solutions.shape == (0, 6)
    assert res.reason.startswith("outside joint limits")
    assert len(res.rejected) == res.n_candidates > 0
    for rej in res.rejected:
        assert max(pose_error(robot, rej, T)) < 1e-9


def test_irb1600_limit_filter_warns(robots):
    robot = robots["irb1600"]
    q = np.array([0.3, 0.2, -0.4, 0.5, 1.0, 0.7])
    with pytest.warns(UserWarning, match="violate the joint limits"):
        res = ik(robot, kin.fk(robot, q))
    assert 0 < len(res) < res.n_candidates


# ------------------------------------------------------------------------------ unreachable


@pytest.mark.parametrize("name, target", [
    ("rrr", [10.0, 0.0, 0.0]),
    ("rrr", [0.0, 0.0, 1.0 + 0.2]),  # on the axis, too close: |r − l2| = 1.2 … reach [1.7, 5.7]
    ("rpr", [0.0, 0.0, 0.15]),  # on joint 1's axis: w = 0 < 0.24
    ("rpr", [1.0, 0.0, 0.15]),
])
@pytest.mark.filterwarnings("ignore:rrr IK. target on the axis")
def test_unreachable_position_targets(robots, name, target):
    robot = robots[name]
    with pytest.warns(UserWarning, match="unreachable"):
        res = ik(robot, target)
    assert len(res) == 0 and res.solutions.shape == (0, robot.nq)
    assert res.reason.startswith("unreachable") and "reach" in res.reason
    assert not res  # falsy
    assert res.best is None and res.max_residual == 0.0


def test_unreachable_pose_irb1600(robots):
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.0]
    with pytest.warns(UserWarning, match="unreachable"):
        res = ik(robots["irb1600"], T)
    assert len(res) == 0 and "wrist centre" in res.reason


@pytest.mark.parametrize("name", ["irb1600", "ur5", "panda"])
def test_numeric_unreachable_gives_reason_not_nan(robots, name):
    T = np.eye(4)
    T[:3, 3] = [5.0, 0.0, 0.0]
    with pytest.warns(UserWarning, match="did not converge"):
        res = ik_numeric(robots[name], T, restarts=2, max_iter=50)
    assert len(res) == 0 and res.reason.startswith("did not converge")
    assert res.solutions.shape == (0, robots[name].nq)


# ------------------------------------------------------------------------------ numeric


@pytest.mark.parametrize("name", ["irb1600", "ur5", "panda"])
def test_numeric_round_trips(robots, rng, name):
    robot = robots[name]
    worst = 0.0
    for i in range(N_TARGETS):
        q = robot.random_q(rng, margin=0.02)
        T = kin.fk(robot, q)
        q0 = np.clip(q + 0.3 * rng.standard_normal(robot.nq), robot.lower, robot.upper)
        res = ik_numeric(robot, T, q0=q0, rng=i, warn=False)
        assert len(res) == 1, res.reason
        s = res.solutions[0]
        assert np.all(robot.within_limits(s))
        ep, er = pose_error(robot, s, T)
        assert max(ep, er) < 1e-9
        worst = max(worst, res.max_residual)
    assert worst < 1e-9


@pytest.mark.parametrize("name", ["irb1600", "ur5", "panda"])
def test_numeric_from_default_start_with_restarts(robots, rng, name):
    robot = robots[name]
    solved = 0
    for i in range(20):
        q = robot.random_q(rng, margin=0.02)
        T = kin.fk(robot, q)
        res = ik_numeric(robot, T, rng=i, warn=False)
        if res:
            solved += 1
            assert max(pose_error(robot, res.solutions[0], T)) < 1e-9
    assert solved >= 18  # random restarts: almost always


def test_numeric_position_only_and_agrees_with_closed_form(robots, rng):
    """On the 3-DoF arms the numeric solution is one of the closed-form solutions."""
    for name in ("rrr", "rpr"):
        robot = robots[name]
        for i in range(20):
            q = robot.random_q(rng)
            p = kin.fk(robot, q)[:3, 3]
            num = ik_numeric(robot, p, rng=i, warn=False)
            assert len(num) == 1 and num.mode == "position"
            closed = quiet_ik(robot, p)
            assert contains(closed.solutions, num.solutions[0], atol=1e-6)


def test_numeric_position_only_on_a_six_dof_arm(robots, rng):
    robot = robots["irb1600"]
    for i in range(10):
        q = robot.random_q(rng, margin=0.02)
        p = kin.fk(robot, q)[:3, 3]
        res = ik_numeric(robot, p, rng=i, warn=False)
        assert res.mode == "position" and len(res) == 1
        assert np.linalg.norm(kin.fk(robot, res.solutions[0])[:3, 3] - p) < 1e-9
    T = kin.fk(robot, robot.random_q(rng))
    res = ik_numeric(robot, T, position_only=True, warn=False)
    assert res.mode == "position" and res.position_errors[0] < 1e-9 and res.residuals[0] == res.position_errors[0]


def test_numeric_irb1600_solution_is_among_the_closed_form_ones(robots, rng):
    robot = robots["irb1600"]
    for i in range(20):
        q = robot.random_q(rng)
        T = kin.fk(robot, q)
        num = ik_numeric(robot, T, q0=q + 0.2, rng=i, warn=False)
        closed = quiet_ik(robot, T, all_turns=True)
        assert contains(closed.solutions, num.solutions[0], atol=1e-6)


def test_numeric_respects_joint_limits(robots):
    """A target reachable only past J2's limit: the solver stays inside and reports failure."""
    robot = robots["irb1600"]
    T = np.eye(4)
    with pytest.warns(UserWarning, match="did not converge"):
        res = ik_numeric(robot, T, restarts=3)
    assert len(res) == 0


def test_ik_auto_falls_back_to_numeric(robots, rng):
    robot = robots["ur5"]
    q = robot.random_q(rng, margin=0.05)
    T = kin.fk(robot, q)
    res = ik(robot, T, q_ref=np.clip(q + 0.1, robot.lower, robot.upper))
    assert res.method == "numeric" and len(res) == 1
    with pytest.raises(UnknownNameError, match="closed-form IK"):
        ik(robot, T, method="closed")


# ------------------------------------------------------------------------------ inputs


def test_bad_targets(robots):
    irb = robots["irb1600"]
    with pytest.raises(DimensionError, match="4×4 pose or a 3-vector"):
        ik(irb, np.zeros(5))
    with pytest.raises(InputValueError, match="not a rotation"):
        ik(irb, np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(InputValueError, match="non-finite"):
        ik(irb, np.full((4, 4), np.nan))
    with pytest.raises(InputValueError, match="needs a 4×4 target pose"):
        ik(irb, [0.5, 0.0, 1.0])
    with pytest.raises(InputValueError, match="not finite"):
        ik(robots["rrr"], [np.nan, 0.0, 0.0])
    with pytest.raises(DimensionError, match=r"q_ref: expected shape \(6,\)"):
        ik(irb, np.eye(4), q_ref=[0, 0])
    with pytest.raises(UnknownNameError, match="IK method"):
        ik(irb, np.eye(4), method="magic")


def test_pose_target_for_3dof_is_position_only(robots):
    robot = robots["rrr"]
    q = np.array([0.3, 0.5, -0.7])
    T = kin.fk(robot, q)
    res = ik(robot, T, q_ref=q)
    assert res.mode == "position" and any("position only" in n for n in res.notes)
    assert len(res) == rrr_expected_count(T[:3, 3])
    # the orientation error is reported: zero for q itself, not for the other branches
    assert res.rotation_errors[0] < 1e-12 and res.rotation_errors.max() > 0.1


# ------------------------------------------------------------------------------ seed 002


SEED002_QI = np.array([2.1845, -0.5092, 1.0618, 0.1590, 0.3621, -1.0926])
SEED002_QF = np.array([-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357])
SEED002_POSES = ([0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4],
                 [-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4])


@pytest.mark.parametrize("axes", ["zyz", "xyz", "zyx"])
def test_seed002_goal_poses_solved_for_each_euler_convention(robots, axes):
    """Our solutions reproduce the goal poses (FK < 1e-9); the first pose has in-limit solutions for
    ZYZ and ZYX, the second pose none for any convention (J2 or J5 out of range)."""
    robot = robots["irb1600"]
    for k, x in enumerate(SEED002_POSES):
        T = kin.pose_from_position_euler(x, axes)
        res = quiet_ik(robot, T)
        assert res.n_candidates == 8
        for s in [*res.solutions, *res.rejected]:
            assert max(pose_error(robot, s, T)) < 1e-9
        if k == 1:
            assert len(res) == 0 and res.reason.startswith("outside joint limits")
        elif axes in ("zyz", "zyx"):
            assert len(res) == 4


def test_seed002_report_configurations_do_not_reach_its_goal_poses_on_our_model(robots):
    """FK of the report's q_i, q_f on the ABB kinematics is far (1.03 m, 0.64 m) from the goal positions."""
    robot = robots["irb1600"]
    for q, x in zip((SEED002_QI, SEED002_QF), SEED002_POSES):
        assert np.linalg.norm(kin.fk(robot, q)[:3, 3] - x[:3]) > 0.6


def test_seed002_q_i_is_incompatible_with_the_first_pose_on_any_elbow_arm():
    """Model-independent: on an arm whose joint 1 is a vertical axis through the base origin and
    whose wrist centre lies in the plane of q1 (IRB1600: no lateral offset), the wrist centre's
    azimuth is q1 or q1 + π. For p = (0.5, 1, 0.5) and q1 = 2.1845 the flange would have to sit
    ≥ ρ |sin Δ| ≈ 0.98 m from the wrist centre; the IRB1600's is 0.065 m."""
    p = np.array(SEED002_POSES[0][:3])
    rho = math.hypot(p[0], p[1])
    delta = math.atan2(p[1], p[0]) - SEED002_QI[0]
    needed = rho * abs(math.sin(delta))
    assert needed > 0.9
    p2 = np.array(SEED002_POSES[1][:3])  # the second pose is compatible in azimuth
    assert math.hypot(*p2[:2]) * abs(math.sin(math.atan2(p2[1], p2[0]) - SEED002_QF[0])) < 0.065


def test_as_dict_is_the_result_as_json_data(robots):
    """``IKResult.as_dict``: every field as plain JSON data, equal to the attributes — on the IRB1600 at a
    reachable pose and at an unreachable one (no solution, a ``reason``)."""
    import json

    robot = robots["irb1600"]
    far = np.eye(4)
    far[:3, 3] = [5.0, 0.0, 0.5]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        results = [ik(robot, kin.fk(robot, np.array([0.3, 0.2, 0.1, 0.4, 0.5, 0.6]))), ik(robot, far)]
    assert len(results[0]) > 0 and results[1].reason and not len(results[1])
    for res in results:
        d = json.loads(json.dumps(res.as_dict()))
        assert list(d) == ["method", "mode", "solutions", "residuals", "n_candidates", "rejected", "reason", "notes",
                           "max_residual"]
        np.testing.assert_array_equal(np.reshape(d["solutions"], res.solutions.shape), res.solutions)
        np.testing.assert_array_equal(np.reshape(d["residuals"], res.residuals.shape), res.residuals)
        np.testing.assert_array_equal(np.reshape(d["rejected"], res.rejected.shape), res.rejected)
        assert (d["method"], d["mode"], d["n_candidates"], d["reason"], d["notes"], d["max_residual"]) == (
            res.method, res.mode, res.n_candidates, res.reason, res.notes, res.max_residual)
