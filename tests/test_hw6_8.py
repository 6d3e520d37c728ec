"""Homeworks 6–8 and the seed 001 / 002 joint-space studies as commands: each runs (quick) for every
arm it applies to, its printed numbers agree with the theory computed here independently, the
seed 002 comparisons are filled, and bad input ends in the right exit code and message."""
from __future__ import annotations

import ast
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from acs import dynamics as dyn
from acs import experiments
from acs.cli import main
from acs.experiments import Options

ROOT = Path(__file__).resolve().parents[1]
MINE = ("hw6", "hw7", "hw8", "seed001_joint", "seed002_ijc", "seed002_jsid")


_CACHE: dict = {}


def _run(name: str, robot: str | None = None, **kw):
    """Run an experiment (quick, no plots by default); the default runs are shared between tests."""
    exp = experiments.get(name)
    robot = robot or exp.default_robot or exp.robots[0]
    key = (name, robot) if not kw else None
    if key in _CACHE:
        return _CACHE[key]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = exp.run(robot, Options(quick=kw.pop("quick", True), plots=kw.pop("plots", False), **kw))
    if key is not None:
        _CACHE[key] = out
    return out


@pytest.mark.parametrize("name, robot", [(n, r) for n in MINE for r in experiments.get(n).robots])
def test_every_joint_control_experiment_runs_quick(name, robot):
    out = _run(name, robot)
    assert out.status.passed and out.metrics["status"] in ("ok", "warning")  # warning: it finished, with warnings
    assert out.robot == robot and out.text.count("\n") > 5
    for res in out.results.values():
        assert res.status == "ok" and np.all(np.isfinite(res.q))


def test_seed_tags():
    assert experiments.get("seed001_joint").seed == "001"
    assert experiments.get("seed002_ijc").seed == "002"
    assert experiments.get("seed002_jsid").seed == "002"


def test_hw6_table_matches_theory_on_the_rrr(rrr):
    """The quick run (9 s after the step): PD without g settles where Kp e = g(q_d − e) (checked
    here with g at the simulated rest state), PD + g(q) and PD + g(q_d) reach zero error."""
    out = _run("hw6", "rrr")
    m = out.metrics
    robot = rrr
    kp = np.asarray(m["kp"])
    e_pd = np.asarray(m["error_pd"])
    q_rest = np.asarray(m["q_d"]) - e_pd
    np.testing.assert_allclose(kp * e_pd, dyn.gravity(robot, q_rest), atol=1e-4 * kp.max())
    assert np.max(np.abs(e_pd - np.asarray(m["error_pd_theory"]))) < 1e-4
    assert np.max(np.abs(m["error_pd_gravity"])) < 1e-6
    assert np.max(np.abs(m["error_pd_gravity_qd"])) < 1e-6
    assert np.max(m["transient_difference_g_vs_gqd"]) > 1e-3
    assert m["min_eig_kp_plus_dg"] > 0
    assert np.all(np.asarray(m["noise_rms_deviation"]) > 0)


def test_hw7_settling_and_torque_table(rrr):
    """t_s (2 %) of a critically damped loop is 5.834 / ωn; the peak torque is the one at t = 0,
    B(q0) Kp e0 + g(q0), so it grows as ωn²."""
    out = _run("hw7", "rrr")
    m = out.metrics
    robot = rrr
    q0, q_d = np.zeros(3), np.asarray(m["q_d"])
    for row in m["sweep"]:
        assert abs(row["settling_sim"] - 5.8339 / row["wn"]) <= 2 * m["dt"]
        if row["wn"] >= 20:
            tau0 = dyn.mass_matrix(robot, q0) @ (row["wn"] ** 2 * (q_d - q0)) + dyn.gravity(robot, q0)
            np.testing.assert_allclose(row["peak_tau"], np.abs(tau0), rtol=1e-9)
    assert m["max_acc_minus_y"] < 1e-9
    e95, exact = np.asarray(m["error_0.95g"]), np.asarray(m["error_0.95g_exact"])
    big = np.abs(exact) > 1e-6
    np.testing.assert_allclose(e95[big], exact[big], rtol=0.02)
    assert "0.95 g" in out.text and "Settling time" in out.text


