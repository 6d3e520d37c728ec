"""Homeworks 9–14 and the task-space studies of seeds 001 and 002, run as commands in --quick mode."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import acs
from acs import experiments
from acs.cli import main
from acs.experiments import Options
from acs.sim import closest_error_difference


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


@pytest.mark.slow  # ~4 s of CPU time
def test_hw9_rpr_offset_without_gravity_is_predicted(tmp_path):
    out = _run("hw9", "rpr", tmp_path, plots=True)
    assert out.metrics["status"] == "warning"                                 # the runs finished, with warnings …
    assert out.warnings and all("exceeded its velocity limit" in w for w in out.warnings)  # … of joint 2's speed
    assert out.metrics["pd_g"]["error_norm"] < 1e-4
    nog = out.metrics["pd_no_g"]
    assert nog["error_norm"] > 0.01                       # gravity really pulls the end effector off x_d
    assert nog["deviation_from_prediction"] < 1e-6        # … to the solution of J_Aᵀ K_P x̃ = g(q)
    assert {p.name for p in out.files} == {"pd_g_task.png", "pd_no_g_task.png", "metrics.json"}
    assert all(p.stat().st_size > 10_000 for p in out.files if p.suffix == ".png")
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


# ------------------------------------------------------------------------------ seed 002 (b)/(c): both readings

#: the report's (b)/(c) error table, z row with its sign flip undone (printed (−0.5, −0.4986, −0.0014), goal z = +0.5)
REPORT_ERR = np.array([0.0004, 0.0011, 0.0014])


def _overdamped_from_rest(e0, t, wn=4 * math.pi, zeta=5.0):
    """Own closed form of ë + 2ζω ė + ω² e = 0, e(0) = e0, ė(0) = 0 (ζ > 1), written here from the roots."""
    s = wn * math.sqrt(zeta**2 - 1)
    r1, r2 = -zeta * wn + s, -zeta * wn - s
    f = (r1 * np.exp(r2 * t) - r2 * np.exp(r1 * t)) / (r1 - r2)
    return np.outer(f, e0)


@pytest.fixture(scope="module")
def seed002_runs():
    """The α = 0.1 and α = 1 runs of both readings, 6 s (past t*), dt = 2 ms."""
    from acs.experiments import task_control as T

    irb = acs.load("irb1600")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        runs = {(law, a): T._seed002_run(irb, a, 6.0, 2e-3, law=law) for law in ("id", "pd") for a in (0.1, 1.0)}
    return irb, runs


@pytest.mark.slow  # ~3 s of CPU time
def test_seed002_id_reading_is_the_overdamped_closed_loop_and_alpha_independent(seed002_runs):
    irb, runs = seed002_runs
    goal = np.array([-0.5, 0.5, 0.5])
    res, _ = runs[("id", 0.1)]
    e = goal - res.x[:, :3]
    e0 = e[0]
    assert e0 == pytest.approx([-1.0, -0.5, 0.0], abs=1e-9)       # the IK start is the printed start position
    pred = _overdamped_from_rest(e0, res.t)
    # the loop of eq. (1)–(2), measured: ZOH (dt = 2 ms against the fast pole −124 1/s) costs ≤ 1.3 mm early on
    assert np.max(np.abs(e - pred)) < 1.5e-3
    late = res.t >= 3.0
    assert np.max(np.abs(e - pred)[late]) < 2e-5
    # t* from the own closed form: the time the norm passes the report's 1.8 mm
    t_fine = np.linspace(0, 6, 600_001)
    norm = np.linalg.norm(_overdamped_from_rest(e0, t_fine), axis=1)
    t_star = t_fine[np.argmax(norm <= np.linalg.norm(REPORT_ERR))]
    from acs.experiments import task_control as T

    assert T.seed002_report_horizon(float(np.linalg.norm(e0))) == pytest.approx(t_star, abs=2e-5)
    k = int(round(t_star / 2e-3))
    tables = {a: np.round(goal - runs[("id", a)][0].x[k, :3], 4) for a in (0.1, 1.0)}
    # the report's finding: the α = 0.1 and α = 1 tables are the same to 4 decimals (norm 0.0018: t* is solved for it)
    np.testing.assert_array_equal(tables[0.1], tables[1.0])
    assert np.linalg.norm(tables[0.1]) == pytest.approx(0.0018, abs=1e-4)
    # … but not its components: the decoupled loop moves along the start→goal line, z stays put, no overshoot
    np.testing.assert_array_equal(tables[0.1], [-0.0016, -0.0008, 0.0])
    assert np.all(np.sign(tables[0.1][:2]) != np.sign(REPORT_ERR[:2]))


def test_seed002_pd_reading_dissipates_its_lyapunov_energy_and_depends_on_alpha(seed002_runs):
    from acs import dynamics as dyn
    from acs import kinematics as kin
    from acs.experiments import task_control as T
    from acs.sim import MotorModel

    irb, runs = seed002_runs
    goal = np.array([-0.5, 0.5, 0.5])
    kp, kv = 16 * math.pi**2, 40 * math.pi
    for a in (0.1, 1.0):
        res, _ = runs[("pd", a)]
        mot = MotorModel.from_robot(irb, alpha=a)
        # V = ½ kp |x̃|² + ½ q̇ᵀ(B + r²J_m)q̇ and its dissipation P = q̇ᵀ(kv J_pᵀJ_p + r²αJ_m)q̇: V(0) − V(t) = ∫P
        V, P = [], []
        for k in range(0, len(res.t), 5):
            q, v = res.q[k], res.v[k]
            B = dyn.mass_matrix(irb, q) + np.diag(mot.reflected_inertia)
            Jp = kin.jacobian(irb, q)[:3]
            V.append(0.5 * kp * np.sum((goal - res.x[k, :3]) ** 2) + 0.5 * v @ B @ v)
            P.append(kv * np.sum((Jp @ v) ** 2) + v @ (mot.reflected_damping * v))
        V, P = np.array(V), np.array(P)
        tt = res.t[::5]
        dissipated = np.concatenate([[0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(tt))])
        assert np.all(np.diff(V) <= 1e-9 * V[0])                               # V never grows
        assert np.max(np.abs(V[0] - V - dissipated)) < 2e-3 * V[0]             # and falls by what it dissipates
    # at t* the two α give errors centimetres apart (the report's two tables are identical) …
    t_star = T.seed002_report_horizon(math.sqrt(1.25))
    k = int(round(t_star / 2e-3))
    ea, eb = (goal - runs[("pd", a)][0].x[k, :3] for a in (0.1, 1.0))
    assert np.max(np.abs(ea - eb)) > 0.005 and np.linalg.norm(ea) > 5 * np.linalg.norm(REPORT_ERR)
    # … and at no common time are both errors of the report's size within 6 s
    band = T.REPORT_BAND
    assert band == pytest.approx((0.0009124, 0.0036497), abs=1e-7)              # half to twice ‖REPORT_ERR‖
    assert closest_error_difference(runs[("pd", 0.1)][0], runs[("pd", 1.0)][0], goal, band) is None
    assert closest_error_difference(runs[("id", 0.1)][0], runs[("id", 1.0)][0], goal, band) < 5e-5


@pytest.mark.slow  # ~4 s of CPU time
def test_seed002_motor_damping_verdict_names_the_inverse_dynamics_reading():
    out = _run("seed002_motor_damping", "irb1600", alphas=[0.1, 1.0])
    v = out.metrics["verdict"]
    assert v["id"]["reproduces"] and not v["pd"]["reproduces"]
    assert v["id"]["difference_at_report"] < 5e-5 < 0.005 < v["pd"]["difference_at_report"]
    # t* is solved so that the id closed form's norm is ‖REPORT_ERR‖ (a match by construction, not a finding):
    # what is measured is that the simulated α = 0.1 run follows the test's own closed form at the logged
    # sample nearest t* (the zero-order hold's error there is below 2e-5 m) …
    id01 = out.metrics["runs"]["id"]["0.1"]
    pred = _overdamped_from_rest(np.array([-1.0, -0.5, 0.0]), np.array([id01["t_report"]]))[0]
    assert v["id"]["norms_at_report"][0] == pytest.approx(np.linalg.norm(pred), abs=2e-5)
    np.testing.assert_allclose(id01["error_at_report"], pred, rtol=0, atol=2e-5)
    # … that its components are not the report's (the norm agrees, the vector does not) …
    assert np.max(np.abs(np.array(id01["error_at_report"]) - REPORT_ERR)) > 1e-3
    # … and that α = 1, whose t* was not solved for, lands on the same table to 4 decimals
    np.testing.assert_array_equal(np.round(out.metrics["runs"]["id"]["1"]["error_at_report"], 4),
                                  np.round(id01["error_at_report"], 4))
    comps = {c.quantity: c for c in out.comparisons}
    c = comps["id: max |table(α = 0.1) − table(α = 1)| at t* [m]"]
    assert c.published == 0.0 and c.acs < c.tolerance
    assert ("verdict: the inverse dynamics (eq. 1–2) reading gives the same table for α = 0.1 and α = 1 (to 4 "
            "decimals at t*) — the one finding reproduced; the norm ≈ 0.0018 m holds by construction") in out.text
    assert "the components (-0.0016, -0.0008, 0.0000) of the id reading are not the report's" in out.text
    assert "ambiguous" in out.text


@pytest.mark.slow  # ~7 s of CPU time
def test_seed002_motor_damping_pd_transient_per_alpha():
    out = _run("seed002_motor_damping", "irb1600", t_final=12.0, alphas=[1.0, 100.0])
    runs = out.metrics["runs"]["pd"]
    assert set(runs) == {"1", "100"}
    # viscous damping does not move the equilibrium: with α = 1 the error vanishes …
    assert runs["1"]["final_error_norm"] < 1e-3
    # … while α = 100 is only slower (overdamped), still approaching at t_f
    assert runs["100"]["final_error_norm"] > 0.1
    assert runs["100"]["settling_2pct"] > runs["1"]["settling_2pct"]
    # the inverse-dynamics reading: α = 100's unmodelled damping slows it, still
    # ‖x̃(12 s)‖ ≈ ‖x̃(0)‖ f(12 s) = 3e-7 m for α = 1
    idr = out.metrics["runs"]["id"]
    assert idr["1"]["final_error_norm"] < 1e-6 and idr["100"]["settling_1mm"] > idr["1"]["settling_1mm"]
    assert "vanishes at rest" in out.text


@pytest.mark.slow  # ~2 s of CPU time
def test_seed002_ts_pd_shows_both_readings_beside_the_report():
    out = _run("seed002_ts_pd", "irb1600")
    assert out.metrics["status"] == "warning"  # it finished; the wrist leaves its range (warned, not stopped)
    assert out.warnings and all("left its range" in w for w in out.warnings)
    comps = {c.quantity: c for c in out.comparisons}
    t = out.metrics["t_report"]
    z_id = comps[f"id: z_d − z(t* = {t:.2f} s) [m]"]
    assert z_id.published == 0.0014 and abs(z_id.acs) < 1e-5 and "sign" in z_id.reason
    assert comps[f"id: x_d − x(t* = {t:.2f} s) [m]"].acs == pytest.approx(-0.00163, abs=1e-5)
    assert comps["pd: ‖x̃(t*)‖ [m]"].acs > 0.01
    np.testing.assert_allclose(out.metrics["id_prediction_at_report"], out.metrics["laws"]["id"]["error_at_report"],
                               atol=1e-5)
    assert "ambiguous" in out.text and "pd" in out.text and "id" in out.text
    # the goal pose's verdict, said once: every one of its 8 IK branches violates a limit
    assert "its full goal pose is outside the joint limits (all 8 solutions of its kinematics violate them)" in out.text
    assert "(outside joint limits)" not in out.text


@pytest.mark.slow  # ~2 s of CPU time
def test_seed002_ts_pd_starts_at_the_printed_pose_and_the_id_law_reaches_the_goal(irb1600):
    """Recomputed independently: both readings start at FK(q0) = the printed initial position, and the
    inverse-dynamics reading (quick run) has covered 99.9 % of the way to the printed goal."""
    import numpy as np

    from acs import kinematics as kin
    from acs.experiments import published

    out = _run("seed002_ts_pd", "irb1600")
    irb = irb1600
    pub = published()["002_irb1600"]["task_space"]
    for law in ("id", "pd"):
        res = out.results[f"{law}_alpha_0.1"]
        np.testing.assert_allclose(kin.fk(irb, res.q[0])[:3, 3], pub["ee_initial"][:3], atol=1e-9)
    x_end = kin.fk(irb, out.results["id_alpha_0.1"].q[-1])[:3, 3]
    start = np.linalg.norm(np.subtract(pub["ee_final"][:3], pub["ee_initial"][:3]))
    assert np.linalg.norm(x_end - pub["ee_final"][:3]) < 1e-3 * start


def test_seed001_os_pd(rpr):
    """seed 001's PD without g settles where J_pᵀ K_p x̃ = g(q) (evaluated here; solved with fsolve
    from the simulated end)."""
    import numpy as np
    from scipy.optimize import fsolve

    from acs import dynamics as dyn
    from acs import kinematics as kin

    out = _run("seed001_os_pd", "rpr")
    m = out.metrics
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


@pytest.mark.slow  # ~3 s of CPU time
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


@pytest.mark.slow  # ~6 s of CPU time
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
@pytest.mark.slow  # ~4 s of CPU time
def test_force_homeworks_regulate_the_force(name, tmp_path):
    out = _run(name, "rrr", tmp_path, plots=name == "hw13")
    if name == "hw13":
        assert {p.name for p in out.files} == {"hw13_task.png", "hw13_wrench.png", "metrics.json"}  # the scaffold's
    m = out.metrics
    assert m["status"] == "ok" and m["contact"]
    assert m["force_relative_error"] < 0.01
    assert m["free_direction_error_final"] < 1e-4
    assert m["z_final"] == pytest.approx(m["z_predicted"], abs=1e-4)


@pytest.mark.slow  # ~2 s of CPU time
def test_interaction_on_the_irb_full_pose():
    out = _run("hw14", "irb1600")
    assert out.status.passed and out.metrics["force_relative_error"] < 0.01  # "warning": joint 5 passes its limit


# ------------------------------------------------------------------------------ bad input through the CLI


@pytest.mark.parametrize("argv, needle", [
    (["hw9", "--task", "pose", "--quick", "--no-plots"], "cannot control"),
    (["hw11", "--ke", "-5", "--quick", "--no-plots"], "--ke: must be zero or positive [N/m], got -5"),
    (["hw9", "--target", "0", "50", "1", "--quick", "--no-plots"], "not reachable"),
    (["seed002_motor_damping", "--alphas", "-1", "--quick", "--no-plots"], "--alphas: must be zero or positive"),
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
