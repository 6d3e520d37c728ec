"""Parameter sweeps and Monte Carlo over experiments: ``acs sweep EXPERIMENT``.

Layers (docs/sweeps.md):

1. A [`SweepSpec`][acs.loop.SweepSpec] per sweepable experiment, given by its registration
   (``register(..., sweep=SPEC)``; `SWEEPS` is a view of the registry), names its
   parameters (units, defaults) and builds,
   for a chunk of samples, one batched closed loop ([`acs.batch.simulate_batch`][acs.batch.simulate_batch]) plus the
   theory of each sample (the predicted steady error, the PD + g(q_d) stability condition, …).
2. `sample_table` builds every sample's parameters from ``--grid name=lo:hi:n`` (a Cartesian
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
import contextlib
import csv
import html
import json
import math
import os
import re
import secrets
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .errors import AcsError, InputValueError, as_real_array, short_repr, unknown_name
from .experiments import RegistryView
from .io import OutputError, check_out_dir, describe_os_error, ensure_dir
from .loop import Param, Setup, SweepSpec

__all__ = ["Param", "SweepSpec", "SWEEPS", "parse_grid", "parse_percent", "sample_table", "run_chunk",
           "run_sweep", "SweepOutput", "add_parser", "main"]


# ----------------------------------------------------------------------------- specs


_ROBOTS: dict[str, Any] = {}


def _robot(name: str, lock: dict[str, float] | None = None) -> Any:
    """The robot (with the joints of ``lock`` locked), loaded once per process (workers keep theirs)."""
    key = name if not lock else f"{name} {sorted(lock.items())}"
    if key not in _ROBOTS:
        from .robot import load

        _ROBOTS[key] = load(name, lock=lock)
    return _ROBOTS[key]


#: every sweepable experiment: the ``sweep=`` of its registration (`acs.experiments.register`),
#: in the registry's order; a view of the registry, not a second table
SWEEPS: Mapping[str, SweepSpec] = RegistryView("sweep")


def get_spec(name: str) -> SweepSpec:
    if not isinstance(name, str) or name not in SWEEPS:
        raise unknown_name("sweepable experiment", name, SWEEPS)
    return SWEEPS[name]


def user_spec(name: str, controller: str, params: dict[str, str] | None = None) -> SweepSpec:
    """hw6's or hw7's sweep with the user's law (`acs.user_law`) in the homework's loop (hw6: PD +
    g(q), hw7: the exact inverse dynamics): its numeric parameters are the sweepable ones (defaults its
    own, or ``params``: ``--param`` texts); no theory is drawn. Workers rebuild it from the same texts."""
    from .control.batch import BatchLoop
    from .experiments.scenarios import _hw6_loops, _hw7_loop, _timed  # the homework's own sweep loops
    from .user_law import load_law, user_loop

    if name not in ("hw6", "hw7"):
        raise InputValueError(f"--controller: acs sweep takes your law on hw6 and hw7, not on {name}")
    base = get_spec(name)
    law = load_law(controller)
    values = law.parameters(params)
    swept = tuple(Param(k, "", float(v), f"{law.name}'s {k}") for k, v in values.items()
                  if isinstance(v, (int, float)) and not isinstance(v, bool))
    if not swept:
        raise InputValueError(f"--controller: {law.label} has no numeric parameter to sweep")

    def loop(robot: Any, settings: dict[str, Any] | None = None) -> Any:
        s = settings or {}
        course = _hw6_loops(robot, s)["pd_gravity"] if name == "hw6" else _hw7_loop(robot, s)
        return user_loop(course, law, params)

    def build(robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any]) -> Setup:
        lp = _timed(loop(robot, settings), settings,
                    None if name == "hw6" else 4.0 if settings.get("quick", False) else 10.0)
        ctl = BatchLoop([lp.controller(**{p.name: r[p.name] for p in swept}) for r in rows])
        settle = 1.0 if name == "hw6" else 0.0  # hw6 steps at 1 s
        return Setup(lp.plant, ctl, lp.q0, lp.v0, lp.reference, lp.timing.t_final, lp.timing.dt, settle_from=settle)

    def theory(_robot: Any, rows: list[dict[str, Any]], _settings: dict[str, Any]) -> list[dict[str, float]]:
        return [{} for _ in rows]

    return SweepSpec(name, f"{base.title}: your law {law.label}", base.robots, swept, build, theory,
                     notes=f"your law {law.label} in the loop of {name}", loop=loop)


def _spec(name: str, settings: dict[str, Any]) -> SweepSpec:
    """The sweep's spec: the registered one, or with ``settings["controller"]`` the user's law's."""
    if settings.get("controller"):
        return user_spec(name, settings["controller"], settings.get("params"))
    return get_spec(name)


# ----------------------------------------------------------------------------- the sample table

#: most samples of a sweep (the product of the grids × --samples, checked before the table is built)
MAX_SAMPLES = 1_000_000
#: most values of one --grid axis
MAX_AXIS = 100_000
#: largest value a numeric --grid axis takes (ωn = 1e6 rad/s diverges at any step; 1e160 overflows ωn²)
MAX_VALUE = 1e6
#: largest --seed (SeedSequence takes any whole number >= 0; 64 bits are plenty)
MAX_SEED = 2**64 - 1