def test_hw7_settling_and_torque_table_on_the_irb1600_with_its_rotors(irb1600):
    """The same table on the IRB1600, which runs with its rotors: the peak torque is the one at t = 0,
    (B(q0) + r²J_m) Kp e0 + g(q0) — the rotor-less B(q0) Kp e0 + g(q0) is off by far more than the tolerance."""
    out = _run("hw7", "irb1600")
    m = out.metrics
    robot = irb1600
    arm = np.array([mo.gear_ratio**2 * mo.rotor_inertia for mo in robot.motors])
    np.testing.assert_allclose(m["armature"], arm, rtol=1e-15)
    q0, q_d = robot.home(), np.asarray(m["q_d"])
    checked = 0
    for row in m["sweep"]:
        assert abs(row["settling_sim"] - 5.8339 / row["wn"]) <= 3 * m["dt"]
        if row["wn"] >= 20:
            B = dyn.mass_matrix(robot, q0)
            tau0 = (B + np.diag(arm)) @ (row["wn"] ** 2 * (q_d - q0)) + dyn.gravity(robot, q0)
            np.testing.assert_allclose(row["peak_tau"], np.abs(tau0), rtol=1e-9)
            rigid = np.abs(B @ (row["wn"] ** 2 * (q_d - q0)) + dyn.gravity(robot, q0))
            assert np.max(np.abs(row["peak_tau"] - rigid) / np.abs(tau0)) > 0.1
            checked += 1
    assert checked >= 1


def test_seed002_ijc_matches_theory_and_is_compared_with_the_report(irb1600):
    out = _run("seed002_ijc")
    m = out.metrics
    assert m["max_abs_ijc_vs_theory"] < 1e-6
    # independently of the experiment's own theory: at the simulated rest q_ss = q_f − e the PD's
    # stiffness K Kp = ωn² (r² J_m + d_ii(q_ss)) balances gravity, joint by joint
    irb = irb1600
    e = np.asarray(m["error_ijc"])
    q_ss = np.asarray(m["q_final"]) - e
    J = np.array([mo.gear_ratio**2 * mo.rotor_inertia for mo in irb.motors]) + np.diag(dyn.mass_matrix(irb, q_ss))
    g = dyn.gravity(irb, q_ss)
    np.testing.assert_allclose((10 * np.pi) ** 2 * J * e, g, atol=1e-6 * max(1.0, np.abs(g).max()))
    assert np.max(np.abs(e)) > 1e-3
    assert np.max(np.abs(m["error_pd_gravity"])) < 1e-6
    # J1's target π is at its limit, J2's π is beyond its [−90°, 120°]; J3's π is the pose −π, inside −245° … +65°
    assert [w for w in out.warnings if "q_final[1]" in w] and not [w for w in out.warnings if "q_final[2]" in w]
    assert not [w for w in out.warnings if "q_final[0]" in w]
    quantities = [c.quantity for c in out.comparisons]
    assert len(quantities) == 24 and all(c.reason for c in out.comparisons)
    pub = {c.quantity: c.published for c in out.comparisons}
    assert pub["IJC steady error J1 [rad]"] == -0.011 and pub["PD+g steady error J6 [rad]"] == -0.0011


#: seed 002's report text (the reports beside this checkout, as tests/test_published.py finds them)
SEED002_TEXT = ROOT.parent / "shared" / "seeds" / "002_0d332a71ca00427c.txt"


def _report_table(header: str, n: int = 6) -> list[list[str]]:
    """The ``n`` rows after the line ``header`` in seed 002's text, as printed strings."""
    lines = SEED002_TEXT.read_text(encoding="utf-8").splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip() == header)
    return [ln.split("\t")[1:] for ln in lines[k + 1:k + 1 + n]]


@pytest.mark.skipif(not SEED002_TEXT.is_file(), reason="shared/seeds not beside this checkout")
def test_seed002_ijc_table_shipped_is_the_reports():
    """published.json's IJC and PD + g tables are the report's, digit for digit (the text is the independent
    source), and the PD + g one is consistent in itself (q_final − q_d to its rounding), the IJC one is not."""
    from acs.experiments import published

    head = "Joint\t$q_{desired}$\t$q_{final}$\tNumerical Error"
    pub = published()["002_irb1600"]["independent_joint"]
    for header, key, cols in ((head + "\tTheoretical Error", "ijc_table", 4), (head, "pd_gravity_table", 3)):
        printed = _report_table(header)
        assert [[float(x) for x in r[:cols]] for r in printed] == [r[:cols] for r in pub[key]["rows"]], key
    pd = np.array([[float(x) for x in r[:3]] for r in _report_table(head)])
    assert np.all(np.abs((pd[:, 1] - pd[:, 0]) - pd[:, 2]) <= 1e-4 + 1e-12)


