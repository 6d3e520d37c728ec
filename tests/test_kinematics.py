"""Forward kinematics, Jacobians, ZYZ angles: each against an independent computation.

* Pinocchio FK = the DH product of the definition (no Pinocchio), every DH frame;
* geometric J = central finite differences of FK (position and rotation via log3);
* analytical J_A = finite differences of the pose vector (p, ZYZ) away from the ZYZ singularity,
  and J = T_A(φ) J_A;
* J̇ v and J̇_A v = finite differences of J v and J_A v along v;
* the RRR's H_4^0 and J(q) as printed in seed 000 §1.3, §1.5.1;
* ZYZ round trips (generic, near- and exactly singular) and warning-not-NaN at the singularity.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

import acs
from acs import kinematics as kin
from acs.errors import DimensionError, InputValueError, SingularityError, UnknownNameError

ARMS = ["rrr", "rpr", "irb1600", "link1", "ur5", "panda"]
DH_ARMS = ["rrr", "rpr", "irb1600", "link1"]
N_STATES = 30
H = 1e-6  # central-difference step [rad, m]: truncation O(h²) ≈ 1e-12, rounding ≈ 1e-10
FD_TOL = 2e-8


def fd_geometric_jacobian(robot: acs.Robot, q: np.ndarray, h: float = H) -> np.ndarray:
    """[ṗ; ω] columns by central differences of the FK pose (ω from log3 of R₊ R₋ᵀ)."""
    J = np.zeros((6, robot.nv))
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = h
        Tp, Tm = kin.fk(robot, q + dq), kin.fk(robot, q - dq)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        J[3:, k] = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
    return J


def wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def zyz_theta(robot: acs.Robot, q: np.ndarray) -> float:
    return float(kin.zyz_from_rotation(kin.fk(robot, q)[:3, :3])[1])


def random_states(robot: acs.Robot, rng: np.random.Generator, n: int = N_STATES):
    for _ in range(n):
        yield robot.random_q(rng, margin=0.01), rng.uniform(-1.0, 1.0, robot.nv)


# ------------------------------------------------------------------------------ FK


@pytest.mark.parametrize("name", DH_ARMS)
def test_pinocchio_frames_equal_dh_product(robots, rng, name):
    robot = robots[name]
    worst = 0.0
    for q, _ in random_states(robot, rng):
        ours = kin.dh_frames(robot, q)
        ref = robot.definition.dh_frames(q)
        assert len(ours) == len(ref) == len(robot.definition.rows) + 1
        for A, B in zip(ours, ref):
            worst = max(worst, np.abs(A - B).max())
        np.testing.assert_allclose(kin.fk(robot, q), robot.definition.fk(q), atol=1e-12)
    assert worst < 1e-12


@pytest.mark.parametrize("name", [*DH_ARMS, "ur5", "panda"])
def test_joint_frames(robots, rng, name):
    """``joint_frames``: a DH arm's frames are its definition's DH product H_1^0 … H_n^0 (no Pinocchio) and
    the last one times the end-effector offset is FK; a plain URDF gives one frame per joint, the last one
    times the end effector's placement on that joint being FK too (1e-12)."""
    robot = robots[name]
    for q, _ in random_states(robot, rng, n=5):
        names, frames = kin.joint_frames(robot, q)
        if robot.definition is not None:
            assert names == [f"H_{i}^0" for i in range(1, len(robot.definition.rows) + 1)]
            for H, ref in zip(frames, robot.definition.dh_frames(q)[1:], strict=True):
                np.testing.assert_allclose(H, ref, atol=1e-12)
            np.testing.assert_allclose(frames[-1] @ np.array(robot.definition.ee), kin.fk(robot, q), atol=1e-12)
        else:
            assert names == [f"joint {robot.model.names[i]}" for i in range(1, robot.model.njoints)]
            ee = robot.model.frames[robot.ee_frame_id]
            np.testing.assert_allclose(frames[ee.parentJoint - 1] @ ee.placement.homogeneous, kin.fk(robot, q),
                                       atol=1e-12)


def test_dh_frames_definition_is_the_row_product():
    """ArmDefinition.dh_frames itself: H_i^0 = H_{i-1}^0 · Rz(θ) Tz(d) Tx(a) Rx(α), written out here."""
    definition = acs.robots.DEFINITIONS["irb1600"]
    q = np.array([0.3, -0.2, 0.5, 1.0, -0.7, 2.0])
    H = np.eye(4)
    for row, qi, frame in zip(definition.rows, q, definition.dh_frames(q)[1:]):
        th, d = row.theta + qi, row.d
        Rz = np.array([[math.cos(th), -math.sin(th), 0, 0], [math.sin(th), math.cos(th), 0, 0], [0, 0, 1, 0],
                       [0, 0, 0, 1]])
        Tz = np.eye(4)
        Tz[2, 3] = d
        Tx = np.eye(4)
        Tx[0, 3] = row.a
        ca, sa = math.cos(row.alpha), math.sin(row.alpha)
        Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
        H = H @ Rz @ Tz @ Tx @ Rx
        np.testing.assert_allclose(frame, H, atol=1e-14)


