"""The Pinocchio facade (acs.dynamics) against identities and independent algorithms.

50 seeded random states per arm. Tolerances: 1e-9 relative to the ∞-norm of the reference
(the identities are exact), except g = ∂U/∂q by central finite differences (step 1e-5):
truncation h²/6·|U'''| plus rounding ε|U|/h, below 1e-7 relative to ‖g‖∞ on these arms.
"""
from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import acs
from acs import dynamics as dyn
from acs import kinematics as kin
from acs.errors import DimensionError, InputValueError

ROBOTS = ["rrr", "rpr", "irb1600", "link1", "ur5", "panda"]
N_STATES = 50
RTOL = 1e-9
FD_STEP = 1e-5
FD_RTOL = 1e-7


def rel_err(x, ref, floor: float = 1e-300) -> float:
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    return float(np.max(np.abs(x - ref)) / max(float(np.max(np.abs(ref))), floor))


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request, robots):
    return robots[request.param]


def states(robot, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield robot.random_q(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)


def test_mass_matrix_symmetric_positive_definite(robot):
    """Every entry of B (the facade mirrors CRBA's upper triangle, which older Pinocchio versions fill
    alone) against the kinetic energy computed by another algorithm (``computeKineticEnergy``, from
    the link velocities): B_ij = T(e_i + e_j) − T(e_i) − T(e_j), B_ii = 2 T(e_i)."""
    data = robot.new_data()
    worst, min_eig = 0.0, np.inf
    n = robot.nv
    for q, _, _ in list(states(robot, 1))[:20]:
        B = dyn.mass_matrix(robot, q, data=data)

        def T(v, q=q):  # q bound per sample
            return float(pin.computeKineticEnergy(robot.model, robot.new_data(), q, v))

        E = np.eye(n)
        polar = np.array([[T(E[i] + E[j]) - T(E[i]) - T(E[j]) if i != j else 2 * T(E[i]) for j in range(n)]
                          for i in range(n)])
        worst = max(worst, rel_err(B, polar))
        np.linalg.cholesky(B)  # raises if not positive definite
        min_eig = min(min_eig, float(np.linalg.eigvalsh(B)[0] / np.linalg.eigvalsh(B)[-1]))
    assert worst < RTOL
    assert min_eig > 1e-8, f"B nearly singular: λmin/λmax = {min_eig:.1e}"


def test_inverse_of_crba_equals_compute_minverse(robot):
    worst = 0.0
    for q, _, _ in states(robot, 2):
        Minv = np.array(pin.computeMinverse(robot.model, robot.new_data(), q))
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        worst = max(worst, rel_err(np.linalg.inv(dyn.mass_matrix(robot, q)), Minv))
    assert worst < RTOL


def test_aba_inverts_rnea(robot):
    data = robot.new_data()
    worst = 0.0
    for q, v, a in states(robot, 3):
        tau = dyn.inverse_dynamics(robot, q, v, a, data=data)
        worst = max(worst, rel_err(dyn.forward_dynamics(robot, q, v, tau, data=data), a))
        # and ABA = B⁻¹ (τ − n)
        B, n = dyn.mass_matrix(robot, q), dyn.nonlinear_effects(robot, q, v)
        worst = max(worst, rel_err(np.linalg.solve(B, tau - n), a))
    assert worst < RTOL


def test_bdot_minus_2c_is_skew_symmetric(robot):
    worst = 0.0
    for q, v, _ in states(robot, 4):
        Bdot = dyn.mass_matrix_derivatives(robot, q) @ v
        N = Bdot - 2.0 * dyn.coriolis_matrix(robot, q, v)
        scale = max(float(np.max(np.abs(Bdot))), float(np.max(np.abs(dyn.mass_matrix(robot, q)))) * np.max(np.abs(v)))
        worst = max(worst, float(np.max(np.abs(N + N.T))) / scale)
        # and Ḃ = C + Cᵀ (the same property, as used by passivity-based controllers)
        C = dyn.coriolis_matrix(robot, q, v)
        worst = max(worst, float(np.max(np.abs(Bdot - C - C.T))) / scale)
    assert worst < RTOL


def test_mass_matrix_derivatives_by_finite_differences(robot):
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(10):
        q = robot.random_q(rng)
        fd = np.stack([(dyn.mass_matrix(robot, q + FD_STEP * e) - dyn.mass_matrix(robot, q - FD_STEP * e))
                       / (2 * FD_STEP) for e in np.eye(robot.nv)], axis=2)
        worst = max(worst, rel_err(dyn.mass_matrix_derivatives(robot, q), fd,
                                   float(np.max(np.abs(dyn.mass_matrix(robot, q))))))
    assert worst < FD_RTOL


def test_kinetic_energy_is_half_vt_b_v(robot):
    worst = 0.0
    for q, v, _ in states(robot, 6):
        ref = 0.5 * v @ dyn.mass_matrix(robot, q) @ v
        worst = max(worst, abs(dyn.kinetic_energy(robot, q, v) - ref) / ref)
    assert worst < RTOL


def test_gravity_is_gradient_of_potential_energy(robot):
    worst = 0.0
    for q, _, _ in states(robot, 7):
        fd = np.array([(dyn.potential_energy(robot, q + FD_STEP * e) - dyn.potential_energy(robot, q - FD_STEP * e))
                       / (2 * FD_STEP) for e in np.eye(robot.nv)])
        g = dyn.gravity(robot, q)
        worst = max(worst, rel_err(fd, g, 1e-3))
    assert worst < FD_RTOL


def test_rnea_decomposes_into_b_c_g(robot):
    worst = 0.0
    for q, v, a in states(robot, 8):
        tau = dyn.inverse_dynamics(robot, q, v, a)
        parts = dyn.mass_matrix(robot, q) @ a + dyn.coriolis_matrix(robot, q, v) @ v + dyn.gravity(robot, q)
        worst = max(worst, rel_err(parts, tau))
        worst = max(worst, rel_err(dyn.nonlinear_effects(robot, q, v),
                                   dyn.coriolis_matrix(robot, q, v) @ v + dyn.gravity(robot, q)))
    assert worst < RTOL


def test_christoffel_symmetry_and_coriolis(robot):
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, v = robot.random_q(rng), rng.standard_normal(robot.nv)
        c = dyn.christoffel(robot, q)
        scale = float(np.max(np.abs(dyn.mass_matrix(robot, q))))
        assert rel_err(c, c.transpose(0, 2, 1), scale) < RTOL  # c_ijk = c_ikj
        assert rel_err(c @ v, dyn.coriolis_matrix(robot, q, v), scale * np.max(np.abs(v))) < RTOL


@pytest.mark.parametrize("name,rows", [("irb1600", slice(0, 6)), ("ur5", slice(0, 6)), ("rrr", slice(0, 3)),
                                       ("rpr", slice(0, 3))])
def test_operational_space_square_jacobian(name, rows):
    """Non-redundant task: Λ = J⁻ᵀ B J⁻¹, η = J⁻ᵀ g, μ = J⁻ᵀ C q̇ − Λ J̇ q̇ (geometric J)."""
    robot = acs.load(name)
    rng = np.random.default_rng(10)
    worst, used = 0.0, 0
    for _ in range(20):
        q, v = robot.random_q(rng, margin=0.05), rng.standard_normal(robot.nv)
        J = kin.jacobian(robot, q)[rows]
        if abs(np.linalg.det(J)) < 1e-3:
            continue
        used += 1
        op = dyn.operational_space(robot, q, v, kind="geometric", rows=rows)
        Jinv = np.linalg.inv(J)
        Lam = Jinv.T @ dyn.mass_matrix(robot, q) @ Jinv
        worst = max(worst, rel_err(op.Lambda, Lam), rel_err(op.eta, Jinv.T @ dyn.gravity(robot, q), 1.0),
                    rel_err(op.mu,
                            Jinv.T @ (dyn.coriolis_matrix(robot, q, v) @ v) - Lam @ kin.jdot_v(robot, q, v)[rows],
                            1.0))
        assert not op.singular
    assert used >= 10
    assert worst < 1e-7  # Λ through two inverses of J: conditioning-limited, not 1e-9


def test_bad_inputs(rrr):
    robot = rrr
    with pytest.raises(DimensionError, match=r"q: expected shape \(3,\), got \(2,\)"):
        dyn.mass_matrix(robot, [0.0, 0.0])
    with pytest.raises(DimensionError, match="tau"):
        dyn.forward_dynamics(robot, [0, 0, 0], [0, 0, 0], [1.0])
    with pytest.raises(InputValueError, match="not finite"):
        dyn.gravity(robot, [0.0, np.inf, 0.0])
    with pytest.raises(InputValueError, match="kind"):
        dyn.operational_space(robot, [0, 0.3, 0.3], kind="polar")


def test_potential_energy_maximum_rrr(rrr):
    # the RRR's U = 148.8 sin(θ2+θ3) + 209.9 sin θ2 + const (seed 000 §2.5) is largest where both sines are 1
    q, u = dyn.potential_energy_maximum(rrr, starts=4)
    u_claim = dyn.potential_energy(rrr, [0.0, np.pi / 2, 0.0])
    assert abs(u - u_claim) <= 1e-9 * abs(u_claim)
    assert abs(u - dyn.potential_energy(rrr, q)) <= 1e-12 * abs(u)
    assert np.all(rrr.within_limits(q, tol=0.0))
    assert np.abs(dyn.gravity(rrr, q)).max() < 1e-6  # an interior maximum: g = ∂U/∂q vanishes [N m]
    rng = np.random.default_rng(0)
    sampled = max(dyn.potential_energy(rrr, rrr.random_q(rng)) for _ in range(2000))
    assert sampled <= u + 1e-9 * abs(u)
    with pytest.raises(InputValueError, match="starts"):
        dyn.potential_energy_maximum(rrr, starts=0)


# ------------------------------------------------------------------------------ apparent_inertia


@pytest.mark.parametrize("name, rows", [("irb1600", None), ("irb1600", [0, 1, 2]), ("rrr", [0, 1, 2]),
                                        ("ur5", [0, 1, 2, 3, 4, 5])])
def test_apparent_inertia_is_the_diagonal_of_lambda(robots, name, rows):
    """|Λ_ii| with Λ = (J_A B⁻¹ J_Aᵀ)⁻¹ built here from the analytical Jacobian and CRBA (1e-9 relative),
    the same as operational_space's; with floor = 0 nothing is raised."""
    robot = robots[name]
    q = robot.random_q(np.random.default_rng(4), margin=0.3)
    idx = rows if rows is not None else list(range(6))
    J = kin.analytical_jacobian(robot, q)[idx]
    B = pin.crba(robot.model, robot.model.createData(), q)
    B = np.triu(B) + np.triu(B, 1).T
    lam = np.abs(np.diag(np.linalg.inv(J @ np.linalg.solve(B, J.T))))
    got = dyn.apparent_inertia(robot, q, rows, floor=0.0)
    np.testing.assert_allclose(got, lam, rtol=1e-9, atol=0)
    np.testing.assert_array_equal(got, np.abs(np.diag(dyn.operational_space(robot, q, rows=rows).Lambda)))
    floor = 1e-3
    np.testing.assert_array_equal(dyn.apparent_inertia(robot, q, rows), np.maximum(got, floor * got.max()))


def test_apparent_inertia_floor_raises_the_light_rows_only(irb1600):
    """The wrist's angle rows weigh far less than the position rows: with floor f every entry below
    f·max becomes exactly f·max, the others are unchanged (bit for bit)."""
    q = np.array([0.5, 0.4, -0.3, 0.6, 0.5, 0.4])
    raw = dyn.apparent_inertia(irb1600, q, floor=0.0)
    f = 0.5 * float(np.max(raw[3:])) / float(np.max(raw))  # between the light and the heavy rows
    assert 0 < f < 1
    got = dyn.apparent_inertia(irb1600, q, floor=f)
    light = raw < f * raw.max()
    assert light.any() and not light.all()
    np.testing.assert_array_equal(got[light], np.full(int(light.sum()), f * raw.max()))
    np.testing.assert_array_equal(got[~light], raw[~light])
    with pytest.raises(InputValueError, match="floor"):
        dyn.apparent_inertia(irb1600, q, floor=1.5)


def test_apparent_inertia_does_not_warn_at_a_zyz_singularity(irb1600):
    """At q5 = −π/2 the tool points straight up (ϑ = 0, the ZYZ angles singular): operational_space warns
    (damped T(φ)⁻¹), the gain scale does not, and both give the same Λ."""
    q = np.array([0.0, 0.0, 0.0, 0.0, -np.pi / 2, 0.0])
    assert abs(np.sin(kin.pose_vector(irb1600, q)[4])) < 1e-12
    with pytest.warns(UserWarning, match="ZYZ"):
        op = dyn.operational_space(irb1600, q)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = dyn.apparent_inertia(irb1600, q, floor=0.0)
        dyn.operational_space(irb1600, q, warn=False)
    np.testing.assert_array_equal(got, np.abs(np.diag(op.Lambda)))
