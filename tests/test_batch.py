"""simulate_batch: every batched rollout equals its single run (acs.sim.simulate) to 1e-12."""
from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest

from acs import trajectory as tr
from acs.batch import BatchResult, simulate_batch
from acs.control.batch import (
    BatchIndependentJoint,
    BatchInverseDynamics,
    BatchLoop,
    BatchPD,
    BatchPDGravity,
    batch_gain,
)
from acs.control.joint import PD, IndependentJoint, InverseDynamics, PDGravity, perturbed_robot
from acs.errors import AcsError, DimensionError, InputValueError
from acs.sim import MotorModel, Plant, simulate

RTOL = 1e-12


def assert_same_run(single, batched, label=""):
    """Same status, failure time/joint, length; every log equal to 1e-12 of its scale."""
    assert batched.status == single.status, label
    assert batched.fail_time == single.fail_time and batched.fail_joint == single.fail_joint, label
    assert batched.message == single.message, label
    assert len(batched.t) == len(single.t), label
    np.testing.assert_array_equal(batched.t, single.t)
    for key in ("q", "v", "a", "tau", "q_ref", "v_ref", "a_ref", "x", "xd"):
        s, b = getattr(single, key), getattr(batched, key)
        fin = np.isfinite(s)
        np.testing.assert_array_equal(fin, np.isfinite(b), err_msg=f"{label} {key}")
        scale = max(1.0, float(np.max(np.abs(s[fin])))) if fin.any() else 1.0
        np.testing.assert_allclose(b[fin], s[fin], rtol=0, atol=RTOL * scale, err_msg=f"{label} {key}")


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_64_mixed_rollouts_equal_single_runs_including_diverging(rrr):
    """B = 64: PD, PD + g(q) and PD + g(q_d) with random gains, gravity scales and mass errors;
    several rollouts diverge (huge Kp without damping) and must stop at the single run's time and joint."""
    rng = np.random.default_rng(64)
    n, B = rrr.nv, 64
    q0 = rrr.pose("home")
    q_d = np.array([0.5, 0.8, -0.6])
    ref = tr.step(q0, q_d, 0.1)
    kp = rng.uniform(20.0, 600.0, size=(B, n))
    kd = rng.uniform(2.0, 80.0, size=(B, n))
    kp[::9] = 4e6  # these diverge: RK4 at 1 ms is unstable for ωn·dt ≫ 2.8
    kd[::9] = 0.0
    sg = rng.uniform(0.8, 1.1, size=B)
    sg[1::4] = 1.0
    ms = rng.uniform(0.9, 1.1, size=(B, n))
    ms[::3] = 1.0
    q0s = q0 + rng.normal(0.0, 0.05, size=(B, n))
    plant = Plant(rrr)
    kw = dict(reference=ref, t_final=0.6, dt=1e-3)
    batches = {
        "pd": (BatchPD(rrr, kp, kd), lambda b: PD(rrr, kp[b], kd[b])),
        "pd_g": (BatchPDGravity(rrr, kp, kd, gravity_scale=sg, mass_scale=ms),
                 lambda b: PDGravity(perturbed_robot(rrr, mass_scale=ms[b]), kp[b], kd[b], gravity_scale=sg[b])),
        "pd_gqd": (BatchPDGravity(rrr, kp, kd, at="q_d", gravity_scale=sg),
                   lambda b: PDGravity(rrr, kp[b], kd[b], at="q_d", gravity_scale=sg[b])),
    }
    for label, (ctl, single) in batches.items():
        res = simulate_batch(plant, ctl, q0=q0s, **kw)
        assert res.size == B
        assert (~res.ok).sum() >= 7, label  # the diverging rollouts did diverge …
        assert res.ok.sum() >= 50, label    # … and the others went on
        for b in range(B):
            s = simulate(plant, single(b), q0=q0s[b], **kw)
            assert_same_run(s, res.result(b), f"{label}[{b}]")
            if s.ok:
                np.testing.assert_allclose(res.metrics["final_error"][b], s.final_error(), rtol=0, atol=1e-12)
                np.testing.assert_allclose(res.metrics["peak_torque"][b], np.max(np.abs(s.tau), axis=0),
                                           rtol=1e-12)