def parse_grid(text: str, spec: SweepSpec) -> tuple[str, list[Any]]:
    """``name=lo:hi:n`` (n values, linspace, ends included), ``name=a,b,c`` or ``name=value``."""
    if not isinstance(text, str):
        raise InputValueError(f"--grid: expected a text name=lo:hi:n, got {short_repr(text)}")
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
        if not (math.isfinite(lo) and math.isfinite(hi)) or count < 1 or count > MAX_AXIS:
            raise InputValueError(f"--grid {text!r}: need finite lo, hi and 1 <= n <= {MAX_AXIS}")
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
        if v > MAX_VALUE:  # ωn² B, s_B B, ... would overflow in the batch long before the guard could see it
            raise InputValueError(f"--grid {text!r}: {name} = {v:g} is beyond the sweepable range (at most "
                                  f"{MAX_VALUE:g})")
    if len(vals_f) > MAX_AXIS:
        raise InputValueError(f"--grid {text!r}: {len(vals_f)} values; at most {MAX_AXIS} per axis")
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
    if isinstance(grids, (str, bytes)) or not isinstance(grids, (list, tuple)):
        raise InputValueError(f"--grid: expected a list of texts name=lo:hi:n, got {short_repr(grids)}")
    axes: dict[str, list[Any]] = {}
    for g in grids:
        name, vals = parse_grid(g, spec)
        if name in axes:
            raise InputValueError(f"--grid {name}: given twice")
        axes[name] = vals
    if mass_error is not None and not spec.mass_error:
        raise InputValueError(f"--mass-error: {spec.name}'s sweep has no model error to draw")
    if mass_error is not None and not (isinstance(mass_error, (int, float)) and not isinstance(mass_error, bool)
                                       and 0 <= mass_error < 1):
        raise InputValueError(f"--mass-error: expected a fraction in [0, 1), got {short_repr(mass_error)}")
    if samples is not None and not (isinstance(samples, int) and 1 <= samples <= MAX_SAMPLES):
        raise InputValueError(f"--samples: expected a whole number in [1, {MAX_SAMPLES}], got {samples!r}")
    if samples is not None and mass_error is None:
        raise InputValueError("--samples: needs something random to draw, and the samples draw model errors only: "
                              "add --mass-error P% (e.g. --samples 200 --mass-error 10%), or sweep parameters "
                              "with --grid")
    if not (isinstance(seed, int) and 0 <= seed <= MAX_SEED):
        raise InputValueError(f"--seed: expected a whole number in [0, 2**64 − 1], got {seed!r}")
    total = math.prod(len(v) for v in axes.values()) * (samples or 1)  # counted before anything is built
    if total > MAX_SAMPLES:
        sizes = " × ".join([*(str(len(v)) for v in axes.values()), *([str(samples)] if samples else [])])
        raise InputValueError(f"the sweep has {sizes} = {total} samples; at most {MAX_SAMPLES}")
    base = spec.defaults(robot)
    points: list[dict[str, Any]] = [dict(base)]
    for name, vals in axes.items():
        points = [dict(p, **{name: v}) for p in points for v in vals]
    reps = samples or 1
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
    spec = _spec(name, settings)
    robot = _robot(robot_name, settings.get("lock"))
    n = robot.nv
    setup = spec.build(robot, rows, settings)
    res = simulate_batch(setup.plant, setup.controller, q0=setup.q0, v0=setup.v0, reference=setup.reference,
                         t_final=setup.t_final, dt=setup.dt, threads=int(settings.get("threads", 1)), log=False,
                         settle_from=setup.settle_start)
    theory = spec.theory(robot, rows, settings)
    omega_h, artefact = _step_guard(spec, robot, rows, settings, setup, res)
    out = []
    for b, r in enumerate(rows):
        ok = res.status[b] == "ok" and b not in artefact
        d: dict[str, Any] = dict(r)
        d["status"] = STEP_STATUS if b in artefact else str(res.status[b])
        d["fail_time"] = artefact[b][0] if b in artefact else float(res.fail_time[b]) if not ok else math.nan
        d["fail_joint"] = artefact[b][1] if b in artefact else int(res.fail_joint[b]) + 1 if not ok else 0
        e = res.metrics["final_error"][b] if ok else np.full(n, np.nan)
        for i in range(n):
            d[f"e_J{i + 1}"] = float(e[i])
        d["err_max"] = float(np.max(np.abs(e)))
        d["settling_time"] = float(np.max(res.metrics["settling_time"][b])) if ok else math.nan
        d["overshoot"] = float(np.max(res.metrics["overshoot"][b])) if ok else math.nan
        d["peak_torque"] = float(np.max(res.metrics["peak_torque"][b])) if ok else math.nan
        d["step_omega_h"] = float(omega_h[b])
        d["energy_residual"] = float(res.metrics["energy_residual_relative"][b])  # NaN if it diverged
        d.update(theory[b])
        out.append(d)
    return out


#: status of a sample whose result is the integrator's: it diverges, or ends elsewhere, with GUARD_SUBSTEPS
STEP_STATUS = "step_too_large"
#: substeps of the re-run that decides whether a fast sample's result is resolved by the step
GUARD_SUBSTEPS = 2
#: a re-run whose final error differs by more than this (absolute [rad | m] + relative) disagrees
GUARD_ATOL, GUARD_RTOL = 1e-6, 1e-3


