"""acs sweep: sample tables, theory on the maps, chunking- and worker-independent bits, Dask, the CLI."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from acs import cli, sweep
from acs.errors import InputValueError, UnknownNameError
from acs.sweep import parse_grid, parse_percent, read_table, run_sweep, sample_table


def same_rows(a, b):
    """Bit-identical tables (NaN equals NaN)."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k in ra:
            x, y = ra[k], rb[k]
            if isinstance(x, float) and math.isnan(x):
                assert isinstance(y, float) and math.isnan(y), k
            else:
                assert x == y, (k, x, y)


def test_parse_grid_and_percent():
    spec = sweep.get_spec("hw7")
    assert parse_grid("b_scale=0.05:1.5:30", spec)[1] == np.linspace(0.05, 1.5, 30).tolist()
    assert parse_grid("wn=5,10", spec) == ("wn", [5.0, 10.0])
    assert parse_percent("10%") == pytest.approx(0.1) and parse_percent("0.05") == 0.05
    for bad, err in (("b_scale=1:2", InputValueError), ("b_scale", InputValueError), ("kp=1:2:3", UnknownNameError),
                     ("b_scale=a:b:3", InputValueError), ("wn=0:1:3", InputValueError),
                     ("b_scale=1:2:0", InputValueError)):
        with pytest.raises(err):
            parse_grid(bad, spec)
    with pytest.raises(UnknownNameError, match="pd, pd_g, pd_gqd"):
        parse_grid("law=pid", sweep.get_spec("hw6"))
    with pytest.raises(InputValueError):
        parse_percent("150%")


def test_sample_seeds_are_spawned_by_index():
    """Sample i's draws come from SeedSequence(seed).spawn(N)[i], whatever else is in the table."""
    robot = sweep._robot("rrr")
    spec = sweep.get_spec("hw6")
    rows = sample_table(spec, robot, samples=20, mass_error=0.1, seed=7)
    children = np.random.SeedSequence(7).spawn(20)
    for i in (0, 5, 19):
        expect = np.random.default_rng(children[i]).uniform(0.9, 1.1, size=3)
        np.testing.assert_array_equal([rows[i][f"mass_scale_{j}"] for j in (1, 2, 3)], expect)
    grid = sample_table(spec, robot, grids=["wn=2,3"], samples=3, mass_error=0.1, seed=7)
    assert [r["wn"] for r in grid] == [2.0] * 3 + [3.0] * 3 and [r["sample"] for r in grid] == list(range(6))


def test_results_do_not_depend_on_the_chunking():
    kw = dict(grids=["law=pd_g,pd_gqd"], samples=7, mass_error="8%", seed=3, workers=0, quick=True, t_final=1.0)
    a = run_sweep("hw6", "rrr", chunk_size=1, **kw)
    b = run_sweep("hw6", "rrr", chunk_size=5, **kw)
    c = run_sweep("hw6", "rrr", chunk_size=128, **kw)
    same_rows(a.rows, b.rows)
    same_rows(a.rows, c.rows)


def test_seed002_jsid_map_on_the_gravity_offset_line():
    """Final error = the predicted offset Kp e = (1 − s_g) B⁻¹ g (Newton) to 1e-12 rad, zero at s_g = 1."""
    out = run_sweep("seed002_jsid", grids=["gravity_scale=0.8:1.05:6"], workers=0)
    for r in out.rows:
        e = np.array([r[f"e_J{i}"] for i in range(1, 7)])
        p = np.array([r[f"pred_e_J{i}"] for i in range(1, 7)])
        np.testing.assert_allclose(e, p, rtol=0, atol=1e-12)
    at95 = min(out.rows, key=lambda r: abs(r["gravity_scale"] - 0.95))
    assert at95["err_max"] > 5e-4  # seed 002's "zero error with 5 % error in g" is refuted


def test_seed002_ijc_steady_error_is_the_fixed_point_of_k_kp_e_equals_g():
    """Seed 002's independent joint control: e solves K Kp(q) e = g(q), q = q_f − e, for every ωn and ζ."""
    out = run_sweep("seed002_ijc", grids=["wn=20,50", "zeta=0.7,1.0"], workers=0)
    for r in out.rows:
        e = np.array([r[f"e_J{i}"] for i in range(1, 7)])
        p = np.array([r[f"pred_e_J{i}"] for i in range(1, 7)])
        np.testing.assert_allclose(e, p, rtol=0, atol=1e-12)
    assert out.rows[0]["err_max"] > 6 * out.rows[-1]["err_max"]  # e ∝ 1/ωn²: (50/20)² = 6.25


def test_hw7_map_matches_the_offset_theory():
    out = run_sweep("hw7", "rrr", grids=["b_scale=0.2,0.5,1.0", "n_scale=0,0.5,0.9"], workers=0, t_final=10.0)
    for r in out.rows:
        assert r["status"] == "ok"
        np.testing.assert_allclose(r["err_max"], r["pred_err_max"], rtol=1e-6)


@pytest.mark.slow  # ~4 s of CPU time
def test_hw6_pd_gqd_converges_exactly_where_kp_plus_dg_is_positive_definite():
    out = run_sweep("hw6", "rrr", grids=["law=pd_gqd", "wn=0.5:3:11"], workers=0, t_final=30.0)
    for r in out.rows:
        if r["lambda_min"] < 0:
            assert r["err_max"] > 0.03, r  # q_d is not an equilibrium it can hold
        elif r["lambda_min"] > 70:
            assert r["err_max"] < 1e-6, r