def test_inverse_dynamics_scales_and_mass_errors_equal_single_runs(rrr):
    rng = np.random.default_rng(7)
    n, B = rrr.nv, 12
    q0 = rrr.pose("home")
    traj = tr.quintic(q0, q0 + np.array([0.6, -0.4, 0.5]), 0.5)
    wn = rng.uniform(5.0, 30.0, size=(B, 1))
    kp, kd = wn**2, 2 * wn
    sB = rng.uniform(0.3, 1.5, size=B)
    sC = rng.uniform(0.0, 1.5, size=B)
    sg = rng.uniform(0.5, 1.2, size=B)
    sB[:3] = sC[:3] = sg[:3] = 1.0  # nominal rollouts take the one-RNEA path
    ms = np.ones((B, n))
    ms[6:] = rng.uniform(0.8, 1.2, size=(B - 6, n))
    F = np.array([0.3, 0.2, 0.1])
    visc = np.outer(sC, F)
    plant = Plant(rrr)
    ctl = BatchInverseDynamics(rrr, kp, kd, mass_matrix_scale=sB, coriolis_scale=sC, gravity_scale=sg,
                               viscous=visc, mass_scale=ms)
    res = simulate_batch(plant, ctl, q0=q0, reference=traj, t_final=0.8, dt=1e-3)
    for b in range(B):
        c = InverseDynamics(perturbed_robot(rrr, mass_scale=ms[b]) if b >= 6 else rrr, kp[b, 0], kd[b, 0],
                            mass_matrix_scale=sB[b], coriolis_scale=sC[b], gravity_scale=sg[b], viscous=visc[b])
        s = simulate(plant, c, q0=q0, reference=traj, t_final=0.8, dt=1e-3)
        assert_same_run(s, res.result(b), f"id[{b}]")


def test_independent_joint_on_the_motor_plant_and_substeps_euler(irb1600):
    """Seed 002's IJC on the IRB1600 with rotors (armature) and Coulomb friction, per-rollout ωn and ζ;
    RK4 with 2 substeps and semi-implicit Euler with 3."""
    n, B = irb1600.nv, 6
    motors = MotorModel.from_robot(irb1600, alpha=0.5, coulomb=np.full(irb1600.nv, 0.2))
    plant = Plant(irb1600, motors=motors, joint_friction=True)
    q0 = np.array([0.0, math.pi / 6, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])
    q_f = np.array([0.3, 0.6, -0.2, 0.5, 0.2, 0.4])
    wn = np.linspace(10.0, 40.0, B)[:, None]
    zeta = np.linspace(0.5, 1.5, B)
    for method, substeps in (("rk4", 2), ("euler", 3)):
        res = simulate_batch(plant, BatchIndependentJoint(irb1600, wn=wn, zeta=zeta), q0=q0, v0=np.full(n, 0.5),
                             reference=tr.constant(q_f), t_final=0.3, dt=1e-3, substeps=substeps, method=method)
        for b in range(B):
            s = simulate(plant, IndependentJoint(irb1600, wn=float(wn[b, 0]), zeta=float(zeta[b])), q0=q0,
                         v0=np.full(n, 0.5), reference=tr.constant(q_f), t_final=0.3, dt=1e-3, substeps=substeps,
                         method=method)
            assert_same_run(s, res.result(b), f"ijc {method}[{b}]")


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_threads_and_chunks_give_identical_bits(rrr):
    """A rollout's result does not depend on the other rollouts of its batch nor on the thread count."""
    rng = np.random.default_rng(3)
    n, B = rrr.nv, 10
    kp = rng.uniform(50, 500, size=(B, n))
    kd = rng.uniform(5, 50, size=(B, n))
    sg = rng.uniform(0.8, 1.0, size=B)
    plant = Plant(rrr)
    kw = dict(q0=rrr.pose("home"), reference=tr.constant([0.4, 0.5, -0.3]), t_final=0.3, dt=1e-3)
    full = simulate_batch(plant, BatchPDGravity(rrr, kp, kd, gravity_scale=sg), threads=2, **kw)
    for lo, hi in ((0, 3), (3, 4), (4, 10)):
        part = simulate_batch(plant, BatchPDGravity(rrr, kp[lo:hi], kd[lo:hi], gravity_scale=sg[lo:hi]), threads=1,
                              **kw)
        np.testing.assert_array_equal(part.q, full.q[lo:hi])
        np.testing.assert_array_equal(part.metrics["settling_time"], full.metrics["settling_time"][lo:hi])