def _closed_loop_rates(setup: Setup, res: Any) -> NDArray[np.float64]:
    """(B,) largest |λ| [1/s] of each rollout's closed loop (plant + law) linearised at its final state
    (central differences of q̈(q, q̇, τ(q, q̇)), as [`acs.sim.fastest_mode`][acs.sim.fastest_mode] does for the plant
    alone);
    NaN for a rollout that diverged."""
    from .control.base import Reference
    from .control.batch import BatchReference

    plant, ctl = setup.plant, setup.controller
    Q = np.array(res.final_q, dtype=float).T.copy()  # (n, B)
    V = np.array(res.final_v, dtype=float).T.copy()
    n, B = Q.shape
    t = float(setup.t_final)
    r = setup.reference(t) if callable(setup.reference) else setup.reference
    # a joint reference in lockstep; a task-space one (laws without a batched twin) per rollout
    ref = (BatchReference(*(np.asarray(x, dtype=float).reshape(n, 1) for x in (r.q, r.v, r.a)))
           if isinstance(r, Reference) else [r] * B)
    good = np.all(np.isfinite(Q), axis=0) & np.all(np.isfinite(V), axis=0) & (np.asarray(res.status) == "ok")
    if not good.any():
        return np.full(B, np.nan)
    Q[:, ~good] = 0.0
    V[:, ~good] = 0.0

    def f(Qx: NDArray[np.float64], Vx: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = np.asarray(ctl(t, np.asfortranarray(Qx), np.asfortranarray(Vx), ref), dtype=float)
        return np.stack([plant.acceleration(t, Qx[:, b].copy(), Vx[:, b].copy(), tau[:, b].copy())
                         for b in range(B)], axis=1)

    A = np.zeros((B, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    for j in range(n):
        for X, col in ((Q, j), (V, n + j)):
            eps = 1e-6 * np.maximum(1.0, np.abs(X[j]))
            Xp, Xm = X.copy(), X.copy()
            Xp[j] += eps
            Xm[j] -= eps
            fp, fm = (f(Xp, V), f(Xm, V)) if X is Q else (f(Q, Xp), f(Q, Xm))
            A[:, n:, col] = ((fp - fm) / (2 * eps)).T
    w = np.full(B, np.nan)
    fin = good & np.all(np.isfinite(A), axis=(1, 2))
    if fin.any():
        w[fin] = np.abs(np.linalg.eigvals(A[fin])).max(axis=1)
    return w


def _step_guard(spec: SweepSpec, robot: Any, rows: list[dict[str, Any]], settings: dict[str, Any], setup: Setup,
                res: Any) -> tuple[NDArray[np.float64], dict[int, tuple[float, int]]]:
    """The single run's physics guards per sample: ``|λ| h`` of the closed loop at the final state and the
    energy balance (``energy_residual_relative``); every sample that did not diverge with ``|λ| h`` above
    `acs.sim.STEP_FRACTION` (RK4: 0.2) or a residual above `acs.sim.ENERGY_DRIFT_TOL` is re-run
    with `GUARD_SUBSTEPS` substeps. A sample that diverges there, or ends elsewhere, is the
    integrator's artefact: ``{b: (fail_time, fail_joint)}`` (NaN, 0 when it ends elsewhere)."""
    from .batch import simulate_batch
    from .sim import ENERGY_DRIFT_TOL, STEP_FRACTION

    omega_h = _closed_loop_rates(setup, res) * setup.dt
    drift = res.metrics["energy_residual_relative"]
    fast = [b for b in range(len(rows)) if res.status[b] == "ok"
            and (omega_h[b] > STEP_FRACTION["rk4"] or drift[b] > ENERGY_DRIFT_TOL)]
    if not fast:
        return omega_h, {}
    sub = [rows[b] for b in fast]
    s2 = spec.build(robot, sub, settings)
    fine = simulate_batch(s2.plant, s2.controller, q0=s2.q0, v0=s2.v0, reference=s2.reference, t_final=s2.t_final,
                          dt=s2.dt, substeps=GUARD_SUBSTEPS, threads=int(settings.get("threads", 1)), log=False,
                          settle_from=s2.settle_start)
    out: dict[int, tuple[float, int]] = {}
    for k, b in enumerate(fast):
        if fine.status[k] != "ok":
            out[b] = (float(fine.fail_time[k]), int(fine.fail_joint[k]) + 1)
            continue
        e1, e4 = res.metrics["final_error"][b], fine.metrics["final_error"][k]
        if not np.all(np.abs(e1 - e4) <= GUARD_ATOL + GUARD_RTOL * np.abs(e4)):
            out[b] = (math.nan, 0)
    return omega_h, out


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

#: how long connecting to --scheduler may take, its handshake included [s]
CONNECT_TIMEOUT = 10.0
#: how long a Dask sweep may go without a finished chunk before it gives up [s] (at least
#: STALL_FACTOR × the first chunk's time, so slow chunks are not mistaken for a stall)
STALL_TIMEOUT = 120.0
STALL_FACTOR = 20.0
#: seconds between progress lines when stderr is not a terminal
PROGRESS_EVERY = 10.0
#: a sweep expected to take longer than this [s] gets an estimate before it goes on
ESTIMATE_FROM = 5.0
#: most OpenMP threads a batch may ask for
MAX_THREADS = 256
#: how long the Dask client and the local cluster are given to close [s]
CLOSE_TIMEOUT = 10.0

Emit = Callable[[list[dict[str, Any]]], None]


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class _Progress:
    """Samples done: a tqdm bar on a terminal, else a line every `PROGRESS_EVERY` s and at the end."""

    def __init__(self, total: int, done: int, label: str, enabled: bool) -> None:
        self.total, self.done, self.label, self.enabled = total, done, label, enabled
        self.t0 = self.last = time.perf_counter()
        self.start_done = done
        self.bar: Any = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # pragma: no cover - the sweep extra brings tqdm
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, initial=done, unit="sample", desc=label, file=sys.stderr,
                                dynamic_ncols=True)

    def update(self, n: int) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
            return
        now = time.perf_counter()
        if self.enabled and (now - self.last >= PROGRESS_EVERY or self.done >= self.total):
            self.last = now
            rate = (self.done - self.start_done) / max(now - self.t0, 1e-9)
            left = (self.total - self.done) / rate if rate > 0 else math.inf
            print(f"acs sweep {self.label}: {self.done}/{self.total} samples ({100 * self.done / self.total:.0f} %), "
                  f"{_duration(now - self.t0)}" + (f", about {_duration(left)} left" if self.done < self.total else ""),
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_inprocess(name: str, robot_name: str, chunks: list[list[dict[str, Any]]], settings: dict[str, Any],
                   emit: Emit) -> None:
    for c in chunks:
        emit(run_chunk(name, robot_name, c, settings))


def _import_dask() -> Any:
    try:
        import dask  # noqa: F401
        from dask import distributed
    except ImportError:
        raise InputValueError("--workers/--scheduler need Dask: pip install 'acs-manipulators[sweep]' "
                              "(dask[distributed], tqdm); --workers 0 runs in-process without it") from None
    return distributed


_SCHEDULER = re.compile(r"tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]{0,252}[A-Za-z0-9])?)"
                        r":(?P<port>[0-9]{1,5})")


def check_scheduler(text: str) -> str:
    """``--scheduler``: a ``tcp://HOST:PORT`` address (the only transport a sweep speaks), else an error."""
    s = text.strip() if isinstance(text, str) else ""
    if not s:
        raise InputValueError("--scheduler: must not be empty: give tcp://HOST:PORT (or --workers N for a cluster "
                              "on this machine)")
    m = _SCHEDULER.fullmatch(s)
    if m is None or not 1 <= int(m["port"]) <= 65535:
        scheme = s.partition("://")[0] if "://" in s else ""
        why = (f"the {scheme}:// transport is not supported" if scheme and scheme != "tcp" else
               "expected tcp://HOST:PORT with a port in 1–65535")
        raise InputValueError(f"--scheduler {short_repr(text)}: {why} (e.g. tcp://127.0.0.1:8786)")
    return s


async def _handshake(address: str, timeout: float) -> dict[str, Any]:
    """Ask the server at ``address`` who it is (Dask's ``identity``), within ``timeout`` seconds."""
    import asyncio

    from distributed.comm import connect
    from distributed.core import send_recv

    async def ask() -> Any:
        comm = await connect(address, timeout=timeout)
        try:
            return await send_recv(comm, op="identity")
        finally:
            comm.abort()

    return await asyncio.wait_for(ask(), timeout)


def check_scheduler_answers(scheduler: str, timeout: float) -> None:
    """The server at ``scheduler`` answers Dask's ``identity`` as a scheduler within ``timeout`` s; else one line."""
    import asyncio
    import socket

    _import_dask()
    where = f"--scheduler {scheduler}"
    m = _SCHEDULER.fullmatch(scheduler)
    deadline = time.monotonic() + timeout
    while m is not None:  # a plain TCP connect first: a refused port is retried (a scheduler still starting)
        try:  # until the timeout, an unknown host told at once
            socket.create_connection((m["host"].strip("[]"), int(m["port"])),
                                     timeout=max(deadline - time.monotonic(), 0.01)).close()
            break
        except ConnectionRefusedError:
            if time.monotonic() >= deadline:
                raise InputValueError(f"{where}: cannot connect (connection refused for {timeout:g} s, "
                                      "--connect-timeout)") from None
            time.sleep(0.1)
        except TimeoutError:
            raise InputValueError(f"{where}: no answer within {timeout:g} s (--connect-timeout); is a Dask "
                                  "scheduler listening there?") from None
        except OSError as exc:
            raise InputValueError(f"{where}: cannot connect ({describe_os_error(exc)})") from None
    try:
        ident = asyncio.run(_handshake(scheduler, timeout))
    except (asyncio.TimeoutError, TimeoutError):
        raise InputValueError(f"{where}: no answer within {timeout:g} s (--connect-timeout); is a Dask scheduler "
                              "listening there?") from None
    except OSError as exc:
        raise InputValueError(f"{where}: cannot connect ({describe_os_error(exc)})") from None
    except Exception as exc:  # junk, an oversized frame, another protocol: whatever the decoder raised
        raise InputValueError(f"{where}: not a Dask scheduler ({type(exc).__name__}: {short_repr(str(exc), 60)})"
                              ) from None
    if not isinstance(ident, dict) or ident.get("type") != "Scheduler":
        raise InputValueError(f"{where}: not a Dask scheduler (it answered {short_repr(ident, 60)})")


def _connect(distributed: Any, scheduler: str, timeout: float) -> Any:
    """A Client of a Dask scheduler that answered its handshake within ``timeout``, with a worker; else one line."""
    where = f"--scheduler {scheduler}"
    check_scheduler_answers(scheduler, timeout)
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except Exception as exc:
        raise InputValueError(f"{where}: cannot connect ({type(exc).__name__}: {short_repr(str(exc), 60)})"
                              ) from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except Exception:
        _close(client, None)
        raise InputValueError(f"{where}: the scheduler has no worker (none joined within {timeout:g} s, "
                              "--connect-timeout)") from None
    return client


def _close(client: Any, cluster: Any) -> None:
    """Close the client and the local cluster, bounded in time, whatever state they are in."""

    if client is not None:
        with contextlib.suppress(Exception):
            client.close(timeout=CLOSE_TIMEOUT)
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close(timeout=CLOSE_TIMEOUT)


def dask_setup(worker: Any) -> None:  # noqa: ARG001 (Dask's preload hook signature)
    """Dask's preload hook, run in each local worker process: Ctrl-C is the main process's business
    (it stops the cluster); a worker that took it would print its traceback and die mid-task."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _no_http(base: type) -> type:
    """``base`` (Dask's Scheduler or Worker) whose HTTP server (dashboard, /metrics) is made but never listens."""

    class NoHttp(base):
        def start_http_server(self, routes: Any, dashboard_address: Any, default_port: int = 0,  # noqa: ARG002
                              ssl_options: Any = None) -> None:  # noqa: ARG002 (no dashboard, no /metrics)
            from distributed.http.routing import RoutingApplication
            from tornado.httpserver import HTTPServer

            self.http_application = RoutingApplication(routes)
            self.http_server = HTTPServer(self.http_application)

    NoHttp.__name__ = NoHttp.__qualname__ = f"_NoHttp{base.__name__}"
    NoHttp.__module__ = __name__
    return NoHttp


_LAZY: dict[str, type] = {}


def __getattr__(name: str) -> Any:
    """``_NoHttpWorker``: the worker class of the local cluster, made on first use (a worker process
    unpickles it by this name), so that importing acs.sweep never imports Dask."""
    if name == "_NoHttpWorker":
        if name not in _LAZY:
            from distributed import Worker

            _LAZY[name] = _no_http(Worker)
        return _LAZY[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _local_cluster(distributed: Any, workers: int) -> tuple[Any, Any]:
    """A LocalCluster of single-threaded worker processes on 127.0.0.1 that opens no HTTP port."""
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 5,  # a task may outlive 5 dead workers
                          "distributed.worker.preload": ["acs.sweep"]}):
        cluster = distributed.SpecCluster(
            scheduler={"cls": _no_http(distributed.Scheduler), "options": {"host": "127.0.0.1", "dashboard": False,
                                                                            "dashboard_address": None}},
            workers={i: {"cls": distributed.Nanny,
                         "options": {"nthreads": 1, "host": "127.0.0.1", "dashboard": False, "silence_logs": 50,
                                     "worker_class": __getattr__("_NoHttpWorker")}} for i in range(workers)},
            silence_logs=50, asynchronous=False)
    client = distributed.Client(cluster)
    client.wait_for_workers(workers, timeout=120)
    return cluster, client


def _run_dask(name: str, robot_name: str, chunks: list[list[dict[str, Any]]], settings: dict[str, Any], *,
              workers: int, scheduler: str | None, emit: Emit, timings: dict[str, float],
              connect_timeout: float = CONNECT_TIMEOUT, stall_timeout: float = STALL_TIMEOUT,
              retries: int = 3) -> None:
    """Run the chunks on Dask, handing each chunk's rows to ``emit`` as it finishes (in any order)."""
    import asyncio
    import concurrent.futures
    import logging

    distributed = _import_dask()
    where = f"--scheduler {scheduler}" if scheduler else "the local Dask cluster"
    t0 = time.perf_counter()
    cluster = client = None
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in ("distributed", "asyncio", "tornado")]
    quiet = {n: logging.getLogger(n) for n in {"distributed", "asyncio", "tornado", *names}}
    levels = {n: lg.level for n, lg in quiet.items()}
    lost = f"{where}: lost the scheduler (it stopped, or the connection to it broke)"
    try:
        for lg in quiet.values():  # a lost scheduler is reported below in one line, not as logged tracebacks
            lg.setLevel(logging.CRITICAL + 1)
        if scheduler:
            client = _connect(distributed, scheduler, connect_timeout)
        else:
            cluster, client = _local_cluster(distributed, workers)
        timings["startup_s"] = time.perf_counter() - t0
        futures = [client.submit(run_chunk, name, robot_name, c, settings, key=f"acs-sweep-{name}-{i}-{time.time_ns()}",
                                 retries=retries, pure=False) for i, c in enumerate(chunks)]
        pending = set(futures)
        while pending:
            try:
                done, pending = distributed.wait(pending, timeout=stall_timeout, return_when="FIRST_COMPLETED")
            except (TimeoutError, asyncio.TimeoutError, distributed.TimeoutError):
                raise AcsError(f"{where}: no chunk finished in {stall_timeout:g} s ({len(futures) - len(pending)} of "
                               f"{len(futures)} done): no worker, a frozen worker or a silent scheduler "
                               "(--stall-timeout)") from None
            except (concurrent.futures.CancelledError, asyncio.CancelledError, OSError):
                raise AcsError(lost) from None
            for fut in done:
                try:
                    rows = fut.result(timeout=stall_timeout)
                except (concurrent.futures.CancelledError, asyncio.CancelledError, OSError, TimeoutError,
                        asyncio.TimeoutError):
                    raise AcsError(lost) from None
                emit(rows)
    finally:
        _close(client, cluster)
        for n, lg in quiet.items():
            lg.setLevel(levels[n])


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
        step = sum(r["status"] == STEP_STATUS for r in self.rows)
        return {"samples": len(self.rows), "ok": ok, "diverged": len(self.rows) - ok - step, STEP_STATUS: step}


def _write_csv(fh: Any, rows: list[dict[str, Any]]) -> None:
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    w = csv.DictWriter(fh, fieldnames=cols)
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})