@pytest.mark.slow  # ~5 s of CPU time
def test_hw6_mass_error_distribution_within_the_bound_and_the_linear_theory():
    out = run_sweep("hw6", "rrr", grids=["law=pd_g"], samples=30, mass_error="10%", workers=0, t_final=15.0)
    E = np.array([[r[f"e_J{i}"] for i in (1, 2, 3)] for r in out.rows])
    P = np.array([[r[f"pred_e_J{i}"] for i in (1, 2, 3)] for r in out.rows])
    Bd = np.array([[r[f"bound_J{i}"] for i in (1, 2, 3)] for r in out.rows])
    # the bound and the theory are first order in δ = 0.1 (3000 samples: the extreme one is 0.3 % beyond)
    assert np.all(np.abs(E) <= 1.05 * Bd + 1e-12)
    assert np.max(np.abs(E - P)) <= 0.02 * np.max(np.abs(P))


def test_outputs_and_interrupted_sweep_leaves_no_table(tmp_path, monkeypatch):
    out = run_sweep("seed002_jsid", grids=["gravity_scale=0.9,1.0"], workers=0, quick=True, out_dir=tmp_path / "ok")
    names = sorted(p.name for p in (tmp_path / "ok").iterdir())
    assert names == ["index.html", "samples.csv", "sweep_seed002_jsid.png"]
    back = read_table(tmp_path / "ok" / "samples.csv")
    assert [r["err_max"] for r in back] == [r["err_max"] for r in out.rows]
    calls = []
    real = sweep.run_chunk

    def interrupted(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(sweep, "run_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep("seed002_jsid", grids=["gravity_scale=0.9,1.0"], workers=0, quick=True, chunk_size=1,
                  out_dir=tmp_path / "cut")
    assert not (tmp_path / "cut" / "samples.csv").exists()


@pytest.mark.parametrize("argv, needle", [
    (["sweep", "hw99"], "unknown sweepable experiment 'hw99'"),
    (["sweep", "hw7", "--grid", "kp=1:2:3"], "unknown parameter of hw7 'kp'"),
    (["sweep", "hw7", "--grid", "b_scale=1:2"], "expected name=lo:hi:n"),
    (["sweep", "hw7", "--samples", "5"], "--samples: needs something random"),
    (["sweep", "seed002_ijc", "--mass-error", "5%"], "no model error"),
    (["sweep", "seed002_ijc", "--robot", "rrr"], "IRB1600"),
    (["sweep", "hw6", "--mass-error", "x%", "--samples", "3"], "--mass-error"),
])
def test_bad_input_is_one_line_and_exit_2(argv, needle, capsys, tmp_path):
    rc = cli.main(argv + ["--workers", "0", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.count("\n") == 0 and err.startswith("acs: error:") and needle in err


def test_help_lists_the_sweepable_parameters():
    p = subprocess.run([sys.executable, "-m", "acs", "sweep", "--help"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0
    for word in ("hw6", "hw7", "seed002_ijc", "seed002_jsid", "b_scale", "n_scale", "gravity_scale", "zeta", "pd_gqd"):
        assert word in p.stdout


# ----------------------------------------------------------------------------- Dask


@pytest.mark.slow  # > 5 s measured
def test_local_cluster_two_workers_bit_identical_and_a_killed_worker_loses_nothing(tmp_path):
    pytest.importorskip("distributed")
    kw = dict(grids=["b_scale=0.3,0.7,1.0", "n_scale=0.2,1.0"], samples=None, workers=0, quick=True, t_final=0.5,
              chunk_size=2)
    ref = run_sweep("hw7", "rrr", **kw)
    two = run_sweep("hw7", "rrr", **{**kw, "workers": 2, "chunk_size": 3})
    same_rows(ref.rows, two.rows)
    # the task holding sample 2 kills its worker process on its first attempt: Dask reruns it elsewhere
    killed = run_sweep("hw7", "rrr", **{**kw, "workers": 2},
                       _test_settings={"_kill_marker": str(tmp_path), "_kill_sample": 2})
    assert (tmp_path / "chunk2").exists()
    same_rows(ref.rows, killed.rows)


@pytest.mark.slow  # four 10 s rollouts of the IRB1600 (≈ 20 s)
def test_hw7_map_on_the_irb1600_rests_where_its_rotors_say(irb1600):
    """The IRB1600 map runs with its rotors: each rollout rests where ``Kp e = ((1 − s_n)/s_B) (B(q) + r²J_m)⁻¹ g(q)``,
    q = q_d − e, solved here by scipy's fsolve on Pinocchio's B and g — and not where the rotor-less arm would."""
    from scipy.optimize import fsolve

    from acs import dynamics as dyn
    from acs.experiments.scenarios import HW6_TARGETS

    robot = irb1600
    arm = np.array([m.gear_ratio**2 * m.rotor_inertia for m in robot.motors])
    q_d = np.array(HW6_TARGETS["irb1600"], dtype=float)
    kp = 10.0**2

    def rest(s_b, s_n, a):
        f = lambda e: kp * e - (1 - s_n) / s_b * np.linalg.solve(dyn.mass_matrix(robot, q_d - e) + np.diag(a),  # noqa: E731
                                                                  dyn.gravity(robot, q_d - e))
        return fsolve(f, np.zeros(6), xtol=1e-12)

    out = run_sweep("hw7", "irb1600", grids=["b_scale=0.5,1.0", "n_scale=0.5,0.9"], workers=0, t_final=10.0)
    assert len(out.rows) == 4
    for r in out.rows:
        assert r["status"] == "ok"
        e = np.array([r[f"e_J{i}"] for i in range(1, 7)])
        np.testing.assert_allclose(e, rest(r["b_scale"], r["n_scale"], arm), rtol=0, atol=1e-9)
        assert np.max(np.abs(e - rest(r["b_scale"], r["n_scale"], np.zeros(6)))) > 1e-3   # the rotors matter