def test_irb1600_calibration_pose_matches_abb_geometry(robots):
    """At q = 0: wrist centre (0.150 + 0.600, 0, 0.4865 + 0.700), flange 0.065 m further along x."""
    frames = kin.dh_frames(robots["irb1600"], np.zeros(6))
    np.testing.assert_allclose(frames[4][:3, 3], [0.75, 0.0, 1.1865], atol=1e-12)
    np.testing.assert_allclose(frames[6][:3, 3], [0.815, 0.0, 1.1865], atol=1e-12)
    np.testing.assert_allclose(frames[6][:3, 2], [1.0, 0.0, 0.0], atol=1e-12)


def rrr_h40_printed(t1: float, t2: float, t3: float, l1=1.0, l2=1.2, l3=2.0, l4=3.7) -> np.ndarray:
    """Seed 000 §1.3, H_4^0 as printed."""
    c1, s1 = math.cos(t1), math.sin(t1)
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    r = l2 + l4 * c23 + l3 * math.cos(t2)
    return np.array([
        [-c23 * s1, s23 * s1, c1, -s1 * r],
        [c23 * c1, -s23 * c1, s1, c1 * r],
        [s23, c23, 0.0, l1 + l4 * s23 + l3 * math.sin(t2)],
        [0.0, 0.0, 0.0, 1.0],
    ])


def rrr_jacobian_printed(t1: float, t2: float, t3: float, l2=1.2, l3=2.0, l4=3.7) -> np.ndarray:
    """Seed 000 §1.5.1, J(q) as printed (rows ṗ, ω; the text's garbled rows re-aligned)."""
    c1, s1 = math.cos(t1), math.sin(t1)
    c2, s2 = math.cos(t2), math.sin(t2)
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    r = l2 + l4 * c23 + l3 * c2
    u = l4 * s23 + l3 * s2
    return np.array([
        [-c1 * r, s1 * u, l4 * s23 * s1],
        [-s1 * r, -c1 * u, -l4 * s23 * c1],
        [0.0, l4 * c23 + l3 * c2, l4 * c23],
        [0.0, c1, c1],
        [0.0, s1, s1],
        [1.0, 0.0, 0.0],
    ])


def test_rrr_matches_the_printed_h40_and_jacobian(robots, rng):
    robot = robots["rrr"]
    for q, _ in random_states(robot, rng, 50):
        np.testing.assert_allclose(kin.fk(robot, q), rrr_h40_printed(*q), atol=1e-12)
        np.testing.assert_allclose(kin.jacobian(robot, q), rrr_jacobian_printed(*q), atol=1e-12)


def test_rrr_printed_formulas_can_fail(robots):
    """The comparison is sensitive: a 1 cm change of l4 is seen."""
    q = np.array([0.4, 0.3, -0.8])
    assert np.abs(kin.fk(robots["rrr"], q) - rrr_h40_printed(*q, l4=3.71)).max() > 5e-3
    assert np.abs(kin.jacobian(robots["rrr"], q) - rrr_jacobian_printed(*q, l4=3.71)).max() > 5e-3


def test_rpr_fk_matches_report_equations_6_to_8(robots, rng):
    robot = robots["rpr"]
    for q, _ in random_states(robot, rng, 50):
        q1, q2, q3 = q
        p = [0.4 * math.cos(q1) + 0.16 * math.cos(q1) * math.cos(q3),
             0.16 * math.sin(q3) - q2 - 0.3,
             0.4 * math.sin(q1) + 0.16 * math.cos(q3) * math.sin(q1) + 0.15]
        np.testing.assert_allclose(kin.fk(robot, q)[:3, 3], p, atol=1e-12)


# ------------------------------------------------------------------------------ Jacobians


@pytest.mark.parametrize("name", ARMS)
def test_geometric_jacobian_equals_finite_differences(robots, rng, name):
    robot = robots[name]
    worst = 0.0
    for q, _ in random_states(robot, rng):
        err = np.abs(kin.jacobian(robot, q) - fd_geometric_jacobian(robot, q)).max()
        worst = max(worst, err)
    assert worst < FD_TOL, worst