def test_seed002_ijc_table_of_the_report_is_internally_inconsistent():
    """The report's q_final column and its 'numerical error' column disagree (q_final 3.1070 vs −0.011):
    acs's verdict (its metric) against the same classification made here from the decimal strings."""
    from decimal import Decimal

    from acs.experiments import published

    rows = published()["002_irb1600"]["independent_joint"]["ijc_table"]["rows"]
    qd, qf, err = ([Decimal(repr(r[k])) for r in rows] for k in range(3))
    diff = [a - b for a, b in zip(qd, qf)]                       # exact decimal arithmetic on the printed digits
    rel = [(b - a) / a for a, b in zip(qd, qf)]
    places = [Decimal(1).scaleb(e.as_tuple().exponent) for e in err]
    same = [r.quantize(p) == e for r, p, e in zip(rel, places, err)]
    mag = [not s_ and abs(r).quantize(p) == abs(e) for s_, r, p, e in zip(same, rel, places, err)]
    out = _run("seed002_ijc")
    c = out.metrics["report_table_consistency"]
    np.testing.assert_allclose(c["q_d_minus_q_final"], [float(d) for d in diff], rtol=0, atol=1e-12)
    assert c["consistent"] == (all(abs(d - e) <= Decimal("0.001") for d, e in zip(diff, err))
                               or all(abs(-d - e) <= Decimal("0.001") for d, e in zip(diff, err)))
    names = [f"J{i + 1}" for i in range(6)]
    assert c["relative_matches"] == [n for n, s_ in zip(names, same) if s_]
    assert c["relative_magnitude_only"] == [n for n, m in zip(names, mag) if m]
    assert c["relative_mismatch"] == [n for n, s_, m in zip(names, same, mag) if not s_ and not m]
    # which is, read out: inconsistent; the relative error on J1, J2, J6, in magnitude on J4, J5, not J3
    assert not c["consistent"]
    assert c["relative_matches"] == ["J1", "J2", "J6"] and c["relative_magnitude_only"] == ["J4", "J5"]
    assert c["relative_mismatch"] == ["J3"]
    assert "internally inconsistent" in out.text
    comps = {x.quantity: x for x in out.comparisons}
    assert comps["IJC final q J1 [rad]"].published == 3.107 and "inconsistent" in comps["IJC final q J1 [rad]"].reason
    assert all("not established" in w for w in out.warnings if "beyond joint" in w)


def test_seed002_jsid_refutes_zero_error_with_095g_in_both_cases():
    out = _run("seed002_jsid")
    for case in ("ik", "report"):
        m = out.metrics["cases"][case]
        assert np.max(np.abs(m["error_inverse_dynamics"])) < 1e-8
        assert np.max(np.abs(m["error_0.95g"])) > 1e-4
        np.testing.assert_allclose(m["error_0.95g"], m["error_0.95g_exact"], atol=1e-7)
    assert any("velocity limit of J1" in w and "1.7766" in w for w in out.warnings)
    coeffs = [c for c in out.comparisons if c.quantity.startswith("quintic")]
    assert len(coeffs) == 18 and all(abs(c.deviation) <= c.tolerance for c in coeffs)
    assert all(c.quantity.endswith("(case report)") for c in coeffs)
    claim = [c for c in out.comparisons if c.quantity.startswith("0.95 g steady offset")]
    assert claim and claim[0].published == 0.0 and claim[0].acs > 1e-4
    # the report's q_f[2] = 2.1561 is inside J3's range as 2.1561 − 2π, but the planned path from q_i[2] = 1.0618
    # crosses +65°: that is the violation named, conditional on acs's model
    assert not [w for w in out.warnings if "q_final[2]" in w]
    j3 = [w for w in out.warnings if "report: the planned quintic" in w]
    assert len(j3) == 1 and "leaves joint 3's range" in j3[0] and "through the upper limit" in j3[0]
    assert "not established" in j3[0] and "zeros and signs are unknown" in j3[0]


