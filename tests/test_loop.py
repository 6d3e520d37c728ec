"""acs.loop: the closed loop as one record, and the analyses that must read the loop they claim to.

* every loop of ``acs linear hw6`` / ``hw7`` / ``hw9`` / ``hw10`` / ``seed001_joint`` / ``seed002_ijc`` /
  ``seed002_jsid``: its sampled
  linearization equals a central-difference Jacobian of the *simulated* one-period step map of the
  homework's declared loop (acs.sim.simulate over dt), to 1e-8 — a loop analysed with other gains
  (1.1 ωn moves entries by ~3e-3) or another plant (no rotors) fails;
* every loop with a stability boundary in ωn: the linear prediction against a bisection with
  acs.sim.simulate, within 1 %;
* the record's entry points (simulate, simulate_batch with and without a batched twin, linearize)
  against the library calls they stand for, and the sweep's defaults and horizon read from the loop.
"""
from __future__ import annotations

import argparse
import math
import warnings

import numpy as np
import pytest

import acs
from acs import experiments, sweep
from acs import linear as lin
from acs import loop as acs_loop
from acs.control import joint as jc
from acs.errors import UnknownNameError
from acs.experiments import linear as el
from acs.experiments import scenarios as scn
from acs.sim import simulate

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def _loops(experiment: str, robot):
    """The experiment's declared loops, as its registration gives them."""
    return experiments.get(experiment).loops(robot)

#: max |Φ_lin − ∂x₁/∂x₀| allowed (entries are O(1); the two agree to ~2e-10)
STEP_MAP_ATOL = 1e-8


def _step_map_cases(experiment: str, robot_name: str) -> list[tuple[str, float]]:
    robot = acs.load(robot_name)
    an = el.analyse(experiment, robot_name)
    loops = _loops(experiment, robot)
    assert an.cases, "the analysis has loops"
    out = []
    for case in an.cases:
        J = acs_loop.step_map_jacobian(loops[case.key])
        A = np.asarray(case.lin.discrete.A)
        assert case.lin.dt == loops[case.key].timing.dt
        np.testing.assert_allclose(case.lin.q, loops[case.key].rest(), rtol=0, atol=1e-12, err_msg=case.key)
        out.append((case.key, float(np.max(np.abs(A - J)))))
    return out


@pytest.mark.parametrize("experiment, robot_name", [
    ("hw6", "rrr"), ("hw6", "rpr"),
    pytest.param("hw6", "irb1600", marks=pytest.mark.slow),
    ("hw7", "rrr"), ("hw7", "rpr"),
    pytest.param("hw7", "irb1600", marks=pytest.mark.slow),
    pytest.param("seed002_ijc", "irb1600", marks=pytest.mark.slow),
    pytest.param("seed002_jsid", "irb1600", marks=pytest.mark.slow),
    ("hw9", "rrr"), ("hw9", "rpr"),
    pytest.param("hw9", "irb1600", marks=pytest.mark.slow),
    ("hw10", "rrr"), ("hw10", "rpr"),
    pytest.param("hw10", "irb1600", marks=pytest.mark.slow),
    ("seed001_joint", "rpr"),
])
def test_linear_analysis_equals_the_simulated_step_map(experiment, robot_name):
    """``acs linear`` analyses the loops the homework runs: Φ + Γ K_x of each case equals the
    finite-difference Jacobian of one simulated control period of the declared loop."""
    for key, dev in _step_map_cases(experiment, robot_name):
        assert dev < STEP_MAP_ATOL, f"{experiment} {robot_name} {key}: max |Φ_lin − ∂x₁/∂x₀| = {dev:.3g}"


def _simulated_boundary(loop, predicted: float) -> float:
    """The ωn where small deviations from the rest point stop decaying, bisected with acs.sim.simulate
    between 0.97 and 1.03 × ``predicted`` to 0.05 %: from ``rest + 1e-6`` under the set point, 4000
    periods, "grows" when the envelope of the last 10 % exceeds that of 10–20 % (or the run diverged)."""
    dt, ref = loop.timing.dt, loop.held_reference()

    def grows(w: float, steps: int = 4000, delta: float = 1e-6) -> bool:
        q = loop.rest(wn=w)
        res = simulate(loop.plant, loop.controller(wn=w), q0=q + delta, reference=ref, t_final=steps * dt, dt=dt,
                       log_pose=False)
        if res.status != "ok":
            return True
        d = np.max(np.abs(res.q - q), axis=1)
        if np.max(d) > 1e3 * delta:
            return True
        k = len(d) // 10
        return bool(np.max(d[-k:]) > np.max(d[k:2 * k]))

    a, b = 0.97 * predicted, 1.03 * predicted
    assert not grows(a) and grows(b), "the simulated boundary is not within 3 % of the prediction"
    while b - a > 5e-4 * predicted:
        mid = 0.5 * (a + b)
        a, b = (a, mid) if grows(mid) else (mid, b)
    return 0.5 * (a + b)