def write_table(rows: list[dict[str, Any]], path: Path) -> Path:
    """CSV of every sample, written atomically (a temporary file of this run's own, renamed when complete)."""
    from .io import atomic_open

    with atomic_open(path, "w", newline="") as fh:
        _write_csv(fh, rows)
    return path


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The CSV back, numbers as floats; a file that cannot be read, or a row longer or shorter than the
    header, is refused naming the file (and the line)."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InputValueError(f"read_table: expected the path of a sweep table, got {short_repr(path)}")
    out = []
    try:
        with Path(path).open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            for r in reader:
                if None in r or None in r.values():  # DictReader's marks of a short row and a long one
                    got = sum(v is not None for k, v in r.items() if k is not None) + len(r.get(None) or ())
                    raise InputValueError(f"{path}: line {reader.line_num} has {got} fields, the header "
                                          f"{len(reader.fieldnames or ())}")
                d: dict[str, Any] = {}
                for k, v in r.items():
                    try:
                        d[k] = float(v)
                    except ValueError:
                        d[k] = v
                out.append(d)
    except OSError as exc:
        raise InputValueError(f"{path}: cannot read the table: {describe_os_error(exc)}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputValueError(f"{path}: not a sweep table (CSV, UTF-8): {exc}") from None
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


def _page_text(out: SweepOutput, spec: SweepSpec, figure: Path | None) -> str:
    c = out.counts
    errs = [r["err_max"] for r in out.rows if r["status"] == "ok"]
    rows_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in [
        ("experiment", f"{out.experiment} — {spec.title}"), ("robot", out.robot), ("samples", c["samples"]),
        ("ok / diverged", f"{c['ok']} / {c['diverged']}"
                          + (f" / {c[STEP_STATUS]} step too large" if c[STEP_STATUS] else "")),
        ("parameters varied", ", ".join(out.params) or "—"),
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
    return text


def write_page(out: SweepOutput, spec: SweepSpec, figure: Path | None, path: Path) -> Path:
    """The small HTML page of a sweep, written atomically."""
    from .io import atomic_write_text

    return atomic_write_text(path, _page_text(out, spec, figure))


# ----------------------------------------------------------------------------- the results store

#: the store of a sweep's finished rows in its output folder: samples-partial-<fingerprint>-<run>.jsonl
STORE_PREFIX = "samples-partial-"
#: least seconds between two fsyncs of the store (each chunk is flushed to the kernel at once)
STORE_SYNC_EVERY = 1.0


class _Store:
    """A sweep's finished rows, one JSON line each (floats exact), appended as chunks finish.

    The file is this run's own (its name carries the sweep's fingerprint and a unique run id), so two
    sweeps into one folder never share it; a sweep that stops keeps it, and ``--resume`` reads every
    store of the same fingerprint in the folder."""

    def __init__(self, folder: Path, fingerprint: str) -> None:
        self.path = folder / f"{STORE_PREFIX}{fingerprint}-{os.getpid()}-{secrets.token_hex(4)}.jsonl"
        self.rows = 0
        self._synced = -math.inf
        try:
            self._fh: Any = self.path.open("x", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {describe_os_error(exc)}") from None

    def add(self, rows: list[dict[str, Any]]) -> None:
        try:
            self._fh.write("".join(json.dumps(r, allow_nan=True) + "\n" for r in rows))
            self._fh.flush()  # in the kernel: a killed process loses nothing
            now = time.monotonic()
            if now - self._synced >= STORE_SYNC_EVERY:  # on the disk: at most once a second, not per chunk
                os.fsync(self._fh.fileno())
                self._synced = now
        except OSError as exc:
            raise OutputError(f"cannot write {self.path}: {describe_os_error(exc)}") from None
        self.rows += len(rows)

    def close(self, keep: bool) -> None:
        with contextlib.suppress(OSError):
            self._fh.close()
        if not keep:
            with contextlib.suppress(OSError):
                self.path.unlink()

    def note(self) -> str:
        return (f"{self.rows} finished samples kept in {self.path} (the same command with --resume finishes the sweep)"
                if self.rows else "")


def _fingerprint(name: str, robot: Any, robot_name: str, spec: SweepSpec, grids: Sequence[str],
                 samples: int | None, delta: float | None, seed: int, settings: dict[str, Any]) -> str:
    """What a sample's result depends on (not the chunking, the workers or the threads), hashed."""
    import hashlib

    axes = sorted(parse_grid(g, spec) for g in grids)
    key = {"experiment": name, "robot": robot.name, "robot_arg": robot_name, "nv": robot.nv, "axes": axes,
           "samples": samples, "mass_error": delta, "seed": seed,
           "settings": {k: v for k, v in settings.items() if k != "threads" and not k.startswith("_kill")}}
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def _stored_rows(folder: Path, fingerprint: str) -> tuple[dict[int, dict[str, Any]], list[Path]]:
    """The rows of every store of ``fingerprint`` in ``folder`` (a line cut by a crash is skipped)."""
    found: dict[int, dict[str, Any]] = {}
    paths = sorted(folder.glob(f"{STORE_PREFIX}{fingerprint}-*.jsonl"))
    for p in paths:
        try:
            lines = p.read_text(encoding="utf-8").splitlines()
        except OSError as exc:
            raise OutputError(f"cannot read {p}: {describe_os_error(exc)}") from None
        for line in lines:
            try:
                r = json.loads(line)
            except ValueError:
                continue
            if isinstance(r, dict) and isinstance(r.get("sample"), int):
                found.setdefault(r["sample"], r)
    return found, paths


def _check_writable(folder: Path) -> Path:
    """The output folder exists (created) and takes a file, before the first chunk is computed."""
    check_out_dir(folder)
    ensure_dir(folder)
    try:
        fd, probe = tempfile.mkstemp(prefix=".acs-sweep-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out {folder}: cannot write there ({describe_os_error(exc)})") from None
    return folder


# ----------------------------------------------------------------------------- signals


class Interrupted(KeyboardInterrupt):
    """The sweep was stopped by SIGINT or SIGTERM; ``exit_code`` is 128 + the signal number (130, 143)."""

    def __init__(self, signum: int, note: str = "") -> None:
        super().__init__(note)
        self.signum = signum
        self.exit_code = 128 + signum


class _StopOnSignals:
    """SIGINT and SIGTERM raise `Interrupted` in the main thread (once: a second signal while the
    cluster stops is ignored, the clean-up is bounded). Elsewhere a no-op."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:  # noqa: ARG002 (signal handler signature)
        if self.signum is None:
            self.signum = signum
            raise Interrupted(signum)

    def __enter__(self) -> _StopOnSignals:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._previous[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        import signal

        for s, h in self._previous.items():
            signal.signal(s, h)


# ----------------------------------------------------------------------------- driver


class _Carry(Exception):
    """An OSError on its way out of nested atomic writes (each outer one removes its temporary file and
    lets it pass, so the message names the file that failed)."""

    def __init__(self, exc: OSError) -> None:
        super().__init__(str(exc))
        self.exc = exc


@contextlib.contextmanager
def _carried(cm: Any) -> Iterator[Any]:
    try:
        with cm as fh:
            yield fh
    except OSError as exc:
        raise _Carry(exc) from None


def write_outputs(out: SweepOutput, spec: SweepSpec, robot: Any, out_dir: Path, plots: bool = True) -> list[Path]:
    """``samples.csv``, ``sweep_<experiment>.png`` and ``index.html`` as one set: each written to its own
    temporary file (`acs.io.atomic_open`) and the three renamed only when all three are complete, so
    a failure (a full disk) leaves the earlier set as it was and names the file it could not write."""
    import io as _io

    from .io import atomic_open

    table_path, page_path = out_dir / "samples.csv", out_dir / "index.html"
    fig_path = out_dir / f"sweep_{out.experiment}.png" if plots else None
    png = b""
    if fig_path is not None:
        fig = sweep_figure(out, spec, robot)
        buf = _io.BytesIO()
        fig.savefig(buf, format="png", dpi=120)  # as acs.plotting.save
        fig.clear()
        png = buf.getvalue()
    page = _page_text(out, spec, fig_path)
    try:
        with _carried(atomic_open(table_path, "w", newline="")) as fh:
            _write_csv(fh, out.rows)
            if fig_path is not None:
                with _carried(atomic_open(fig_path, "wb")) as fb:
                    fb.write(png)
            with _carried(atomic_open(page_path, "w")) as fp:
                fp.write(page)
    except _Carry as c:
        raise c.exc from None
    return [table_path, *([fig_path] if fig_path is not None else []), page_path]


def _kept(exc: BaseException, store: _Store | None) -> BaseException:
    """``exc`` with the note of the rows ``store`` keeps appended (the CLI prints it as one line)."""
    note = store.note() if store is not None else ""
    if not note:
        return exc
    if isinstance(exc, Interrupted):
        return Interrupted(exc.signum, note)
    if isinstance(exc, KeyboardInterrupt):
        return Interrupted(2, note)
    msg = f"{exc}; {note}"
    try:
        return type(exc)(msg)
    except Exception:
        return AcsError(msg)


def _positive_seconds(x: float | None, flag: str) -> float | None:
    if x is not None and not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
        raise InputValueError(f"{flag}: expected a positive number of seconds, got {x!r}")
    return None if x is None else float(x)


def run_sweep(name: str, robot_name: str | None = None, *, grids: Sequence[str] = (), samples: int | None = None,
              mass_error: float | str | None = None, seed: int = 0, workers: int | None = 0,
              scheduler: str | None = None, chunk_size: int = 128, threads: int = 1, quick: bool = False,
              t_final: float | None = None, out_dir: str | Path | None = None, plots: bool = True,
              progress: bool = False, q: Sequence[float] | None = None, resume: bool = False,
              connect_timeout: float = CONNECT_TIMEOUT, stall_timeout: float | None = None,
              lock: dict[str, float] | None = None, controller: str | None = None,
              params: dict[str, str] | None = None, _test_settings: dict[str, Any] | None = None) -> SweepOutput:
    """Run a sweep and (with ``out_dir``) write its table, figure and page. See the module.

    With ``out_dir`` the folder is checked writable before the first chunk, finished chunks are
    streamed to a store there as they finish (kept if the sweep stops: a signal, a lost scheduler,
    a full disk), and ``resume=True`` takes the samples a stopped run of the same sweep finished
    instead of computing them again. ``connect_timeout`` bounds the connection to ``scheduler``
    (its handshake and the first worker); ``stall_timeout`` the time without a finished chunk on
    Dask (default `STALL_TIMEOUT`, at least `STALL_FACTOR` × the first chunk's time).
    ``lock`` locks joints of a URDF file at a value ([`acs.load`][acs.load]); ``controller`` (``FILE.py:NAME``)
    puts the user's law into hw6's or hw7's loop, its parameters (``params``: texts) swept (`user_spec`).
    """
    user = {"controller": controller, "params": dict(params or {})} if controller else {}
    if not isinstance(name, str):
        raise InputValueError(f"name: expected the name of a sweepable experiment, got {short_repr(name)}")
    spec = _spec(name, user)
    if robot_name is not None and not isinstance(robot_name, (str, os.PathLike)):
        raise InputValueError(f"--robot: expected a robot name or the path of a URDF file, got "
                              f"{short_repr(robot_name)}")
    if robot_name is not None and not str(robot_name).strip():
        raise InputValueError("--robot: must not be empty: give a robot name or the path of a URDF file")
    robot_name = robot_name or spec.robots[0]
    if not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise InputValueError(f"--chunk-size: expected a whole number >= 1, got {chunk_size!r}")
    if not (isinstance(threads, int) and 1 <= threads <= MAX_THREADS):
        raise InputValueError(f"--threads: expected a whole number in [1, {MAX_THREADS}], got {threads!r}")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise InputValueError(f"--workers: expected a whole number >= 0, got {workers!r}")
    if t_final is not None and not (isinstance(t_final, (int, float)) and not isinstance(t_final, bool)
                                    and math.isfinite(t_final) and t_final > 0):
        raise InputValueError(f"--t-final: must be a positive number of seconds, got {short_repr(t_final)}")
    if q is not None and name not in ("hw6", "hw7"):
        raise InputValueError(f"--q: {name} runs seed 002's own states; only hw6 and hw7 take a set point")
    if q is not None and (isinstance(q, (str, bytes, bool))
                          or as_real_array(q, "--q", "a list of joint values").ndim != 1):
        raise InputValueError(f"--q: expected a list of joint values, got {short_repr(q)}")
    connect_s = _positive_seconds(connect_timeout, "--connect-timeout") or CONNECT_TIMEOUT
    stall_s = _positive_seconds(stall_timeout, "--stall-timeout")
    if scheduler is not None:
        scheduler = check_scheduler(scheduler)
    if out_dir is not None:
        if not str(out_dir).strip():
            raise InputValueError("--out: must not be empty: give an output folder ('.' for the current one)")
        out_dir = Path(out_dir)
    if resume and out_dir is None:
        raise InputValueError("--resume: needs the output folder of the sweep to finish")
    robot = _robot(robot_name, lock)
    delta = parse_percent(mass_error)
    rows = sample_table(spec, robot, grids=grids, samples=samples, mass_error=delta, seed=seed)
    settings = {"quick": quick, "t_final": t_final, "threads": threads, "mass_error": delta,
                "q": None if q is None else list(map(float, q)), **({"lock": dict(lock)} if lock else {}), **user,
                **(_test_settings or {})}
    spec.build(robot, rows[:1], settings)  # bad settings (a robot the study is not for, --q) fail here, once
    if scheduler:  # a wrong or silent address is told before anything is computed
        check_scheduler_answers(scheduler, connect_s)

    def say(msg: str) -> None:
        if progress:
            print(msg, file=sys.stderr, flush=True)

    store: _Store | None = None
    finished: dict[int, dict[str, Any]] = {}
    if out_dir is not None:
        _check_writable(out_dir)  # /dev/full, a read-only folder: refused before the first chunk
        fp = _fingerprint(name, robot, robot_name, spec, grids, samples, delta, seed, settings)
        old: list[Path] = []
        if resume:
            found, old = _stored_rows(out_dir, fp)
            wanted = {r["sample"] for r in rows}
            finished = {k: r for k, r in found.items() if k in wanted}
            say(f"acs sweep {name}: resuming, {len(finished)} of {len(rows)} samples already finished" if old else
                f"acs sweep {name}: nothing to resume in {out_dir}; running every sample")
        store = _Store(out_dir, fp)
        if finished:
            store.add([finished[k] for k in sorted(finished)])
        for p in old:  # their rows are in this run's store now
            p.unlink(missing_ok=True)
    todo = [r for r in rows if r["sample"] not in finished]
    chunks = _chunks(todo, chunk_size)
    table: list[dict[str, Any]] = list(finished.values())
    bar = _Progress(len(rows), len(finished), name, progress)

    def emit(chunk_rows: list[dict[str, Any]]) -> None:
        if store is not None:
            store.add(chunk_rows)
        table.extend(chunk_rows)
        bar.update(len(chunk_rows))

    timings: dict[str, float] = {"startup_s": 0.0}
    used: int | str = 0
    t0 = time.perf_counter()
    try:
        with _StopOnSignals(), np.errstate(over="ignore", invalid="ignore"):  # a diverging rollout is the guard's
            if chunks:
                t1 = time.perf_counter()
                first = run_chunk(name, robot_name, chunks[0], settings)  # here: it measures the cost of a sample
                first_s = time.perf_counter() - t1
                rest = chunks[1:]
                dask = bool(scheduler) or (workers or 0) > 0
                n_workers = 1
                if dask and not scheduler and rest:
                    from .control.batch import default_threads

                    cores = default_threads()
                    n_workers = min(int(workers or 1), cores, len(rest))
                    if n_workers < int(workers or 1):
                        say(f"note: --workers {workers}: using {n_workers} ({cores} cores here, {len(rest)} chunks "
                            "left)")
                left = sum(len(c) for c in rest)
                est = first_s / len(chunks[0]) * left / n_workers
                if left and est > ESTIMATE_FROM:
                    say(f"acs sweep {name}: {len(chunks[0])} samples took {first_s:.2f} s "
                        f"({1e3 * first_s / len(chunks[0]):.3g} ms each); the other {left}: about {_duration(est)}"
                        + (f" on {n_workers} workers" if dask and not scheduler else
                           " on this machine's speed" if scheduler else ""))
                emit(first)
                if rest and dask:
                    stall = stall_s if stall_s is not None else max(STALL_TIMEOUT, STALL_FACTOR * first_s)
                    _run_dask(name, robot_name, rest, settings, workers=n_workers, scheduler=scheduler, emit=emit,
                              timings=timings, connect_timeout=connect_s, stall_timeout=stall)
                    used = scheduler or n_workers
                elif rest:
                    _run_inprocess(name, robot_name, rest, settings, emit)
        elapsed = time.perf_counter() - t0
        table.sort(key=lambda r: r["sample"])
        out = SweepOutput(name, robot.name, table, _varied(rows, spec), elapsed, used, chunk_size,
                          settings={k: v for k, v in settings.items() if not k.startswith("_")},
                          startup_s=timings["startup_s"])
        if out_dir is not None:
            out.files.extend(write_outputs(out, spec, robot, out_dir, plots))
    except BaseException as exc:
        if store is not None:
            store.close(keep=store.rows > 0)
        bar.close()
        if isinstance(exc, (AcsError, KeyboardInterrupt)):
            raise _kept(exc, store) from None
        raise
    bar.close()
    if store is not None:
        store.close(keep=False)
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


def _nonempty(flag: str, hint: str) -> Callable[[str], str]:
    """An argparse type refusing an empty value of ``flag`` in one line (``--robot ""`` is no robot)."""

    def check(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"must not be empty: {hint}")
        return text

    check.__name__ = flag.lstrip("-")
    return check


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register ``acs sweep`` on the CLI's subparsers."""
    p = sub.add_parser("sweep", help="parameter sweeps and Monte Carlo of an experiment (maps, distributions)",
                       description="Run an experiment over a grid of its parameters (--grid) or over random "
                                   "samples of the controller's model errors (--samples with --mass-error: the only "
                                   "random draw) as batched closed loops, in-process or on Dask; write a CSV table, "
                                   "a figure with the theory drawn on it and a small HTML page.",
                       epilog=_help_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", metavar="EXPERIMENT", help=f"one of {', '.join(SWEEPS)}")
    p.add_argument("--robot", default=None, type=_nonempty("--robot", "give a robot name or the path of a URDF file"),
                   help="robot name (default: the experiment's first)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=lo:hi:n",
                   help="a parameter axis (repeat for a Cartesian product)")
    p.add_argument("--samples", type=int, default=None,
                   help="random samples per grid point; each draws the model errors of --mass-error (required "
                        "with it: nothing else is drawn at random)")
    p.add_argument("--mass-error", default=None, metavar="P%",
                   help="the controller's body masses × U(1 − P, 1 + P), drawn per sample")
    p.add_argument("--seed", type=int, default=0, help="root seed >= 0 (sample i uses "
                                                                   "SeedSequence(seed).spawn(...)[i])")
    p.add_argument("--workers", type=int, default=None,
                   help="Dask LocalCluster worker processes on 127.0.0.1 (default: the cores here; 0: in-process; "
                        "at most the cores and the chunks)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786", help="an existing Dask scheduler")
    p.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="S",
                   help=f"seconds for --scheduler to answer and have a worker (default {CONNECT_TIMEOUT:g})")
    p.add_argument("--stall-timeout", type=float, default=None, metavar="S",
                   help=f"on Dask, give up after S seconds without a finished chunk (default {STALL_TIMEOUT:g}, at "
                        f"least {STALL_FACTOR:g} × the first chunk's time)")
    p.add_argument("--chunk-size", type=int, default=128, help="rollouts per batch / Dask task")
    p.add_argument("--threads", type=int, default=1, help=f"OpenMP threads of Pinocchio per batch (1–{MAX_THREADS})")
    p.add_argument("--t-final", type=float, default=None, help="horizon [s] (default: the experiment's)")
    p.add_argument("--q", type=float, nargs="+", default=None, help="set point (hw6, hw7)")
    p.add_argument("--out", default=None, type=_nonempty("--out", "give an output folder ('.' for the current one)"),
                   help="output folder (default out/sweep/<experiment>/<robot>)")
    p.add_argument("--resume", action="store_true",
                   help="finish a stopped sweep into the same --out: its finished samples are not computed again")
    p.add_argument("--quick", action="store_true", help="shorter horizons and a 2 ms step (smoke runs)")
    p.add_argument("--no-plots", action="store_true", help="no figure")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    from .user_law import add_controller_arguments, add_lock_argument

    add_lock_argument(p)
    add_controller_arguments(p)
    return p


def main(args: argparse.Namespace) -> int:
    from .control.batch import default_threads

    workers = args.workers
    if args.scheduler is not None:
        args.scheduler = check_scheduler(args.scheduler)  # '' is refused, not read as "no scheduler"
    if workers is None and not args.scheduler:
        try:
            import distributed  # noqa: F401
            workers = default_threads()
        except ImportError:
            workers = 0
            print("warning: Dask is not installed (pip install 'acs-manipulators[sweep]'); running in-process",
                  file=sys.stderr)
    from .user_law import parse_lock, parse_pairs

    lock = parse_lock(getattr(args, "lock", None))
    params = parse_pairs(getattr(args, "param", None), "--param")
    if params and getattr(args, "controller", None) is None:
        raise InputValueError("--param: sets a parameter of --controller's law; give --controller FILE.py:NAME")
    spec = get_spec(args.experiment)
    robot = args.robot or spec.robots[0]
    out_dir = Path(args.out) if args.out is not None else Path("out") / "sweep" / args.experiment / Path(robot).stem
    out = run_sweep(args.experiment, robot, grids=args.grid, samples=args.samples, mass_error=args.mass_error,
                    seed=args.seed, workers=workers, scheduler=args.scheduler, chunk_size=args.chunk_size,
                    threads=args.threads, quick=args.quick, t_final=args.t_final, out_dir=out_dir,
                    plots=not args.no_plots, progress=not args.json, q=args.q, resume=args.resume,
                    connect_timeout=args.connect_timeout, stall_timeout=args.stall_timeout, lock=lock,
                    controller=getattr(args, "controller", None), params=params)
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
              f"{c['diverged']} diverged, "
              + (f"{c[STEP_STATUS]} step too large (status {STEP_STATUS}: the result is the integrator's, it "
                 f"diverges or ends elsewhere with {GUARD_SUBSTEPS} substeps), " if c[STEP_STATUS] else "")
              + f"{out.elapsed:.2f} s ({out.workers} workers; {out.startup_s:.2f} s of it "
              "starting them)")
        for f in out.files:
            print(f"wrote {f}")
    return 0
