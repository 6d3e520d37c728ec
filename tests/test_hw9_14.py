"""Homeworks 9–14 and the task-space studies of seeds 001 and 002, run as commands in --quick mode."""
from __future__ import annotations

import warnings

import pytest

from acs import experiments
from acs.cli import main
from acs.experiments import Options


def _run(name, robot=None, tmp_path=None, plots=False, **extra):
    opts = Options(quick=True, plots=plots, out_dir=tmp_path, extra=extra)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return experiments.get(name).run(robot, opts)


def test_registered_with_their_seeds():
    reg = experiments.load_all()
    for name in ("hw9", "hw10", "hw11", "hw12", "hw13", "hw14"):
        assert reg[name].seed == "000" and "rrr" in reg[name].robots
    assert reg["seed001_os_pd"].seed == "001"
    for name in ("seed002_ts_equivalence", "seed002_ts_pd", "seed002_motor_damping"):
        assert reg[name].seed == "002" and reg[name].robots == ("irb1600",)


def test_hw9_rpr_offset_without_gravity_is_predicted(tmp_path):
    out = _run("hw9", "rpr", tmp_path, plots=True)
    assert out.metrics["status"] == "ok"
    assert out.metrics["pd_g"]["error_norm"] < 1e-4
    nog = out.metrics["pd_no_g"]
    assert nog["error_norm"] > 0.01                       # gravity really pulls the end effector off x_d
    assert nog["deviation_from_prediction"] < 1e-6        # … to the solution of J_Aᵀ K_P x̃ = g(q)
    assert {p.name for p in out.files} == {"pd_g_task.png", "pd_no_g_task.png"}
    assert all(p.stat().st_size > 10_000 for p in out.files)
    assert "x̃ predicted" in out.text


def test_hw9_irb1600_full_pose():
    out = _run("hw9", "irb1600", t_final=3.0)
    assert out.metrics["task"] == "pose" and out.metrics["status"] == "ok"
    assert out.metrics["pd_g"]["error_norm"] < 1e-4
    assert out.metrics["pd_no_g"]["error_norm"] > 0.25                   # a large offset (28 cm, 0.15 rad) …
    assert out.metrics["pd_no_g"]["deviation_from_prediction"] < 1e-3   # … predicted to < 1 mm after 3 s


def test_hw10_rrr_matches_the_second_order_response():
    out = _run("hw10", "rrr")
    sp = out.metrics["setpoint"]
    assert sp["max_dev_richardson"] < 1e-6
    assert sp["max_dev_dt"] > sp["max_dev_dt2"] > sp["max_dev_richardson"]
    assert out.metrics["line"]["max_tracking_error"] < 1e-3


def test_seed002_equivalence():
    out = _run("seed002_ts_equivalence", "irb1600")
    assert out.metrics["max_relative_difference"] < 1e-9
    assert out.metrics["samples"] >= 15


def test_seed002_motor_damping_table():
    out = _run("seed002_motor_damping", "irb1600", t_final=12.0, alphas=[1.0, 100.0])
    runs = out.metrics["runs"]
    assert set(runs) == {"1", "100"}
    # viscous damping does not move the equilibrium: with α = 1 the error vanishes …
    assert runs["1"]["final_error_norm"] < 1e-3
    # … while α = 100 is only slower (overdamped), still approaching at t_f
    assert runs["100"]["final_error_norm"] > runs["1"]["final_error_norm"]
    assert runs["100"]["settling_2pct"] > runs["1"]["settling_2pct"]
    assert "vanishes at rest" in out.text


