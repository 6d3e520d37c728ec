"""Identification: base parameters, least squares on the regressor, error vs number of samples."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import acs.identification as idf
from acs.errors import AcsError
from acs.experiments import published


@pytest.fixture(scope="module")
def rpr_base(rpr):
    """The RPR arm and its base parameters."""
    return rpr, idf.base_parameters(rpr)


def test_regressor_times_parameters_is_rnea(rpr_base, rng):
    robot, _ = rpr_base
    pi = idf.dynamic_parameters(robot)
    for _ in range(3):
        q, v, a = robot.random_q(rng), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(idf.regressor(robot, q, v, a) @ pi,
                                   pin.rnea(robot.model, robot.new_data(), q, v, a), rtol=1e-12, atol=1e-12)


def test_base_parameters_reproduce_torques_on_fresh_states(rpr_base, rng):
    """W π = W_b β on states not used to find the base: β = π_b + K π_d is exact."""
    robot, base = rpr_base
    beta = base.project(idf.dynamic_parameters(robot))
    Q = np.array([robot.random_q(rng) for _ in range(25)])
    V, A = rng.normal(size=(25, 3)), rng.normal(size=(25, 3))
    W = idf.stacked_regressor(robot, Q, V, A)
    tau = np.concatenate([pin.rnea(robot.model, robot.new_data(), Q[k], V[k], A[k]) for k in range(25)])
    np.testing.assert_allclose(base.reduce(W) @ beta, tau, rtol=0, atol=1e-12)
    # the dependent columns are the stated combinations of the independent ones
    np.testing.assert_allclose(W[:, base.dependent], base.reduce(W) @ base.K, rtol=0, atol=1e-10)
    # the base is minimal: W_b has full column rank, and rank(W) is the number of base parameters
    assert np.linalg.matrix_rank(W) == base.rank == np.linalg.matrix_rank(base.reduce(W))


def test_rpr_base_parameters_are_the_physical_combinations(rpr_base):
    """The prismatic joint carries links 2 and 3 against gravity: m2 + m3 is a base parameter (2 kg);
    link 1's mass (its CoM only turns about the fixed first axis) never affects τ."""
    robot, base = rpr_base
    assert base.rank == 11
    combos = [base.combination(j) for j in range(base.rank)]
    beta = base.project(idf.dynamic_parameters(robot))
    j = combos.index("m2 + m3")
    assert beta[j] == pytest.approx(2.0, rel=1e-12)
    unid = [base.names[i] for i in base.unidentifiable]
    assert "m1" in unid and "Ixx1" in unid and "Izz1" not in unid


@pytest.mark.parametrize("name, source", [("rpr", "inverse_dynamics"), ("rpr", "simulation"),
                                          ("irb1600", "inverse_dynamics")])
def test_noise_free_estimate_recovers_base_parameters(robots, name, source):
    robot = robots[name]
    base = idf.base_parameters(robot)
    beta = base.project(idf.dynamic_parameters(robot))
    traj = idf.exciting_trajectory(robot, period=4.0)
    data = idf.generate_data(robot, traj, samples=400, duration=4.0, source=source)
    est = idf.estimate(robot, data, base)
    np.testing.assert_allclose(est.beta, beta, rtol=0, atol=1e-8 * np.abs(beta).max())
    assert idf.relative_error(est.beta, beta) < 1e-8
    assert est.residual_rms < 1e-9


def test_error_falls_like_one_over_root_n(rpr_base):
    robot, base = rpr_base
    traj = idf.exciting_trajectory(robot, period=4.0)
    sweep = idf.error_vs_samples(robot, base, traj, [40, 160, 640, 2560], duration=4.0, noise_std=0.05, repeats=4)
    assert np.all(np.diff(sweep["error"]) < 0)
    assert -0.7 < sweep["slope"] < -0.3
    # the predicted standard deviations shrink by √(N ratio) too (σ (W_bᵀW_b)^{-1/2})
    ratio = sweep["std"][0] / sweep["std"][-1]
    np.testing.assert_allclose(np.median(ratio), np.sqrt(2560 / 40), rtol=0.25)


def test_noisy_estimate_within_its_predicted_uncertainty(rpr_base):
    robot, base = rpr_base
    beta = base.project(idf.dynamic_parameters(robot))
    traj = idf.exciting_trajectory(robot, period=4.0)
    data = idf.generate_data(robot, traj, samples=1000, duration=4.0, noise_std=0.05, rng=np.random.default_rng(5))
    est = idf.estimate(robot, data, base)
    z = (est.beta - beta) / est.std
    assert np.all(np.abs(z) < 4.5)
    assert est.residual_rms == pytest.approx(0.05, rel=0.1)


