"""B closed-loop rollouts in lockstep: [`simulate_batch`][acs.batch.simulate_batch] and
[`BatchResult`][acs.batch.BatchResult].

``simulate_batch`` keeps [`acs.sim.simulate`][acs.sim.simulate]'s meaning — the controller called once per
control period and its torque held (ZOH), ``substeps`` steps of classical RK4 or semi-implicit
Euler, the same guard — for B rollouts at once. The single run and the batch share the stage code
([`acs.sim.rk4_step`][acs.sim.rk4_step], [`acs.sim.euler_step`][acs.sim.euler_step]): the batch stacks the rollouts'
states
rollout-major, ``Z`` of shape (6, n·B), so the RK4 combinations are the very same 2×6 products,
and the four accelerations of a step are four ``pin.abaInParallel`` calls over (n, B)
Fortran-ordered columns (OpenMP, ``threads``). A rollout equals its single run to rounding
(``abaInParallel`` and ``pin.aba`` differ in the last bits; tests/test_batch.py: ≤ 1e-12).

Guard: after each control period a rollout whose ``|q̇|² > v_max²`` (or a NaN/inf) is checked
exactly as ``simulate`` does; a diverged rollout is frozen (its state held, torque zero, its logs
NaN from there), reported with its time and joint, and the others go on.

Per-rollout plants: one plant (one Pinocchio model) for all rollouts; model errors live in the
controller's model ([`acs.control.batch`][acs.control.batch], as hw7 does). Plants with an environment, an
external wrench or hard stops (``limits="stop"``), pose references and
[`BatchLoop`][acs.control.batch.BatchLoop] controllers fall back to one [`simulate`][acs.sim.simulate] per
rollout behind the same interface (correct, not faster). Joint-limit *records* (``limits="warn"``)
are not kept in lockstep: ``result(i).violations`` is None and no JointLimitWarning is emitted.
"""
from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .control.base import PoseReference, Reference
from .control.batch import BatchLoop, BatchReference
from .errors import MAX_MAGNITUDE, DimensionError, InputValueError, SimulationError, as_int, as_positive, as_real_array
from .robot import load, nearest_turn
from .sim import (
    ENERGY_SAMPLES,
    LIMIT_TOL,
    JointLimitWarning,
    Plant,
    Result,
    SimConfig,
    _pose_log,
    _rk4_tables,
    euler_step,
    friction_torque,
    rk4_step,
    simulate,
)

__all__ = ["simulate_batch", "BatchResult", "MAX_LOG_BYTES"]

#: largest logs (bytes) simulate_batch allocates with ``log=True``; beyond, ask for ``log=False``
MAX_LOG_BYTES = 2 * 1024**3

_LOGS = ("q", "v", "a", "tau", "q_ref", "v_ref", "a_ref")
_METRICS = ("final_error", "settling_time", "peak_torque", "overshoot")
_ENERGY = ("energy_residual", "energy_residual_relative")


