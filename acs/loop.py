"""The closed loop as one record: [`Loop`][acs.loop.Loop], and the analyses that read it.

A loop is the arm, its plant (motors, armature, friction, limits, environment: an
[`acs.sim.Plant`][acs.sim.Plant]), the control law built from its named parameters, the reference, the initial
state, the timing (an [`acs.sim.SimConfig`][acs.sim.SimConfig]) and, where theory gives it, the equilibrium the law
holds at its set point. A homework declares its loops once ([`acs.experiments.scenarios`][acs.experiments.scenarios]),
and
every view of them reads the same record:

    loop = scenarios.hw6_loops(robot)["pd_gravity"]
    res = acs.loop.simulate(loop)                                   # the run
    bat = acs.loop.simulate_batch(loop, params={"wn": np.linspace(1, 20, 64)})   # many at once
    lin = acs.loop.linearize(loop)                                  # the same loop, linearized
    lin = acs.loop.linearize(loop, wn=8.0)                          # … with another parameter

so the linear analysis, the sweep and the homework cannot analyse different plants or gains.

``Loop.law(params)`` builds the single-run controller from a complete parameter dict;
``Loop.batch_law(rows)``, where a batched twin exists ([`acs.control.batch`][acs.control.batch]), builds one
controller for a list of such dicts; without it [`simulate_batch`][acs.loop.simulate_batch] runs a
[`BatchLoop`][acs.control.batch.BatchLoop] of single-run laws (the per-rollout path behind the same
interface).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .control.base import Controller, PoseReference, Reference
from .errors import DimensionError, InputValueError, short_repr, unknown_name
from .robot import Robot
from .sim import Plant, Result, SimConfig

__all__ = ["Loop", "simulate", "simulate_batch", "linearize", "step_map_jacobian", "stability_boundary",
           "largest_stable", "Param", "Setup", "SweepSpec"]

Params = dict[str, Any]


@dataclass(frozen=True)
class Loop:
    """One closed loop, declared once.

    Parameters
    ----------
    name : str
        Key of the loop within its homework (``"pd_gravity"``); also the run's name.
    label : str
        A line for tables (``"PD + g(q)"``).
    robot : Robot
    plant : Plant
        The simulated arm (rotors as armature, friction, limits, environment).
    law : callable params -> Controller
        The control law at a complete parameter dict.
    params : mapping
        The law's named parameters and their values in this loop (``{"wn": 4.0, "zeta": 1.0}``).
    reference : callable t -> Reference, or a Reference / PoseReference
        What the run follows.
    q0 : (n,)
        Initial configuration [rad, m].
    timing : SimConfig
        ``t_final``, ``dt``, ``substeps``, ``method``, ``v_max``.
    v0 : (n,), optional
        Initial velocity (default zero).
    set_point : Reference or PoseReference, optional
        The held reference the equilibrium belongs to (linearization); default ``reference(t_final)``.
    equilibrium : callable params -> (n,), optional
        The configuration the loop rests at under ``set_point`` (theory); default the set point's ``q``.
    batch_law : callable list[params] -> batched controller, optional
        The law's batched twin ([`acs.control.batch`][acs.control.batch]).
    units : mapping, optional
        Units of the parameters (``{"wn": "rad/s"}``), for tables and sweeps.
    note : str
        What the loop is, in a sentence (printed by the analyses).
    """

    name: str
    label: str
    robot: Robot
    plant: Plant
    law: Callable[[Params], Controller]
    params: Mapping[str, Any]
    reference: Any
    q0: NDArray[np.float64]
    timing: SimConfig
    v0: NDArray[np.float64] | None = None
    set_point: Reference | PoseReference | None = None
    equilibrium: Callable[[Params], NDArray[np.float64]] | None = None
    batch_law: Callable[[list[Params]], Any] | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    note: str = ""

    def parameters(self, **overrides: Any) -> Params:
        """The loop's parameters with ``overrides`` (an unknown name lists the valid ones)."""
        for key in overrides:
            if key not in self.params:
                raise unknown_name(f"parameter of loop {self.name!r}", key, self.params)
        return {**self.params, **overrides}

    def with_params(self, **overrides: Any) -> "Loop":
        """The same loop with some parameters changed."""
        return replace(self, params=self.parameters(**overrides))

    def with_timing(self, **changes: Any) -> "Loop":
        """The same loop with other timing (``t_final``, ``dt``, ``substeps``, ``method``, ``v_max``)."""
        return replace(self, timing=replace(self.timing, **changes))

    def controller(self, **overrides: Any) -> Controller:
        """The law at the loop's parameters (with ``overrides``)."""
        return self.law(self.parameters(**overrides))

    def held_reference(self) -> Reference | PoseReference:
        """The set point the equilibrium belongs to."""
        if self.set_point is not None:
            return self.set_point
        ref = self.reference
        if isinstance(ref, (Reference, PoseReference)):
            return ref
        r = ref(self.timing.t_final)
        if isinstance(r, Reference):
            return Reference.at_rest(r.q)
        return PoseReference.at_rest(r.x)

    def rest(self, **overrides: Any) -> NDArray[np.float64]:
        """The configuration the loop rests at under its set point [rad, m]."""
        p = self.parameters(**overrides)
        if self.equilibrium is not None:
            return np.asarray(self.equilibrium(p), dtype=float)
        ref = self.held_reference()
        if not isinstance(ref, Reference):
            raise InputValueError(f"loop {self.name!r}: a task-space set point needs the loop's equilibrium")
        return np.asarray(ref.q, dtype=float)