def test_seed002_ts_pd_and_seed001():
    """Values, recomputed independently: seed 002 (b) starts at the printed initial position and its
    table is FK of the simulated final q against the transcribed report rows; seed 001's PD without g
    settles where J_pᵀ K_p x̃ = g(q) (evaluated here; solved with fsolve from the simulated end)."""
    import numpy as np
    from scipy.optimize import fsolve

    from acs import dynamics as dyn
    from acs import kinematics as kin
    from acs.experiments import published
    from acs.robot import load

    out = _run("seed002_ts_pd", "irb1600")
    assert out.metrics["status"] == "ok"
    irb = load("irb1600")
    pub = published()["002_irb1600"]["task_space"]
    res = out.results["alpha_0.1"]
    np.testing.assert_allclose(kin.fk(irb, res.q[0])[:3, 3], pub["ee_initial"][:3], atol=1e-9)
    x_end = kin.fk(irb, res.q[-1])[:3, 3]
    goal = np.array(pub["ee_final"][:3])
    comps = {c.quantity: c for c in out.comparisons}
    rows = pub["ss_error_alpha_0.1"]["rows"]
    for i, lab in enumerate("xyz"):
        c = comps[f"{lab}(t_f) [m]"]
        assert c.acs == pytest.approx(x_end[i], abs=1e-12)
        assert c.published == pytest.approx(abs(rows[i][1]) if lab == "z" else rows[i][1], abs=0)  # z: sign slip
    np.testing.assert_allclose(out.metrics["final_error"], goal - x_end, atol=1e-6)
    assert out.metrics["final_error_norm"] == pytest.approx(float(np.linalg.norm(goal - x_end)), rel=1e-9)
    assert out.metrics["final_error_norm"] < 0.5 * float(np.linalg.norm(goal - np.array(pub["ee_initial"][:3])))

    out = _run("seed001_os_pd", "rpr")
    m = out.metrics
    rpr = load("rpr")
    assert m["pd_g"]["error_norm"] < 1e-4
    np.testing.assert_allclose(m["pd_g"]["x_final"], kin.fk(rpr, out.results["pd_g"].q[-1])[:3, 3], atol=1e-7)
    np.testing.assert_allclose(m["pd_g"]["x_final"], m["x_d"], atol=1e-6)
    kp, x_d = np.diag(m["kp"]), np.array(m["x_d"])

    def equilibrium(q):
        return kin.jacobian(rpr, q)[:3].T @ kp @ (x_d - kin.fk(rpr, q)[:3, 3]) - dyn.gravity(rpr, q)

    q_end = out.results["pd_no_g"].q[-1]
    assert np.max(np.abs(equilibrium(q_end))) < 1e-3        # the simulated end is an equilibrium [N m] …
    q_eq = fsolve(equilibrium, q_end, xtol=1e-13)            # … of that equation (the nearest root)
    assert np.max(np.abs(equilibrium(q_eq))) < 1e-9
    np.testing.assert_allclose(m["pd_no_g_q_equilibrium"], q_eq, atol=1e-5)  # metrics' x_d has 6 decimals
    np.testing.assert_allclose(m["pd_no_g"]["x_final"], kin.fk(rpr, q_eq)[:3, 3], atol=1e-6)
    np.testing.assert_allclose(m["pd_no_g"]["error"], x_d - kin.fk(rpr, q_eq)[:3, 3], atol=1e-6)


def test_hw11_rrr_report_scenario_equilibria():
    out = _run("hw11", "rrr")
    assert out.metrics["status"] == "ok"
    cases = out.metrics["cases"]
    assert set(cases) == {"ke>>kp", "ke<<kp"}
    for c in cases.values():
        assert c["contact"] and c["z_deviation"] < 1e-4
        assert c["x_d"][2] < 2.6                           # the desired position is beyond the surface
    hi, lo = cases["ke>>kp"], cases["ke<<kp"]
    assert hi["x_final"][2] > 2.59 and lo["x_final"][2] < 2.27   # stops at the surface vs sinks near z_d
    assert "substeps" in out.text


def test_hw12_impedance(tmp_path):
    out = _run("hw12", "rrr")
    assert out.metrics["status"] == "ok"
    assert out.metrics["free_step"]["max_dev_richardson"] < 1e-6
    for case in out.metrics["cases"].values():
        assert len(case["contacts"]) == 2
        z = [c["x"][2] for c in case["contacts"]]
        assert abs(z[0] - z[1]) > 1e-3                     # two contacts, two different rest positions
        for c in case["contacts"]:
            assert c["z_deviation"] < 1e-4


@pytest.mark.parametrize("name", ["hw13", "hw14"])
def test_force_homeworks_regulate_the_force(name, tmp_path):
    out = _run(name, "rrr", tmp_path, plots=name == "hw13")
    if name == "hw13":
        assert {p.name for p in out.files} == {"hw13_task.png", "hw13_wrench.png"}
    m = out.metrics
    assert m["status"] == "ok" and m["contact"]
    assert m["force_relative_error"] < 0.01
    assert m["free_direction_error_final"] < 1e-4
    assert m["z_final"] == pytest.approx(m["z_predicted"], abs=1e-4)


def test_interaction_on_the_irb_full_pose():
    out = _run("hw14", "irb1600")
    assert out.metrics["status"] == "ok" and out.metrics["force_relative_error"] < 0.01


# ------------------------------------------------------------------------------ bad input through the CLI


@pytest.mark.parametrize("argv, needle", [
    (["hw9", "--task", "pose", "--quick", "--no-plots"], "cannot control"),
    (["hw11", "--ke", "-5", "--quick", "--no-plots"], "stiffness must be ≥ 0"),
    (["hw9", "--target", "0", "50", "1", "--quick", "--no-plots"], "not reachable"),
    (["seed002_motor_damping", "--alphas", "-1", "--quick", "--no-plots"], "α must be ≥ 0"),
])
def test_bad_input_is_one_clear_line(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_surface_never_reached_warns(capsys):
    assert main(["hw11", "--rest", "0.5", "--ke", "1e4", "--quick", "--no-plots", "--json"]) == 0
    cap = capsys.readouterr()
    assert "never reached the surface" in cap.err
    assert "NaN" not in cap.out and "nan" not in cap.out


def test_too_large_step_warns_with_the_safe_step(capsys):
    rc = main(["hw11", "--ke", "1e6", "--substeps", "1", "--quick", "--no-plots"])
    assert rc in (0, 1)   # the run may still be stable; the warning is what matters
    err = capsys.readouterr().err
    assert "too large for contact stiffness" in err and "use a step ≤" in err