@dataclass
class BatchResult:
    """B rollouts of one batch: fixed-shape logs and per-rollout status and metrics.

    ``q, v, a, tau, q_ref, v_ref, a_ref`` are (B, N, n) (``None`` with ``log=False``); row k is
    time ``t[k]``; rows after a rollout's failure are NaN (``length[b]`` rows are valid).
    ``status[b]`` is ``"ok"`` or ``"diverged"``, ``fail_time``/``fail_joint`` (NaN / −1 if ok,
    joints from 0), ``message[b]`` the single run's message. ``metrics`` holds (B, n) arrays:

    - ``final_error``: ``q_d − q`` at the last valid row [rad | m] (a task-space reference: ``x_d − x``
      on its m rows, in the first m columns, NaN in the others);
    - ``settling_time``: from ``settle_from``, the time after which ``|e_i|`` stays within
      ``settle_band`` × ``|e_i(settle_from)|`` (0 if it never leaves, inf if it is outside at the end) [s];
    - ``peak_torque``: ``max_t |τ_i|`` [N m | N];
    - ``overshoot``: ``max_t max(0, −e_i sign e_i(settle_from)) / |e_i(settle_from)|`` (0 when e_i(settle_from) = 0).

    and two (B,) arrays, the energy balance ``E(T) − E(0) = W_τ(T) − D(T)`` of `acs.sim.simulate` at the end
    of each rollout (accumulated step by step, no logs needed; NaN for a rollout that diverged):

    - ``energy_residual``: ``|E(T) − E(0) − W_τ(T) + D(T)|`` [J];
    - ``energy_residual_relative``: that over the rollout's energy scale (the largest of T(0), T(T),
      ``|U(T) − U(0)|``, ``max_t |W_τ|`` (sampled every max(8, N / ENERGY_SAMPLES) periods) and ``D(T)``;
      0 when all vanish).
    """

    t: NDArray[np.float64]
    length: NDArray[np.int64]
    status: NDArray[np.str_]
    fail_time: NDArray[np.float64]
    fail_joint: NDArray[np.int64]
    message: list[str]
    final_q: NDArray[np.float64]
    final_v: NDArray[np.float64]
    metrics: dict[str, NDArray[np.float64]]
    q: NDArray[np.float64] | None = None
    v: NDArray[np.float64] | None = None
    a: NDArray[np.float64] | None = None
    tau: NDArray[np.float64] | None = None
    q_ref: NDArray[np.float64] | None = None
    v_ref: NDArray[np.float64] | None = None
    a_ref: NDArray[np.float64] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    robot_name: str = ""
    _robot: Any = field(default=None, repr=False, compare=False)

    @property
    def size(self) -> int:
        return int(self.length.shape[0])

    @property
    def ok(self) -> NDArray[np.bool_]:
        """(B,) True where the rollout did not diverge."""
        return self.status == "ok"

    def result(self, i: int) -> Result:
        """Rollout ``i`` as a plain [`Result`][acs.sim.Result] (rows up to its failure; the pose log
        computed from q, q̇ when the robot is known)."""
        if self.q is None:
            raise InputValueError("BatchResult.result: the batch was run with log=False (only metrics kept)")
        if not (isinstance(i, (int, np.integer)) and -self.size <= i < self.size):
            raise InputValueError(f"BatchResult.result: rollout index must be in [0, {self.size}), got {i!r}")
        i = int(i) % self.size
        rows = slice(0, int(self.length[i]))
        arr = {k: np.array(getattr(self, k)[i, rows]) for k in _LOGS}
        N, n = arr["q"].shape
        robot = self._robot
        if robot is None:
            try:
                robot = load(self.robot_name)
            except Exception:  # noqa: BLE001 - a URDF that moved: the pose log stays zero
                robot = None
        if robot is not None and self.meta.get("log_pose", True):
            X, XD = _pose_log(robot, arr["q"], arr["v"])
        else:
            X, XD = np.zeros((N, 6)), np.zeros((N, 6))
        mask = np.zeros(6, dtype=bool)
        ok = self.status[i] == "ok"
        meta = dict(self.meta)
        meta["rollout"] = i
        return Result(self.t[rows].copy(), arr["q"], arr["v"], arr["a"], arr["tau"], arr["q_ref"], arr["v_ref"],
                      arr["a_ref"], X, XD, X.copy(), XD.copy(), mask, np.zeros((N, 6)), np.zeros((N, 6)),
                      ref_kind="joint", status=str(self.status[i]), message=self.message[i],
                      fail_time=None if ok else float(self.fail_time[i]),
                      fail_joint=None if ok else int(self.fail_joint[i]), meta=meta, robot_name=self.robot_name)

    def save_npz(self, path: str | Path) -> Path:
        """Everything (logs if kept, status, metrics, meta) in one compressed ``.npz``."""
        from .io import savez

        path = Path(path)
        arrays: dict[str, Any] = {"t": self.t, "length": self.length, "status": self.status.astype(str),
                                  "fail_time": self.fail_time, "fail_joint": self.fail_joint,
                                  "message": np.array(self.message, dtype=str), "final_q": self.final_q,
                                  "final_v": self.final_v, "robot_name": np.array(self.robot_name),
                                  "meta": np.array(json.dumps(self.meta, default=str))}
        for k in _LOGS:
            if getattr(self, k) is not None:
                arrays[k] = getattr(self, k)
        for k, val in self.metrics.items():
            arrays[f"metric__{k}"] = val
        return savez(path, compressed=True, **arrays)  # in memory, then written atomically

    @classmethod
    def load_npz(cls, path: str | Path) -> "BatchResult":
        with np.load(path, allow_pickle=False) as z:
            logs = {k: (np.array(z[k]) if k in z.files else None) for k in _LOGS}
            metrics = {k[len("metric__"):]: np.array(z[k]) for k in z.files if k.startswith("metric__")}
            return cls(np.array(z["t"]), np.array(z["length"]), np.array(z["status"]), np.array(z["fail_time"]),
                       np.array(z["fail_joint"]), [str(m) for m in z["message"]], np.array(z["final_q"]),
                       np.array(z["final_v"]), metrics, **logs, meta=json.loads(str(z["meta"])),
                       robot_name=str(z["robot_name"]))


# ----------------------------------------------------------------------------- inputs


def _rows(x: ArrayLike, B: int | None, n: int, name: str) -> NDArray[np.float64]:
    arr = as_real_array(x, name, f"(B, {n}) numbers")  # a complex row is refused, not run as its real part
    if arr.ndim == 1:
        if arr.shape != (n,):
            raise DimensionError(f"{name}: expected shape ({n},) or (B, {n}), got {arr.shape}")
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n or (B is not None and arr.shape[0] not in (1, B)):
        raise DimensionError(f"{name}: expected shape (B, {n}) (B = {B}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{name}: entries are not finite")
    if arr.size and float(np.max(np.abs(arr))) > MAX_MAGNITUDE:
        raise InputValueError(f"{name}: entries larger than {MAX_MAGNITUDE:g} in magnitude (overflow)")
    return arr


