"""Parameter sweeps and Monte Carlo over experiments: ``acs sweep EXPERIMENT``.

Layers (docs/sweeps.md):

1. A :class:`SweepSpec` per sweepable experiment names its parameters (units, defaults) and builds,
   for a chunk of samples, one batched closed loop (:func:`acs.batch.simulate_batch`) plus the
   theory of each sample (the predicted steady error, the PD + g(q_d) stability condition, …).
2. :func:`sample_table` builds every sample's parameters from ``--grid name=lo:hi:n`` (a Cartesian
   product), ``--samples N`` and ``--mass-error P%``. Sample i's random draws come from
   ``SeedSequence(seed).spawn(N)[i]`` (written as ``SeedSequence(seed, spawn_key=(i,))``), made when the
   table is built: a sample's result depends on its parameters and its own seed only — never on the
   chunking, the number of workers or the other samples of its chunk (tests/test_sweep.py).
3. An executor runs the chunks: in-process (``--workers 0``), a Dask ``LocalCluster`` on 127.0.0.1
   (``--workers N``, default the cores here) or an existing scheduler (``--scheduler tcp://HOST:8786``).
   Dask is imported here and nowhere else, and only when asked for. A task lost with its worker is
   recomputed by Dask (and ``retries`` covers a failing one).
4. The table (CSV, written to a temporary file and renamed: a sweep interrupted by Ctrl-C leaves no
   table that looks complete), a figure with the theory drawn on it (heat map, line or histogram),
   a small HTML page, and ``--json``.
"""
from __future__ import annotations

import argparse
import csv
import html
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from .errors import AcsError, InputValueError, unknown_name

__all__ = ["Param", "SweepSpec", "SWEEPS", "parse_grid", "parse_percent", "sample_table", "run_chunk",
           "run_sweep", "SweepOutput", "add_parser", "main"]


# ----------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class Param:
    """A sweepable parameter: name, unit, default, help; ``choices`` for a categorical one."""

    name: str
    unit: str
    default: float | str
    help: str
    choices: tuple[str, ...] | None = None
    positive: bool = False


@dataclass
class Setup:
    """One chunk's batched closed loop."""

    plant: Any
    controller: Any
    q0: Any
    v0: Any
    reference: Any
    t_final: float
    dt: float
    settle_from: float = 0.0


@dataclass(frozen=True)
class SweepSpec:
    name: str
    title: str
    robots: tuple[str, ...]
    params: tuple[Param, ...]
    build: Callable[[Any, list[dict[str, Any]], dict[str, Any]], Setup]
    theory: Callable[[Any, list[dict[str, Any]], dict[str, Any]], list[dict[str, float]]]
    mass_error: bool = False
    notes: str = ""
    #: the loop whose declared parameters give the defaults on an arm (e.g. hw6's ωn = 8 on the RPR)
    loop: Callable[[Any], Any] | None = None

    def defaults(self, robot: Any) -> dict[str, Any]:
        """Each parameter's value when it is not swept: the loop's own on this arm, else the spec's default."""
        base: dict[str, Any] = {p.name: p.default for p in self.params}
        if self.loop is not None:
            declared = self.loop(robot).params
            base.update({k: declared[k] for k in base if k in declared})
        return base

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise unknown_name(f"parameter of {self.name}", name, [p.name for p in self.params])


_ROBOTS: dict[str, Any] = {}


def _robot(name: str) -> Any:
    """The robot, loaded once per process (workers keep theirs)."""
    if name not in _ROBOTS:
        from .robot import load

        _ROBOTS[name] = load(name)
    return _ROBOTS[name]


def _mass_scales(rows: list[dict[str, Any]], n: int) -> NDArray[np.float64] | None:
    if not any("mass_scale_1" in r for r in rows):
        return None
    return np.array([[r.get(f"mass_scale_{j + 1}", 1.0) for j in range(n)] for r in rows], dtype=float)


