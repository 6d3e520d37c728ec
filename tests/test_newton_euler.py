"""The hand-written recursive Newton–Euler (acs.newton_euler, no Pinocchio) against Pinocchio
and the hand-written Lagrangian.

For each arm, 50 seeded random states (q inside the limits, q̇ and q̈ standard normal):
τ = RNE(q, q̇, q̈) against ``pin.rnea`` and against the Lagrangian's B q̈ + C q̇ + g; B, C q̇, g
obtained from RNE runs (g = RNE(q, 0, 0), B e_i = RNE(q, 0, e_i) − g, C q̇ = RNE(q, q̇, 0) − g)
against CRBA, Pinocchio's C q̇ and g, and the Lagrangian's. Tolerance 1e-9 relative to the
∞-norm of the reference (C q̇ of link1 is zero: relative to ‖B‖∞ ‖q̇‖∞²); the errors measured
are ~1e-15. The per-link forward/backward quantities are checked against Pinocchio's
``data.v``, ``data.a_gf`` and ``data.f`` after ``rnea``, and against statics.
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import acs
from acs import dynamics as dyn
from acs.errors import DimensionError, URDFError
from acs.lagrange import Lagrangian
from acs.newton_euler import NewtonEuler
from acs.robots import DEFINITIONS, write_urdf
from acs.robots.dh import Inertial

ROBOTS = ["rrr", "rpr", "irb1600", "link1", "ur5", "panda"]
N_STATES = 50
RTOL = 1e-9


def rel_err(x: np.ndarray, ref: np.ndarray, floor: float = 1e-300) -> float:
    """max |x − ref| / max(‖ref‖∞, floor)."""
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    return float(np.max(np.abs(x - ref)) / max(float(np.max(np.abs(ref))), floor))


@pytest.fixture(scope="module", params=ROBOTS)
def arm(request, robots):
    robot = robots[request.param]
    return robot, NewtonEuler(robot), Lagrangian(robot)


def states(robot, seed: int = 21):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield robot.random_q(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)


def test_rne_equals_pin_rnea_and_lagrangian(arm):
    robot, ne, lag = arm
    data = robot.new_data()
    worst_pin, worst_lag = 0.0, 0.0
    for q, v, a in states(robot):
        tau = ne.inverse_dynamics(q, v, a)
        ref = np.array(pin.rnea(robot.model, data, q, v, a))
        worst_pin = max(worst_pin, rel_err(tau, ref))
        worst_lag = max(worst_lag, rel_err(tau, lag.mass_matrix(q) @ a + lag.coriolis_matrix(q, v) @ v
                                           + lag.gravity(q)))
    assert worst_pin < RTOL, f"{robot.name}: RNE vs pin.rnea {worst_pin:.2e}"
    assert worst_lag < RTOL, f"{robot.name}: RNE vs Lagrangian {worst_lag:.2e}"


@pytest.mark.slow  # ~4 s of CPU time
def test_b_cv_g_from_rne_runs_equal_crba_and_lagrangian(arm):
    robot, ne, lag = arm
    data = robot.new_data()
    errs = dict.fromkeys(("B crba", "B lag", "g pin", "g lag", "Cv pin", "Cv lag", "identities"), 0.0)
    z = np.zeros(robot.nv)
    for q, v, _ in states(robot, seed=22):
        B, g, Cv = ne.mass_matrix(q), ne.gravity(q), ne.coriolis_vector(q, v)
        errs["B crba"] = max(errs["B crba"], rel_err(B, dyn.mass_matrix(robot, q, data=data)))
        errs["B lag"] = max(errs["B lag"], rel_err(B, lag.mass_matrix(q)))
        g_pin = np.array(pin.computeGeneralizedGravity(robot.model, data, q))
        if np.max(np.abs(g_pin)) > 0:
            errs["g pin"] = max(errs["g pin"], rel_err(g, g_pin))
            errs["g lag"] = max(errs["g lag"], rel_err(g, lag.gravity(q)))
        floor = float(np.max(np.abs(B)) * np.max(np.abs(v)) ** 2)  # C q̇ of link1 vanishes
        cv_pin = np.array(pin.nonLinearEffects(robot.model, data, q, v)) - g_pin
        errs["Cv pin"] = max(errs["Cv pin"], rel_err(Cv, cv_pin, floor))
        errs["Cv lag"] = max(errs["Cv lag"], rel_err(Cv, lag.coriolis_matrix(q, v) @ v, floor))
        # and they are what the definitions say: RNE runs with those inputs
        e0 = np.eye(robot.nv)[0]
        errs["identities"] = max(errs["identities"],
                                 rel_err(g, ne.run(q, z, z).tau),
                                 rel_err(B[:, 0], ne.run(q, z, e0).tau - ne.run(q, z, z).tau),
                                 rel_err(B[:, 0], ne.run(q, z, e0, gravity=False).tau),
                                 rel_err(Cv, ne.run(q, v, z, gravity=False).tau, floor))
    assert max(errs.values()) < RTOL, f"{robot.name}: {errs}"


def test_per_link_quantities_equal_pinocchio_rnea_data(arm):
    """ω, ω̇, p̈ (classical, gravity as −g₀) and the transmitted f, μ of the link each joint carries
    equal Pinocchio's data.v, data.a_gf and data.f after rnea (joint frame = the URDF child link frame)."""
    robot, ne, _ = arm
    data = robot.new_data()
    worst = 0.0
    for q, v, a in list(states(robot, seed=23))[:10]:
        pin.rnea(robot.model, data, q, v, a)
        links = {lk.joint: lk for lk in ne.links(q, v, a) if lk.joint_index >= 0}
        assert sorted(links) == sorted(robot.joint_names)
        for name, lk in links.items():
            jid = robot.model.getJointId(name)
            vel, acc, f = data.v[jid], data.a_gf[jid], data.f[jid]
            classical = np.array(acc.linear) + np.cross(np.array(vel.angular), np.array(vel.linear))
            scale_a = max(1.0, float(np.max(np.abs(classical))))
            scale_f = max(1.0, float(np.max(np.abs(np.array(f.linear)))))
            worst = max(worst, rel_err(lk.omega, np.array(vel.angular), 1.0),
                        rel_err(lk.omega_dot, np.array(acc.angular), 1.0),
                        float(np.max(np.abs(lk.p_ddot - classical))) / scale_a,
                        float(np.max(np.abs(lk.force - np.array(f.linear)))) / scale_f,
                        float(np.max(np.abs(lk.moment - np.array(f.angular)))) / scale_f)
    assert worst < RTOL, f"{robot.name}: per-link quantities differ by {worst:.1e}"