#: most OpenMP threads simulate_batch accepts (Pinocchio's pools take a C int)
MAX_THREADS = 1024


def _check_batch_options(threads: Any, block: Any, settle_from: Any, settle_band: Any,
                         cfg: SimConfig) -> tuple[int, int | None, float, float]:
    """``(threads, block, settle_from, settle_band)`` validated: each refusal names its argument."""
    threads = as_int(threads, "threads", minimum=1, maximum=MAX_THREADS)
    if block is not None:
        block = as_int(block, "block", minimum=1)
    settle_from = as_positive(settle_from, "settle_from", allow_zero=True)
    if settle_from > cfg.t_final:
        raise InputValueError(f"settle_from: {settle_from:g} s is after the end of the run (t_final = "
                              f"{cfg.t_final:g} s); no settling time can be measured")
    settle_band = as_positive(settle_band, "settle_band")
    if settle_band >= 1.0:
        raise InputValueError(f"settle_band: a relative band must be < 1, got {settle_band:g}")
    return threads, block, settle_from, settle_band


def _warn_outside_limits(plant: Plant, Q0: NDArray[np.float64]) -> None:
    """One [`JointLimitWarning`][acs.sim.JointLimitWarning] per rollout whose start ``q0[b]`` is outside the joint
    limits,
    as [`acs.sim.simulate`][acs.sim.simulate] warns for its run (lockstep rollouts keep no limit records): a revolute
    joint's start is inside when some ``q + 2πk`` is ([`acs.robot.nearest_turn`][acs.robot.nearest_turn])."""
    if plant.limits == "off":
        return
    Q0 = nearest_turn(Q0, plant.lower, plant.upper, plant.robot.wraps)
    out = (Q0 < plant.lower - LIMIT_TOL) | (Q0 > plant.upper + LIMIT_TOL)
    for b in np.flatnonzero(out.any(axis=1)):
        i = int(np.flatnonzero(out[b])[0])
        warnings.warn(f"{plant.robot.name}: q0[{b}] starts outside joint {i + 1}'s range "
                      f"[{plant.lower[i]:.4g}, {plant.upper[i]:.4g}] (q = {Q0[b, i]:.4g})", JointLimitWarning,
                      stacklevel=3)


def _reference_fn(reference: Any, B: int, n: int) -> Callable[[float], BatchReference]:
    """``t -> BatchReference``: one reference shared by every rollout, or a sequence of B."""

    def one(r: Any) -> Callable[[float], Reference]:
        if isinstance(r, Reference):
            constant = r

            def fixed(_t: float) -> Reference:
                return constant

            return fixed
        if callable(r):
            return r
        raise InputValueError(f"reference: expected a joint Reference or a callable t -> Reference, "
                              f"got {type(r).__name__}")

    if isinstance(reference, (list, tuple)):
        if len(reference) != B:
            raise DimensionError(f"reference: expected {B} references (one per rollout), got {len(reference)}")
        fns = [one(r) for r in reference]

        def many(t: float) -> BatchReference:
            rs = [f(t) for f in fns]
            return BatchReference(np.array([r.q for r in rs], dtype=float).T,
                                  np.array([r.v for r in rs], dtype=float).T,
                                  np.array([r.a for r in rs], dtype=float).T)

        return many
    f = one(reference)

    def shared(t: float) -> BatchReference:
        r = f(t)
        if not isinstance(r, Reference):
            raise InputValueError(f"simulate_batch: joint references only in lockstep, got {type(r).__name__}")
        return BatchReference(np.asarray(r.q, dtype=float).reshape(n, 1), np.asarray(r.v, dtype=float).reshape(n, 1),
                              np.asarray(r.a, dtype=float).reshape(n, 1))

    return shared


def _task_error(res: Any, n: int) -> NDArray[np.float64]:
    """(N, n) ``x_ref − x`` of a task-space run on its referenced rows (the first m columns; NaN beyond)."""
    ex = (res.x_ref - res.x)[:, res.x_ref_mask]
    out = np.full((ex.shape[0], n), np.nan)
    out[:, : min(n, ex.shape[1])] = ex[:, :n]
    return out


def _is_pose_reference(reference: Any) -> bool:
    refs = reference if isinstance(reference, (list, tuple)) else [reference]
    for r in refs:
        r0 = r(0.0) if callable(r) and not isinstance(r, (Reference, PoseReference)) else r
        if isinstance(r0, PoseReference):
            return True
    return False


