"""The hand-written Lagrangian (acs.lagrange, no Pinocchio) against Pinocchio (acs.dynamics).

For each arm, 50 seeded random states (q inside the limits, v and a standard normal):
RNEA τ = B q̈ + C q̇ + g of the Lagrangian, CRBA = B, C, g, T, U (up to the constant of the
bodies fixed to the base, which Pinocchio leaves out of U) and ∂B/∂q. Tolerance: 1e-9
relative to the ∞-norm of the Pinocchio value (the errors measured are ~1e-15).
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import acs
from acs import dynamics as dyn
from acs.errors import DimensionError, URDFError
from acs.lagrange import Lagrangian
from acs.robots import DEFINITIONS, write_urdf
from acs.robots.dh import Inertial

ROBOTS = ["rrr", "rpr", "irb1600", "link1", "ur5", "panda"]
N_STATES = 50
RTOL = 1e-9


def rel_err(x: np.ndarray, ref: np.ndarray, floor: float = 1e-300) -> float:
    """max |x − ref| / max(‖ref‖∞, floor).

    ``floor`` is the natural scale of a quantity that may vanish identically (∂B/∂q and C of
    the 1-DoF link are zero): ‖B‖∞ for ∂B/∂q, ‖B‖∞ ‖q̇‖∞ for C.
    """
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    return float(np.max(np.abs(x - ref)) / max(float(np.max(np.abs(ref))), floor))


@pytest.fixture(scope="module", params=ROBOTS)
def arm(request, robots):
    robot = robots[request.param]
    return robot, Lagrangian(robot)


def states(robot, seed: int = 7):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield robot.random_q(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)


def test_rnea_equals_lagrangian_b_c_g(arm):
    robot, lag = arm
    data = robot.new_data()
    worst = 0.0
    for q, v, a in states(robot):
        tau_rnea = dyn.inverse_dynamics(robot, q, v, a, data=data)
        B, C, g = lag.mass_matrix(q), lag.coriolis_matrix(q, v), lag.gravity(q)
        worst = max(worst, rel_err(B @ a + C @ v + g, tau_rnea))
        worst = max(worst, rel_err(lag.inverse_dynamics(q, v, a), tau_rnea))
    assert worst < RTOL, f"{robot.name}: RNEA vs Lagrangian relative error {worst:.2e}"


def test_crba_c_g_terms_equal_lagrangian(arm):
    robot, lag = arm
    data = robot.new_data()
    errs = {"B": 0.0, "C": 0.0, "g": 0.0, "Cv": 0.0}
    for q, v, _ in states(robot, seed=8):
        errs["B"] = max(errs["B"], rel_err(lag.mass_matrix(q), dyn.mass_matrix(robot, q, data=data)))
        # Pinocchio's computeCoriolisMatrix is the Christoffel factorisation too: equal entry by entry
        floor = float(np.max(np.abs(lag.mass_matrix(q))) * np.max(np.abs(v)))
        errs["C"] = max(errs["C"], rel_err(lag.coriolis_matrix(q, v), dyn.coriolis_matrix(robot, q, v, data=data),
                                           floor))
        errs["Cv"] = max(errs["Cv"], rel_err(lag.nonlinear_effects(q, v) - lag.gravity(q),
                                             dyn.nonlinear_effects(robot, q, v, data=data)
                                             - dyn.gravity(robot, q, data=data), floor * np.max(np.abs(v))))
        g = dyn.gravity(robot, q, data=data)
        if np.max(np.abs(g)) > 0:
            errs["g"] = max(errs["g"], rel_err(lag.gravity(q), g))
    assert max(errs.values()) < RTOL, f"{robot.name}: {errs}"


def test_energies_equal(arm):
    robot, lag = arm
    data = robot.new_data()
    ke, du = 0.0, []
    for q, v, _ in states(robot, seed=9):
        ref = dyn.kinetic_energy(robot, q, v, data=data)
        ke = max(ke, abs(lag.kinetic_energy(q, v) - ref) / max(abs(ref), 1e-300))
        du.append(lag.potential_energy(q) - dyn.potential_energy(robot, q, data=data))
    assert ke < RTOL
    # U includes the bodies fixed to the base on both sides (acs.dynamics adds what Pinocchio's
    # computePotentialEnergy leaves out): equal, not just equal up to a constant
    scale = max(1.0, max(abs(lag.potential_energy(q)) for q, _, _ in states(robot, seed=9)))
    assert max(abs(d) for d in du) < 1e-9 * scale
    # and that constant is really there: bodies that do not move (both CoM Jacobians zero)
    fixed = sum(-m * float(lag.gravity_vector @ pc)
                for _, m, pc, _, Jp, Jo in lag.com_jacobians(np.zeros(lag.n)) if not Jp.any() and not Jo.any())
    import pinocchio as pin

    q0 = np.zeros(lag.n)
    added = dyn.potential_energy(robot, q0) - pin.computePotentialEnergy(robot.model, robot.new_data(), q0)
    assert added == pytest.approx(fixed, abs=1e-9)


def test_mass_matrix_derivative_complex_step_equals_rnea_derivatives(arm):
    robot, lag = arm
    worst = 0.0
    rng = np.random.default_rng(10)
    for _ in range(10):
        q = robot.random_q(rng)
        ref = dyn.mass_matrix_derivatives(robot, q)
        worst = max(worst, rel_err(lag.mass_matrix_derivatives(q), ref, float(np.max(np.abs(lag.mass_matrix(q))))))
    assert worst < RTOL


def test_facade_christoffel_equals_lagrangian(arm):
    robot, lag = arm
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(10):
        q, v = robot.random_q(rng), rng.standard_normal(robot.nv)
        c = dyn.christoffel(robot, q)
        scale = float(np.max(np.abs(lag.mass_matrix(q))))
        worst = max(worst, rel_err(c, lag.christoffel(q), scale))
        # and the facade's Christoffel C equals Pinocchio's C q̇ (its columns may differ, not C q̇)
        worst = max(worst, rel_err((c @ v) @ v, dyn.coriolis_matrix(robot, q, v) @ v, scale * np.max(np.abs(v)) ** 2))
    assert worst < RTOL


# ------------------------------------------------------------------- can it fail?


def _wrong_rrr(tmp_path: Path, m4: float) -> Path:
    d = DEFINITIONS["rrr"]
    link4 = d.links[3]
    links = d.links[:3] + (Inertial(m4, link4.com, link4.inertia),)
    path = tmp_path / "rrr_wrong.urdf"
    path.write_text(write_urdf(dataclasses.replace(d, links=links)))
    return path


def test_a_wrong_mass_makes_the_cross_check_fail(rrr, tmp_path):
    """The RRR with link 4 at 3.7 kg instead of 8.2 kg: RNEA of the true arm ≠ Lagrangian of the wrong one."""
    robot = rrr
    right, wrong = Lagrangian(robot), Lagrangian(_wrong_rrr(tmp_path, 3.7))
    worst_right, smallest_wrong = 0.0, np.inf
    for q, v, a in states(robot, seed=12):
        tau = dyn.inverse_dynamics(robot, q, v, a)
        worst_right = max(worst_right, rel_err(right.inverse_dynamics(q, v, a), tau))
        smallest_wrong = min(smallest_wrong, rel_err(wrong.inverse_dynamics(q, v, a), tau))
    assert worst_right < RTOL
    assert smallest_wrong > 1e-2, f"a 4.5 kg error went unnoticed (relative error only {smallest_wrong:.1e})"
    # a mass change of one part in a million is still seen, far above the 1e-15 agreement
    slight = Lagrangian(_wrong_rrr(tmp_path, 8.2 * (1 + 1e-6)))
    q, v, a = next(states(robot, seed=13))
    assert rel_err(slight.inverse_dynamics(q, v, a), dyn.inverse_dynamics(robot, q, v, a)) > 1e-8


# ------------------------------------------------------------------- inputs and independence


def test_from_urdf_path_default_gravity_and_order(irb1600):
    robot = irb1600
    lag = Lagrangian(robot.urdf_path)
    assert lag.joint_names == robot.joint_names
    np.testing.assert_array_equal(lag.gravity_vector, [0.0, 0.0, -9.81])
    q = np.linspace(-0.5, 0.5, 6)
    assert rel_err(lag.gravity(q), dyn.gravity(robot, q)) < RTOL
    up = Lagrangian(robot.urdf_path, gravity=[0.0, 0.0, 9.81])
    np.testing.assert_allclose(up.gravity(q), -lag.gravity(q), rtol=1e-14, atol=1e-12)


def test_bad_inputs(rrr, tmp_path):
    lag = Lagrangian(rrr)
    with pytest.raises(DimensionError, match=r"q: expected shape \(3,\), got \(2,\)"):
        lag.mass_matrix([0.0, 1.0])
    with pytest.raises(ValueError, match="not finite"):
        lag.gravity([0.0, np.nan, 0.0])
    with pytest.raises(DimensionError, match="v: expected shape"):
        lag.coriolis_matrix([0, 0, 0], [1.0])
    with pytest.raises(URDFError, match="no such URDF file"):
        Lagrangian(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint")
    with pytest.raises(URDFError, match="bad.urdf"):
        Lagrangian(bad)
    with pytest.raises(URDFError, match="expected a Robot or a URDF path"):
        Lagrangian(3.0)


def test_lagrangian_runs_without_pinocchio(rpr):
    """Import acs.lagrange with Pinocchio blocked and reproduce Pinocchio's numbers."""
    robot = rpr
    q, v, a = [0.3, 0.1, -0.7], [0.5, -0.2, 1.1], [0.2, 0.4, -0.3]
    expected = dyn.inverse_dynamics(robot, q, v, a)
    pkg = Path(acs.__file__).parent
    code = f"""
import json, sys, types
sys.modules['pinocchio'] = None          # any 'import pinocchio' now raises ImportError
pkg = types.ModuleType('acs'); pkg.__path__ = [{str(pkg)!r}]; sys.modules['acs'] = pkg
from acs.lagrange import Lagrangian
lag = Lagrangian({str(robot.urdf_path)!r})
print(json.dumps(lag.inverse_dynamics({q}, {v}, {a}).tolist()))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert rel_err(np.array(json.loads(out.stdout)), expected) < RTOL
    assert "import pinocchio" not in (pkg / "lagrange.py").read_text()


def _random_chain_urdf(rng: np.random.Generator, n: int) -> str:
    """A serial chain with random joint origins (xyz, rpy), random unit axes, revolute and
    prismatic joints, fixed joints in between, inertial frames with rpy and full inertia tensors."""

    def vec(x):
        return " ".join(repr(float(v)) for v in x)

    def inertial():
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        s = rng.uniform(0.05, 1.0, 3)  # second moments of the mass along the body axes [kg m²]
        # principal moments s_y + s_z, s_x + s_z, s_x + s_y: a real body's (triangle inequalities hold), rotated
        I = (Q @ np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]]) @ Q.T).tolist()
        return (f'<inertial><origin xyz="{vec(rng.uniform(-0.3, 0.3, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/>'
                f'<mass value="{float(rng.uniform(0.5, 5.0))!r}"/><inertia ixx="{I[0][0]!r}" ixy="{I[0][1]!r}" '
                f'ixz="{I[0][2]!r}" iyy="{I[1][1]!r}" iyz="{I[1][2]!r}" izz="{I[2][2]!r}"/></inertial>')

    parts = ['<?xml version="1.0"?>\n<robot name="chain">', f'<link name="l0">{inertial()}</link>']
    prev = "l0"
    for i in range(n):
        kind = "prismatic" if rng.random() < 0.35 else "revolute"
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        parts.append(f'<joint name="j{i}" type="{kind}"><parent link="{prev}"/><child link="m{i}"/>'
                     f'<origin xyz="{vec(rng.uniform(-0.5, 0.5, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/>'
                     f'<axis xyz="{vec(axis)}"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
        parts.append(f'<link name="m{i}">{inertial()}</link>')
        prev = f"m{i}"
        if rng.random() < 0.5:  # a fixed joint and a massive link behind it
            parts.append(f'<joint name="f{i}" type="fixed"><parent link="{prev}"/><child link="x{i}"/>'
                         f'<origin xyz="{vec(rng.uniform(-0.5, 0.5, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/></joint>')
            parts.append(f'<link name="x{i}">{inertial()}</link>')
            prev = f"x{i}"
    parts.append("</robot>\n")
    return "\n".join(parts)


def test_any_serial_chain_random_urdfs(tmp_path):
    """Five random chains (4–7 joints, general axes, mixed joint types, fixed links, rotated
    inertial frames, full inertia tensors): Lagrangian = Pinocchio to 1e-9, 20 states each."""
    rng = np.random.default_rng(14)
    for c in range(5):
        path = tmp_path / f"chain{c}.urdf"
        path.write_text(_random_chain_urdf(rng, int(rng.integers(4, 8))))
        robot = acs.load(path)
        lag = Lagrangian(robot)
        assert lag.joint_names == robot.joint_names
        worst = 0.0
        for q, v, a in list(states(robot, seed=c))[:20]:
            worst = max(worst, rel_err(lag.inverse_dynamics(q, v, a), dyn.inverse_dynamics(robot, q, v, a)),
                        rel_err(lag.mass_matrix(q), dyn.mass_matrix(robot, q)))
        assert worst < RTOL, f"chain {c}: {worst:.1e}"


def test_from_definition_equals_the_shipped_urdf_and_sees_a_replaced_link(rrr):
    """``Lagrangian.from_definition``: the shipped RRR's definition gives the Lagrangian of its URDF
    (to rounding), and with link 4 at 3.7 kg instead of 8.2 kg U drops by exactly 4.5 kg · g0 · z_C4,
    z_C4 from the DH product of the definition (no URDF, no Pinocchio)."""
    d = DEFINITIONS["rrr"]
    same, shipped = Lagrangian.from_definition(d), Lagrangian(rrr)
    l4 = d.links[3]
    light = Lagrangian.from_definition(dataclasses.replace(d, links=d.links[:3] + (Inertial(3.7, l4.com, l4.inertia),)))
    assert same.joint_names == shipped.joint_names and not same.urdf_path.exists()  # the temporary file is gone
    g0 = float(np.linalg.norm(shipped.gravity_vector))
    for q, v, a in states(rrr, seed=21):
        assert rel_err(same.inverse_dynamics(q, v, a), shipped.inverse_dynamics(q, v, a)) < 1e-14
        assert rel_err(same.mass_matrix(q), shipped.mass_matrix(q)) < 1e-14
        z_c4 = (d.dh_frames(q)[4] @ np.append(l4.com, 1.0))[2]
        assert shipped.potential_energy(q) - light.potential_energy(q) == pytest.approx(4.5 * g0 * z_c4, abs=1e-11)


@pytest.mark.parametrize("name", ["rrr", "rpr", "irb1600", "link1"])
def test_bodies_are_the_definitions_links_with_mass(robots, name):
    """``Lagrangian.bodies``: read back from the URDF, the links with mass of the arm's definition (base
    first, then DH link i as URDF link i): name, mass, CoM in the link frame and inertia about the CoM
    (R I Rᵀ in the link frame), to 1e-12; in the order of ``com_jacobians``."""
    d = DEFINITIONS[name]
    lag = Lagrangian(robots[name])
    expected = [(f"link{i}", lk) for i, lk in enumerate((d.base, *d.links)) if lk is not None and lk.mass > 0]
    assert [b.name for b in lag.bodies] == [nm for nm, _ in expected]
    assert [b.name for b in lag.bodies] == [c[0] for c in lag.com_jacobians(np.zeros(lag.n))]
    for b, (_, lk) in zip(lag.bodies, expected, strict=True):
        assert b.mass == pytest.approx(lk.mass, rel=1e-12)
        np.testing.assert_allclose(b.com, lk.com, atol=1e-12)
        np.testing.assert_allclose(b.R_inertia @ b.inertia @ b.R_inertia.T, lk.inertia_matrix, atol=1e-12)
