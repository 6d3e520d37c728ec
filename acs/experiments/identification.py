"""``acs ident``: dynamic parameter identification (seed 001 §3.6) for the RPR arm and the IRB1600.

A Fourier-series excitation is simulated (RK4, 1 ms, a computed-torque tracker), Gaussian noise
is added to the torques, and the base parameters are estimated by least squares on Pinocchio's
joint torque regressor. The table gives each base parameter as its combination of the link
parameters, the true value, the noise-free and noisy estimates and — for the RPR — the value
that seed 001's Table 2 implies. The plots are the report's Figures 3–4: estimates and error
against the number of samples.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import identification as idf
from .. import plotting
from ..checks import finite, fmt_difference, within
from . import Column, Run, Table, option, published, register

#: noise-free data (simulated torques, RK4 at 1 ms) recover the true base parameters to this
#: relative error ‖β̂ − β‖/‖β‖ (measured: 9e-16 on the RPR, 5e-15 on the IRB1600) [-]
NOISE_FREE_RTOL = 1e-9


def _table2_beta(robot, base: idf.BaseParameters) -> np.ndarray | None:
    """Seed 001's Table 2 (masses and CoM inertias; CoMs not given: acs's) projected on β."""
    t2 = published()["001_rpr"]["estimated_parameters_table2"]
    if t2 is None or robot.definition is None:
        return None
    coms = np.array([link.com for link in robot.definition.links if link is not None])
    return base.project(idf.parameters_from_links(robot, np.array(t2["mass_kg"], dtype=float), coms,
                                                  np.array(t2["inertia_wrt_com"], dtype=float)))


#: torque noise of the main estimate per arm when --noise is not given [N m]
DEFAULT_NOISE = {"rpr": 0.05}
OTHER_NOISE = 1.0


@dataclass(frozen=True)
class IdentConfig:
    noise: float | None = option(None, "torque noise std (default 0.05 for rpr, 1.0 for other arms)", unit="N m",
                                 nonnegative=True)
    samples: int = option(2000, "samples of the main estimate", low=20, high=100_000)
    duration: float = option(10.0, "excitation length", unit="s", positive=True)
    seed: int = option(1, "seed of the excitation and the noise", nonnegative=True)


@register("ident", "Dynamic parameter identification: base parameters by least squares on the regressor",
          robots=("rpr", "irb1600"), group="identification", seed="001", default_robot="rpr", config=IdentConfig)
def ident(run: Run, cfg: IdentConfig) -> None:
    robot = run.robot
    run.out.title = "Parameter identification (seed 001 §3.6)"
    noise = cfg.noise if cfg.noise is not None else DEFAULT_NOISE.get(robot.name, OTHER_NOISE)
    samples, duration, seed = cfg.samples, cfg.duration, cfg.seed
    if run.quick:
        samples, duration = min(samples, 500), min(duration, 2.0)
    counts = [20, 50, 100, 200, 500, 1000, 2000, 5000] if not run.quick else [20, 100, 500]
    repeats = 2 if run.quick else 5

    base = idf.base_parameters(robot)
    beta_true = base.project(idf.dynamic_parameters(robot))
    beta_true[np.abs(beta_true) < 1e-12 * np.abs(beta_true).max()] = 0.0  # rounding of zero combinations
    traj = idf.exciting_trajectory(robot, period=duration, rng=np.random.default_rng(seed))
    # simulated torques (RK4 at 1 ms, computed-torque tracking of the excitation)
    clean = idf.generate_data(robot, traj, samples=samples, duration=duration, source="simulation")
    est0 = idf.estimate(robot, clean, base)
    est = idf.estimate(robot, clean.with_noise(noise, np.random.default_rng(seed + 17)), base)
    sweep = idf.error_vs_samples(robot, base, traj, counts, duration=duration, noise_std=noise, repeats=repeats,
                                 seed=seed)
    beta_t2 = _table2_beta(robot, base) if robot.name == "rpr" else None

    run.print(f"{robot.name}: {len(base.names)} inertial parameters (10 per moving body, joint frames, about the "
              f"joint origin), {base.rank} base parameters; {len(base.unidentifiable)} never affect τ: "
              + ", ".join(base.names[i] for i in base.unidentifiable),
              f"excitation: Fourier series, 5 harmonics, period {duration:g} s; {samples} samples; torque noise "
              f"σ = {noise:g}; condition number of W_b {est.condition:.1f}", "")
    cols = [Column("", base.base_names), Column("true", beta_true, key="beta_true", fmt="{:.5g}"),
            Column("noise-free", est0.beta, key="beta_noise_free", fmt="{:.5g}"),
            Column(f"σ={noise:g}", est.beta, key="beta_noisy", fmt="{:.5g}"),
            Column("±1σ", est.std, key="beta_std", fmt="{:.2g}")]
    if beta_t2 is not None:
        cols.append(Column("Table 2", beta_t2, key="table2_beta", fmt="{:.5g}"))
        for j in range(base.rank):
            run.compare(f"{base.base_names[j]} = {base.combination(j)}", float(est0.beta[j]), float(beta_t2[j]),
                        reason="acs: noise-free estimate; published: seed 001 Table 2 projected on the base "
                        "parameters (its CoMs are not given: acs's)", tolerance=1e-4)
    combos = [base.combination(j) for j in range(base.rank)]
    run.table(Table([*cols, Column("combination", combos, key="combinations")]), blank=False)
    err0 = idf.relative_error(est0.beta, beta_true)
    err = idf.relative_error(est.beta, beta_true)
    run.print("", f"relative error ‖β̂ − β‖/‖β‖: noise-free {err0:.2e}, with noise {err:.2e} "
              f"(N = {samples}); vs N: slope {sweep['slope']:.2f} (1/√N is −0.5)")
    run.table(Table([Column("N", [int(c) for c in sweep["counts"]]),
                     Column("error", sweep["error"], fmt="{:.2e}")]), blank=False)
    # the check: noise-free data give the true base parameters (to rounding); a NaN anywhere fails it
    if not within(err0, NOISE_FREE_RTOL):
        run.fail(f"the noise-free estimate misses the true β: relative error {fmt_difference(err0, '.2e')} "
                 f"(tolerance {NOISE_FREE_RTOL:g})")
    if not finite(est.beta, est.std, err, sweep["error"]):
        run.fail("the noisy estimates are not finite")
    run.metrics.update({"n_parameters": len(base.names), "n_base": base.rank,
                        "unidentifiable": [base.names[i] for i in base.unidentifiable],
                        "relative_error_noise_free": err0, "relative_error_noisy": err, "noise_std": noise,
                        "samples": samples, "condition": est.condition, "sweep_counts": sweep["counts"],
                        "sweep_error": sweep["error"], "sweep_slope": sweep["slope"]})
    if beta_t2 is not None:
        dev = float(np.max(np.abs(beta_t2 - beta_true)))
        run.metrics["table2_max_deviation_from_true_beta"] = dev
        run.print("", f"seed 001's Table 2 differs from Table 1 parameter by parameter, yet its base parameters "
                  f"equal the true ones (max |Δβ| = {dev:.1e}): it is one of the infinitely many parameter sets "
                  "that produce exactly the same torques. Only β is identifiable.")
    labels = [f"{b} = {base.combination(j, digits=3)}" for j, b in enumerate(base.base_names)]
    run.figure("ident_estimates", lambda: plotting.identification_estimates(
        sweep["counts"], sweep["beta"], beta_true, labels, std=sweep["std"],
        title=plotting.run_title("ident", robot.name, "least-squares base-parameter estimates vs number of samples "
                                 f"(torque noise σ = {noise:g} N m)")))
    run.figure("ident_error", lambda: plotting.identification_error(
        sweep["counts"], sweep["error"], slope=sweep["slope"],
        title=plotting.run_title("ident", robot.name, "relative estimation error")))