def simulate(loop: Loop, *, name: str | None = None, log_pose: bool = True, **params: Any) -> Result:
    """Run ``loop`` (with some of its parameters changed) through [`acs.sim.simulate`][acs.sim.simulate]."""
    from .sim import simulate as run

    tm = loop.timing
    return run(loop.plant, loop.controller(**params), q0=loop.q0, v0=loop.v0, reference=loop.reference,
               t_final=tm.t_final, dt=tm.dt, substeps=tm.substeps, method=tm.method, v_max=tm.v_max,
               name=loop.name if name is None else name, log_pose=log_pose)


def _rows(loop: Loop, params: Mapping[str, ArrayLike]) -> list[Params]:
    """One complete parameter dict per rollout from arrays of B values (scalars are shared)."""
    if not isinstance(params, Mapping):
        raise InputValueError(f"params: expected a mapping name -> values, got {short_repr(params)}")
    for key in params:
        if key not in loop.params:
            raise unknown_name(f"parameter of loop {loop.name!r}", key, loop.params)
    try:
        cols = {k: np.asarray(v) for k, v in params.items()}
    except ValueError:  # a ragged nesting
        raise InputValueError(f"params: expected one value or a flat array of values per name, got "
                              f"{short_repr(dict(params))}") from None
    sizes = {v.shape[0] for v in cols.values() if v.ndim >= 1}
    if len(sizes) > 1:
        raise DimensionError(f"params: every swept parameter needs the same number of values, got "
                             f"{ {k: v.shape[0] for k, v in cols.items() if v.ndim >= 1} }")
    B = sizes.pop() if sizes else 1
    if B < 1:
        raise InputValueError("params: no values to run")
    return [loop.parameters(**{k: (np.asarray(v[b]).item() if v.ndim == 1 else (v[b] if v.ndim else v.item()))
                               for k, v in cols.items()}) for b in range(B)]


def simulate_batch(loop: Loop, params: Mapping[str, ArrayLike] | None = None, *, threads: int = 1, log: bool = True,
                   settle_from: float = 0.0, settle_band: float = 0.02, block: int | None = 512) -> Any:
    """B rollouts of ``loop`` at once, one per value of the swept ``params`` (arrays of B values).

    The law's batched twin runs them in lockstep ([`acs.batch.simulate_batch`][acs.batch.simulate_batch]); a law without
    one runs as a [`BatchLoop`][acs.control.batch.BatchLoop] of single-run laws behind the same interface.
    """
    from .batch import simulate_batch as run
    from .control.batch import BatchLoop

    rows = _rows(loop, params or {})
    ctl = loop.batch_law(rows) if loop.batch_law is not None else BatchLoop([loop.law(r) for r in rows])
    tm = loop.timing
    return run(loop.plant, ctl, q0=loop.q0, v0=loop.v0, reference=loop.reference, t_final=tm.t_final, dt=tm.dt,
               substeps=tm.substeps, method=tm.method, v_max=tm.v_max, threads=threads, log=log,
               settle_from=settle_from, settle_band=settle_band, name=loop.name, block=block)