def body_gravity(robot: Any, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``G[:, j] = g_j(q)``: the gravity torque of body j alone (the body moved by joint j) [N m];
    ``g(q) = Σ_j G[:, j]`` and a controller with body masses × s_j computes ``ĝ = G s``."""
    import pinocchio as pin

    n = robot.nv
    G = np.empty((n, n))
    for j in range(n):
        m = robot.model.copy()
        for jj in range(1, m.njoints):
            if m.joints[jj].idx_v != j:
                m.inertias[jj] = pin.Inertia.Zero()
        G[:, j] = pin.computeGeneralizedGravity(m, m.createData(), q)
    return G


# -- hw6 -----------------------------------------------------------------------------------

#: the sweep's law names → hw6's loops (acs.experiments.scenarios.hw6_loops)
HW6_LOOP = {"pd": "pd", "pd_g": "pd_gravity", "pd_gqd": "pd_gravity_qd"}


def _loop_rows(rows: list[dict[str, Any]], names: Sequence[str], n: int) -> list[dict[str, Any]]:
    """The loop parameters of each sample: the swept ``names`` and the body-mass factors (None: nominal)."""
    scales = _mass_scales(rows, n)
    return [{**{k: r[k] for k in names}, "mass_scale": None if scales is None else scales[b]}
            for b, r in enumerate(rows)]


def _timed(loop: Any, settings: dict[str, Any], default: float | None = None) -> Any:
    """The loop with the sweep's ``--t-final`` (else ``default``, else the homework's horizon)."""
    t_final = settings.get("t_final") or default
    return loop.with_timing(t_final=t_final) if t_final else loop


def _hw6_loops(robot: Any, settings: dict[str, Any]) -> dict[str, Any]:
    from .experiments.scenarios import hw6_loops

    return hw6_loops(robot, q_d=settings.get("q"), quick=settings.get("quick", False))


def _hw6_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    law = {r["law"] for r in rows}
    if len(law) != 1:
        raise InputValueError("hw6 sweep: one law per chunk (the table is chunked by law)")
    loop = _timed(_hw6_loops(robot, settings)[HW6_LOOP[law.pop()]], settings)
    ctl = loop.batch_law([loop.parameters(**r) for r in _loop_rows(rows, ("wn", "zeta"), robot.nv)])
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt,
                 settle_from=1.0)


def _hw6_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """PD + g(q_d): stable iff λ_min(Kp + ∂g/∂q(q_d)) > 0; PD (no g): Kp e = g(q_d − e);
    mass errors: e ≈ M⁻¹ (g − ĝ)(q_d), M = Kp (g(q)) or Kp + ∂g/∂q (g(q_d)), |e_i| ≤ δ Σ_j |(M⁻¹ G)_ij|."""
    from .control.joint import pd_steady_state_error
    from .dynamics import gravity_stiffness

    loop = _hw6_loops(robot, settings)["pd_gravity"]
    q_d = np.asarray(loop.held_reference().q, dtype=float)
    J = loop.controller(wn=1.0, zeta=1.0).kp  # B_ii(q_d) (+ r² J_m), the loop's design
    n = robot.nv
    dG = gravity_stiffness(robot, q_d)
    Gb = body_gravity(robot, q_d) if settings.get("mass_error") else None
    out = []
    for r in rows:
        kp = r["wn"] ** 2 * J
        lam = float(np.linalg.eigvalsh(np.diag(kp) + dG).min())
        d: dict[str, float] = {"lambda_min": lam, "predicted_stable": float(lam > 0 if r["law"] == "pd_gqd" else 1.0)}
        pred = np.zeros(n)
        if r["law"] == "pd":
            try:
                pred = pd_steady_state_error(robot, kp, q_d)
            except AcsError:
                pred = np.full(n, np.nan)
        elif Gb is not None:
            M = np.diag(kp) + (dG if r["law"] == "pd_gqd" else 0.0)
            s = np.array([r.get(f"mass_scale_{j + 1}", 1.0) for j in range(n)])
            W = np.linalg.solve(M, Gb)
            pred = W @ (1.0 - s)
            bound = settings["mass_error"] * np.abs(W).sum(axis=1)
            for i in range(n):
                d[f"bound_J{i + 1}"] = float(bound[i])
        for i in range(n):
            d[f"pred_e_J{i + 1}"] = float(pred[i])
        d["pred_err_max"] = float(np.max(np.abs(pred)))
        out.append(d)
    return out


# -- hw7 -----------------------------------------------------------------------------------

HW7_SWEPT = ("wn", "zeta", "b_scale", "n_scale", "gravity_scale")


def _hw7_loop(robot: Any, settings: dict[str, Any]) -> Any:
    from .experiments.scenarios import hw7_loops

    return hw7_loops(robot, q_d=settings.get("q"), quick=settings.get("quick", False))["nominal"]


def _hw7_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    # hw7 runs its nominal loop 4 s and its wrong-matrix loop 30 s; the map over s_B, s_n runs 10 s
    # (quick 4 s), between the two (docs/sweeps.md's map and its numbers are at 10 s)
    loop = _timed(_hw7_loop(robot, settings), settings, 4.0 if settings.get("quick", False) else 10.0)
    ctl = loop.batch_law([loop.parameters(**r) for r in _loop_rows(rows, HW7_SWEPT, robot.nv)])
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt)


def _hw7_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """Set point: ``Kp e = ((1 − s_g)/s_B) B(q)⁻¹ g(q)``, q = q_d − e (Newton; NaN where no equilibrium is near)."""
    from .control.joint import inverse_dynamics_gravity_offset

    loop = _hw7_loop(robot, settings)
    q_d = np.asarray(loop.held_reference().q, dtype=float)
    arm = loop.plant.motors.reflected_inertia if loop.plant.motors is not None else None  # the loop's B̂
    n = robot.nv
    out = []
    for r in rows:
        sg = r["n_scale"] * r["gravity_scale"]
        try:
            e = inverse_dynamics_gravity_offset(robot, np.full(n, r["wn"] ** 2), q_d, gravity_scale=sg,
                                                mass_matrix_scale=r["b_scale"], armature=arm)
        except AcsError:
            e = np.full(n, np.nan)
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(n)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


# -- seed 002 ---------------------------------------------------------------------------------


def _ijc_loop(robot: Any, settings: dict[str, Any]) -> Any:
    from .experiments.scenarios import ijc_loops

    return ijc_loops(robot, quick=settings.get("quick", False))["independent_joint"]


def _ijc_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    loop = _timed(_ijc_loop(robot, settings), settings)
    ctl = loop.batch_law([loop.parameters(wn=r["wn"], zeta=r["zeta"]) for r in rows])
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt)


def _ijc_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """``K Kp(q) e = g(q)``, q = q_f − e: the steady error depends on ωn only (``e ≈ g / (ωn² J_eff)``)."""
    from .control.joint import IndependentJoint

    loop = _ijc_loop(robot, settings)
    q_f = np.asarray(loop.held_reference().q, dtype=float)
    cache: dict[float, NDArray[np.float64]] = {}
    out = []
    for r in rows:
        if r["wn"] not in cache:
            try:
                cache[r["wn"]] = IndependentJoint(robot, wn=r["wn"], zeta=1.0).steady_state_error(q_f)
            except AcsError:
                cache[r["wn"]] = np.full(robot.nv, np.nan)
        e = cache[r["wn"]]
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(robot.nv)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


def _jsid_loop(robot: Any, settings: dict[str, Any]) -> Any:
    from .experiments.scenarios import jsid_loops

    return jsid_loops(robot, quick=settings.get("quick", False))["inverse_dynamics_0.95g"]


def _jsid_build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
    loop = _timed(_jsid_loop(robot, settings), settings)
    ctl = loop.batch_law([loop.parameters(wn=r["wn"], gravity_scale=r["gravity_scale"]) for r in rows])
    from .experiments.scenarios import seed002

    T = float(seed002()["joint_space_inverse_dynamics"]["T"])  # the quintic's duration: settling from its end
    return Setup(loop.plant, ctl, loop.q0, loop.v0, loop.reference, loop.timing.t_final, loop.timing.dt,
                 settle_from=T)


def _jsid_theory(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, float]]:
    """``Kp e = (1 − s_g) B(q)⁻¹ g(q)`` at q = q_f − e (B with the rotors' r² J_m); first order (B Kp)⁻¹ (1 − s_g) g."""
    from .control.joint import inverse_dynamics_gravity_offset

    loop = _jsid_loop(robot, settings)
    q_f = np.asarray(loop.held_reference().q, dtype=float)
    arm = loop.plant.motors.reflected_inertia
    out = []
    for r in rows:
        kp = np.full(robot.nv, r["wn"] ** 2)
        try:
            e = inverse_dynamics_gravity_offset(robot, kp, q_f, gravity_scale=r["gravity_scale"], armature=arm)
        except AcsError:
            e = np.full(robot.nv, np.nan)
        d = {f"pred_e_J{i + 1}": float(e[i]) for i in range(robot.nv)}
        d["pred_err_max"] = float(np.max(np.abs(e)))
        out.append(d)
    return out


_WN = Param("wn", "rad/s", 4.0, "natural frequency of the design: Kp = ωn² B_ii(q_d), Kd = 2 ζ ωn B_ii(q_d)",
            positive=True)
SWEEPS: dict[str, SweepSpec] = {
    "hw6": SweepSpec("hw6", "Joint-space PD variants (seed 000 §6)", ("rrr", "rpr", "irb1600"),
                     (_WN, Param("zeta", "", 1.0, "damping ratio ζ"),
                      Param("law", "", "pd_g", "pd (no g), pd_g (+ g(q)), pd_gqd (+ g(q_d))",
                            choices=("pd", "pd_g", "pd_gqd"))),
                     _hw6_build, _hw6_theory, mass_error=True,
                     notes="step at 1 s from home to the hw6 set point; --mass-error: ĝ from body masses × U(1 ± δ)",
                     loop=lambda robot: _hw6_loops(robot, {})["pd_gravity"]),
    "hw7": SweepSpec("hw7", "Joint-space inverse dynamics with wrong B, n and g (seed 000 §7)",
                     ("rrr", "rpr", "irb1600"),
                     (Param("b_scale", "", 1.0, "s_B: B̂ = s_B B"),
                      Param("n_scale", "", 1.0, "s_n: Ĉ = s_n C, ĝ = s_n g, F̂ = s_n F (hw7's 'n × 0.2')"),
                      Param("gravity_scale", "", 1.0, "an extra factor on ĝ (0.95: seed 002 (e))"),
                      Param("wn", "rad/s", 10.0, "outer loop Kp = ωn², Kd = 2 ζ ωn", positive=True),
                      Param("zeta", "", 1.0, "damping ratio ζ")),
                     _hw7_build, _hw7_theory, mass_error=True,
                     notes="set point from home to the hw6 target; --mass-error: the controller's body masses "
                           "× U(1 ± δ)", loop=lambda robot: _hw7_loop(robot, {})),
    "seed002_ijc": SweepSpec("seed002_ijc", "IRB1600 independent joint control (seed 002 (a))", ("irb1600",),
                             (Param("wn", "rad/s", 10 * math.pi, "closed-loop ωn", positive=True),
                              Param("zeta", "", 1.0, "damping ratio ζ")),
                             _ijc_build, _ijc_theory, notes="seed 002's states; plant with the rotors, friction zero",
                             loop=lambda robot: _ijc_loop(robot, {})),
    "seed002_jsid": SweepSpec("seed002_jsid", "IRB1600 quintic + inverse dynamics with ĝ = s_g g (seed 002 (e))",
                              ("irb1600",),
                              (Param("gravity_scale", "", 0.95, "s_g: ĝ = s_g g"),
                               Param("wn", "rad/s", 10 * math.pi, "outer loop Kp = ωn², Kd = 2 ωn", positive=True)),
                              _jsid_build, _jsid_theory, notes="seed 002's quintic in 1 s, horizon 3 s",
                              loop=lambda robot: _jsid_loop(robot, {})),
}


def get_spec(name: str) -> SweepSpec:
    if name not in SWEEPS:
        raise unknown_name("sweepable experiment", name, SWEEPS)
    return SWEEPS[name]


# ----------------------------------------------------------------------------- the sample table


def parse_grid(text: str, spec: SweepSpec) -> tuple[str, list[Any]]:
    """``name=lo:hi:n`` (n values, linspace, ends included), ``name=a,b,c`` or ``name=value``."""
    if "=" not in text:
        raise InputValueError(f"--grid {text!r}: expected name=lo:hi:n or name=v1,v2,… (e.g. wn=1:20:40)")
    name, _, val = text.partition("=")
    name = name.strip()
    p = spec.param(name)
    val = val.strip()
    if not val:
        raise InputValueError(f"--grid {text!r}: no values after '='")
    if p.choices is not None:
        vals = [c.strip() for c in val.split(",")]
        for c in vals:
            if c not in p.choices:
                raise unknown_name(f"value of {name}", c, p.choices)
        return name, vals
    if ":" in val:
        parts = val.split(":")
        if len(parts) != 3:
            raise InputValueError(f"--grid {text!r}: expected name=lo:hi:n (three fields), got {len(parts)}")
        try:
            lo, hi = float(parts[0]), float(parts[1])
            count = int(parts[2])
        except ValueError:
            raise InputValueError(f"--grid {text!r}: lo and hi must be numbers and n a whole number") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or count < 1 or count > 100_000:
            raise InputValueError(f"--grid {text!r}: need finite lo, hi and 1 <= n <= 100000")
        vals_f = np.linspace(lo, hi, count).tolist() if count > 1 else [lo]
    else:
        try:
            vals_f = [float(x) for x in val.split(",")]
        except ValueError:
            raise InputValueError(f"--grid {text!r}: expected numbers for {name}") from None
    for v in vals_f:
        if not math.isfinite(v) or v < 0 or (p.positive and v <= 0):
            raise InputValueError(f"--grid {text!r}: {name} must be {'positive' if p.positive else 'non-negative'} "
                                  f"and finite, got {v}")
    return name, vals_f


def parse_percent(text: str | float | None) -> float | None:
    """``10%`` → 0.10, ``0.1`` → 0.1 (a fraction); must lie in [0, 1)."""
    if text is None:
        return None
    s = str(text).strip()
    try:
        val = float(s[:-1]) / 100.0 if s.endswith("%") else float(s)
    except ValueError:
        raise InputValueError("--mass-error: expected a percentage such as 10% or a fraction such as 0.1, got "
                              f"{text!r}") from None
    if not (math.isfinite(val) and 0 <= val < 1):
        raise InputValueError(f"--mass-error: must be in [0, 100%), got {text!r}")
    return val


def sample_table(spec: SweepSpec, robot: Any, *, grids: Sequence[str] = (), samples: int | None = None,
                 mass_error: float | None = None, seed: int = 0) -> list[dict[str, Any]]:
    """Every sample's parameters: the Cartesian product of the grids (defaults elsewhere), each point
    repeated ``samples`` times with its own seed's draws (``mass_scale_j ~ U(1 − δ, 1 + δ)``)."""
    axes: dict[str, list[Any]] = {}
    for g in grids:
        name, vals = parse_grid(g, spec)
        if name in axes:
            raise InputValueError(f"--grid {name}: given twice")
        axes[name] = vals
    if mass_error is not None and not spec.mass_error:
        raise InputValueError(f"--mass-error: {spec.name}'s sweep has no model error to draw")
    if samples is not None and not (isinstance(samples, int) and 1 <= samples <= 1_000_000):
        raise InputValueError(f"--samples: expected a whole number in [1, 1000000], got {samples!r}")
    if samples is not None and mass_error is None:
        raise InputValueError("--samples: needs something random to draw (--mass-error P%)")
    base = spec.defaults(robot)
    points: list[dict[str, Any]] = [dict(base)]
    for name, vals in axes.items():
        points = [dict(p, **{name: v}) for p in points for v in vals]
    reps = samples or 1
    total = len(points) * reps
    if total > 1_000_000:
        raise InputValueError(f"the sweep has {total} samples; at most 1000000")
    rows: list[dict[str, Any]] = []
    n = robot.nv
    for p in points:
        for _ in range(reps):
            i = len(rows)
            row = {"sample": i, **p}
            if mass_error is not None:
                # SeedSequence(seed, spawn_key=(i,)) is SeedSequence(seed).spawn(total)[i]
                rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
                for j, s in enumerate(rng.uniform(1.0 - mass_error, 1.0 + mass_error, size=n)):
                    row[f"mass_scale_{j + 1}"] = float(s)
            rows.append(row)
    return rows


# ----------------------------------------------------------------------------- one chunk


def run_chunk(name: str, robot_name: str, rows: list[dict[str, Any]], settings: dict[str, Any]) -> list[dict[str, Any]]:
    """Simulate one chunk of samples as one batch and return its table rows (parameters, metrics,
    theory). A pure function of its arguments: what a Dask task runs."""
    from .batch import simulate_batch

    if settings.get("_kill_marker"):  # tests: the first attempt of this chunk kills its worker process
        marker = Path(settings["_kill_marker"]) / f"chunk{rows[0]['sample']}"
        if rows[0]["sample"] == settings.get("_kill_sample", -1) and not marker.exists():
            marker.write_text("killed")
            os._exit(17)
    spec = get_spec(name)
    robot = _robot(robot_name)
    n = robot.nv
    setup = spec.build(robot, rows, settings)
    res = simulate_batch(setup.plant, setup.controller, q0=setup.q0, v0=setup.v0, reference=setup.reference,
                         t_final=setup.t_final, dt=setup.dt, threads=int(settings.get("threads", 1)), log=False,
                         settle_from=setup.settle_from)
    theory = spec.theory(robot, rows, settings)
    out = []
    for b, r in enumerate(rows):
        ok = res.status[b] == "ok"
        d: dict[str, Any] = dict(r)
        d["status"] = str(res.status[b])
        d["fail_time"] = float(res.fail_time[b]) if not ok else math.nan
        d["fail_joint"] = int(res.fail_joint[b]) + 1 if not ok else 0
        e = res.metrics["final_error"][b] if ok else np.full(n, np.nan)
        for i in range(n):
            d[f"e_J{i + 1}"] = float(e[i])
        d["err_max"] = float(np.max(np.abs(e)))
        d["settling_time"] = float(np.max(res.metrics["settling_time"][b])) if ok else math.nan
        d["overshoot"] = float(np.max(res.metrics["overshoot"][b])) if ok else math.nan
        d["peak_torque"] = float(np.max(res.metrics["peak_torque"][b])) if ok else math.nan
        d.update(theory[b])
        out.append(d)
    return out


def _chunks(rows: list[dict[str, Any]], size: int) -> list[list[dict[str, Any]]]:
    """Chunks of at most ``size`` samples; hw6's law is categorical, so a chunk holds one law."""
    groups: dict[Any, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r.get("law"), []).append(r)
    out = []
    for g in groups.values():
        out += [g[i: i + size] for i in range(0, len(g), size)]
    return out


# ----------------------------------------------------------------------------- executors


def _progress(total: int, label: str) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - the sweep extra brings tqdm
        return None
    return tqdm(total=total, unit="sample", desc=label, disable=None, file=sys.stderr, dynamic_ncols=True)


def _run_inprocess(name: str, robot_name: str, chunks: list[list[dict[str, Any]]], settings: dict[str, Any],
                   progress: bool) -> list[dict[str, Any]]:
    bar = _progress(sum(len(c) for c in chunks), name) if progress else None
    out: list[dict[str, Any]] = []
    try:
        for c in chunks:
            out += run_chunk(name, robot_name, c, settings)
            if bar is not None:
                bar.update(len(c))
    finally:
        if bar is not None:
            bar.close()
    return out


def _import_dask() -> Any:
    try:
        import dask  # noqa: F401
        from dask import distributed
    except ImportError:
        raise InputValueError("--workers/--scheduler need Dask: pip install 'acs[sweep]' (dask[distributed], tqdm); "
                              "--workers 0 runs in-process without it") from None
    return distributed


def _run_dask(name: str, robot_name: str, chunks: list[list[dict[str, Any]]], settings: dict[str, Any], *,
              workers: int | None, scheduler: str | None, progress: bool, timings: dict[str, float],
              retries: int = 3) -> list[dict[str, Any]]:
    distributed = _import_dask()
    timings["t0"] = time.perf_counter()
    cluster = None
    if scheduler:
        try:
            client = distributed.Client(scheduler, timeout=20)
        except (OSError, TimeoutError) as exc:
            raise InputValueError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    else:
        import dask

        with dask.config.set({"distributed.scheduler.allowed-failures": 5}):  # a task may outlive 5 dead workers
            cluster = distributed.LocalCluster(n_workers=int(workers or 1), threads_per_worker=1, processes=True,
                                               host="127.0.0.1", dashboard_address=None, silence_logs=40)
        client = distributed.Client(cluster)
        client.wait_for_workers(int(workers or 1), timeout=120)
    timings["startup_s"] = time.perf_counter() - timings["t0"]
    bar = _progress(sum(len(c) for c in chunks), name) if progress else None
    try:
        futures = [client.submit(run_chunk, name, robot_name, c, settings, key=f"acs-sweep-{name}-{i}-{time.time_ns()}",
                                 retries=retries, pure=False) for i, c in enumerate(chunks)]
        results: dict[int, list[dict[str, Any]]] = {}
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in distributed.as_completed(futures):
            rows = fut.result()
            results[index[fut.key]] = rows
            if bar is not None:
                bar.update(len(rows))
        return [r for i in range(len(chunks)) for r in results[i]]
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()


# ----------------------------------------------------------------------------- outputs


@dataclass
class SweepOutput:
    experiment: str
    robot: str
    rows: list[dict[str, Any]]
    params: list[str]
    elapsed: float
    workers: int | str
    chunk_size: int
    files: list[Path] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)
    startup_s: float = 0.0  # of the elapsed time: starting the LocalCluster / connecting

    @property
    def counts(self) -> dict[str, int]:
        ok = sum(r["status"] == "ok" for r in self.rows)
        return {"samples": len(self.rows), "ok": ok, "diverged": len(self.rows) - ok}