@pytest.mark.slow
@pytest.mark.parametrize("experiment, robot_name", [("hw6", "rrr"), ("hw6", "rpr"), ("hw6", "irb1600"),
                                                    ("hw7", "rrr"), ("hw7", "rpr"), ("hw7", "irb1600"),
                                                    ("seed002_ijc", "irb1600")])
def test_predicted_stability_boundary_within_1_percent_of_the_simulated(experiment, robot_name):
    """The largest stable ωn of each loop with a boundary, linear prediction vs simulation (1 %)."""
    loop = el.analyse(experiment, robot_name).boundary_loop
    predicted = el.loop_boundary(loop, "wn")
    simulated = _simulated_boundary(loop, predicted)
    assert abs(simulated - predicted) <= 0.01 * predicted, (predicted, simulated)


def test_hw6_irb1600_boundary_is_the_arm_with_its_rotors(irb1600):
    """The IRB1600's hw6 loop is analysed with r²J_m: its predicted boundary sits where the rotors put
    it (≈ 577 rad/s on an independent model), not at the rigid arm's 404.77."""
    loop = el.analyse("hw6", "irb1600").boundary_loop
    assert loop.plant.motors is not None
    predicted = el.loop_boundary(loop, "wn", tol=1e-5)
    assert 560.0 < predicted < 595.0, predicted
    assert lin.is_stable(acs_loop.linearize(loop, wn=0.99 * predicted))
    assert not lin.is_stable(acs_loop.linearize(loop, wn=1.01 * predicted))


def test_hw6_and_hw7_irb1600_analyses_read_the_homeworks_numbers(irb1600):
    """The numbers docs/joint_control.md quotes from hw6 and hw7 (with the rotors) are the analysis'
    rest points now: PD without g e = (0, −0.563337, −0.407303, 0.030263, 0.013994, 0), λ_min(Kp + ∂g/∂q)
    6.94; hw7's wrong matrices J2 −0.854577, J3 0.186632, J5 0.069134."""
    an = el.analyse("hw6", "irb1600")
    q_d = np.asarray(scn.HW6_TARGETS["irb1600"])
    pd = next(c for c in an.cases if c.key == "pd")
    e = q_d - pd.lin.q
    np.testing.assert_allclose(e[1:5], [-0.563337, -0.407303, 0.030263, 0.013994], rtol=0, atol=1e-6)
    kp = next(c for c in an.cases if c.key == "pd_gravity").controller.kp
    np.testing.assert_allclose(kp[3], 13.71, rtol=0, atol=5e-3)
    assert "= 6.93" in " ".join(an.notes)
    an7 = el.analyse("hw7", "irb1600")
    wrong = next(c for c in an7.cases if c.key == "wrong_matrices")
    e7 = q_d - wrong.lin.q
    np.testing.assert_allclose(e7[[1, 2, 4]], [-0.854577, 0.186632, 0.069134], rtol=0, atol=1e-6)


# ----------------------------------------------------------------------------- the record's entry points


def test_simulate_of_a_loop_is_the_library_run(rrr):
    loop = scn.hw6_loops(rrr, quick=True)["pd_gravity"].with_timing(t_final=1.5)
    res = acs_loop.simulate(loop)
    kp, kd = jc.decoupled_pd_gains(rrr, scn.HW6_TARGETS["rrr"], scn.HW6_WN["rrr"])
    ref = acs.trajectory.step(rrr.home(), scn.HW6_TARGETS["rrr"], 1.0)
    direct = simulate(loop.plant, jc.PDGravity(rrr, kp, kd), q0=rrr.home(), reference=ref, t_final=1.5, dt=2e-3)
    np.testing.assert_array_equal(res.q, direct.q)
    np.testing.assert_array_equal(res.tau, direct.tau)
    with pytest.raises(UnknownNameError, match="wn"):
        acs_loop.simulate(loop, omega=3.0)