def test_seed002_jsid_solves_the_printed_goal_poses_and_chooses_as_stated(irb1600):
    from acs import kinematics as kin
    from acs.experiments.joint_control import seed002_ik_configurations
    from acs.experiments.scenarios import irb_seed_start

    irb = irb1600
    iks = seed002_ik_configurations(irb)
    poses = {"initial": (0.5, 1.0, 0.5, math.pi / 3, math.pi / 6, math.pi / 4),
             "final": (-0.5, 0.5, 0.5, math.pi / 3, math.pi / 6, math.pi / 4)}
    report = {"initial": [2.1845, -0.5092, 1.0618, 0.1590, 0.3621, -1.0926],
              "final": [-0.7922, -1.1405, 2.1561, -2.5294, 0.1293, 2.5357]}
    c, s = np.cos, np.sin

    def Rz(a):
        return np.array([[c(a), -s(a), 0], [s(a), c(a), 0], [0, 0, 1]])

    def Ry(a):
        return np.array([[c(a), 0, s(a)], [0, 1, 0], [-s(a), 0, c(a)]])

    for key, x in poses.items():
        e = iks[key]
        R = Rz(x[3]) @ Ry(x[4]) @ Rz(x[5])  # own target: R = Rz(φ) Ry(ϑ) Rz(ψ)
        assert len(e["solutions"]) == 8
        qs = np.array([s_["q"] for s_ in e["solutions"]])
        assert len({tuple(np.round(q, 6)) for q in qs}) == 8                  # eight distinct branches
        for sol in e["solutions"]:
            T = kin.fk(irb, sol["q"])
            assert np.max(np.abs(T[:3, 3] - x[:3])) < 1e-9 and np.max(np.abs(T[:3, :3] - R)) < 1e-9
            turned = sol["q"][:, None] + 2 * math.pi * np.arange(-3, 4)[None, :]   # every joint is revolute
            inside = bool(np.all(((turned >= irb.lower[:, None]) & (turned <= irb.upper[:, None])).any(axis=1)))
            assert sol["within_limits"] == inside
            assert sol["distance_to_report"] == pytest.approx(np.max(np.abs(sol["q"] - report[key])), abs=1e-12)
        inside = [s_ for s_ in e["solutions"] if s_["within_limits"]]
        pool = inside or e["solutions"]
        assert e["chosen"]["distance_to_report"] == min(s_["distance_to_report"] for s_ in pool)
    # initial: 4 of 8 inside the limits; the chosen one is the task-space study's start (seed002_ts_pd)
    assert iks["initial"]["n_within_limits"] == 4
    np.testing.assert_allclose(iks["initial"]["chosen"]["q"], irb_seed_start(irb), atol=1e-9)
    np.testing.assert_allclose(iks["initial"]["chosen"]["q"], [1.1089, 0.9216, -0.0323, 0.0331, -1.9371, -2.3978],
                               atol=5e-5)
    # final: none inside; the nearest to the report's vector, 2.0047 rad away, beyond J2's −90° by 0.8221 rad
    assert iks["final"]["n_within_limits"] == 0
    ch = iks["final"]["chosen"]
    np.testing.assert_allclose(ch["q"], [-0.7405, -2.3929, 0.1514, -2.3198, -0.7298, 1.9296], atol=5e-5)
    assert ch["distance_to_report"] == pytest.approx(2.0047, abs=1e-4)
    assert ch["excess"][1] == pytest.approx(-math.pi / 2 - ch["q"][1], abs=1e-12) and ch["excess"][1] > 0.82
    assert "J2 by 0.8221 rad" in iks["final"]["rule"]
    out = _run("seed002_jsid")
    np.testing.assert_allclose(out.metrics["cases"]["ik"]["q_final"], ch["q"], atol=1e-12)
    assert "chosen: ZYZ IK solution" in out.text and "== case report" in out.text and "== case ik" in out.text


def test_hw8_link1_adaptive_metrics():
    """Quick (6 s) run: the error shrinks in every case; with the persistently exciting reference θ̂
    converges at the predicted rate, with the report's sinusoid that rate is ~10³ times smaller
    (the full-length convergence is tested in test_adaptive.py)."""
    m = _run("hw8").metrics["cases"]
    for case in m.values():
        assert case["max_error_last_period"] < case["max_error_first_period"] / 2
    for key in ("pe_theta0_0.7", "pe_theta0_zero"):  # θ̂ → θ at the averaged rate Γ R
        assert abs(m[key]["measured_rate"] - m[key]["predicted_slowest_rate"]) < 0.15 * m[key]["predicted_slowest_rate"]
    assert m["sin_theta0_0.7"]["predicted_slowest_rate"] < 1e-2 * m["pe_theta0_0.7"]["predicted_slowest_rate"]


@pytest.mark.slow  # ~3 s of CPU time
def test_plots_and_metrics_are_written(tmp_path):
    out = _run("hw8", "link1", plots=True, out_dir=tmp_path)
    pngs = [f for f in out.files if f.suffix == ".png"]
    assert 1 <= len(pngs) <= 2  # --quick writes the first figures only
    for f in pngs:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "metrics.json").is_file()