def test_statics_the_base_carries_the_whole_weight(arm):
    """At rest, the force the base exerts on the first moving link is the weight of everything it
    carries, −Σ m g₀ in world axes, and every link's p̈ is −g₀ (ω = ω̇ = 0)."""
    robot, ne, _ = arm
    q = robot.random_q(np.random.default_rng(24))
    z = np.zeros(robot.nv)
    res = ne.run(q, z, z)
    g0 = ne.gravity_vector
    for lk in res.links:
        np.testing.assert_allclose(lk.R_world @ lk.p_ddot, -g0, atol=1e-12)
        np.testing.assert_array_equal(lk.omega, 0.0)
    first = next(lk for lk in res.links if lk.joint_index >= 0)
    idx = [i for i, lk in enumerate(res.links) if lk.name == first.name][0]
    carried = sum(lk.mass for lk in res.links[idx:])  # depth-first: a serial arm's later links hang on it
    np.testing.assert_allclose(first.R_world @ first.force, -carried * g0, rtol=1e-12, atol=1e-9)


def test_link1_is_the_pendulum_of_seed_000_hw8(link1):
    """link1's model is I q̈ + G sin q = τ with (I, G) = (5, −19.6) (seed 000 hw8, friction apart):
    RNE gives exactly that, from the URDF's mass, CoM and inertia."""
    ne = NewtonEuler(link1)
    for q, v, a in ((0.3, 0.0, 0.0), (0.3, 1.5, 2.0), (-1.2, -3.0, -0.5), (2.5, 0.0, 1.0)):
        tau = ne.inverse_dynamics([q], [v], [a])[0]
        assert tau == pytest.approx(5.0 * a - 19.6 * np.sin(q), rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------- can it fail?


def _wrong_rrr(tmp_path: Path, m4: float) -> Path:
    d = DEFINITIONS["rrr"]
    link4 = d.links[3]
    links = d.links[:3] + (Inertial(m4, link4.com, link4.inertia),)
    path = tmp_path / "rrr_wrong.urdf"
    path.write_text(write_urdf(dataclasses.replace(d, links=links)))
    return path


def test_a_wrong_mass_makes_the_check_fail(rrr, tmp_path):
    """RNE of the RRR with link 4 at 3.7 kg instead of 8.2 kg: τ, B, g all differ from Pinocchio's."""
    robot = rrr
    right, wrong = NewtonEuler(robot), NewtonEuler(_wrong_rrr(tmp_path, 3.7))
    worst_right, smallest = 0.0, np.inf
    for q, v, a in states(robot, seed=25):
        tau = dyn.inverse_dynamics(robot, q, v, a)
        worst_right = max(worst_right, rel_err(right.inverse_dynamics(q, v, a), tau))
        smallest = min(smallest, rel_err(wrong.inverse_dynamics(q, v, a), tau),
                       rel_err(wrong.mass_matrix(q), dyn.mass_matrix(robot, q)))
    assert worst_right < RTOL
    assert smallest > 1e-2, f"a 4.5 kg error went unnoticed ({smallest:.1e})"
    slight = NewtonEuler(_wrong_rrr(tmp_path, 8.2 * (1 + 1e-6)))
    q, v, a = next(states(robot, seed=26))
    assert rel_err(slight.inverse_dynamics(q, v, a), dyn.inverse_dynamics(robot, q, v, a)) > 1e-8


def test_a_wrong_mass_in_the_recursion_is_caught(irb1600):
    """Break the model inside the module (the upper arm's mass × 1.01): the cross-check exceeds 1e-9 by far."""
    robot = irb1600
    ne = NewtonEuler(robot)
    i = [b.name for b in ne._bodies].index("link2")  # the upper arm
    ne._bodies[i] = dataclasses.replace(ne._bodies[i], mass=ne._bodies[i].mass * 1.01)  # this instance only
    q, v, a = next(states(robot, seed=27))
    assert rel_err(ne.inverse_dynamics(q, v, a), dyn.inverse_dynamics(robot, q, v, a)) > 1e-4


# ------------------------------------------------------------------- inputs and independence


def test_bad_inputs(rrr, tmp_path):
    ne = NewtonEuler(rrr)
    with pytest.raises(DimensionError, match=r"q: expected shape \(3,\), got \(2,\)"):
        ne.inverse_dynamics([0.0, 1.0], [0, 0, 0], [0, 0, 0])
    with pytest.raises(DimensionError, match=r"a: expected shape"):
        ne.run([0, 0, 0], [0, 0, 0], [1.0])
    with pytest.raises(ValueError, match="not finite"):
        ne.gravity([0.0, np.inf, 0.0])
    with pytest.raises(URDFError, match="no such URDF file"):
        NewtonEuler(tmp_path / "missing.urdf")
    with pytest.raises(URDFError, match="expected a Robot or a URDF path"):
        NewtonEuler(2)
    with pytest.raises(URDFError, match="no link named 'nosuch'"):
        ne.run([0, 0, 0], [0, 0, 0], [0, 0, 0]).link("nosuch")


def test_newton_euler_runs_without_pinocchio_or_lagrange(panda):
    """Import acs.newton_euler with Pinocchio and acs.lagrange blocked; reproduce pin.rnea."""
    robot = panda
    q, v, a = robot.random_q(np.random.default_rng(28)), np.linspace(-1, 1, 7), np.linspace(0.5, -0.5, 7)
    expected = dyn.inverse_dynamics(robot, q, v, a)
    pkg = Path(acs.__file__).parent
    code = f"""
import json, sys, types
sys.modules['pinocchio'] = None          # any 'import pinocchio' now raises ImportError
sys.modules['acs.lagrange'] = None
pkg = types.ModuleType('acs'); pkg.__path__ = [{str(pkg)!r}]; sys.modules['acs'] = pkg
from acs.newton_euler import NewtonEuler
class R:                                 # a Robot-like object: URDF, locked fingers, joint order, gravity
    urdf_path = {str(robot.urdf_path)!r}
    locked = {dict(robot.locked)!r}
    joint_names = {list(robot.joint_names)!r}
    gravity = {robot.gravity.tolist()!r}
ne = NewtonEuler(R())
print(json.dumps(ne.inverse_dynamics({q.tolist()}, {v.tolist()}, {a.tolist()}).tolist()))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert rel_err(np.array(json.loads(out.stdout)), expected) < RTOL
    src = (pkg / "newton_euler.py").read_text()
    assert "import pinocchio" not in src and "lagrange import" not in src and "from .lagrange" not in src


def test_any_tree_random_urdfs(tmp_path):
    """Random chains (general axes, prismatic joints, fixed links, rotated inertial frames): RNE = pin.rnea."""
    sys.path.insert(0, str(Path(__file__).parent))
    from test_lagrange import _random_chain_urdf

    rng = np.random.default_rng(29)
    for c in range(4):
        path = tmp_path / f"chain{c}.urdf"
        path.write_text(_random_chain_urdf(rng, int(rng.integers(4, 8))))
        robot = acs.load(path)
        ne = NewtonEuler(robot)
        worst = 0.0
        for q, v, a in list(states(robot, seed=c))[:10]:
            worst = max(worst, rel_err(ne.inverse_dynamics(q, v, a), dyn.inverse_dynamics(robot, q, v, a)),
                        rel_err(ne.mass_matrix(q), dyn.mass_matrix(robot, q)))
        assert worst < RTOL, f"chain {c}: {worst:.1e}"