def test_geometric_jacobian_check_can_fail(robots):
    """The FD check detects a wrong column (here: the body-frame Jacobian)."""
    robot = robots["irb1600"]
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.9, 0.7])
    data = robot.new_data()
    J_local = pin.computeFrameJacobian(robot.model, data, q, robot.ee_frame_id, pin.ReferenceFrame.LOCAL)
    assert np.abs(J_local - fd_geometric_jacobian(robot, q)).max() > 0.1


def fd_analytical_jacobian(robot: acs.Robot, q: np.ndarray, h: float = H) -> np.ndarray:
    JA = np.zeros((6, robot.nv))
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = h
        xp, xm = kin.pose_vector(robot, q + dq), kin.pose_vector(robot, q - dq)
        d = xp - xm
        d[3:] = wrap(d[3:])
        JA[:, k] = d / (2 * h)
    return JA


@pytest.mark.parametrize("name", ARMS)
def test_analytical_jacobian_equals_finite_differences_of_pose_vector(robots, rng, name):
    robot = robots[name]
    worst, n = 0.0, 0
    for q, _ in random_states(robot, rng, 60):
        if not 0.2 < zyz_theta(robot, q) < math.pi - 0.2:  # away from the ZYZ singularity
            continue
        n += 1
        JA = kin.analytical_jacobian(robot, q)
        worst = max(worst, np.abs(JA - fd_analytical_jacobian(robot, q)).max())
        # J = T_A(φ) J_A
        phi = kin.pose_vector(robot, q)[3:]
        TA = np.eye(6)
        TA[3:, 3:] = kin.zyz_rate_matrix(phi)
        np.testing.assert_allclose(TA @ JA, kin.jacobian(robot, q), atol=1e-12)
    assert n >= 20
    assert worst < 1e-7, worst


def test_rate_matrix_maps_zyz_rates_to_angular_velocity(rng):
    """ω = T(φ) φ̇: finite differences of R(φ(t)) along a random φ̇."""
    for _ in range(50):
        phi = rng.uniform([-3, 0.2, -3], [3, 2.9, 3])
        phid = rng.standard_normal(3)
        h = 1e-6
        Rp, Rm = kin.rotation_from_zyz(phi + h * phid), kin.rotation_from_zyz(phi - h * phid)
        omega = pin.log3(Rp @ Rm.T) / (2 * h)
        np.testing.assert_allclose(kin.zyz_rate_matrix(phi) @ phid, omega, atol=1e-8)
        # Ṫ by finite differences
        Td = (kin.zyz_rate_matrix(phi + h * phid) - kin.zyz_rate_matrix(phi - h * phid)) / (2 * h)
        np.testing.assert_allclose(kin.zyz_rate_matrix_dot(phi, phid), Td, atol=1e-8)


@pytest.mark.parametrize("name", ARMS)
def test_jdot_v_equals_finite_differences(robots, rng, name):
    robot = robots[name]
    worst = 0.0
    for q, v in random_states(robot, rng, 20):
        h = 1e-6
        fd = (kin.jacobian(robot, q + h * v) - kin.jacobian(robot, q - h * v)) / (2 * h) @ v
        worst = max(worst, np.abs(kin.jdot_v(robot, q, v) - fd).max())
    assert worst < 1e-7, worst


@pytest.mark.parametrize("name", ARMS)
def test_analytical_jdot_v_equals_finite_differences(robots, rng, name):
    robot = robots[name]
    worst, n = 0.0, 0
    for q, v in random_states(robot, rng, 40):
        if not 0.2 < zyz_theta(robot, q) < math.pi - 0.2:
            continue
        n += 1
        h = 1e-6
        fd = (kin.analytical_jacobian(robot, q + h * v) - kin.analytical_jacobian(robot, q - h * v)) / (2 * h) @ v
        worst = max(worst, np.abs(kin.analytical_jdot_v(robot, q, v) - fd).max())
    assert n >= 10
    assert worst < 1e-6, worst


def test_manipulability_is_sqrt_det_jjt(robots, rng):
    robot = robots["ur5"]
    for q, _ in random_states(robot, rng, 10):
        J = kin.jacobian(robot, q)
        assert kin.manipulability(robot, q) == pytest.approx(abs(np.linalg.det(J)), rel=1e-9)


# ------------------------------------------------------------------------------ ZYZ