def test_cli_unstable_gains_exit_1_with_time_and_joint(capsys, tmp_path):
    rc = main(["hw7", "--robot", "rrr", "--quick", "--no-plots", "--wn", "3000", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert rc == 1
    assert "diverged at t = 0.0020 s on joint 1" in captured.out
    assert "acs: hw7: diverged" in captured.err
    assert "Traceback" not in captured.err


def test_cli_negative_gains_exit_2(capsys):
    rc = main(["hw6", "--robot", "rrr", "--quick", "--no-plots", "--kp", "-5"])
    err = capsys.readouterr().err
    assert rc == 2 and "kp: gains must be non-negative" in err and "Traceback" not in err
    rc = main(["hw7", "--robot", "rrr", "--quick", "--no-plots", "--wn", "-1"])
    assert rc == 2 and "--wn: must be positive [rad/s], got -1" in capsys.readouterr().err


SCRIPTS = {"hw06_pd_gravity.py": "hw6", "hw07_inverse_dynamics.py": "hw7", "hw08_adaptive.py": "hw8",
           "seed001_joint.py": "seed001_joint", "seed002_ijc.py": "seed002_ijc", "seed002_jsid.py": "seed002_jsid"}


def test_scripts_are_thin_calls_into_the_cli():
    """Each script is a docstring, ``import sys``, ``from acs.cli import main`` and one
    ``sys.exit(main([NAME, *sys.argv[1:]]))``: nothing of its own (read with ast)."""
    for fname, name in SCRIPTS.items():
        body = ast.parse((ROOT / "scripts" / fname).read_text()).body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]  # the docstring
        assert [ast.unparse(node) for node in body] == [
            "import sys", "from acs.cli import main", f"sys.exit(main([{name!r}, *sys.argv[1:]]))"], fname


@pytest.mark.slow  # ~2 s of CPU time
def test_script_end_to_end(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "seed002_jsid.py"), "--quick", "--no-plots",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Verdict on seed 002's claim" in proc.stdout
    assert "velocity limit of J1" in proc.stderr


def test_irb1600_joint_space_runs_include_the_rotor_inertia(irb1600):
    """hw6/hw7 on the IRB1600 run the arm with its motors: r²J_m on B's diagonal in the plant and in the
    controllers' models (J4's Kp 13.71, not the rotor-less 1.420768; the 0.95 g J2 offset −0.00231, not −0.002135)."""
    robot = irb1600
    arm = np.array([m.gear_ratio**2 * m.rotor_inertia for m in robot.motors])
    m6 = _run("hw6", "irb1600").metrics
    q_d = np.asarray(m6["q_d"])
    np.testing.assert_allclose(m6["armature"], arm, rtol=1e-15)
    np.testing.assert_allclose(m6["kp"], 4.0**2 * (np.diag(dyn.mass_matrix(robot, q_d)) + arm), rtol=1e-12)
    assert m6["kp"][3] == pytest.approx(13.709, abs=1e-3)
    m7 = _run("hw7", "irb1600").metrics
    e95 = np.asarray(m7["error_0.95g"])
    # independent rest condition of the plant with rotors: Kp e = 0.05 (B(q) + r²J_m)⁻¹ g(q), q = q_d − e
    q_ss = np.asarray(m7["q_d"]) - e95
    rhs = 0.05 * np.linalg.solve(dyn.mass_matrix(robot, q_ss) + np.diag(arm), dyn.gravity(robot, q_ss))
    np.testing.assert_allclose(100.0 * e95, rhs, atol=1e-5)   # the quick run (2 s) is settled to 1e-7 rad
    assert e95[1] == pytest.approx(-0.00231, abs=5e-6)
    # the rotor-less arm would rest elsewhere: its rest condition is violated by far more than the tolerance
    rhs0 = 0.05 * np.linalg.solve(dyn.mass_matrix(robot, q_ss), dyn.gravity(robot, q_ss))
    assert np.max(np.abs(100.0 * e95 - rhs0)) > 0.05


@pytest.mark.slow  # ~8 s of CPU time: it draws every figure of hw6
def test_hw6_draws_each_run_once(tmp_path, monkeypatch):
    """The PD + g(q) run is drawn on its own; the g(q) vs g(q_d) comparison adds only the g(q_d) run
    (a --quick run, every figure drawn: the limit on a quick run's figures lifted)."""
    from acs.experiments import joint_control

    monkeypatch.setattr(joint_control, "QUICK_FIGURES", None)
    out = _run("hw6", "rrr", plots=True, out_dir=tmp_path)
    tracking = [key for key in out.figures if "compare" not in key]
    assert "pd_gravity" in out.figures and "pd_g_vs_gqd__g_q_d" in out.figures
    assert "pd_g_vs_gqd__g_q" not in out.figures
    runs = [r for r in out.results.values() if hasattr(r, "q_ref")]
    assert len(tracking) == len(runs)  # one tracking figure per simulated run