def test_metrics_against_the_logs(rrr):
    """Online settling time, overshoot, peak torque and final error = the same numbers from the full logs."""
    q0 = rrr.pose("home")
    q_d = np.array([0.5, 0.8, -0.6])
    zeta = np.array([0.3, 0.7, 1.0, 1.5])
    wn = 12.0
    ctl = BatchInverseDynamics(rrr, wn**2, (2 * wn * zeta)[:, None])
    res = simulate_batch(Plant(rrr), ctl, q0=q0, reference=tr.step(q0, q_d, 0.2), t_final=1.5, dt=1e-3,
                         settle_from=0.2)
    from acs.response import step_settling_time

    k0 = 200
    for b in range(4):
        r = res.result(b)
        np.testing.assert_array_equal(res.metrics["settling_time"][b], step_settling_time(r.t, r.q_ref - r.q, 0.2))
        e = r.q_ref - r.q
        over = np.max(np.maximum(0, -e[k0:] * np.sign(e[k0])), axis=0) / np.abs(e[k0])
        np.testing.assert_allclose(res.metrics["overshoot"][b], over, rtol=1e-12)
    # theory: the underdamped double integrator overshoots by exp(−π ζ / √(1 − ζ²)) (ZOH at 1 ms: ~1 %)
    theory = math.exp(-math.pi * 0.3 / math.sqrt(1 - 0.09))
    np.testing.assert_allclose(res.metrics["overshoot"][0], theory, rtol=0.02)
    assert np.all(res.metrics["overshoot"][2:] < 1e-3)


def test_npz_round_trip_and_log_false(tmp_path, rrr):
    ctl = BatchPD(rrr, np.array([[200.0], [4e6]]), np.array([[30.0], [0.0]]))
    kw = dict(q0=rrr.pose("home"), reference=tr.constant([0.4, 0.5, -0.3]), t_final=0.4, dt=1e-3)
    res = simulate_batch(Plant(rrr), ctl, **kw)
    assert list(res.status) == ["ok", "diverged"]
    back = BatchResult.load_npz(res.save_npz(tmp_path / "b.npz"))
    np.testing.assert_array_equal(back.q, res.q)
    np.testing.assert_array_equal(back.metrics["final_error"], res.metrics["final_error"])
    assert back.message == res.message and list(back.fail_joint) == list(res.fail_joint)
    assert_same_run(res.result(1), back.result(1))
    lean = simulate_batch(Plant(rrr), ctl, log=False, **kw)
    assert lean.q is None
    np.testing.assert_array_equal(lean.metrics["final_error"], res.metrics["final_error"])
    np.testing.assert_array_equal(lean.final_q, res.final_q)
    with pytest.raises(InputValueError, match="log=False"):
        lean.result(0)


def test_per_rollout_fallback_for_other_laws(rrr):
    """BatchLoop: single-run controllers, one simulate per rollout behind the same interface."""
    ctls = [PDGravity(rrr, 100.0, 20.0), InverseDynamics(rrr, 100.0, 20.0, gravity_scale=0.9)]
    kw = dict(q0=rrr.pose("home"), reference=tr.constant([0.4, 0.5, -0.3]), t_final=0.3, dt=1e-3)
    res = simulate_batch(Plant(rrr), BatchLoop(ctls), **kw)
    for b, c in enumerate(ctls):
        assert_same_run(simulate(Plant(rrr), c, **kw), res.result(b))