def _energy_stride(N: int) -> int:
    """Periods between the samples of the running max |W_τ| (the energy scale) over a run of N samples."""
    return max(8, (N - 1) // ENERGY_SAMPLES)


def _end_balance(plant: Plant, Q0: NDArray[np.float64], V0: NDArray[np.float64], QN: NDArray[np.float64],
                 VN: NDArray[np.float64], work: NDArray[np.float64], work_max: NDArray[np.float64],
                 loss: NDArray[np.float64], ok: NDArray[np.bool_]) -> dict[str, NDArray[np.float64]]:
    """``energy_residual`` [J] and ``energy_residual_relative`` (B,) from each rollout's start and end states,
    the work of its held torques and its friction loss (the balance of `acs.sim._energy_balance` at the
    last sample); NaN where ``ok`` is False or a figure is not finite."""
    B = Q0.shape[0]
    drift, rel = np.full(B, np.nan), np.full(B, np.nan)
    for b in np.flatnonzero(ok):
        if not (np.all(np.isfinite(QN[b])) and np.all(np.isfinite(VN[b])) and math.isfinite(work[b])
                and math.isfinite(loss[b])):
            continue
        T0, U0 = plant._energy_parts(Q0[b], V0[b])
        TN, UN = plant._energy_parts(QN[b], VN[b])
        drift[b] = abs(TN + UN - T0 - U0 - work[b] + loss[b])
        scale = max(T0, TN, abs(UN - U0), float(work_max[b]), float(loss[b]))
        rel[b] = drift[b] / scale if scale > 0 else 0.0
    return {"energy_residual": drift, "energy_residual_relative": rel}


# ----------------------------------------------------------------------------- simulate_batch


def simulate_batch(plant: Plant, controller: Any, *, q0: ArrayLike, v0: ArrayLike | None = None, reference: Any,
                   t_final: float, dt: float, substeps: int = 1, method: str = "rk4", threads: int = 1,
                   v_max: float = 1e3, log: bool = True, log_pose: bool = True, settle_from: float = 0.0,
                   settle_band: float = 0.02, name: str = "", block: int | None = 512) -> BatchResult:
    """Simulate B rollouts of ``plant`` under a batched ``controller`` in lockstep.

    Parameters
    ----------
    plant : Plant
        One plant for all rollouts (rigid body, armature, viscous and Coulomb friction).
    controller : batched law of [`acs.control.batch`][acs.control.batch]
        ``controller(t, q, v, ref) -> τ`` on (n, B) columns; a [`BatchLoop`][acs.control.batch.BatchLoop]
        runs single-run controllers through [`acs.sim.simulate`][acs.sim.simulate], one rollout after the other.
    q0, v0 : (B, n) or (n,)
        Initial states (a single row is shared); ``v0`` default zero.
    reference : Reference, callable t -> Reference, or a sequence of B of them
    t_final, dt, substeps, method, v_max :
        As [`acs.sim.simulate`][acs.sim.simulate].
    threads : int
        OpenMP threads of ``pin.abaInParallel`` / ``rneaInParallel``.
    log : bool
        Keep the (B, N, n) logs (``False``: final state and metrics only — for sweeps).
    log_pose : bool
        ``result(i)`` computes the end-effector pose log (as ``simulate``'s default).
    settle_from, settle_band : float
        Start [s] and relative band of the settling-time / overshoot metrics.
    block : int or None
        Larger batches run as blocks of this many rollouts one after the other (the working set stays
        in cache; results identical); None: all in one lockstep.

    Returns
    -------
    BatchResult
        Per-rollout status, final states and metrics, and with ``log=True`` the (B, N, n) logs.

    Examples
    --------
    Two rollouts of PD + gravity compensation in lockstep, one per row of gains; the stiffer one
    ends nearer the set point.

    >>> import numpy as np, acs
    >>> from acs.batch import simulate_batch
    >>> from acs.control import Reference
    >>> from acs.control.batch import BatchPDGravity
    >>> from acs.sim import Plant
    >>> robot = acs.load("rrr")
    >>> q_d = np.array([0.0, 0.5, -0.5])
    >>> law = BatchPDGravity(robot, [[400.0] * 3, [1600.0] * 3], [[200.0] * 3, [400.0] * 3])
    >>> res = simulate_batch(Plant(robot), law, q0=robot.home(), reference=Reference(q_d, np.zeros(3), np.zeros(3)),
    ...                      t_final=1.0, dt=1e-3)
    >>> res.status.tolist(), res.final_q.shape
    (['ok', 'ok'], (2, 3))
    >>> err = np.abs(res.metrics["final_error"]).max(axis=1)
    >>> bool(err[1] < err[0])
    True
    """
    n = plant.nv
    B = getattr(controller, "size", None)
    q0a = _rows(q0, B, n, "q0")
    B = B or q0a.shape[0]
    v0a = _rows(v0, B, n, "v0") if v0 is not None else np.zeros((1, n))
    if v0a.shape[0] not in (1, B) or q0a.shape[0] not in (1, B):
        raise DimensionError(f"q0, v0: expected {B} rows (one per rollout) or one shared row")
    Q0 = np.broadcast_to(q0a, (B, n)).copy()
    V0 = np.broadcast_to(v0a, (B, n)).copy()
    cfg = SimConfig(t_final, dt, substeps, method, v_max)
    t_final, dt, substeps, method, v_max, steps = cfg.t_final, cfg.dt, cfg.substeps, cfg.method, cfg.v_max, cfg.steps
    threads, block, settle_from, settle_band = _check_batch_options(threads, block, settle_from, settle_band, cfg)
    N = steps + 1
    if log and B * N * n * 8 * len(_LOGS) > MAX_LOG_BYTES:
        raise InputValueError(f"simulate_batch: the logs of {B} rollouts × {N} samples would take "
                              f"{B * N * n * 8 * len(_LOGS) / 1e9:.1f} GB; pass log=False (metrics only) or fewer "
                              "rollouts")

    if (isinstance(controller, BatchLoop) or plant.has_wrench or getattr(plant, "has_stops", False)
            or _is_pose_reference(reference)):
        return _per_rollout(plant, controller, Q0, V0, reference, t_final=t_final, dt=dt, substeps=substeps,
                            method=method, v_max=v_max, log=log, log_pose=log_pose, settle_from=settle_from,
                            settle_band=settle_band, name=name)

    _warn_outside_limits(plant, Q0)
    if block is not None and B > block and hasattr(controller, "take"):
        # rollouts are independent (tests/test_batch.py): cache-sized blocks one after the other
        parts = [_lockstep(plant, controller.take(slice(i, i + block)), Q0[i: i + block], V0[i: i + block],
                           reference[i: i + block] if isinstance(reference, (list, tuple)) else reference, cfg,
                           threads=threads, log=log, log_pose=log_pose, settle_from=settle_from,
                           settle_band=settle_band, name=name)
                 for i in range(0, B, block)]
        return _concatenate(parts)
    return _lockstep(plant, controller, Q0, V0, reference, cfg, threads=threads, log=log, log_pose=log_pose,
                     settle_from=settle_from, settle_band=settle_band, name=name)


@np.errstate(over="ignore", invalid="ignore")  # a state that overflows is caught by the guard and declared diverged
def _lockstep(plant: Plant, controller: Any, Q0: NDArray[np.float64], V0: NDArray[np.float64], reference: Any,
              cfg: SimConfig, *, threads: int, log: bool, log_pose: bool, settle_from: float, settle_band: float,
              name: str) -> BatchResult:
    """The B rollouts of validated inputs in one lockstep (the body of [`simulate_batch`][acs.batch.simulate_batch])."""
    robot = plant.robot
    B, n = Q0.shape
    t_final, dt, substeps, method, v_max = cfg.t_final, cfg.dt, cfg.substeps, cfg.method, cfg.v_max
    N = cfg.steps + 1
    ref_fn = _reference_fn(reference, B, n)
    controller.reset()
    if hasattr(controller, "set_threads"):
        controller.set_threads(threads)
    pool = pin.ModelPool(plant.model, int(threads))
    m = n * B
    # state rollout-major: element (i, b) at b·n + i; X.reshape(B, n).T is the (n, B) Fortran view
    col = lambda x: x.reshape(B, n).T  # noqa: E731
    q = Q0.reshape(m).copy()
    v = V0.reshape(m).copy()
    tau = np.zeros(m)
    acc_buf = np.empty(m)
    viscous = np.tile(plant.viscous, B) if plant.has_friction else None
    coulomb = np.tile(plant.coulomb, B) if plant.has_coulomb else None
    eps = plant.coulomb_eps
    aba_par = pin.abaInParallel

    def acc(qf: NDArray[np.float64], vf: NDArray[np.float64], tf: NDArray[np.float64]) -> NDArray[np.float64]:
        friction = friction_torque(vf, viscous, coulomb, eps)  # the plant's model, on the stacked rollouts
        if friction is not None:
            tf = tf - friction
        aba_par(threads, pool, col(qf), col(vf), col(tf), col(acc_buf))
        return acc_buf

    logs = {k: np.full((B, N, n), np.nan) for k in _LOGS} if log else None
    t_log = np.asarray(np.arange(N) * dt, dtype=np.float64)
    k0 = int(np.searchsorted(t_log, settle_from - 1e-12))
    # online metrics in the (n, B) layout (the same numbers the full logs give; tests/test_batch.py)
    band = np.zeros((n, B))
    sign0 = np.zeros((n, B))
    inv0 = np.zeros((n, B))
    last_out = np.full((n, B), -1, dtype=np.int64)
    overshoot = np.zeros((n, B))
    peak = np.zeros((n, B))
    final_e = np.zeros((n, B))
    active = np.ones(B, dtype=bool)
    all_active = True
    length = np.full(B, N, dtype=np.int64)
    status = np.full(B, "ok", dtype=object)
    fail_time = np.full(B, np.nan)
    fail_joint = np.full(B, -1, dtype=np.int64)
    message = [""] * B
    final_q = np.zeros((B, n))
    final_v = np.zeros((B, n))
    # the energy balance per rollout, as simulate's _energy_balance takes it from its logs: the exact work
    # Σ τ·Δq of the held torques and the friction power f(q̇)·q̇, summed per joint in the hot loop (three
    # in-place operations a period) and per rollout, for the scale max |W_τ|, every `stride` periods (at most
    # ENERGY_SAMPLES samples as the single run, and no closer than every 8 periods: the sum costs as much again)
    work_j = np.zeros(m)
    dq = np.empty(m)
    work_max = np.zeros(B)
    rubs = viscous is not None or coulomb is not None
    power_j = np.zeros(m) if rubs else None
    stride = _energy_stride(N)

    h = dt / substeps
    tables = _rk4_tables(h)
    rk4 = method == "rk4"
    vmax2 = v_max * v_max
    Z = np.zeros((6, m))
    Tc = col(tau)
    Tk = tau.reshape(B, n)

    def fail(b: int, st: str, msg: str, ft: float, fj: int, k: int) -> None:
        active[b] = False
        status[b], message[b], fail_time[b], fail_joint[b] = st, msg, ft, fj
        length[b] = k + 1
        final_q[b] = Qk[b]
        final_v[b] = Vk[b]

    stage = lambda q_, v_, _s: acc(q_, v_, tau)  # noqa: E731  (RK4 stages: the torque held)
    for k in range(N):
        t = k * dt
        ref = ref_fn(t)
        Qc, Vc = col(q), col(v)
        Qk, Vk = q.reshape(B, n), v.reshape(B, n)  # q, v are rebound, never written, after this row
        out = controller(t, Qc, Vc, ref)
        if getattr(out, "shape", None) != (n, B):
            out = np.asarray(out, dtype=float)
            if out.shape != (n, B):
                raise SimulationError(f"controller {type(controller).__name__} returned shape {out.shape}, "
                                      f"expected ({n}, {B})")
        Tc[...] = out
        if not all_active:  # frozen rollouts: state held, torque zero, nothing logged
            Tc[:, ~active] = 0.0
        ek = ref.q - Qc
        if all_active:
            np.fmax(peak, np.abs(Tc), out=peak)
            final_e[...] = ek
            if k >= k0:
                if k == k0:
                    band[...] = settle_band * np.abs(ek)
                    sign0[...] = np.sign(ek)
                    nz = ek != 0
                    inv0[nz] = 1.0 / np.abs(ek[nz])
                last_out[np.abs(ek) > band] = k
                np.fmax(overshoot, np.maximum(0.0, -ek * sign0) * inv0, out=overshoot)
        else:
            act = active
            peak[:, act] = np.fmax(peak[:, act], np.abs(Tc[:, act]))
            final_e[:, act] = ek[:, act]
            if k >= k0:
                if k == k0:
                    band[:, act] = settle_band * np.abs(ek[:, act])
                    sign0[:, act] = np.sign(ek[:, act])
                    nz = (ek != 0) & act
                    inv0[nz] = 1.0 / np.abs(ek[nz])
                last_out[(np.abs(ek) > band) & act] = k
                over = np.maximum(0.0, -ek * sign0) * inv0
                overshoot[:, act] = np.fmax(overshoot[:, act], over[:, act])
        if logs is not None:
            rows = slice(None) if all_active else active
            logs["q"][rows, k] = Qk[rows]
            logs["v"][rows, k] = Vk[rows]
            logs["tau"][rows, k] = Tk[rows]
            logs["q_ref"][rows, k] = np.broadcast_to(ref.q.T, (B, n))[rows]
            logs["v_ref"][rows, k] = np.broadcast_to(ref.v.T, (B, n))[rows]
            logs["a_ref"][rows, k] = np.broadcast_to(ref.a.T, (B, n))[rows]
        if k == N - 1:
            a_last = acc(q, v, tau).reshape(B, n)
            if logs is not None:
                logs["a"][rows, k] = a_last[rows]
            tt = np.einsum("ij,ij->i", Tk, Tk)
            for bt in np.flatnonzero(active & ~np.isfinite(tt)):
                bad = int(np.flatnonzero(~np.isfinite(Tk[bt]))[0])
                fail(int(bt), "diverged", f"controller torque not finite at t = {t:.4f} s on joint {bad + 1}", t, bad,
                     k)
            final_q[active] = Qk[active]
            final_v[active] = Vk[active]
            break
        q_start = q
        for sub in range(substeps):
            a1 = acc(q, v, tau)
            if sub == 0 and logs is not None:
                logs["a"][rows, k] = a1.reshape(B, n)[rows]
            if rk4:
                Z[0] = q
                Z[1] = v
                Z[2] = a1
                S = rk4_step(stage, Z, tables, h)
                q = S[0]
                v = S[1]
            else:
                q, v = euler_step(q, v, a1, h)
        np.subtract(q, q_start, out=dq)
        dq *= tau
        work_j += dq
        if k % stride == 0:
            np.maximum(work_max, np.abs(work_j.reshape(B, n).sum(axis=1)), out=work_max)
        if power_j is not None:
            f = friction_torque(v, viscous, coulomb, eps)
            f *= v
            power_j += f  # the samples 1 … N − 1; the trapezoid's halves at the ends below
        total = float(v.dot(v))  # ≥ every rollout's |q̇|²: one dot product when nothing is near the guard
        if total > vmax2 or total != total:
            Vb = v.reshape(B, n)
            vv = np.einsum("ij,ij->i", Vb, Vb)
            trip = active & ((vv > vmax2) | np.isnan(vv))
            for bt in np.flatnonzero(trip):
                b = int(bt)
                qb, vb = q.reshape(B, n)[b], Vb[b]
                bad_mask = ~np.isfinite(vb) | ~np.isfinite(qb) | (np.abs(vb) > v_max)
                if not np.all(np.isfinite(Tk[b])):
                    bad = int(np.flatnonzero(~np.isfinite(Tk[b]))[0])
                    if logs is not None:
                        logs["a"][b, k] = np.nan
                    fail(b, "diverged", f"controller torque not finite at t = {t:.4f} s on joint {bad + 1}", t, bad, k)
                elif bad_mask.any():
                    bad = int(np.flatnonzero(bad_mask)[0])
                    fail(b, "diverged", f"simulation diverged at t = {(k + 1) * dt:.4f} s on joint {bad + 1} "
                         f"(|q̇| = {abs(vb[bad]):.3g} > v_max = {v_max:g}, or not finite); unstable gains or too "
                         "large a step?", (k + 1) * dt, bad, k)
            all_active = bool(active.all())
        if not all_active:  # hold the frozen rollouts at their last logged state (finite)
            frozen = ~active
            q = q.copy()
            v = v.copy()
            q.reshape(B, n)[frozen] = final_q[frozen]
            v.reshape(B, n)[frozen] = final_v[frozen]

    settling = np.where(last_out < 0, 0.0, np.inf)
    has = last_out >= 0
    nxt = last_out + 1
    inside = has & (nxt < length[None, :])
    settling[inside] = t_log[np.minimum(nxt, N - 1)][inside] - settle_from
    settling[band == 0] = 0.0
    final_e, settling, peak, overshoot = final_e.T.copy(), settling.T.copy(), peak.T.copy(), overshoot.T.copy()
    work = work_j.reshape(B, n).sum(axis=1)
    np.maximum(work_max, np.abs(work), out=work_max)
    loss = np.zeros(B)
    if power_j is not None:
        def end_power(V: NDArray[np.float64]) -> NDArray[np.float64]:
            f = friction_torque(V.reshape(m), viscous, coulomb, eps)
            return (f * V.reshape(m)).reshape(B, n).sum(axis=1)

        loss = dt * (power_j.reshape(B, n).sum(axis=1) + 0.5 * end_power(V0) - 0.5 * end_power(final_v))
    metrics = {"final_error": final_e, "settling_time": settling, "peak_torque": peak, "overshoot": overshoot,
               **_end_balance(plant, Q0, V0, final_q, final_v, work, work_max, loss, status == "ok")}
    meta = {"robot": robot.name, "controller": type(controller).__name__, "dt": dt, "substeps": substeps,
            "method": method, "name": name, "t_final": t_final, "threads": int(threads), "log_pose": log_pose,
            "settle_from": settle_from, "settle_band": settle_band, "joint_types": robot.joint_types}
    res = BatchResult(t_log, length, status.astype(str), fail_time, fail_joint, message, final_q, final_v, metrics,
                      **(logs or {}), meta=meta, robot_name=robot.name)
    res._robot = robot
    return res


def _concatenate(parts: list[BatchResult]) -> BatchResult:
    """One BatchResult from blocks of rollouts (same time grid)."""
    first = parts[0]
    cat = lambda key: np.concatenate([getattr(p, key) for p in parts])  # noqa: E731
    logs = {k: (cat(k) if first.q is not None else None) for k in _LOGS}
    res = BatchResult(first.t, cat("length"), cat("status"), cat("fail_time"), cat("fail_joint"),
                      [m for p in parts for m in p.message], cat("final_q"), cat("final_v"),
                      {k: np.concatenate([p.metrics[k] for p in parts]) for k in first.metrics}, **logs,
                      meta=dict(first.meta, blocks=len(parts)), robot_name=first.robot_name)
    res._robot = first._robot
    return res


def _per_rollout(plant: Plant, controller: Any, Q0: NDArray[np.float64], V0: NDArray[np.float64], reference: Any, *,
                 t_final: float, dt: float, substeps: int, method: str, v_max: float, log: bool, log_pose: bool,
                 settle_from: float, settle_band: float, name: str) -> BatchResult:
    """The fallback: one [`acs.sim.simulate`][acs.sim.simulate] per rollout, packed into a BatchResult."""
    if not isinstance(controller, BatchLoop):
        raise InputValueError("simulate_batch: this plant (environment, external wrench or hard stops at the joint "
                              "limits) or a pose reference is not batched in lockstep; pass a BatchLoop of single-run "
                              "controllers")
    B, n = Q0.shape
    refs = reference if isinstance(reference, (list, tuple)) else [reference] * B
    if len(refs) != B:
        raise DimensionError(f"reference: expected {B} references, got {len(refs)}")
    pose = _is_pose_reference(refs)
    results = [simulate(plant, c, q0=Q0[b], v0=V0[b], reference=refs[b], t_final=t_final, dt=dt, substeps=substeps,
                        method=method, v_max=v_max, name=name, log_pose=pose)
               for b, c in enumerate(controller.controllers)]
    N = int(round(t_final / dt)) + 1
    t_log = np.asarray(np.arange(N) * dt, dtype=np.float64)
    logs = {k: np.full((B, N, n), np.nan) for k in _LOGS}
    for b, r in enumerate(results):
        for k in _LOGS:
            logs[k][b, : len(r.t)] = getattr(r, k)
    length = np.array([len(r.t) for r in results], dtype=np.int64)
    k0 = int(np.searchsorted(t_log, settle_from - 1e-12))
    metrics = {key: np.zeros((B, n)) for key in _METRICS}
    for b, r in enumerate(results):
        e = r.q_ref - r.q if r.ref_kind == "joint" else _task_error(r, n)
        metrics["final_error"][b] = e[-1]
        metrics["peak_torque"][b] = np.max(np.abs(r.tau), axis=0)
        if k0 < len(r.t):
            e0 = e[k0]
            bnd = settle_band * np.abs(e0)
            for i in range(n):
                out = np.flatnonzero(np.abs(e[k0:, i]) > bnd[i]) + k0
                if bnd[i] == 0 or out.size == 0:
                    metrics["settling_time"][b, i] = 0.0
                else:
                    metrics["settling_time"][b, i] = ((t_log[out[-1] + 1] - t_log[k0]) if out[-1] + 1 < len(r.t)
                                                      else np.inf)
                metrics["overshoot"][b, i] = (np.max(np.maximum(0.0, -e[k0:, i] * np.sign(e0[i]))) / abs(e0[i])
                                              if e0[i] != 0 else 0.0)
    work, work_max, loss = np.zeros(B), np.zeros(B), np.zeros(B)
    for b, r in enumerate(results):  # the balance from each run's logs, as the lockstep accumulates it
        w = np.cumsum(np.einsum("ij,ij->i", r.tau[:-1], np.diff(r.q, axis=0)))
        stride = _energy_stride(len(r.t))  # the lockstep's samples of the scale
        work[b], work_max[b] = (w[-1], max(np.max(np.abs(w[::stride])), abs(w[-1]))) if w.size else (0.0, 0.0)
        f = friction_torque(r.v, plant.viscous if plant.has_friction else None,
                            plant.coulomb if plant.has_coulomb else None, plant.coulomb_eps)
        if f is not None:
            p = np.einsum("ij,ij->i", f, r.v)
            loss[b] = float(np.sum(0.5 * (p[1:] + p[:-1]) * dt))
    ok = np.array([r.status == "ok" for r in results], dtype=bool)
    metrics.update(_end_balance(plant, Q0, V0, np.array([r.q[-1] for r in results]),
                                np.array([r.v[-1] for r in results]), work, work_max, loss,
                                ok & (not plant.has_wrench)))
    res = BatchResult(t_log, length, np.array([r.status for r in results], dtype=str),
                      np.array([np.nan if r.fail_time is None else r.fail_time for r in results]),
                      np.array([-1 if r.fail_joint is None else r.fail_joint for r in results], dtype=np.int64),
                      [r.message for r in results], np.array([r.q[-1] for r in results]),
                      np.array([r.v[-1] for r in results]), metrics, **(logs if log else {}),
                      meta={"robot": plant.robot.name, "controller": "BatchLoop", "dt": dt, "substeps": substeps,
                            "method": method, "name": name, "t_final": t_final, "log_pose": log_pose,
                            "settle_from": settle_from, "settle_band": settle_band, "fallback": "per-rollout simulate"},
                      robot_name=plant.robot.name)
    res._robot = plant.robot
    return res
