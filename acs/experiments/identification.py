"""``acs ident``: dynamic parameter identification (seed 001 §3.6) for the RPR arm and the IRB1600.

A Fourier-series excitation is simulated (RK4, 1 ms, a computed-torque tracker), Gaussian noise
is added to the torques, and the base parameters are estimated by least squares on Pinocchio's
joint torque regressor. The table gives each base parameter as its combination of the link
parameters, the true value, the noise-free and noisy estimates and — for the RPR — the value
that seed 001's Table 2 implies. The plots are the report's Figures 3–4: estimates and error
against the number of samples.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import identification as idf
from .. import plotting
from ..checks import finite, fmt_difference, within
from ..errors import InputValueError
from ..robot import load
from . import Arg, Comparison, Options, Output, published, register

#: noise-free data (simulated torques, RK4 at 1 ms) recover the true base parameters to this
#: relative error ‖β̂ − β‖/‖β‖ (measured: 9e-16 on the RPR, 5e-15 on the IRB1600) [-]
NOISE_FREE_RTOL = 1e-9


def _published_table2() -> dict:
    return published()["001_rpr"]["estimated_parameters_table2"]


def _table2_beta(robot, base: idf.BaseParameters) -> np.ndarray | None:
    """Seed 001's Table 2 (masses and CoM inertias; CoMs not given: acs's) projected on β."""
    t2 = _published_table2()
    if t2 is None or robot.definition is None:
        return None
    links = [link for link in robot.definition.links if link is not None]
    coms = np.array([link.com for link in links])
    pi2 = idf.parameters_from_links(robot, np.array(t2["mass_kg"], dtype=float), coms,
                                    np.array(t2["inertia_wrt_com"], dtype=float))
    return base.project(pi2)


@register("ident", "Dynamic parameter identification: base parameters by least squares on the regressor",
          robots=("rpr", "irb1600"), group="identification", seed="001", default_robot="rpr",
          arguments=[Arg(("--noise",), dict(type=float, default=None, help="torque noise std [N m] "
                                            "(default 0.05 for rpr, 1.0 for irb1600)")),
                     Arg(("--samples",), dict(type=int, default=2000, help="samples of the main estimate")),
                     Arg(("--duration",), dict(type=float, default=10.0, help="excitation length [s]")),
                     Arg(("--seed",), dict(type=int, default=1, help="seed of the excitation and the noise"))])
def ident(robot_name: str, opts: Options) -> Output:
    robot = load(robot_name)
    extra = opts.extra
    noise = extra.get("noise")
    noise = float(noise) if noise is not None else (0.05 if robot.name == "rpr" else 1.0)
    samples = 2000 if extra.get("samples") is None else int(extra["samples"])
    duration = 10.0 if extra.get("duration") is None else float(extra["duration"])
    seed = 1 if extra.get("seed") is None else int(extra["seed"])
    if seed < 0:
        raise InputValueError(f"--seed: must be a non-negative integer, got {seed}")
    if samples < 20:
        raise InputValueError(f"--samples: need at least 20 samples, got {samples}")
    if samples > 100_000:
        raise InputValueError(f"--samples: at most 100000 (the regressor stack grows with it), got {samples}")
    if not (np.isfinite(duration) and duration > 0):
        raise InputValueError(f"--duration: must be > 0 s, got {duration}")
    if not (np.isfinite(noise) and noise >= 0):
        raise InputValueError(f"--noise: must be >= 0, got {noise}")
    if opts.quick:
        samples, duration = min(samples, 500), min(duration, 2.0)
    counts = [20, 50, 100, 200, 500, 1000, 2000, 5000] if not opts.quick else [20, 100, 500]
    repeats = 2 if opts.quick else 5

    base = idf.base_parameters(robot)
    beta_true = base.project(idf.dynamic_parameters(robot))
    beta_true[np.abs(beta_true) < 1e-12 * np.abs(beta_true).max()] = 0.0  # rounding of zero combinations
    traj = idf.exciting_trajectory(robot, period=duration, rng=np.random.default_rng(seed))
    # simulated torques (RK4 at 1 ms, computed-torque tracking of the excitation)
    clean = idf.generate_data(robot, traj, samples=samples, duration=duration, source="simulation")
    est0 = idf.estimate(robot, clean, base)
    rng = np.random.default_rng(seed + 17)
    noisy = idf.IdentificationData(clean.t, clean.q, clean.v, clean.a,
                                   clean.tau_true + noise * rng.normal(size=clean.tau.shape), clean.tau_true,
                                   noise, "simulation")
    est = idf.estimate(robot, noisy, base)
    sweep = idf.error_vs_samples(robot, base, traj, counts, duration=duration, noise_std=noise, repeats=repeats,
                                 seed=seed)
    beta_t2 = _table2_beta(robot, base) if robot.name == "rpr" else None

    lines = [f"{robot.name}: {len(base.names)} inertial parameters (10 per moving body, joint frames, about the "
             f"joint origin), {base.rank} base parameters; {len(base.unidentifiable)} never affect τ: "
             + ", ".join(base.names[i] for i in base.unidentifiable),
             f"excitation: Fourier series, 5 harmonics, period {duration:g} s; {samples} samples; torque noise "
             f"σ = {noise:g}; condition number of W_b {est.condition:.1f}", ""]
    head = f"{'':5} {'true':>11} {'noise-free':>11} {'σ=' + format(noise, 'g'):>11} {'±1σ':>9}"
    if beta_t2 is not None:
        head += f" {'Table 2':>11}"
    lines.append(head + "   combination")
    comparisons = []
    for j in range(base.rank):
        row = (f"{base.base_names[j]:5} {beta_true[j]:11.5g} {est0.beta[j]:11.5g} {est.beta[j]:11.5g} "
               f"{est.std[j]:9.2g}")
        if beta_t2 is not None:
            row += f" {beta_t2[j]:11.5g}"
            comparisons.append(Comparison(f"{base.base_names[j]} = {base.combination(j)}", float(est0.beta[j]),
                                          float(beta_t2[j]), reason="acs: noise-free estimate; published: seed 001 "
                                          "Table 2 projected on the base parameters (its CoMs are not given: acs's)",
                                          tolerance=1e-4))
        lines.append(row + "   " + base.combination(j))
    err0 = idf.relative_error(est0.beta, beta_true)
    err = idf.relative_error(est.beta, beta_true)
    lines += ["", f"relative error ‖β̂ − β‖/‖β‖: noise-free {err0:.2e}, with noise {err:.2e} "
              f"(N = {samples}); vs N: slope {sweep['slope']:.2f} (1/√N is −0.5)"]
    lines.append("N      " + " ".join(f"{int(c):>9d}" for c in sweep["counts"]))
    lines.append("error  " + " ".join(f"{e:9.2e}" for e in sweep["error"]))
    # the check: noise-free data give the true base parameters (to rounding); a NaN anywhere fails it
    problems = []
    if not within(err0, NOISE_FREE_RTOL):
        problems.append(f"the noise-free estimate misses the true β: relative error {fmt_difference(err0, '.2e')} "
                        f"(tolerance {NOISE_FREE_RTOL:g})")
    if not finite(est.beta, est.std, err, sweep["error"]):
        problems.append("the noisy estimates are not finite")
    metrics = {"status": "ok" if not problems else "; ".join(problems),
               "n_parameters": len(base.names), "n_base": base.rank,
               "unidentifiable": [base.names[i] for i in base.unidentifiable],
               "combinations": [base.combination(j) for j in range(base.rank)],
               "beta_true": beta_true, "beta_noise_free": est0.beta, "beta_noisy": est.beta, "beta_std": est.std,
               "relative_error_noise_free": err0, "relative_error_noisy": err, "noise_std": noise,
               "samples": samples, "condition": est.condition, "sweep_counts": sweep["counts"],
               "sweep_error": sweep["error"], "sweep_slope": sweep["slope"]}
    if beta_t2 is not None:
        dev = float(np.max(np.abs(beta_t2 - beta_true)))
        metrics["table2_beta"] = beta_t2
        metrics["table2_max_deviation_from_true_beta"] = dev
        lines += ["", f"seed 001's Table 2 differs from Table 1 parameter by parameter, yet its base parameters equal "
                  f"the true ones (max |Δβ| = {dev:.1e}): it is one of the infinitely many parameter sets that "
                  "produce exactly the same torques. Only β is identifiable."]
    out = Output("ident", robot.name, "Parameter identification (seed 001 §3.6)", "\n".join(lines), metrics,
                 comparisons)
    figs = {
        "estimates": plotting.identification_estimates(sweep["counts"], sweep["beta"], beta_true,
                                                       [f"{b} = {base.combination(j, digits=3)}"
                                                        for j, b in enumerate(base.base_names)],
                                                       std=sweep["std"],
                                                       title=plotting.run_title(
                                                           "ident", robot.name, "least-squares base-parameter "
                                                           f"estimates vs number of samples (torque noise σ = "
                                                           f"{noise:g} N m)")),
        "error": plotting.identification_error(sweep["counts"], sweep["error"], slope=sweep["slope"],
                                               title=plotting.run_title("ident", robot.name,
                                                                        "relative estimation error")),
    }
    if opts.plots:
        out_dir = Path(opts.out_dir) if opts.out_dir is not None else Path("out") / "ident" / robot.name
        for key, fig in figs.items():
            out.files.append(plotting.save(fig, out_dir / f"ident_{key}.png"))
    return out