@pytest.mark.parametrize("key", ["pd", "pd_gravity_noise"])
def test_simulate_batch_of_a_loop_equals_its_single_runs(rrr, key):
    """A law with a batched twin (PD) runs in lockstep, one without (the noisy reference) per rollout:
    either way rollout b is simulate(loop, wn=wn_b) (1e-12)."""
    loop = scn.hw6_loops(rrr, quick=True)[key].with_timing(t_final=0.6)
    wns = np.array([3.0, 5.0, 9.0])
    bat = acs_loop.simulate_batch(loop, params={"wn": wns})
    assert bat.size == 3
    for b, w in enumerate(wns):
        one = acs_loop.simulate(loop, wn=float(w), log_pose=False)
        np.testing.assert_allclose(bat.q[b], one.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bat.tau[b], one.tau, rtol=0, atol=1e-12 * np.max(np.abs(one.tau)))


def test_linearize_with_parameters_is_the_loop_with_them(rrr):
    loop = scn.hw7_loops(rrr)["gravity_0.95"]
    a = acs_loop.linearize(loop, wn=12.0)
    b = acs_loop.linearize(loop.with_params(wn=12.0))
    np.testing.assert_array_equal(a.discrete.A, b.discrete.A)
    kp = np.full(3, 144.0)
    e = jc.inverse_dynamics_gravity_offset(rrr, kp, scn.HW6_TARGETS["rrr"], gravity_scale=0.95)
    np.testing.assert_allclose(a.q, np.asarray(scn.HW6_TARGETS["rrr"]) - e, rtol=0, atol=1e-12)


def test_the_sweeps_read_the_homeworks_loops(rpr, irb1600):
    """hw6's sweep on the RPR starts from the homework's ωn = 8 and runs its 20 s horizon; its batched
    gains are the homework's (the IRB1600's with r²J_m)."""
    spec = sweep.get_spec("hw6")
    assert spec.defaults(rpr)["wn"] == 8.0 and spec.defaults(irb1600)["wn"] == 4.0
    rows = sweep.sample_table(spec, rpr, grids=["law=pd_g"])
    assert rows[0]["wn"] == 8.0
    setup = spec.build(rpr, rows, {})
    assert setup.t_final == 20.0 and setup.dt == 1e-3
    loop = scn.hw6_loops(irb1600)["pd_gravity"]
    setup = spec.build(irb1600, [{"law": "pd_g", "wn": 4.0, "zeta": 1.0}], {})
    kp_loop = loop.controller().kp
    np.testing.assert_array_equal(np.asarray(setup.controller.kp).reshape(-1), kp_loop)
    assert setup.plant.motors is not None
    spec7 = sweep.get_spec("hw7")
    assert spec7.defaults(rpr)["wn"] == 10.0
    assert spec7.build(rpr, [dict(spec7.defaults(rpr), sample=0)], {}).t_final == 10.0


def test_loop_records_name_bad_parameters(rrr):
    loop = scn.hw6_loops(rrr)["pd_gravity"]
    with pytest.raises(UnknownNameError, match="zeta"):
        loop.with_params(damping=1.0)
    with pytest.raises(UnknownNameError):
        acs_loop.simulate_batch(loop, params={"omega": [1.0, 2.0]})
    with pytest.raises(acs.errors.DimensionError, match="same number"):
        acs_loop.simulate_batch(loop, params={"wn": [1.0, 2.0], "zeta": [1.0, 0.9, 0.8]})
    assert math.isclose(loop.timing.t_final, 20.0) and loop.timing.dt == 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert acs_loop.step_map_jacobian(loop).shape == (6, 6)


# ----------------------------------------------------------------------------- sweeps of the declared loops


@pytest.mark.parametrize("experiment, grids, law_key", [
    ("hw9", ["kp_scale=0.5,1", "law=pd_g,pd_no_g"], {"pd_g": "pd_g", "pd_no_g": "pd_no_g"}),
    ("hw10", ["wn=6,10", "law=setpoint,line"], {"setpoint": "setpoint", "line": "line"}),
])
def test_a_task_space_sweep_is_its_single_runs(rrr, experiment, grids, law_key):
    """A sweep of a loop without a batched twin (per-rollout path): each sample's final task error
    x_d − x and peak torque are acs.loop.simulate of the declared loop at the sample's parameters (1e-12)."""
    t_final = 0.4
    out = sweep.run_sweep(experiment, "rrr", grids=grids, workers=0, quick=True, t_final=t_final)
    assert len(out.rows) == 4
    loops = scn.task_loops(rrr, quick=True)
    swept = [p.name for p in sweep.get_spec(experiment).params if p.name != "law"]
    for r in out.rows:
        assert r["status"] == "ok"
        loop = loops[law_key[r["law"]]].with_timing(t_final=t_final)
        one = acs_loop.simulate(loop, **{k: r[k] for k in swept})
        e = np.array([r[f"e_J{i}"] for i in range(1, 4)])
        np.testing.assert_allclose(e, one.final_error(), rtol=0, atol=1e-12)
        assert abs(r["peak_torque"] - float(np.max(np.abs(one.tau)))) <= 1e-12 * float(np.max(np.abs(one.tau)))