@pytest.mark.parametrize("make, match", [
    (lambda r: BatchPD(r, np.ones((4, 2)), 1.0), r"kp: expected"),
    (lambda r: BatchPD(r, np.ones((4, 3)), np.ones((5, 3))), r"disagree"),
    (lambda r: BatchPDGravity(r, 1.0, 1.0, gravity_scale=[-1.0]), r"gravity_scale"),
    (lambda r: BatchInverseDynamics(r, 1.0, 1.0, mass_scale=np.ones((2, 2))), r"mass_scale"),
    (lambda r: BatchPDGravity(r, 1.0, 1.0, at="x"), r"at: expected"),
])
def test_bad_batched_laws(rrr, make, match):
    with pytest.raises(AcsError, match=match):
        make(rrr)


def test_bad_simulate_batch_arguments(rrr):
    ctl = BatchPD(rrr, np.ones((3, 3)), 1.0)
    kw = dict(reference=tr.constant([0.0, 0.0, 0.0]), t_final=0.01, dt=1e-3)
    with pytest.raises(DimensionError, match="q0"):
        simulate_batch(Plant(rrr), ctl, q0=np.zeros((2, 3)), **kw)
    with pytest.raises(InputValueError, match="threads"):
        simulate_batch(Plant(rrr), ctl, q0=np.zeros(3), threads=0, **kw)
    with pytest.raises(InputValueError, match="whole number"):
        simulate_batch(Plant(rrr), ctl, q0=np.zeros(3), reference=kw["reference"], t_final=0.0105, dt=1e-3)
    assert batch_gain(2.0, 3, "kp").shape == (3, 1)


def test_blocks_give_the_same_bits(rrr, irb1600):
    """A large batch runs as cache-sized blocks (block=): per-rollout gains, scales, mass errors and
    divergences come out exactly as in one lockstep."""
    rng = np.random.default_rng(11)
    n, B = rrr.nv, 11
    kp = rng.uniform(50, 500, size=(B, n))
    kd = rng.uniform(5, 50, size=(B, n))
    kp[4] = 4e6
    kd[4] = 0.0
    ms = rng.uniform(0.9, 1.1, size=(B, n))
    ms[::2] = 1.0
    kw = dict(q0=rrr.pose("home"), reference=tr.constant([0.4, 0.5, -0.3]), t_final=0.3, dt=1e-3)
    for make in (lambda: BatchPDGravity(rrr, kp, kd, gravity_scale=rng.uniform(0.8, 1.0, size=B), mass_scale=ms),
                 lambda: BatchInverseDynamics(rrr, 100.0, (20.0 * np.linspace(0.5, 1.5, B))[:, None],
                                              gravity_scale=np.linspace(0.8, 1.2, B), mass_scale=ms)):
        ctl = make()
        whole = simulate_batch(Plant(rrr), ctl, block=None, **kw)
        blocks = simulate_batch(Plant(rrr), ctl, block=3, **kw)
        assert blocks.meta["blocks"] == 4
        for key in ("q", "v", "a", "tau"):
            np.testing.assert_array_equal(getattr(blocks, key), getattr(whole, key))
        assert list(blocks.status) == list(whole.status) and blocks.message == whole.message
        for key in whole.metrics:
            np.testing.assert_array_equal(blocks.metrics[key], whole.metrics[key])
    ijc = BatchIndependentJoint(irb1600, wn=np.linspace(10, 30, 5)[:, None], inertia_at=np.full(6, 0.3))
    kw6 = dict(q0=np.zeros(6), reference=tr.constant(np.full(6, 0.2)), t_final=0.1, dt=1e-3)
    np.testing.assert_array_equal(simulate_batch(Plant(irb1600), ijc, block=2, **kw6).q,
                                  simulate_batch(Plant(irb1600), ijc, block=None, **kw6).q)


