"""Homeworks 6–8 and the seed 001 / 002 joint-space studies as commands: each runs (quick) for every
arm it applies to, its printed numbers agree with the theory computed here independently, the
seed 002 comparisons are filled, and bad input ends in the right exit code and message."""
from __future__ import annotations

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
from acs.robot import load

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
    assert out.metrics["status"] == "ok"
    assert out.robot == robot and out.text.count("\n") > 5
    for res in out.results.values():
        assert res.status == "ok" and np.all(np.isfinite(res.q))


def test_seed_tags():
    assert experiments.get("seed001_joint").seed == "001"
    assert experiments.get("seed002_ijc").seed == "002"
    assert experiments.get("seed002_jsid").seed == "002"


def test_hw6_table_matches_theory_on_the_rrr():
    """The quick run (9 s after the step): PD without g settles where Kp e = g(q_d − e) (checked
    here with g at the simulated rest state), PD + g(q) and PD + g(q_d) reach zero error."""
    out = _run("hw6", "rrr")
    m = out.metrics
    robot = load("rrr")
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


def test_hw7_settling_and_torque_table():
    """t_s (2 %) of a critically damped loop is 5.834 / ωn; the peak torque is the one at t = 0,
    B(q0) Kp e0 + g(q0), so it grows as ωn²."""
    out = _run("hw7", "rrr")
    m = out.metrics
    robot = load("rrr")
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


def test_seed002_ijc_matches_theory_and_is_compared_with_the_report():
    out = _run("seed002_ijc")
    m = out.metrics
    assert m["max_abs_ijc_vs_theory"] < 1e-6
    # independently of the experiment's own theory: at the simulated rest q_ss = q_f − e the PD's
    # stiffness K Kp = ωn² (r² J_m + d_ii(q_ss)) balances gravity, joint by joint
    irb = load("irb1600")
    e = np.asarray(m["error_ijc"])
    q_ss = np.asarray(m["q_final"]) - e
    J = np.array([mo.gear_ratio**2 * mo.rotor_inertia for mo in irb.motors]) + np.diag(dyn.mass_matrix(irb, q_ss))
    g = dyn.gravity(irb, q_ss)
    np.testing.assert_allclose((10 * np.pi) ** 2 * J * e, g, atol=1e-6 * max(1.0, np.abs(g).max()))
    assert np.max(np.abs(e)) > 1e-3
    assert np.max(np.abs(m["error_pd_gravity"])) < 1e-6
    # J1's target π is at its limit, J2's and J3's π are beyond theirs
    assert [w for w in out.warnings if "q_final[1]" in w] and [w for w in out.warnings if "q_final[2]" in w]
    assert not [w for w in out.warnings if "q_final[0]" in w]
    quantities = [c.quantity for c in out.comparisons]
    assert len(quantities) == 18 and all(c.reason for c in out.comparisons)
    pub = {c.quantity: c.published for c in out.comparisons}
    assert pub["IJC steady error J1 [rad]"] == -0.011 and pub["PD+g steady error J6 [rad]"] == -0.0011


def test_seed002_jsid_refutes_zero_error_with_095g():
    out = _run("seed002_jsid")
    m = out.metrics
    assert np.max(np.abs(m["error_inverse_dynamics"])) < 1e-8
    assert np.max(np.abs(m["error_0.95g"])) > 1e-4
    np.testing.assert_allclose(m["error_0.95g"], m["error_0.95g_exact"], atol=1e-7)
    assert any("velocity limit of J1" in w and "1.7766" in w for w in out.warnings)
    coeffs = [c for c in out.comparisons if c.quantity.startswith("quintic")]
    assert len(coeffs) == 18 and all(abs(c.deviation) <= c.tolerance for c in coeffs)
    claim = [c for c in out.comparisons if c.quantity.startswith("0.95 g steady offset")]
    assert claim and claim[0].published == 0.0 and claim[0].acs > 1e-4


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
    assert rc == 2 and "--wn: must be a positive number" in capsys.readouterr().err


SCRIPTS = {"hw06_pd_gravity.py": "hw6", "hw07_inverse_dynamics.py": "hw7", "hw08_adaptive.py": "hw8",
           "seed001_joint.py": "seed001_joint", "seed002_ijc.py": "seed002_ijc", "seed002_jsid.py": "seed002_jsid"}


def test_scripts_are_two_line_calls_into_the_cli():
    for fname, name in SCRIPTS.items():
        lines = (ROOT / "scripts" / fname).read_text().strip().splitlines()
        assert len(lines) == 2 and "from acs.cli import main" in lines[0]
        assert f'main(["{name}", *sys.argv[1:]])' in lines[1]


def test_script_end_to_end(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "seed002_jsid.py"), "--quick", "--no-plots",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Verdict on seed 002's claim" in proc.stdout
    assert "velocity limit of J1" in proc.stderr
