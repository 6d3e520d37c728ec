"""acs.symbolic (sympy, from the DH rows) against the reports' printed closed forms and the numeric models.

Printed forms checked symbolically (difference simplifies to 0): seed 000 §1.3 H_4^0 (all 12
entries), §1.5.1 J(q) (all 18 entries survived the extraction), §1.5.2 J_A(q): its position rows
and the entries of its orientation rows that survived (row 5 is lost in the text, row 6 has a
stray 0, and row 3's last entry reads ``l4 cos(θ2+θ3) cos(θ1)`` where J_A = J has ``l4 cos(θ2+θ3)``).
Seed 001 U (12) and g (16).
Numeric agreement with the Lagrangian / Pinocchio: 1e-12 relative.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import acs
from acs import dynamics as dyn
from acs import kinematics as kin
from acs.lagrange import Lagrangian
from acs.symbolic import PHI, VARTHETA, SymbolicArm, symbolic_arm, zyz_rate_matrix

RTOL = 1e-12


def rel_err(x, ref, floor: float = 1e-300) -> float:
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    return float(np.max(np.abs(x - ref)) / max(float(np.max(np.abs(ref))), floor))


def is_zero(e) -> bool:
    """Exact zero test: expand the trig functions of sums, then the polynomial (simplify if needed)."""
    z = sp.expand(sp.expand_trig(e))
    return z == 0 or sp.simplify(z) == 0


@pytest.fixture(scope="module")
def rrr() -> SymbolicArm:
    return symbolic_arm("rrr")


@pytest.fixture(scope="module")
def rpr() -> SymbolicArm:
    return symbolic_arm("rpr")


def rrr_symbols(arm):
    t1, t2, t3 = arm.q
    l1, l2, l3, l4 = sp.symbols("l_1 l_2 l_3 l_4", real=True)
    return t1, t2, t3, l1, l2, l3, l4


def test_rrr_h40_as_printed(rrr):
    t1, t2, t3, l1, l2, l3, l4 = rrr_symbols(rrr)
    c, s = sp.cos, sp.sin
    reach = l2 + l4 * c(t2 + t3) + l3 * c(t2)
    printed = sp.Matrix([
        [-c(t2 + t3) * s(t1), s(t2 + t3) * s(t1), c(t1), -s(t1) * reach],
        [c(t2 + t3) * c(t1), -s(t2 + t3) * c(t1), s(t1), c(t1) * reach],
        [s(t2 + t3), c(t2 + t3), 0, l1 + l4 * s(t2 + t3) + l3 * s(t2)],
        [0, 0, 0, 1],
    ])
    H = rrr.frames()[-1]
    assert all(is_zero(e) for e in H - printed)
    # and the four single-row matrices H_1^0 … H_4^3 of §1.3: H_1^0 is the fixed row
    assert rrr.frames()[1] == sp.Matrix([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, l1], [0, 0, 0, 1]])


def test_rrr_jacobian_as_printed(rrr):
    t1, t2, t3, l1, l2, l3, l4 = rrr_symbols(rrr)
    c, s = sp.cos, sp.sin
    reach = l2 + l4 * c(t2 + t3) + l3 * c(t2)
    rise = l4 * s(t2 + t3) + l3 * s(t2)
    printed = sp.Matrix([
        [-c(t1) * reach, s(t1) * rise, l4 * s(t2 + t3) * s(t1)],
        [-s(t1) * reach, -c(t1) * rise, -l4 * s(t2 + t3) * c(t1)],
        [0, l4 * c(t2 + t3) + l3 * c(t2), l4 * c(t2 + t3)],
        [0, c(t1), c(t1)],
        [0, s(t1), s(t1)],
        [1, 0, 0],
    ])
    assert all(is_zero(e) for e in rrr.jacobian() - printed)


def test_rrr_analytical_jacobian_surviving_entries(rrr):
    t1, t2, t3, l1, l2, l3, l4 = rrr_symbols(rrr)
    JA, J = rrr.analytical_jacobian(), rrr.jacobian()
    assert all(is_zero(e) for e in JA[:3, :] - J[:3, :])  # position rows: as J (printed rows 1–3)
    cot = sp.cos(VARTHETA) / sp.sin(VARTHETA)
    k = sp.cos(PHI - t1)
    assert all(is_zero(e) for e in JA[3, :] - sp.Matrix([[1, -k * cot, -k * cot]]))  # printed row 4
    assert all(is_zero(e) for e in JA[5, 1:] - sp.Matrix([[k / sp.sin(VARTHETA), k / sp.sin(VARTHETA)]]))  # row 6
    # the row lost in the extraction: ϑ̇ row = sin(θ1 − φ) for joints 2 and 3
    assert all(is_zero(e) for e in JA[4, :] - sp.Matrix([[0, sp.sin(t1 - PHI), sp.sin(t1 - PHI)]]))
    # T(φ) as printed in §1.5.2 and J = T_A J_A
    T = zyz_rate_matrix()
    assert T == sp.Matrix([[0, -sp.sin(PHI), sp.cos(PHI) * sp.sin(VARTHETA)],
                           [0, sp.cos(PHI), sp.sin(PHI) * sp.sin(VARTHETA)], [1, 0, sp.cos(VARTHETA)]])
    assert all(is_zero(e) for e in T * JA[3:, :] - J[3:, :])


def test_rrr_energies_evaluated(rrr):
    t1, t2, t3 = rrr.q
    U = rrr.evaluate(rrr.potential_energy())
    assert float(U.coeff(sp.sin(t2 + t3))) == pytest.approx(8.2 * 9.81 * 1.85, rel=1e-12)  # 148.8
    assert float(U.coeff(sp.sin(t2))) == pytest.approx(9.81 * (5 + 2 * 8.2), rel=1e-12)  # 209.9
    assert not U.has(t1)
    g = rrr.evaluate(rrr.gravity())
    assert g[0] == 0 and all(float(sp.N(e.subs({t2: 0, t3: 0}))) > 0 for e in g[1:])


def _check_dynamics_numeric(arm: SymbolicArm, name: str, n_states: int = 15):
    robot = acs.load(name)
    lag = Lagrangian(robot)
    fB, fg, fU = arm.function(arm.mass_matrix()), arm.function(arm.gravity()), arm.function(arm.potential_energy())
    fC = arm.function(arm.coriolis_matrix(), with_velocity=True)
    fT = arm.function(arm.kinetic_energy(), with_velocity=True)
    fH = [arm.function(H) for H in arm.frames()]
    fJ = arm.function(arm.jacobian())
    rng = np.random.default_rng(31)
    worst = {}
    for _ in range(n_states):
        q, v = robot.random_q(rng), rng.standard_normal(robot.nv)
        B = lag.mass_matrix(q)
        e = {
            "B": rel_err(fB(q), B),
            "C": rel_err(fC(q, v), lag.coriolis_matrix(q, v), np.abs(B).max() * np.abs(v).max()),
            "g": rel_err(fg(q).ravel(), dyn.gravity(robot, q)),
            "U": abs(float(fU(q)) - lag.potential_energy(q)) / abs(lag.potential_energy(np.zeros(3)) + 1.0),
            "T": abs(float(fT(q, v)) - lag.kinetic_energy(q, v)) / lag.kinetic_energy(q, v),
            "H": max(rel_err(f(q), H, 1.0) for f, H in zip(fH, robot.definition.dh_frames(q))),
            "J": rel_err(fJ(q), kin.jacobian(robot, q)),
        }
        worst = {k: max(worst.get(k, 0.0), x) for k, x in e.items()}
    assert max(worst.values()) < RTOL, worst


def test_rrr_closed_forms_equal_numeric_models(rrr):
    _check_dynamics_numeric(rrr, "rrr")


def test_rpr_closed_forms_equal_numeric_models(rpr):
    _check_dynamics_numeric(rpr, "rpr")


def test_rpr_potential_energy_12_and_gravity_16(rpr):
    q1, q2, q3 = rpr.q
    U = rpr.evaluate(rpr.potential_energy())
    U12 = 9.81 * sp.sin(q1) + 0.7848 * sp.cos(q3) * sp.sin(q1) + 4.4145
    assert _float_zero(U - U12)
    g = rpr.evaluate(rpr.gravity())
    g16 = sp.Matrix([0.3924 * sp.cos(q1) * (2 * sp.cos(q3) + 25), 0, -0.7848 * sp.sin(q1) * sp.sin(q3)])
    assert all(_float_zero(e) for e in g - g16)


def _float_zero(e, tol: float = 1e-12) -> bool:
    """Every coefficient of the expanded expression is below ``tol`` (Float round-off)."""
    return all(abs(float(c)) < tol for c in sp.expand(e).as_coefficients_dict().values())


def test_rpr_h_and_jacobian_closed_forms(rpr):
    """FK (6)–(8) with the δ's substituted, and the RPR's J, numerically against Pinocchio."""
    q1, q2, q3 = rpr.q
    p = rpr.evaluate(rpr.ee_pose()[:3, 3])
    printed = sp.Matrix([0.4 * sp.cos(q1) + 0.16 * sp.cos(q1) * sp.cos(q3), 0.16 * sp.sin(q3) - q2 - 0.3,
                         0.4 * sp.sin(q1) + 0.16 * sp.cos(q3) * sp.sin(q1) + 0.15])
    f = sp.lambdify([rpr.q], p - printed)
    for q in np.random.default_rng(32).uniform(-3, 3, size=(10, 3)):
        assert np.max(np.abs(np.array(f(list(q)), dtype=float))) < 1e-14


def test_irb1600_frames_and_jacobian_unsimplified():
    """The 6-DoF closed forms without simplification equal the DH product and Pinocchio's J (their
    build time is a benchmark's business, not a test's: a timed assertion fails on a busy machine)."""
    arm = SymbolicArm(acs.robots.DEFINITIONS["irb1600"])
    fH = [arm.function(H) for H in arm.frames(simplify=False)]
    fJ = arm.function(arm.jacobian(simplify=False))
    robot = acs.load("irb1600")
    rng = np.random.default_rng(33)
    for _ in range(10):
        q = robot.random_q(rng)
        assert max(rel_err(f(q), H, 1.0) for f, H in zip(fH, robot.definition.dh_frames(q))) < RTOL
        assert rel_err(fJ(q), kin.jacobian(robot, q)) < RTOL


def test_analytical_jacobian_numeric(rrr):
    robot = acs.load("rrr")
    f = sp.lambdify([rrr.q, [PHI, VARTHETA]], rrr.evaluate(rrr.analytical_jacobian(), simplify=False))
    rng = np.random.default_rng(34)
    checked = 0
    for _ in range(10):
        q = robot.random_q(rng)
        phi = kin.zyz_from_rotation(kin.fk(robot, q)[:3, :3])
        if abs(math.sin(phi[1])) < 0.1:
            continue
        checked += 1
        assert rel_err(np.array(f(list(q), list(phi[:2])), dtype=float), kin.analytical_jacobian(robot, q)) < 1e-10
    assert checked >= 5


def test_latex_and_cache(rrr):
    tex = rrr.latex(rrr.jacobian())
    assert tex.startswith("\\begin{pmatrix}") and "\\sin" in tex and "l_{4}" in tex
    assert symbolic_arm("rrr") is rrr and rrr.mass_matrix() is rrr.mass_matrix()
    with pytest.raises(acs.errors.UnknownNameError, match="known: irb1600, link1, rpr, rrr"):
        symbolic_arm("ur5")
    with pytest.raises(acs.errors.DimensionError):
        rrr.numeric(rrr.gravity(), [0.0, 1.0])
    np.testing.assert_allclose(rrr.numeric(rrr.gravity(), [0, 0, 0]).ravel(), [0, 358.7517, 148.8177], atol=1e-9)


@pytest.mark.parametrize("name", ["rrr", "rpr"])
def test_closed_forms_with_values_equal_lagrangian(name):
    """The printed closed forms (exact values, simplified, shown in floats) against acs.lagrange."""
    arm = symbolic_arm(name)
    cf = arm.closed_forms()
    robot = acs.load(name)
    lag = Lagrangian(robot)
    f = {k: sp.lambdify([arm.q, arm.qd], v) for k, v in cf.items()}
    rng = np.random.default_rng(35)
    for _ in range(10):
        q, v = robot.random_q(rng), rng.standard_normal(3)
        args = (list(q), list(v))
        B = lag.mass_matrix(q)
        assert rel_err(np.array(f["B"](*args), dtype=float), B) < RTOL
        assert rel_err(np.array(f["C"](*args), dtype=float), lag.coriolis_matrix(q, v), np.abs(B).max()) < RTOL
        assert rel_err(np.array(f["g"](*args), dtype=float).ravel(), lag.gravity(q)) < RTOL
        assert float(f["U"](*args)) == pytest.approx(lag.potential_energy(q), rel=RTOL)
        assert float(f["T"](*args)) == pytest.approx(lag.kinetic_energy(q, v), rel=RTOL)
    # no round-off residue in the printed forms (exact cancellation)
    for e in cf.values():
        for x in sp.sympify(e).atoms(sp.Float):
            assert x == 0 or abs(x) > 1e-9
    if name == "rpr":  # the printed layout of (14) and (16)
        assert sp.sstr(cf["B"][0, 0]) == "0.019*cos(q_3)**2 + 0.064*cos(q_3) + 0.4552"
        assert sp.sstr(cf["g"][0]) == "0.3924*(2.0*cos(q_3) + 25.0)*cos(q_1)"


def test_text_helpers_on_known_expressions():
    """``SymbolicArm.sstr``, ``entries``, ``entry_lines``, ``coefficients`` on expressions written out here."""
    x, y = sp.symbols("x y", real=True)
    e = 3 * sp.sin(x) * sp.cos(y) + 2 * sp.cos(y) ** 2 - 5 + x
    assert SymbolicArm.sstr(e) == sp.sstr(e)
    assert SymbolicArm.coefficients(e) == {"sin(x)*cos(y)": 3.0, "cos(y)**2": 2.0, "1": -5.0, "x": 1.0}
    assert SymbolicArm.coefficients((x + 1) ** 2 / 4) == {"x**2": 0.25, "x": 0.5, "1": 0.25}  # expanded first
    M = sp.Matrix([[x, 0], [1, y**2]])
    assert SymbolicArm.entries(M) == [["x", "0"], ["1", "y**2"]]
    assert SymbolicArm.entry_lines("M", M) == ["  M[1,1] = x", "  M[2,1] = 1", "  M[2,2] = y**2"]
    assert SymbolicArm.entry_lines("M", M, skip_zeros=False) == ["  M[1,1] = x", "  M[1,2] = 0", "  M[2,1] = 1",
                                                                 "  M[2,2] = y**2"]
    assert SymbolicArm.entry_lines("g", sp.zeros(3, 1)) == ["  g = 0"]