def write_table(rows: list[dict[str, Any]], path: Path) -> Path:
    """CSV of every sample, written to ``<path>.part`` and renamed when complete."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    tmp = path.with_name(path.name + ".part")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(tmp, path)
    return path


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The CSV back, numbers as floats."""
    out = []
    with Path(path).open(newline="") as fh:
        for r in csv.DictReader(fh):
            d: dict[str, Any] = {}
            for k, v in r.items():
                try:
                    d[k] = float(v)
                except ValueError:
                    d[k] = v
            out.append(d)
    return out


def _varied(rows: list[dict[str, Any]], spec: SweepSpec) -> list[str]:
    return [p.name for p in spec.params if len({r[p.name] for r in rows}) > 1]


def sweep_figure(out: SweepOutput, spec: SweepSpec, robot: Any) -> Any:
    """Heat map (two varied parameters), line plot (one), or histogram (Monte Carlo), theory drawn."""
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    rows = out.rows
    varied = [p for p in _varied(rows, spec) if spec.param(p).choices is None]
    n = robot.nv
    mc = any("mass_scale_1" in r for r in rows)
    title = f"acs sweep {out.experiment} --robot {out.robot}: {len(rows)} samples"
    if mc and len(varied) == 0:
        fig = Figure(figsize=(max(9.0, 3.2 * n), 4.2), layout="constrained")
        axes = fig.subplots(1, n, squeeze=False)[0]
        for i in range(n):
            ax = axes[i]
            e = np.array([r[f"e_J{i + 1}"] for r in rows], dtype=float)
            pred = np.array([r.get(f"pred_e_J{i + 1}", np.nan) for r in rows], dtype=float)
            fin = np.isfinite(e)
            if not fin.any():
                continue
            bins = np.histogram_bin_edges(np.concatenate([e[fin], pred[np.isfinite(pred)]]), bins=40)
            ax.hist(e[fin], bins=bins, alpha=0.6, label="simulated")
            ax.hist(pred[np.isfinite(pred)], bins=bins, histtype="step", color="k", linewidth=1.2,
                    label="linear theory, same draws")
            bnd = [float(bj) for r in rows if (bj := r.get(f"bound_J{i + 1}")) is not None]
            if bnd:
                b = float(np.nanmax(bnd))
                ax.axvline(b, color="r", linestyle="--", linewidth=1, label="bound δ Σ|M⁻¹G|")
                ax.axvline(-b, color="r", linestyle="--", linewidth=1)
            ax.set_xlabel(f"e{i + 1} = q_d − q at t_final [{'m' if robot.joint_types[i] == 'prismatic' else 'rad'}]")
            ax.set_title(f"joint {i + 1}")
            ax.grid(True, alpha=0.3)
        axes[0].set_ylabel("samples")
        axes[0].legend(fontsize="small")
        fig.suptitle(title + f" (mass error ±{out.settings.get('mass_error', 0) * 100:g} %)")
        return fig
    if len(varied) >= 2:
        px, py = varied[0], varied[1]
        xs = sorted({r[px] for r in rows})
        ys = sorted({r[py] for r in rows})
        ix = {v: k for k, v in enumerate(xs)}
        iy = {v: k for k, v in enumerate(ys)}
        panels = sorted({r.get("law") for r in rows}, key=str)
        fig = Figure(figsize=(6.4 * len(panels), 5.2), layout="constrained")
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, law in zip(axes, panels):
            E = np.full((len(ys), len(xs)), np.nan)
            P = np.full_like(E, np.nan)
            L = np.full_like(E, np.nan)
            D = np.zeros_like(E, dtype=bool)
            for r in rows:
                if law is not None and r.get("law") != law:
                    continue
                k = (iy[r[py]], ix[r[px]])
                E[k] = r["err_max"]
                P[k] = r.get("pred_err_max", np.nan)
                L[k] = r.get("lambda_min", np.nan)
                D[k] = r["status"] != "ok"
            pos = E[np.isfinite(E) & (E > 0)]
            floor = max(float(pos.min()) if pos.size else 1e-12, 1e-12)
            img = ax.pcolormesh(xs, ys, np.where(np.isfinite(E), np.maximum(E, floor), np.nan), shading="nearest",
                                norm=LogNorm(vmin=floor,
                                             vmax=max(floor * 10, float(np.nanmax(E)) if pos.size else 1.0)),
                                cmap="viridis")
            fig.colorbar(img, ax=ax, label="max_i |e_i(t_final)|")
            if D.any():
                yy, xx = np.nonzero(D)
                ax.scatter(np.array(xs)[xx], np.array(ys)[yy], marker="x", color="r", s=12, label="diverged")
            Pf = np.where(np.isfinite(P) & (P > 0), P, np.nan)
            if np.isfinite(Pf).sum() >= 4 and len(xs) > 1 and len(ys) > 1:
                levels = np.logspace(np.log10(np.nanmin(Pf)), np.log10(np.nanmax(Pf)), 6)[1:-1]
                if np.all(np.diff(levels) > 0):
                    cs = ax.contour(xs, ys, Pf, levels=levels, colors="w", linewidths=1.2, linestyles="--")
                    ax.clabel(cs, fmt="%.1e", fontsize=7)
                    ax.plot([], [], "w--", label="theory: predicted |e| contours")
                    Ef = np.where(np.isfinite(E) & (E > 0), E, np.nan)
                    if np.isfinite(Ef).sum() >= 4:
                        ax.contour(xs, ys, Ef, levels=levels, colors="k", linewidths=0.8, linestyles="-")
                        ax.plot([], [], "k-", linewidth=0.8, label="simulated |e|, same levels")
            if law == "pd_gqd" and np.isfinite(L).any() and len(xs) > 1 and len(ys) > 1:
                ax.contour(xs, ys, L, levels=[0.0], colors="r", linewidths=2.0)
                ax.plot([], [], "r-", label="theory: λ_min(Kp + ∂g/∂q(q_d)) = 0")
            ax.set_xlabel(f"{px} [{spec.param(px).unit}]" if spec.param(px).unit else px)
            ax.set_ylabel(f"{py} [{spec.param(py).unit}]" if spec.param(py).unit else py)
            ax.set_title(law or "")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize="small", loc="upper right", framealpha=0.6)
        fig.suptitle(title)
        return fig
    # one varied parameter: per-joint final error with the theory line
    px = varied[0] if varied else spec.params[0].name
    fig = Figure(figsize=(8.5, 5.0), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for law in sorted({r.get("law") for r in rows}, key=str):
        sel = [r for r in rows if r.get("law") == law]
        sel.sort(key=lambda r: r[px])
        x = np.array([r[px] for r in sel], dtype=float)
        for i in range(n):
            e = np.array([r[f"e_J{i + 1}"] for r in sel], dtype=float)
            p = np.array([r.get(f"pred_e_J{i + 1}", np.nan) for r in sel], dtype=float)
            lab = f"J{i + 1}" + (f" {law}" if law else "")
            line, = ax.plot(x, e, "o", markersize=3.5, label=f"{lab} simulated")
            ax.plot(x, p, "-", color=line.get_color(), linewidth=1, alpha=0.8)
    ax.plot([], [], "k-", linewidth=1, label="theory (lines)")
    if px == "gravity_scale":
        ax.axvline(0.95, color="gray", linestyle=":", label="seed 002's 0.95 g")
    ax.axhline(0.0, color="gray", linewidth=0.6)
    ax.set_xlabel(f"{px} [{spec.param(px).unit}]" if spec.param(px).unit else px)
    ax.set_ylabel("e_i = q_d − q at t_final [rad | m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)
    ax.set_title(title)
    return fig


def write_page(out: SweepOutput, spec: SweepSpec, figure: Path | None, path: Path) -> Path:
    c = out.counts
    errs = [r["err_max"] for r in out.rows if r["status"] == "ok"]
    rows_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in [
        ("experiment", f"{out.experiment} — {spec.title}"), ("robot", out.robot), ("samples", c["samples"]),
        ("ok / diverged", f"{c['ok']} / {c['diverged']}"), ("parameters varied", ", ".join(out.params) or "—"),
        ("max |e| over the samples that did not diverge", f"{max(errs):.3e}" if errs else "—"),
        ("median max |e|", f"{float(np.median(errs)):.3e}" if errs else "—"),
        ("run time", f"{out.elapsed:.2f} s, of which {out.startup_s:.2f} s starting the cluster "
                     f"({out.workers} workers, chunks of {out.chunk_size})"),
        ("notes", spec.notes)])
    img = f'<p><img src="{html.escape(figure.name)}" style="max-width:100%"></p>' if figure else ""
    text = (f"<!doctype html><html><head><meta charset='utf-8'><title>acs sweep {html.escape(out.experiment)}</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
            "td,th{padding:2px 10px;text-align:left}"
            "</style></head><body>"
            f"<h1>acs sweep {html.escape(out.experiment)} ({html.escape(out.robot)})</h1>"
            f"<table>{rows_html}</table>{img}"
            f"<p>Every sample's parameters and metrics: <a href='samples.csv'>samples.csv</a>.</p></body></html>")
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


# ----------------------------------------------------------------------------- driver


def run_sweep(name: str, robot_name: str | None = None, *, grids: Sequence[str] = (), samples: int | None = None,
              mass_error: float | str | None = None, seed: int = 0, workers: int | None = 0,
              scheduler: str | None = None, chunk_size: int = 128, threads: int = 1, quick: bool = False,
              t_final: float | None = None, out_dir: str | Path | None = None, plots: bool = True,
              progress: bool = False, q: Sequence[float] | None = None,
              _test_settings: dict[str, Any] | None = None) -> SweepOutput:
    """Run a sweep and (with ``out_dir``) write its table, figure and page. See the module."""
    spec = get_spec(name)
    robot_name = robot_name or spec.robots[0]
    robot = _robot(robot_name)
    delta = parse_percent(mass_error)
    if not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise InputValueError(f"--chunk-size: expected a whole number >= 1, got {chunk_size!r}")
    if not (isinstance(threads, int) and threads >= 1):
        raise InputValueError(f"--threads: expected a whole number >= 1, got {threads!r}")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise InputValueError(f"--workers: expected a whole number >= 0, got {workers!r}")
    if t_final is not None and not (math.isfinite(t_final) and t_final > 0):
        raise InputValueError(f"--t-final: must be positive, got {t_final}")
    if q is not None and name not in ("hw6", "hw7"):
        raise InputValueError(f"--q: {name} runs seed 002's own states; only hw6 and hw7 take a set point")
    rows = sample_table(spec, robot, grids=grids, samples=samples, mass_error=delta, seed=seed)
    settings = {"quick": quick, "t_final": t_final, "threads": threads, "mass_error": delta,
                "q": None if q is None else list(map(float, q)), **(_test_settings or {})}
    spec.build(robot, rows[:1], settings)  # bad settings (a robot the study is not for, --q) fail here, once
    chunks = _chunks(rows, chunk_size)
    timings: dict[str, float] = {"startup_s": 0.0}
    t0 = time.perf_counter()
    if scheduler or (workers or 0) > 0:
        table = _run_dask(name, robot_name, chunks, settings, workers=workers, scheduler=scheduler, progress=progress,
                          timings=timings)
        used: int | str = scheduler or int(workers or 0)
    else:
        table = _run_inprocess(name, robot_name, chunks, settings, progress)
        used = 0
    elapsed = time.perf_counter() - t0
    table.sort(key=lambda r: r["sample"])
    out = SweepOutput(name, robot.name, table, _varied(rows, spec), elapsed, used, chunk_size,
                      settings={k: v for k, v in settings.items() if not k.startswith("_")},
                      startup_s=timings["startup_s"])
    if out_dir is not None:
        out_dir = Path(out_dir)
        fig_path = None
        if plots:
            from . import plotting

            fig_path = plotting.save(sweep_figure(out, spec, robot), out_dir / f"sweep_{name}.png")
            out.files.append(fig_path)
        out.files.insert(0, write_table(table, out_dir / "samples.csv"))
        out.files.append(write_page(out, spec, fig_path, out_dir / "index.html"))
    return out


# ----------------------------------------------------------------------------- command line


def _help_epilog() -> str:
    lines = ["sweepable experiments and parameters (--grid NAME=lo:hi:n | NAME=v1,v2,…):"]
    for s in SWEEPS.values():
        lines.append(f"  {s.name} [{', '.join(s.robots)}]: {s.title}" + ("; --mass-error" if s.mass_error else ""))
        for p in s.params:
            unit = f" [{p.unit}]" if p.unit else ""
            choice = f" ∈ {{{', '.join(p.choices)}}}" if p.choices else ""
            default = f"{p.default:g}" if isinstance(p.default, float) else p.default
            lines.append(f"      {p.name}{unit}{choice}, default {default}: {p.help}")
    lines += ["", "examples:",
              "  acs sweep hw7 --robot irb1600 --grid b_scale=0.05:1.5:30 --grid n_scale=0:1.5:30",
              "  acs sweep hw6 --robot rrr --samples 10000 --mass-error 10%",
              "  acs sweep hw6 --robot rrr --grid law=pd_gqd --grid wn=0.5:6:24 --grid zeta=0.2:2:10",
              "  acs sweep seed002_jsid --grid gravity_scale=0.8:1.05:26 --workers 0",
              "  acs sweep hw6 --samples 100000 --mass-error 5% --scheduler tcp://HOST:8786"]
    return "\n".join(lines)


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register ``acs sweep`` on the CLI's subparsers."""
    p = sub.add_parser("sweep", help="parameter sweeps and Monte Carlo of an experiment (maps, distributions)",
                       description="Run an experiment over a grid or random samples of its parameters as batched "
                                   "closed loops, in-process or on Dask; write a CSV table, a figure with the theory "
                                   "drawn on it and a small HTML page.",
                       epilog=_help_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", metavar="EXPERIMENT", help=f"one of {', '.join(SWEEPS)}")
    p.add_argument("--robot", default=None, help="robot name (default: the experiment's first)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=lo:hi:n",
                   help="a parameter axis (repeat for a Cartesian product)")
    p.add_argument("--samples", type=int, default=None, help="random samples per grid point (with --mass-error)")
    p.add_argument("--mass-error", default=None, metavar="P%",
                   help="the controller's body masses × U(1 − P, 1 + P), drawn per sample")
    p.add_argument("--seed", type=int, default=0, help="root seed (sample i uses SeedSequence(seed).spawn(...)[i])")
    p.add_argument("--workers", type=int, default=None,
                   help="Dask LocalCluster worker processes on 127.0.0.1 (default: the cores here; 0: in-process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786", help="an existing Dask scheduler")
    p.add_argument("--chunk-size", type=int, default=128, help="rollouts per batch / Dask task")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads of Pinocchio per batch")
    p.add_argument("--t-final", type=float, default=None, help="horizon [s] (default: the experiment's)")
    p.add_argument("--q", type=float, nargs="+", default=None, help="set point (hw6, hw7)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default out/sweep/<experiment>/<robot>)")
    p.add_argument("--quick", action="store_true", help="shorter horizons and a 2 ms step (smoke runs)")
    p.add_argument("--no-plots", action="store_true", help="no figure")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    return p


def main(args: argparse.Namespace) -> int:
    from .control.batch import default_threads

    workers = args.workers
    if workers is None and not args.scheduler:
        try:
            import distributed  # noqa: F401
            workers = default_threads()
        except ImportError:
            workers = 0
            print("warning: Dask is not installed (pip install 'acs[sweep]'); running in-process", file=sys.stderr)
    spec = get_spec(args.experiment)
    robot = args.robot or spec.robots[0]
    out_dir = args.out or Path("out") / "sweep" / args.experiment / Path(robot).stem
    out = run_sweep(args.experiment, robot, grids=args.grid, samples=args.samples, mass_error=args.mass_error,
                    seed=args.seed, workers=workers, scheduler=args.scheduler, chunk_size=args.chunk_size,
                    threads=args.threads, quick=args.quick, t_final=args.t_final, out_dir=out_dir,
                    plots=not args.no_plots, progress=not args.json, q=args.q)
    c = out.counts
    if args.json:
        from .io import jsonable

        errs = [r["err_max"] for r in out.rows if r["status"] == "ok"]
        print(json.dumps(jsonable({"experiment": out.experiment, "robot": out.robot, **c, "parameters": out.params,
                                   "elapsed_s": out.elapsed, "startup_s": out.startup_s, "workers": out.workers,
                                   "chunk_size": out.chunk_size,
                                   "err_max_max": max(errs) if errs else None,
                                   "err_max_median": float(np.median(errs)) if errs else None,
                                   "files": [str(f) for f in out.files]})))
    else:
        print(f"== sweep {out.experiment} ({out.robot}): {c['samples']} samples, {c['ok']} ok, "
              f"{c['diverged']} diverged, {out.elapsed:.2f} s ({out.workers} workers; {out.startup_s:.2f} s of it "
              "starting them)")
        for f in out.files:
            print(f"wrote {f}")
    return 0