#: simulating experiments that have no loop declared yet, each with its reason; the list shrinks as they gain one
NOT_YET_LOOPS = {
    "hw8": "adaptive (Slotine–Li): the law carries the estimate θ̂ as state, outside the loop's (q, v); a "
           "linearization in (q, v) would omit the adaptation, so its loops are not declared yet",
    "hw11": "interaction (compliance): environment contact, not declared as a loop yet",
    "hw12": "interaction (impedance): not declared as a loop yet",
    "hw13": "interaction (force control): not declared as a loop yet",
    "hw14": "interaction (parallel force/position): not declared as a loop yet",
    "seed001_os_pd": "seed 001 §4.3: runs hw9's task-space PD on the RPR (sweep hw9 --robot rpr); not its own subject",
    "seed002_ts_pd": "task-space law between the report's poses: linearized (acs linear), its loops not declared yet",
    "seed002_motor_damping": "motor damping per α: linearized (acs linear), its loops not declared yet",
    "seed002_ts_equivalence": "compares two torque formulas on random states: simulates no closed loop",
}
#: experiments that simulate nothing (kinematics, dynamics, identification)
NOT_SIMULATING = {"hw1", "hw2", "hw3", "hw4", "hw5", "ident"}


def test_every_simulating_experiment_is_sweepable_and_linearizable():
    """The registry is the one list: an experiment that declares loops is a subject of acs sweep and
    acs linear (and their --help list it); every other one is named above with its reason."""
    reg = experiments.load_all()
    assert set(NOT_YET_LOOPS) | set(NOT_SIMULATING) <= set(reg), "the exclusions name registered experiments"
    with_loops = {n for n, e in reg.items() if e.loops is not None}
    assert with_loops == set(reg) - set(NOT_YET_LOOPS) - set(NOT_SIMULATING)
    assert with_loops <= set(sweep.SWEEPS) and with_loops <= set(el.ANALYSES)
    assert list(sweep.SWEEPS) == [n for n, e in reg.items() if e.sweep is not None]
    assert list(el.ANALYSES) == [n for n, e in reg.items() if e.linear is not None]
    for name in with_loops:
        assert sweep.get_spec(name).name == name
    epilog = sweep._help_epilog()  # acs sweep --help
    assert all(f"  {n} [" in epilog for n in sweep.SWEEPS)
    ap = argparse.ArgumentParser()
    el.add_parser(ap.add_subparsers())
    text = " ".join(ap._subparsers._group_actions[0].choices["linear"].format_help().split())  # acs linear --help
    assert f"one of: {', '.join(el.ANALYSES)}" in text


def test_a_seed001_joint_sweep_is_its_single_runs(rpr):
    """seed001_joint's sweep (per-rollout path): each sample's final joint error and peak torque are
    acs.loop.simulate of the declared loop (its own model masses) at the sample's ωn (1e-12)."""
    t_final = 0.8
    out = sweep.run_sweep("seed001_joint", "rpr", grids=["wn=6,10", "law=pd_gravity_wrong,inverse_dynamics"],
                          workers=0, quick=True, t_final=t_final)
    assert len(out.rows) == 4
    loops = scn.seed001_joint_loops(rpr, quick=True)
    for r in out.rows:
        assert r["status"] == "ok"
        one = acs_loop.simulate(loops[r["law"]].with_timing(t_final=t_final), wn=r["wn"])
        e = np.array([r[f"e_J{i}"] for i in range(1, 4)])
        np.testing.assert_allclose(e, one.final_error(), rtol=0, atol=1e-12)
        assert abs(r["peak_torque"] - float(np.max(np.abs(one.tau)))) <= 1e-12 * float(np.max(np.abs(one.tau)))
