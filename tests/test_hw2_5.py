"""Homeworks 2–5 through the command line (acs.cli.main), their outputs against independent values.

Each run goes through ``acs.cli.main([...])`` exactly as a user types it; ``--json`` output is
parsed and its numbers are recomputed here from acs.dynamics / acs.kinematics or from the
reports' formulas. Bad input ends in exit code 2 and one line on stderr.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import acs
from acs import dynamics as dyn
from acs import kinematics as kin
from acs.cli import main
from acs.lagrange import Lagrangian
from acs.newton_euler import NewtonEuler

ROOT = Path(__file__).resolve().parents[1]
PI2 = math.pi / 2


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def run_json(capsys, *argv: str) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_registered():
    from acs import experiments

    reg = experiments.load_all()
    for name in ("hw2", "hw3", "hw4", "hw5"):
        assert reg[name].group == "dynamics" and reg[name].robots == ("rrr", "rpr", "irb1600")


# ------------------------------------------------------------------------------------ hw2


def test_hw2_rrr_text_and_json(rrr, capsys):
    code, out, _ = run(capsys, "hw2", "--robot", "rrr", "--quick")
    assert code == 0
    assert "U = 209.934*sin(theta_2) + 148.8177*sin(theta_2 + theta_3) + 230.0445" in out
    assert "maximal at q = (0, π/2, 0)" in out and "confirmed" in out and "NOT" not in out
    js = run_json(capsys, "hw2", "--robot", "rrr", "--quick")
    m = js["metrics"]
    assert m["status"] == "ok"
    assert m["U_coefficients"]["sin(theta_2 + theta_3)"] == pytest.approx(8.2 * 9.81 * 1.85, rel=1e-12)
    assert m["U_coefficients"]["sin(theta_2)"] == pytest.approx(9.81 * 21.4, rel=1e-12)
    assert m["U_max"]["claim_confirmed"] is True
    q_max = np.array(m["U_max"]["q"])
    assert q_max[1] == pytest.approx(PI2, abs=1e-4) and q_max[2] == pytest.approx(0.0, abs=1e-4)
    assert m["U_max"]["U"] == pytest.approx(dyn.potential_energy(rrr, [0.0, PI2, 0.0]), abs=1e-8)
    assert round(m["m4_fit"]["m4"], 1) == 8.2 and m["m4_fit"]["rms"] < 0.05 and m["m4_fit"]["rms_3_7"] > 30
    for c in js["comparisons"]:
        assert abs(c["deviation"]) < 0.05, c
    # T at the state: recomputed from B
    robot = rrr
    q, v = np.array(m["q"]), np.array(m["v"])
    assert m["T"] == pytest.approx(0.5 * v @ dyn.mass_matrix(robot, q) @ v, rel=1e-12)


def test_hw2_rpr_u12_and_t13(capsys):
    js = run_json(capsys, "hw2", "--robot", "rpr", "--quick", "--q", "0.4", "0.1", "1.1", "--v", "0.5", "-1", "2")
    m = js["metrics"]
    assert m["q"] == [0.4, 0.1, 1.1] and m["v"] == [0.5, -1.0, 2.0]
    q1, _, q3 = m["q"]
    assert m["U"] == pytest.approx(9.81 * math.sin(q1) + 0.7848 * math.cos(q3) * math.sin(q1) + 4.4145, abs=1e-12)
    comps = {c["quantity"]: c for c in js["comparisons"]}
    for k in ("sin q1", "cos q3 sin q1", "1"):
        assert abs(comps[f"U (12) coefficient of {k} [J]"]["deviation"]) < 1e-9
    t13 = comps["T(q, q̇) at the state [J] vs (13)"]
    assert abs(t13["deviation"]) > 1e-3  # (13) is not our T: B (14) is not Table 1's B


def test_hw2_symbolic_prints_t(capsys):
    code, out, _ = run(capsys, "hw2", "--robot", "rpr", "--quick", "--symbolic")
    assert code == 0
    assert "T(q, q̇) = 0.0095*qdot_1**2*cos(q_3)**2 + 0.032*qdot_1**2*cos(q_3) + 0.2276*qdot_1**2" in out
    assert "parametric: U = " in out


# ------------------------------------------------------------------------------------ hw3


def test_hw3_rrr_gravity_table(rrr, capsys):
    code, out, _ = run(capsys, "hw3", "--robot", "rrr")
    assert code == 0
    assert "seed 000 §3.3" in out and "358.7517" in out and "209.9340" in out
    js = run_json(capsys, "hw3", "--robot", "rrr")
    robot = rrr
    table = js["metrics"]["gravity_table"]
    assert [tuple(t["q"]) for t in table] == [(0, 0, 0), (0, 0, PI2), (0, PI2, 0), (0, PI2, PI2)]
    for t in table:
        np.testing.assert_allclose(t["acs"], dyn.gravity(robot, t["q"]), atol=1e-12)
        assert np.max(np.abs(np.array(t["acs"]) - t["published"])) < 0.06
    assert len(js["comparisons"]) == 12 and all(abs(c["deviation"]) < 0.1 for c in js["comparisons"])
    m = js["metrics"]
    q, v = np.array(m["q"]), np.array(m["v"])
    # against the hand-written models (not the Pinocchio calls hw3 makes): B from Newton–Euler runs,
    # C from the Lagrangian's Christoffel symbols
    np.testing.assert_allclose(m["B"], NewtonEuler(robot).mass_matrix(q), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(m["C"], Lagrangian(robot).coriolis_matrix(q, v), rtol=1e-9, atol=1e-9)
    assert m["lagrangian_relative_difference"] < 1e-9 and m["skew_residual"] < 1e-9


def test_hw3_rpr_g16_and_b14(capsys):
    js = run_json(capsys, "hw3", "--robot", "rpr")
    for t in js["metrics"]["gravity_table"]:
        q1, _, q3 = t["q"]
        g16 = [0.3924 * math.cos(q1) * (2 * math.cos(q3) + 25), 0.0, -0.7848 * math.sin(q1) * math.sin(q3)]
        np.testing.assert_allclose(t["acs"], g16, atol=1e-12)
    terms = js["metrics"]["B_terms"]["acs"]
    assert terms == pytest.approx({"B11: 1": 0.4552, "B11: cos q3": 0.064, "B11: cos² q3": 0.019, "B22": 2.0,
                                   "B23: cos q3": -0.08, "B33": 0.0192}, abs=1e-12)
    reproduced = {c["quantity"] for c in js["comparisons"] if c["reason"] == "reproduced"}
    assert reproduced == {"B (14) B11: cos q3", "B (14) B22", "B (14) B23: cos q3"}


@pytest.mark.slow  # ~2 s of CPU time
def test_hw3_symbolic_closed_forms(capsys):
    js = run_json(capsys, "hw3", "--robot", "rrr", "--symbolic", "--q", "0.1", "0.2", "0.3")
    sym = js["metrics"]["symbolic"]
    assert sym["g"][0] == "0" and "148.8177*cos(theta_2 + theta_3)" in sym["g"][2]
    assert "\\cos" in sym["B_latex"]
    code, out, _ = run(capsys, "hw3", "--robot", "irb1600", "--symbolic", "--quick")
    assert code == 0 and "g[2,1] = " in out and "at most 3 joints" in out


def test_hw3_irb1600_and_urdf_path(irb1600, capsys):
    js = run_json(capsys, "hw3", "--robot", "irb1600")
    robot = irb1600
    np.testing.assert_allclose(js["metrics"]["gravity_table"]["calibration"], NewtonEuler(robot).gravity(np.zeros(6)),
                               rtol=1e-9, atol=1e-9)
    code, out, _ = run(capsys, "hw3", "--robot", str(ROOT / "acs" / "urdf" / "rrr.urdf"))
    assert code == 0 and "gravity torques at the named poses" in out


# ------------------------------------------------------------------------------------ hw4


def test_hw4_newton_euler_vs_pinocchio_vs_lagrangian(irb1600, capsys):
    js = run_json(capsys, "hw4", "--robot", "irb1600", "--q", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6",
                  "--v", "1", "-1", "1", "-1", "1", "-1", "--a", "0", "1", "0", "1", "0", "1")
    m = js["metrics"]
    assert m["status"] == "ok" and m["max_relative_difference"] < 1e-9
    assert len(m["states"]) == 5
    given = m["states"][0]
    assert given["label"] == "given" and given["q"] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    robot = irb1600
    q, v, a = given["q"], given["v"], given["a"]
    # every column against a computation other than the one that produced it, recomputed here
    tau = dyn.inverse_dynamics(robot, q, v, a)
    lag = Lagrangian(robot)
    by_hand = lag.mass_matrix(q) @ np.array(a) + lag.coriolis_matrix(q, v) @ np.array(v) + lag.gravity(q)
    np.testing.assert_allclose(given["rnea"], by_hand, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(given["newton_euler"], tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(given["lagrangian"], tau, rtol=1e-9, atol=1e-9)
    static = m["states"][1]
    np.testing.assert_allclose(static["newton_euler"], dyn.gravity(robot, static["q"]), rtol=1e-9, atol=1e-9)
    # §4.2: B, C q̇, g from RNE runs against CRBA, Pinocchio's C q̇ and g
    fr = m["from_rne"]
    np.testing.assert_allclose(fr["B"]["newton_euler"], dyn.mass_matrix(robot, q), rtol=1e-9, atol=1e-12)
    g = dyn.gravity(robot, q)
    np.testing.assert_allclose(fr["g"]["newton_euler"], g, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fr["Cv"]["newton_euler"], dyn.nonlinear_effects(robot, q, v) - g, rtol=1e-9,
                               atol=1e-9)
    # the per-link passes: the base carries the weight; the joint rows give τ = μᵀz
    links = {lk["link"]: lk for lk in m["links"]}
    assert set(robot.joint_names) <= {lk["joint"] for lk in m["links"]}
    for name in robot.joint_names:
        lk = next(x for x in m["links"] if x["joint"] == name)
        assert lk["moment"][2] == pytest.approx(tau[robot.joint_names.index(name)], rel=1e-9, abs=1e-9)
    assert links["link1"]["mass"] > 0
    code, out, _ = run(capsys, "hw4", "--robot", "rpr", "--quick")
    assert code == 0
    for s in ("Newton–Euler", "Pinocchio RNEA", "Lagrangian", "column i of B(q) = RNE(q, 0, e_i) − g(q)",
              "p̈_C [m/s²]", "μ about origin [N m]", "fᵀz"):
        assert s in out, s


def test_hw4_ur5_and_panda_on_the_command_line(capsys):
    for name in ("ur5", "panda"):
        js = run_json(capsys, "hw4", "--robot", name, "--quick")
        m = js["metrics"]
        robot = acs.load(name)
        given = m["states"][0]
        np.testing.assert_allclose(given["newton_euler"],
                                   dyn.inverse_dynamics(robot, given["q"], given["v"], given["a"]),
                                   rtol=1e-9, atol=1e-9)
        assert m["status"] == "ok"


# ------------------------------------------------------------------------------------ hw5


def test_hw5_operational_space(rrr, capsys):
    q = [0.3, 0.8, -1.1]
    js = run_json(capsys, "hw5", "--robot", "rrr", "--q", *map(str, q))
    m = js["metrics"]
    robot = rrr
    J = kin.analytical_jacobian(robot, q)[:3]
    B = dyn.mass_matrix(robot, q)
    Lam = np.linalg.inv(J @ np.linalg.solve(B, J.T))
    np.testing.assert_allclose(m["Lambda"], Lam, rtol=1e-10)
    np.testing.assert_allclose(m["eta"], np.linalg.solve(J.T, dyn.gravity(robot, q)), rtol=1e-10, atol=1e-10)
    assert m["consistency"]["relative_difference"] < 1e-12 and m["singular"] is False
    js = run_json(capsys, "hw5", "--robot", "irb1600", "--kind", "geometric")
    assert js["metrics"]["kind"] == "geometric" and np.array(js["metrics"]["Lambda"]).shape == (6, 6)
    assert js["metrics"]["consistency"]["relative_difference"] < 1e-10
    code, out, _ = run(capsys, "hw5", "--robot", "rpr", "--symbolic")
    assert code == 0 and "J_A[4,3] = " in out and "Λ = (J B⁻¹ Jᵀ)⁻¹" in out


def test_hw5_singular_configuration_warns(capsys):
    code, out, err = run(capsys, "hw5", "--robot", "rrr", "--q", "0", "0", "0")  # stretched: singular
    assert code == 0
    assert "ill conditioned" in err and "nan" not in out.lower()


# ------------------------------------------------------------------------------------ bad input


@pytest.mark.parametrize("argv,message", [
    (["hw3", "--robot", "rrr", "--q", "1", "2"], "--q: expected shape (3,), got (2,)"),
    (["hw2", "--robot", "rpr", "--v", "1"], "--v: expected shape (3,), got (1,)"),
    (["hw4", "--robot", "rrr", "--a", "1", "2", "3", "4"], "--a: expected shape (3,), got (4,)"),
    (["hw5", "--robot", "rrr", "--q", "0", "nan", "0"], "--q: entries [1] are not finite"),
    (["hw3", "--robot", "nosuch"], "unknown robot 'nosuch'; known:"),
    (["hw2", "--robot", "missing/arm.urdf"], "no such URDF file"),
])
def test_bad_input_exit_2_one_line(capsys, argv, message):
    from acs import experiments

    code, out, err = run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    # stdout holds at most the header, printed as the run starts (before the run reads its --q, --v, --a)
    exp = experiments.get(argv[0])
    assert out in ("", f"== {exp.name} ({argv[2]}): {exp.title}\n")


@pytest.mark.slow  # ~3 s of CPU time
def test_script_end_to_end():
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "hw03_dynamic_model.py"), "--robot", "rrr",
                          "--json"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["metrics"]["gravity_table"][0]["published"] == [0.0, 358.7, 148.8]


def test_vanishing_torque_is_not_a_disagreement(capsys):
    """link1 pointing up at rest: τ = g = 0 up to 1e-15; the check is relative to max(‖τ‖, 1 N m)."""
    for hw in ("hw3", "hw4"):
        js = run_json(capsys, hw, "--robot", "link1", "--q", "0", "--quick")
        assert js["metrics"]["status"] == "ok"
    js = run_json(capsys, "hw3", "--robot", "link1", "--q", "0.7", "--v", "2")
    np.testing.assert_allclose(js["metrics"]["B"], [[5.0]], atol=1e-12)
    np.testing.assert_allclose(js["metrics"]["g"], [-19.6 * math.sin(0.7)], atol=1e-12)