# the shared config record (acs.sim.SimConfig) and the batch options: each bad argument is refused by name
_BAD_BATCH = [
    ({"t_final": 1e300, "dt": 1e-10}, "t_final / dt"),
    ({"block": 0}, "block"),
    ({"block": -1}, "block"),
    ({"block": 1.5}, "block"),
    ({"threads": 10**20}, "threads"),
    ({"v0": np.array([[0.0, 1j, 0.0], [0.0, 0.0, 0.0]])}, "v0"),
    ({"q0": np.array([[0.0, 0.0, 0.0], [0.0, 2j, 0.0]])}, "q0"),
    ({"v_max": math.nan}, "v_max"),
    ({"v_max": -1.0}, "v_max"),
    ({"settle_band": math.nan}, "settle_band"),
    ({"settle_band": -1.0}, "settle_band"),
    ({"settle_from": math.nan}, "settle_from"),
    ({"settle_from": 1e9}, "settle_from"),
]


@pytest.mark.parametrize("bad, name", _BAD_BATCH, ids=[f"{name}-{i}" for i, (_, name) in enumerate(_BAD_BATCH)])
def test_bad_batch_options_name_the_argument(rrr, bad, name):
    ctl = BatchPD(rrr, np.ones((2, 3)), 1.0)
    kw = dict(q0=np.zeros((2, 3)), reference=tr.constant([0.0, 0.0, 0.0]), t_final=0.01, dt=1e-3, block=1)
    kw.update(bad)
    with pytest.raises(InputValueError, match=re.escape(name)):
        simulate_batch(Plant(rrr), ctl, **kw)


def test_every_start_row_is_checked_against_the_limits(rpr):
    """A rollout starting outside a range (row 2 of 3: the RPR's prismatic J2, ±0.25 m, at 1 m) is warned
    about by its row, as simulate warns for its run; a revolute start 100 rad away is inside modulo 2π
    (100 − 16·2π = −0.531 rad) and warned about by neither."""
    from acs.sim import JointLimitWarning
    q0 = np.zeros((3, 3))
    q0[1, 1] = 1.0
    ctl = BatchPD(rpr, np.ones((3, 3)), 1.0)
    with pytest.warns(JointLimitWarning, match=r"q0\[1\].*joint 2"):
        simulate_batch(Plant(rpr), ctl, q0=q0, reference=tr.constant([0.0, 0.0, 0.0]), t_final=0.01, dt=1e-3)
    with pytest.warns(JointLimitWarning, match="joint 2"):  # the single run of that row
        simulate(Plant(rpr), PD(rpr, 1.0, 1.0), q0=q0[1], reference=tr.constant([0.0, 0.0, 0.0]), t_final=0.01,
                 dt=1e-3)
    q0 = np.zeros((3, 3))
    q0[1, 2] = 100.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", JointLimitWarning)
        simulate_batch(Plant(rpr), ctl, q0=q0, reference=tr.constant([0.0, 0.0, 100.0]), t_final=0.01, dt=1e-3)
        simulate(Plant(rpr), PD(rpr, 1.0, 1.0), q0=q0[1], reference=tr.constant([0.0, 0.0, 100.0]), t_final=0.01,
                 dt=1e-3)


def test_one_friction_model_for_the_plant_and_the_batch(irb1600, rng):
    """acs.sim.friction_torque is Plant.friction, and the batch's stacked rollouts feel it row by row."""
    from acs.sim import friction_torque
    plant = Plant(irb1600, motors=MotorModel.from_robot(irb1600, alpha=0.5, coulomb=np.linspace(0.5, 3.0, 6)))
    assert plant.has_coulomb and plant.has_friction
    V = rng.normal(size=(4, 6))
    stacked = friction_torque(V.reshape(-1), np.tile(plant.viscous, 4), np.tile(plant.coulomb, 4), plant.coulomb_eps)
    expected = plant.viscous * V + plant.coulomb * np.tanh(V / plant.coulomb_eps)  # the model written out
    np.testing.assert_allclose(stacked.reshape(4, 6), expected, rtol=0, atol=1e-15)
    for b in range(4):
        np.testing.assert_array_equal(plant.friction(V[b]), stacked.reshape(4, 6)[b])
    assert friction_torque(V[0], None, None, 1e-3) is None