def linearize(loop: Loop, *, method: str = "auto", **params: Any) -> Any:
    """The loop linearized at its equilibrium under its set point, sampled at its ``dt``
    ([`acs.linear.linearize`][acs.linear.linearize]; the law is asked for its Jacobians)."""
    from . import linear

    return linear.linearize(loop.plant, loop.controller(**params), q=loop.rest(**params),
                            reference=loop.held_reference(), dt=loop.timing.dt, method=method, label=loop.label)


def step_map_jacobian(loop: Loop, *, h: float = 1e-6, **params: Any) -> NDArray[np.float64]:
    """∂x₁/∂x₀ (2n×2n) of the simulated one-control-period step map at the loop's equilibrium, by
    central differences: [`acs.sim.simulate`][acs.sim.simulate] over one period ``dt`` (the loop's substeps and
    integrator, the torque held) from ``x₀ = (q*, 0) ± h e_j`` under the set point.

    Independent of [`acs.linear`][acs.linear]: it is what the discrete linearization (``Φ + Γ K_x``) must equal.
    """
    import warnings

    from .sim import simulate as run

    q_star = loop.rest(**params)
    ref = loop.held_reference()
    n = loop.plant.nv
    tm = loop.timing
    x_star = np.concatenate([q_star, np.zeros(n)])
    ctl = loop.controller(**params)

    def step(x: NDArray[np.float64]) -> NDArray[np.float64]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            res = run(loop.plant, ctl, q0=x[:n], v0=x[n:], reference=ref, t_final=tm.dt, dt=tm.dt,
                      substeps=tm.substeps, method=tm.method, v_max=tm.v_max, log_pose=False)
        return np.concatenate([res.q[-1], res.v[-1]])

    J = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        d = np.zeros(2 * n)
        d[j] = h * max(1.0, abs(x_star[j]))
        J[:, j] = (step(x_star + d) - step(x_star - d)) / (2 * d[j])
    return J


def stability_boundary(loop: Loop, param: str, lo: float, hi: float, *, tol: float = 1e-7) -> float:
    """The value of ``param`` in ``[lo, hi]`` where the loop's sampled linearization changes stability
    ([`acs.linear.stability_boundary`][acs.linear.stability_boundary] over [`linearize`][acs.loop.linearize])."""
    from . import linear

    loop.parameters(**{param: lo})  # an unknown name is refused here
    return linear.stability_boundary(lambda p: linearize(loop.with_params(**{param: p})), lo, hi, tol=tol)


def largest_stable(loop: Loop, param: str, *, tol: float = 1e-7) -> float:
    """The largest stable ``param`` of ``loop``'s sampled linearization, bisected in [1, 4/dt]."""
    return stability_boundary(loop, param, 1.0, 4.0 / loop.timing.dt, tol=tol)


# ------------------------------------------------------------------------------ sweep declarations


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

    @property
    def settle_start(self) -> float:
        """Where a rollout's settling is measured from [s]: ``settle_from``, or the end of a horizon shorter
        than that (a ``--t-final`` probe, which then measures none)."""
        return min(self.settle_from, self.t_final)


@dataclass(frozen=True)
class SweepSpec:
    """What ``acs sweep NAME`` sweeps: given by the experiment's registration (``register(..., sweep=SPEC)``).

    ``params`` are the sweepable parameters (units, defaults, help); ``build(robot, rows, settings)``
    makes one chunk's batched closed loop (a `Setup`) from the samples' parameter dicts
    ``rows``; ``theory(robot, rows, settings)`` gives each sample's predicted numbers (dicts of
    floats, the table's ``pred_*`` columns); ``loop(robot)`` is the declared loop whose parameters
    give the defaults on an arm. ``mass_error``: ``--mass-error`` draws body-mass factors.
    """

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