def test_seed001_table2_has_the_true_base_parameters(rpr_base):
    """Table 2 (masses and CoM inertias) differs from Table 1, yet projects on the same β."""
    robot, base = rpr_base
    t2 = published()["001_rpr"]["estimated_parameters_table2"]
    links = [link for link in robot.definition.links if link is not None]
    coms = np.array([link.com for link in links])
    pi2 = idf.parameters_from_links(robot, np.array(t2["mass_kg"], float), coms, np.array(t2["inertia_wrt_com"], float))
    pi1 = idf.parameters_from_links(robot, [link.mass for link in links], coms, [link.inertia_matrix for link in links])
    np.testing.assert_allclose(pi1, idf.dynamic_parameters(robot), atol=1e-15)
    assert np.abs(pi2 - pi1).max() > 1e-2  # different parameters ...
    np.testing.assert_allclose(base.project(pi2), base.project(pi1), rtol=0, atol=1e-12)  # ... same torques


def test_exciting_trajectory_within_limits(rpr):
    robot = rpr
    traj = idf.exciting_trajectory(robot, period=5.0, fraction=0.8)
    q, v, a = traj.sample(np.linspace(0, 5.0, 5001))
    half = 0.5 * (robot.upper - robot.lower)
    mid = 0.5 * (robot.upper + robot.lower)
    assert np.all(np.abs(q - mid) <= 0.8 * half + 1e-12)
    assert np.all(np.abs(v) <= 0.8 * robot.velocity_limit + 1e-12)
    # v and a are the derivatives of q
    h = 1e-6
    t = np.array([0.7, 2.2])
    np.testing.assert_allclose((traj.sample(t + h)[0] - traj.sample(t - h)[0]) / (2 * h), traj.sample(t)[1], atol=1e-7)
    np.testing.assert_allclose((traj.sample(t + h)[1] - traj.sample(t - h)[1]) / (2 * h), traj.sample(t)[2], atol=1e-6)
    # periodic
    np.testing.assert_allclose(traj.sample(5.3)[0], traj.sample(0.3)[0], atol=1e-12)


@pytest.mark.parametrize("call", [
    lambda r, t: idf.generate_data(r, t, samples=0, duration=1.0),
    lambda r, t: idf.generate_data(r, t, samples=10, duration=-1.0),
    lambda r, t: idf.generate_data(r, t, samples=10, duration=1.0, noise_std=-0.1),
    lambda r, t: idf.generate_data(r, t, samples=10, duration=1.0, source="magic"),
    lambda r, t: idf.exciting_trajectory(r, harmonics=0),
    lambda r, t: idf.stacked_regressor(r, np.zeros((2, 3)), np.zeros((2, 2)), np.zeros((2, 3))),
])
def test_bad_input(rpr, call):
    robot = rpr
    with pytest.raises(AcsError):
        call(robot, idf.exciting_trajectory(robot))


@pytest.mark.slow  # ~2 s of CPU time
def test_ident_experiment_quick(tmp_path):
    from acs.experiments import Options, get

    out = get("ident").run("rpr", Options(quick=True, out_dir=tmp_path))
    assert out.metrics["status"] == "ok" and out.metrics["n_base"] == 11
    assert out.metrics["relative_error_noise_free"] < 1e-8
    assert out.metrics["table2_max_deviation_from_true_beta"] < 1e-12
    pngs = [f for f in out.files if f.suffix == ".png"]
    assert len(pngs) == 2 and all(f.stat().st_size > 10_000 for f in pngs)
    assert [f.name for f in out.files if f.suffix != ".png"] == ["metrics.json"]  # written by the scaffold
    assert "m2 + m3" in out.text and len(out.comparisons) == 11
    assert all(abs(c.deviation) <= c.tolerance for c in out.comparisons)


@pytest.mark.parametrize("extra", [{"samples": 0}, {"noise": -1.0}, {"duration": 0.0}])
def test_ident_experiment_bad_flags(extra, tmp_path):
    from acs.experiments import Options, get

    with pytest.raises(AcsError):
        get("ident").run("rpr", Options(quick=True, out_dir=tmp_path, plots=False, extra=extra))


def test_with_noise_adds_one_seeded_gaussian_draw_to_the_true_torques(rpr):
    """``IdentificationData.with_noise``: τ = τ_true + σ z with z the generator's standard normal draws
    in the torques' shape (the same seed gives the same draw, written out here); the states, the true
    torques and the source stay, σ is recorded, and σ = 0 gives back the true torques."""
    traj = idf.exciting_trajectory(rpr, period=2.0, rng=np.random.default_rng(0))
    clean = idf.generate_data(rpr, traj, samples=40, duration=2.0)
    noisy = clean.with_noise(0.25, np.random.default_rng(9))
    z = np.random.default_rng(9).normal(size=(40, rpr.nv))
    np.testing.assert_array_equal(noisy.tau, clean.tau_true + 0.25 * z)  # bit for bit
    assert noisy.noise_std == 0.25 and noisy.source == clean.source
    for attr in ("t", "q", "v", "a", "tau_true"):
        np.testing.assert_array_equal(getattr(noisy, attr), getattr(clean, attr))
    np.testing.assert_array_equal(clean.with_noise(0.0, np.random.default_rng(1)).tau, clean.tau_true)
    with pytest.raises(AcsError):
        clean.with_noise(-1.0, np.random.default_rng(1))
