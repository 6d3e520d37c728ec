"""Homework 1 (kinematics) as an experiment: its numbers against the library and against sympy."""
from __future__ import annotations

import math
import re
import sys

import numpy as np
import pytest

import acs
from acs import experiments
from acs import kinematics as kin
from acs.experiments import Options


def run(robot: str, **kw) -> experiments.Output:
    return experiments.get("hw1").run(robot, Options(plots=False, quick=True, **kw))


@pytest.mark.parametrize("name, n_solutions", [("rrr", 4), ("rpr", 2), ("irb1600", 4)])
def test_hw1_default_configuration(name, n_solutions):
    out = run(name)
    robot = acs.load(name)
    m = out.metrics
    q = np.array(m["q"])
    assert m["status"] == "ok"
    # DH table as defined
    assert [(r["a"], r["alpha"], r["d"], r["theta"], r["joint"]) for r in m["dh_table"]] == [
        (r.a, r.alpha, r.d, r.theta, r.joint) for r in robot.definition.rows]
    # frames, FK, Jacobians equal the library's (which tests/test_kinematics.py checks independently)
    frames = kin.dh_frames(robot, q)[1:]
    assert len(m["frames"]) == len(frames)
    for H, F in zip(m["frames"].values(), frames):
        np.testing.assert_allclose(H, F, atol=1e-15)
    np.testing.assert_allclose(m["fk"]["T"], kin.fk(robot, q), atol=1e-15)
    np.testing.assert_allclose(m["jacobian"], kin.jacobian(robot, q), atol=1e-15)
    np.testing.assert_allclose(m["analytical_jacobian"], kin.analytical_jacobian(robot, q), atol=1e-15)
    # IK of the FK pose: all solutions, q first, each one reproducing the FK position
    ik = m["ik"]
    assert len(ik["solutions"]) == n_solutions and ik["contains_q"]
    np.testing.assert_allclose(ik["solutions"][0], q, atol=1e-9)
    for s in ik["solutions"]:
        np.testing.assert_allclose(kin.fk(robot, s)[:3, 3], kin.fk(robot, q)[:3, 3], atol=1e-9)
    assert ik["max_residual"] < 1e-9
    assert not m["singular"] and m["ta_ja_minus_j"] < 1e-12
    J = np.array(m["jacobian"])[: 3 if robot.nq <= 3 else 6]
    assert m["manipulability"] == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)
    # readable tables
    assert "DH table" in out.text and "FK residual" in out.text
    # the frames and Jacobians hold entries like −6e-17 (cos π/2): printed to 4 decimals they are 0.0000, unsigned
    assert "0.0000" in out.text and "-0.0000" not in out.text


def test_hw1_singular_configuration_warns():
    out = run("rrr", q=[0.0, 0.0, 0.0])  # stretched arm: θ3 = 0 (the scaffold keeps the warnings in the output)
    assert out.status.value == "warning"
    assert out.metrics["singular"] and out.metrics["sigma_min"] < 1e-12
    assert any("J is singular" in w for w in out.warnings)
    assert len(out.metrics["ik"]["solutions"]) == 1  # the elbow pair coincides; the other branch is out of reach


@pytest.mark.filterwarnings("ignore:irb1600 IK")
def test_hw1_out_of_limits_q_warns(irb1600):
    robot = irb1600
    q = [0.0, 0.0, 2.0, 0.0, 1.0, 0.0]  # J3 above +65°
    assert not robot.within_limits(q)[2]
    out = run("irb1600", q=q)
    assert any(re.search(r"--q\[2\].*outside joint 3's limits", w) for w in out.warnings), out.warnings


def test_hw1_plain_urdf_arm_uses_numeric_ik():
    out = run("ur5", q=[0.3, -1.2, 1.4, -1.0, -1.3, 0.4])
    m = out.metrics
    assert "dh_table" not in m and len(m["joints"]) == 6
    assert m["ik"]["method"] == "numeric" and len(m["ik"]["solutions"]) == 1
    assert m["ik"]["max_residual"] < 1e-9
    assert "no DH table" in out.text


def test_hw1_irb1600_seed002_study(irb1600):
    out = run("irb1600")
    study = out.results["seed002"]
    robot = irb1600
    for key in ("initial", "final"):
        e = study[key]
        assert e["report_q_position_error_m"] > 0.6
        for axes, c in e["conventions"].items():
            T = kin.pose_from_position_euler(e["pose"], axes)
            assert c["n_candidates"] == 8
            for s in c["solutions"]:
                np.testing.assert_allclose(kin.fk(robot, s), T, atol=1e-9)
    assert study["initial"]["conventions"]["zyx"]["n_within_limits"] == 4
    assert study["final"]["conventions"]["zyx"]["n_within_limits"] == 0
    # its q3 = 2.1561 rad is the pose −4.1271 rad, inside J3's −245° … +65° (a revolute joint judged modulo 2π)
    assert study["final"]["report_q"][2] == 2.1561 and study["final"]["report_q_within_limits"]
    assert study["initial"]["required_wrist_offset_m"] > 0.9
    assert any("FK position error" in c.quantity for c in out.comparisons)


@pytest.mark.slow  # ~2 s of CPU time
def test_hw1_symbolic_matches_numbers(rrr):
    sympy = pytest.importorskip("sympy")
    out = run("rrr", symbolic=True)
    sym = out.metrics["symbolic"]
    q = np.array([0.4, -0.3, 1.1])
    values = {"theta_1": q[0], "theta_2": q[1], "theta_3": q[2], "l_1": 1.0, "l_2": 1.2, "l_3": 2.0, "l_4": 3.7}
    robot = rrr
    J = np.array([[float(sympy.sympify(e).subs(values)) for e in row] for row in sym["J"]])
    H = np.array([[float(sympy.sympify(e).subs(values)) for e in row] for row in sym["H"]])
    np.testing.assert_allclose(J, kin.jacobian(robot, q), atol=1e-12)
    np.testing.assert_allclose(H, kin.fk(robot, q), atol=1e-12)
    assert "symbolic J" in out.text


def test_hw1_symbolic_missing_module_says_so(monkeypatch):
    monkeypatch.setitem(sys.modules, "acs.symbolic", None)  # import raises ImportError
    out = run("rrr", symbolic=True)
    assert "acs.symbolic is not available" in out.text
    assert "symbolic" not in out.metrics