def test_zyz_round_trip_generic(rng):
    for _ in range(200):
        phi = np.array([rng.uniform(-math.pi, math.pi), rng.uniform(1e-3, math.pi - 1e-3),
                        rng.uniform(-math.pi, math.pi)])
        R = kin.rotation_from_zyz(phi)
        back = kin.zyz_from_rotation(R)
        np.testing.assert_allclose(wrap(back - phi), 0.0, atol=1e-9)
        np.testing.assert_allclose(kin.rotation_from_zyz(back), R, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 1e-12, 1e-8, 1e-5, math.pi - 1e-5, math.pi - 1e-8, math.pi - 1e-12, math.pi])
def test_zyz_round_trip_near_and_at_the_singularity(theta, rng):
    """Near ϑ = 0, π the angles are ill-conditioned but the rotation always round-trips."""
    for _ in range(20):
        phi = np.array([rng.uniform(-3, 3), theta, rng.uniform(-3, 3)])
        R = kin.rotation_from_zyz(phi)
        back = kin.zyz_from_rotation(R, previous=phi)
        assert np.all(np.isfinite(back))
        np.testing.assert_allclose(kin.rotation_from_zyz(back), R, atol=1e-9)
        assert back[1] == pytest.approx(theta, abs=1e-7)


def test_zyz_singular_keeps_previous_psi():
    R = kin.rotation_from_zyz([0.7, 0.0, 0.2])  # = Rz(0.9)
    back = kin.zyz_from_rotation(R, previous=[0.0, 0.0, 0.5])
    np.testing.assert_allclose(back, [0.4, 0.0, 0.5], atol=1e-12)


def test_rrr_is_never_zyz_singular(robots, rng):
    """z_4 = (cos θ1, sin θ1, 0) is always horizontal: ϑ = π/2 and φ = θ1 for every q (incl. q = 0)."""
    robot = robots["rrr"]
    for q in [np.zeros(3), *[robot.random_q(rng) for _ in range(50)]]:
        phi = kin.pose_vector(robot, q)[3:]
        assert phi[1] == pytest.approx(math.pi / 2, abs=1e-12)
        assert wrap(phi[0] - q[0]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name, q", [
    ("rpr", [math.pi / 2, 0.0, 0.0]),  # z_ee = z_0
    ("irb1600", [0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0]),  # flange pointing down
    ("panda", None),  # neutral: hand pointing down
])
def test_analytical_jacobian_warns_not_nan_at_zyz_singularity(robots, name, q):
    robot = robots[name]
    q = robot.neutral() if q is None else np.array(q)
    assert math.sin(zyz_theta(robot, q)) < 1e-9
    with pytest.warns(UserWarning, match="ZYZ representation singular"):
        JA = kin.analytical_jacobian(robot, q)
    assert np.all(np.isfinite(JA))
    np.testing.assert_allclose(JA[:3], kin.jacobian(robot, q)[:3], atol=1e-15)
    with pytest.raises(SingularityError, match="ZYZ"):
        kin.analytical_jacobian(robot, q, strict=True)
    v = np.ones(robot.nv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # analytical_jdot_v is silent and finite there
        assert np.all(np.isfinite(kin.analytical_jdot_v(robot, q, v)))


# ------------------------------------------------------------------------------ bad input


def test_bad_inputs_name_the_problem(robots):
    robot = robots["irb1600"]
    with pytest.raises(DimensionError, match=r"q: expected shape \(6,\), got \(3,\)"):
        kin.fk(robot, [0, 0, 0])
    with pytest.raises(InputValueError, match="not finite"):
        kin.jacobian(robot, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(DimensionError, match=r"v: expected shape \(6,\)"):
        kin.jdot_v(robot, np.zeros(6), np.zeros(5))
    with pytest.raises(UnknownNameError, match="known: .*link3"):
        kin.fk(robot, np.zeros(6), "no_such_frame")
    with pytest.raises(UnknownNameError, match="DH arm"):
        kin.dh_frames(robots["ur5"], np.zeros(6))


def test_rrr_analytical_jacobian_angular_rows_are_constant(robots, rng):
    """With ϑ ≡ π/2 and φ ≡ θ1 (z_4 horizontal), T(φ)⁻¹ ω gives φ̇ = θ̇1, ϑ̇ = 0, ψ̇ = θ̇2 + θ̇3: the
    report's J_A (§1.5.2), whose cos(φ − θ1)/sin ϑ entries are then 1 and cos ϑ/sin ϑ entries 0."""
    robot = robots["rrr"]
    for q, _ in random_states(robot, rng, 30):
        JA = kin.analytical_jacobian(robot, q)
        np.testing.assert_allclose(JA[3:], [[1, 0, 0], [0, 0, 0], [0, 1, 1]], atol=1e-12)
        np.testing.assert_allclose(JA[:3], rrr_jacobian_printed(*q)[:3], atol=1e-12)
