"""Matplotlib figures of simulation results, shaped like the reports' figures.

Every function *returns* a `matplotlib.figure.Figure` built without pyplot (no global
figure registry, nothing is ever shown); [`save`][acs.plotting.save] writes it as a PNG. Time is on the
horizontal axis in seconds; joint quantities carry rad (revolute) or m (prismatic) units, and
efforts N m (revolute) or N (prismatic).

- [`joint_tracking`][acs.plotting.joint_tracking] — per joint: ``q`` and ``q_d``, the error ``q_d − q``, the torque
``τ``.
- [`task_tracking`][acs.plotting.task_tracking] — end-effector position and ZYZ orientation against the reference, the
  errors, the joint efforts.
- [`wrench`][acs.plotting.wrench] — the environment's force and moment on the end effector (and ``τ_ext = Jᵀ h``
  per joint when the robot is given).
- [`parameters`][acs.plotting.parameters] — estimated parameters ``θ̂(t)`` against the true ``θ`` (adaptive control).
- [`compare`][acs.plotting.compare] — several runs overlaid (e.g. PD + g(q) against PD + g(q_d)).
- [`identification_estimates`][acs.plotting.identification_estimates],
[`identification_error`][acs.plotting.identification_error] — seed 001's Figures 3–4.
- [`run_title`][acs.plotting.run_title] — the figure title every experiment uses: ``"hw6 · rrr — PD + g(q)"``.

Conventions shared by all figures: the reference is dashed (black where one curve is drawn per
axes, the curve's own colour otherwise, drawn on top of the measured curve); legends with more
than three entries sit outside the data, at the right of the axes; errors are drawn in the
SI-prefixed unit that makes them readable (mm, µrad, …), and a curve flat to within round-off is
drawn flat (the y-range never shrinks below 0.1 % of the curve's magnitude, nor the error axes
below ±1 n-unit) with its peak value written on the axes.
"""
from __future__ import annotations

import functools
import math
import re
import textwrap
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter
from numpy.typing import ArrayLike, NDArray

from .dynamics import joint_wrench_torques
from .errors import DimensionError, InputValueError, as_vector
from .io import save_figure
from .kinematics import _wrap_angle
from .response import settling_time

#: longest series drawn; longer logs are decimated (every k-th sample) for speed and file size
MAX_POINTS = 4000
REF_STYLE: dict[str, Any] = dict(color="k", linestyle="--", linewidth=1.1, zorder=3)
#: one colour per joint / run; neighbours in hue are kept apart (joint 4 red, joint 6 cyan, not red and brown)
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:cyan", "tab:pink")
#: measured curves under a same-colour dashed reference: wider and lighter, so the dashes show
UNDER_STYLE: dict[str, Any] = dict(linewidth=2.2, alpha=0.55)
#: a y-range never narrower than this fraction of the curve's largest magnitude (round-off stays flat)
REL_SPAN = 1e-3
#: errors whose peak is below this many base units are round-off: drawn flat on a ±1 n-unit axis
ROUNDOFF = 1e-9
_PREFIXES = ((1.0, ""), (1e3, "m"), (1e6, "µ"), (1e9, "n"))  # (factor, prefix)
#: smallest peak [base unit] each prefix is used for: 0.01 m stays m, 4e-3 m → 4 mm, 5e-5 rad → 50 µrad
_PREFIX_FROM = (1e-2, 1e-4, 1e-7, 0.0)
_ANGLE_ROWS = (3, 4, 5)


#: text sizes of every figure: large enough to stay legible when the docs shrink a figure to 800 px
STYLE: dict[str, Any] = {"font.size": 11.5, "axes.titlesize": "medium", "axes.labelsize": "medium",
                         "xtick.labelsize": "small", "ytick.labelsize": "small", "legend.fontsize": "small",
                         "figure.titlesize": "large", "lines.linewidth": 1.6}


def _styled(func: Any) -> Any:
    """Build the figure under `STYLE` (text sizes are fixed when the artists are made)."""
    import matplotlib

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Figure:
        with matplotlib.rc_context(STYLE):  # type: ignore[arg-type]  # the stub wants Literal rc keys; STYLE's are rc keys
            return func(*args, **kwargs)

    return wrapper


def run_title(experiment: str, robot: str, what: str) -> str:
    """The title of an experiment's figure: ``"<experiment> · <robot> — <what>"``.

    Parameters
    ----------
    experiment : str
        The command (``hw6``, ``seed002_jsid``, …).
    robot : str
        The arm's name (``rrr``, ``irb1600``, …).
    what : str
        The run: control law and case (``PD + g(q)``).
    """
    head = " · ".join(p for p in (str(experiment), str(robot)) if p)
    return f"{head} — {what}" if what else head


def _stride(N: int) -> slice:
    return slice(None, None, max(1, int(np.ceil(N / MAX_POINTS))))


def _joint_kinds(result: Any, n: int) -> list[str]:
    types = list((getattr(result, "meta", {}) or {}).get("joint_types", []) or [])
    return [types[i] if i < len(types) else "revolute" for i in range(n)]


def _joint_units(result: Any, n: int) -> list[tuple[str, str, str]]:
    """(position, velocity, effort) units per joint from ``result.meta['joint_types']``."""
    return [("m", "m/s", "N") if k == "prismatic" else ("rad", "rad/s", "N m") for k in _joint_kinds(result, n)]


def _title(result: Any, what: str, title: str | None) -> str:
    meta = getattr(result, "meta", {}) or {}
    status = getattr(result, "status", "ok")
    ft = getattr(result, "fail_time", None)
    tail = "" if status == "ok" else f"  [{status}" + (f" at t = {ft:.3f} s]" if ft is not None else "]")
    if title:
        return f"{title}{tail}"
    parts = [p for p in (meta.get("name"), getattr(result, "robot_name", ""), meta.get("controller")) if p]
    head = " · ".join(str(p) for p in parts)
    return f"{what}: {head}{tail}" if head else f"{what}{tail}"


def _joints(joints: Sequence[int] | None, n: int) -> list[int]:
    if joints is None:
        return list(range(n))
    js = [int(j) for j in joints]
    bad = [j for j in js if not 0 <= j < n]
    if bad:
        raise InputValueError(f"joints: indices {bad} out of range 0..{n - 1}")
    return js


def _peak(y: ArrayLike) -> float:
    a = np.asarray(y, dtype=float)
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if a.size else 0.0


def error_scale(peak: float, unit: str) -> tuple[float, str]:
    """The SI prefix that shows an error of magnitude ``peak`` [unit] readably: the base unit from
    0.01 up, milli from 1e-4, micro from 1e-7, nano below (round-off).

    Returns ``(factor, unit)``: multiply the data by ``factor`` and label the axis ``unit``
    (e.g. ``(1e3, "mm")`` for a 4e-3 m peak).
    """
    for (factor, prefix), lowest in zip(_PREFIXES, _PREFIX_FROM):
        if peak >= lowest:
            return factor, f"{prefix}{unit}"
    return 1.0, unit  # pragma: no cover (the last threshold is 0)


def _flat_floor(ax: Any, ys: Sequence[ArrayLike], min_span: float = 0.0) -> None:
    """Keep the y-range at least ``max(min_span, REL_SPAN · max|y|)`` wide (no offset notation), so a
    constant curve with round-off wiggles is drawn flat instead of filling the axes as noise."""
    vals = [np.asarray(y, dtype=float).ravel() for y in ys]
    vals = [v[np.isfinite(v)] for v in vals]
    vals = [v for v in vals if v.size]
    try:
        ax.ticklabel_format(axis="y", useOffset=False)
    except AttributeError:  # a log or non-scalar axis
        pass
    if not vals:
        return
    lo = min(float(v.min()) for v in vals)
    hi = max(float(v.max()) for v in vals)
    span = max(min_span, REL_SPAN * max(abs(lo), abs(hi)))
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.55 * span, mid + 0.55 * span)


def _plot_error(ax: Any, t: NDArray, errs: Sequence[NDArray], labels: Sequence[str], colors: Sequence[str],
                unit: str, symbol: str = "e", *, scale_peak: float | None = None) -> str:
    """Draw error curves in the readable SI-prefixed ``unit``; returns the y-label unit used.

    ``scale_peak`` chooses the prefix (default: these curves' own peak): the rows of one figure
    pass their common peak, so the whole figure shows one unit per quantity.
    """
    peak = max((_peak(e) for e in errs), default=0.0)
    factor, shown = error_scale(peak if scale_peak is None else max(scale_peak, peak), unit)
    for e, lab, c in zip(errs, labels, colors):
        ax.plot(t, np.asarray(e) * factor, color=c, label=lab)
    ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
    if peak < ROUNDOFF:
        _flat_floor(ax, [np.asarray(e) * factor for e in errs], min_span=2.0)
        ax.text(0.02, 0.95, f"max |{symbol}| = {peak:.1e} {unit}: zero to round-off", transform=ax.transAxes,
                ha="left", va="top", fontsize="small", color="0.3")
    else:
        _flat_floor(ax, [np.asarray(e) * factor for e in errs])
    return shown


def _legend(ax: Any, *, outside: bool | None = None, ncol: int = 1, **kw: Any) -> Any:
    """A small legend: inside ("best") for up to three entries, else outside at the right of the axes."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    if outside is None:
        outside = len(handles) > 3
    if outside:
        return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize="small",
                         ncol=ncol, **kw)
    return ax.legend(loc="best", fontsize="small", ncol=ncol, **kw)


def _wrap(e: NDArray, rows: Sequence[int]) -> NDArray:
    """Wrap the Euler-angle columns (task rows 3..5) of an error to (−π, π]."""
    e = np.array(e, dtype=float)
    for k, r in enumerate(rows):
        if r in _ANGLE_ROWS:
            e[:, k] = _wrap_angle(e[:, k])
    return e


#: a set-point response is zoomed when it settles (2 % band) within this fraction of the run
ZOOM_BELOW = 0.25


def step_response(t: ArrayLike, y: ArrayLike, y_ref: ArrayLike, *, band: float = 0.02) -> dict[str, float] | None:
    """Settling time and overshoot of a set-point response, or ``None`` when ``y_ref`` is not a step.

    The reference must be constant from some time ``t_step`` on (a step at ``t_step``, or a set point
    held from ``t = 0``) with a jump ``Δ = y_ref(end) − y(t_step)`` that is not round-off.
    Returns ``t_step``, ``t_settle`` (the last time |y − y_ref| exceeds ``band`` · |Δ|, inf if the
    run ends outside the band), ``overshoot`` (the peak beyond the set point in % of |Δ|, ≥ 0) and
    ``t_peak``.
    """
    t, y, r = (np.asarray(a, dtype=float) for a in (t, y, y_ref))
    if t.size < 3 or not (np.all(np.isfinite(y)) and np.all(np.isfinite(r))):
        return None
    final = r[-1]
    scale = max(abs(final), float(np.max(np.abs(y))), 1e-12)
    varying = np.flatnonzero(np.abs(r - final) > 1e-12 * scale)
    k0 = 0 if varying.size == 0 else int(varying[-1]) + 1
    if k0 >= t.size - 2:
        return None
    if varying.size and not np.all(np.abs(r[:k0] - r[0]) <= 1e-12 * scale):
        return None  # a trajectory, not a step
    delta = final - y[k0]
    if abs(delta) <= 1e-9 * scale:
        return None
    t_settle = float(settling_time(t[k0:], y[k0:] - final, band * abs(delta)))  # t_start = 0: absolute time
    beyond = (y[k0:] - final) * np.sign(delta)
    i_peak = int(np.argmax(beyond))
    return {"t_step": float(t[k0]), "t_settle": t_settle,
            "overshoot": float(max(0.0, 100.0 * beyond[i_peak] / abs(delta))), "t_peak": float(t[k0 + i_peak])}


def _mark_step(ax: Any, info: dict[str, float], y_peak: float) -> None:
    """Settling-time line and overshoot mark on a position axis."""
    if not math.isfinite(info["t_settle"]):
        return  # it never reaches its set point (e.g. PD without gravity): no settling, no overshoot
    if info["t_settle"] > info["t_step"]:
        ax.axvline(info["t_settle"], color="0.35", linestyle=":", linewidth=1.1)
        ax.annotate(f"t_s = {info['t_settle'] - info['t_step']:.3g} s", (info["t_settle"], 0.06),
                    xycoords=("data", "axes fraction"), xytext=(3, 0), textcoords="offset points",
                    fontsize="x-small", color="0.25").set_in_layout(False)
    if info["overshoot"] >= 0.1:
        ax.plot([info["t_peak"]], [y_peak], marker="v", color="0.25", markersize=5, zorder=4)
        ax.annotate(f"overshoot {info['overshoot']:.3g} %", (info["t_peak"], y_peak), xytext=(4, 4),
                    textcoords="offset points", fontsize="x-small", color="0.25").set_in_layout(False)


@_styled
def joint_tracking(result: Any, *, joints: Sequence[int] | None = None, title: str | None = None) -> Figure:
    """Per joint (one row each): ``q`` and ``q_d``, the error ``e = q_d − q``, the torque ``τ``.

    The error column is drawn in the SI-prefixed unit that shows the largest error of the figure
    (mrad, µm, …; one unit for all revolute and one for all prismatic joints); a torque that is
    constant to round-off is drawn flat. A set-point response gets its 2 % settling time and its
    overshoot marked ([`step_response`][acs.plotting.step_response]), and when every joint settles within
    ``ZOOM_BELOW`` of the run the time axis shows the transient (2.5 settling times after the step), the title
    saying how long the run lasts.

    Parameters
    ----------
    result : acs.sim.Result
    joints : sequence of int, optional
        Joint indices (0-based) to draw; default all.
    title : str, optional
        Figure title (default: run name, robot and controller); see [`run_title`][acs.plotting.run_title].
    """
    n = result.q.shape[1]
    js = _joints(joints, n)
    units = _joint_units(result, n)
    s = _stride(result.t.size)
    t = result.t[s]
    fig = Figure(figsize=(13, 2.0 * len(js) + 1.1), layout="constrained")
    axes = fig.subplots(len(js), 3, sharex=True, squeeze=False)
    joint_ref = result.ref_kind == "joint"
    steps = {j: step_response(result.t, result.q[:, j], result.q_ref[:, j]) for j in js} if joint_ref else {}
    # one error unit per base unit in the figure (not mrad on one row and µrad on the next)
    common: dict[str, float] = {}
    if joint_ref:
        for j in js:
            pu = units[j][0]
            common[pu] = max(common.get(pu, 0.0), _peak(result.q_ref[s, j] - result.q[s, j]))
    for row, j in enumerate(js):
        pu, _, eu = units[j]
        ax_q, ax_e, ax_t = axes[row]
        ax_q.plot(t, result.q[s, j], color=COLORS[0], label="q (measured)",
                  **(UNDER_STYLE if joint_ref else dict(linewidth=1.6)))
        if joint_ref:
            ax_q.plot(t, result.q_ref[s, j], label="q_d (reference)", **REF_STYLE)
            info = steps.get(j)
            if info:
                _mark_step(ax_q, info, float(np.interp(info["t_peak"], result.t, result.q[:, j])))
            shown = _plot_error(ax_e, t, [result.q_ref[s, j] - result.q[s, j]], ["e = q_d − q"], [COLORS[3]], pu,
                                scale_peak=common[pu])
            _flat_floor(ax_q, [result.q[s, j], result.q_ref[s, j]])
        else:
            shown = pu
            ax_e.text(0.5, 0.5, "task-space reference\n(see the task-space figure)", ha="center", va="center",
                      transform=ax_e.transAxes, color="0.4")
            _flat_floor(ax_q, [result.q[s, j]])
        ax_t.plot(t, result.tau[s, j], color=COLORS[2], drawstyle="steps-post", label="τ")
        _flat_floor(ax_t, [result.tau[s, j]])
        ax_q.set_ylabel(f"q{j + 1} [{pu}]")
        ax_e.set_ylabel(f"e{j + 1} [{shown}]")
        ax_t.set_ylabel(f"τ{j + 1} [{eu}]")
        for ax in (ax_q, ax_e, ax_t):
            ax.grid(True, alpha=0.3)
        if row == 0:
            ax_q.set_title("joint position: measured and reference")
            ax_e.set_title("tracking error e = q_d − q")
            ax_t.set_title("joint torque / force (held over each period)")
    # one legend for the figure, below the axes (inside it would cover a curve of some joint)
    handles, names = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=len(handles), fontsize="small", frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    heading = _title(result, "Joint tracking", title)
    settle = [info["t_settle"] for info in steps.values() if info]
    t_end = float(result.t[-1]) if result.t.size else 0.0
    if (getattr(result, "status", "ok") == "ok" and settle and len(settle) == len(js)
            and all(map(math.isfinite, settle)) and 0 < max(settle) < ZOOM_BELOW * t_end):
        t_step = min(info["t_step"] for info in steps.values() if info)
        t_shown = max(t_step + 2.5 * (max(settle) - t_step), 0.05 * t_end)
        for ax in axes.ravel():
            ax.set_xlim(0.0, t_shown)
        heading += f"\n(transient: the first {t_shown:.3g} s of the {t_end:.3g} s run; it stays settled after)"
    fig.suptitle(heading)
    return fig


@_styled
def task_tracking(result: Any, *, rows: Sequence[int] | None = None, title: str | None = None) -> Figure:
    """End-effector position [m] and ZYZ angles [rad] against the pose reference, the task errors
    ``x̃ = x_d − x`` (position and orientation on separate axes, in readable units) and the joint
    efforts (revolute torques [N m] and prismatic forces [N] on separate axes).

    Parameters
    ----------
    result : acs.sim.Result
    rows : sequence of int, optional
        The controlled task rows (0..2 position, 3..5 ZYZ angles); default the columns the
        reference sets (``result.x_ref_mask``); none for a joint-space run.
    title : str, optional
        Figure title; see [`run_title`][acs.plotting.run_title].
    """
    s = _stride(result.t.size)
    t = result.t[s]
    if rows is None:
        mask = (np.asarray(result.x_ref_mask, dtype=bool) if result.ref_kind == "pose" else np.zeros(6, dtype=bool))
        rows = [int(r) for r in np.flatnonzero(mask)]
    rows = [int(r) for r in rows]
    bad = [r for r in rows if not 0 <= r < 6]
    if bad:
        raise InputValueError(f"rows: task rows {bad} out of range 0..5")
    n = result.tau.shape[1]
    kinds = _joint_kinds(result, n)
    rev = [j for j in range(n) if kinds[j] != "prismatic"]
    pri = [j for j in range(n) if kinds[j] == "prismatic"]
    pos_rows = [r for r in rows if r < 3]
    ori_rows = [r for r in rows if r >= 3]
    # rows: the pose; its errors (the norm on a log axis when the orientation is free); the efforts
    # (the joint positions beside them when every joint is of one kind)
    layout = [["pos", "ori"], ["pos_err", "ori_err" if ori_rows else "err_norm"],
              ["tau_rev", "tau_pri"] if rev and pri else ["tau_rev" if rev else "tau_pri", "q"]]
    fig = Figure(figsize=(13, 9.5), layout="constrained")
    ax = fig.subplot_mosaic(layout, sharex=True)  # type: ignore[arg-type]  # the stub's HashableList is invariant
    names = ("x", "y", "z", "φ", "ϑ", "ψ")
    for key, cols, unit, what in (("pos", range(0, 3), "m", "position"), ("ori", range(3, 6), "rad", "ZYZ angles")):
        a = ax[key]
        controlled = [c for c in cols if c in rows]
        for k, c in enumerate(cols):
            style = UNDER_STYLE if c in controlled else dict(linewidth=1.6)
            a.plot(t, result.x[s, c], color=COLORS[k], label=names[c], **style)
        for k, c in enumerate(cols):
            if c in controlled:
                a.plot(t, result.x_ref[s, c], color=COLORS[k], linestyle="--", linewidth=1.3, zorder=3,
                       label=f"{names[c]}_d")
        a.set_ylabel(f"{what} [{unit}]")
        a.set_title(f"end-effector {what}" + (" (dashed: reference)" if controlled else " (not controlled)"))
        _flat_floor(a, [result.x[s, c] for c in cols] + [result.x_ref[s, c] for c in controlled])
        _legend(a, outside=True, ncol=2 if len(controlled) else 1)
    x_err = _wrap(result.x_ref[s][:, rows] - result.x[s][:, rows], rows) if rows else np.zeros((t.size, 0))
    for key, sub, unit, what in (("pos_err", pos_rows, "m", "position"), ("ori_err", ori_rows, "rad", "orientation")):
        if key not in ax:
            continue
        a = ax[key]
        if sub:
            errs = [x_err[:, rows.index(r)] for r in sub]
            shown = _plot_error(a, t, errs, [f"x̃_{names[r]}" for r in sub], [COLORS[r % 3] for r in sub], unit,
                                symbol="x̃")
            _legend(a, outside=True)
        else:
            shown = unit
            a.text(0.5, 0.5, f"{what} not controlled", ha="center", va="center", transform=a.transAxes, color="0.4")
        a.set_ylabel(f"{what} error [{shown}]")
        a.set_title(f"{what} error x̃ = x_d − x")
    if "err_norm" in ax:
        a = ax["err_norm"]
        if pos_rows:
            norm = np.linalg.norm(x_err[:, [rows.index(r) for r in pos_rows]], axis=1)
            a.semilogy(t, np.maximum(norm, 1e-16), color="0.2", label="‖x̃_p‖")
            pos = norm[norm > 0]
            if pos.size:  # eight decades below the peak at most (a zero start would stretch it to 1e-16)
                a.set_ylim(bottom=max(float(pos.min()), 1e-8 * float(pos.max())) / 2)
            a.set_ylabel("‖x̃_p‖ [m] (log)")
            a.set_title("position error norm (log scale)")
            a.grid(True, which="minor", alpha=0.15)
        else:
            a.text(0.5, 0.5, "position not controlled", ha="center", va="center", transform=a.transAxes, color="0.4")
    if "q" in ax:
        a = ax["q"]
        pu = _joint_units(result, n)
        for j in range(n):
            a.plot(t, result.q[s, j], color=COLORS[j % len(COLORS)], label=f"q{j + 1}")
        a.set_ylabel(f"q [{', '.join(sorted({u[0] for u in pu}, reverse=True))}]")
        a.set_title("joint positions")
        _flat_floor(a, [result.q[s]])
        _legend(a, outside=True)
    for key, js, unit, what in (("tau_rev", rev, "N m", "joint torques"),
                                ("tau_pri", pri, "N", "joint forces (prismatic)")):
        if key not in ax:
            continue
        a = ax[key]
        for j in js:
            a.plot(t, result.tau[s, j], color=COLORS[j % len(COLORS)], drawstyle="steps-post", label=f"τ{j + 1}")
        a.set_ylabel(f"τ [{unit}]")
        a.set_title(what)
        _flat_floor(a, [result.tau[s, j] for j in js])
        _legend(a, outside=True)
    for a in ax.values():
        a.grid(True, alpha=0.3)
    for a in {id(v): v for v in ax.values()}.values():
        spec = a.get_subplotspec()
        if spec is not None and spec.is_last_row():
            a.set_xlabel("t [s]")
    fig.suptitle(_title(result, "Task-space tracking", title))
    return fig


def _nonzero(cols: Sequence[NDArray], floor: float = 1e-9) -> list[bool]:
    return [_peak(c) > floor for c in cols]


@_styled
def wrench(result: Any, *, robot: Any = None, title: str | None = None) -> Figure:
    """The environment's wrench on the end effector (world axes): force [N], moment [N m]; with
    ``robot`` also the joint torques ``τ_ext = Jᵀ h`` it causes [N m, N for prismatic joints].

    The desired force (``result.force_ref``) is drawn dashed where it is non-zero. Components that
    are identically zero (below 1e-9) are not drawn but named on the axes; the moment axes are left
    out when the whole moment is zero (a point contact).
    """
    s = _stride(result.t.size)
    t = result.t[s]
    W = result.wrench[s]
    FR = result.force_ref[s]
    labels = ("f_x", "f_y", "f_z", "m_x", "m_y", "m_z")
    live = [a or b for a, b in zip(_nonzero([W[:, c] for c in range(6)]), _nonzero([FR[:, c] for c in range(6)]))]
    groups = [(range(0, 3), "N", "contact force")]
    if any(live[3:]):
        groups.append((range(3, 6), "N m", "contact moment"))
    rows = len(groups) + (1 if robot is not None else 0)
    fig = Figure(figsize=(12, 2.9 * rows + 0.8), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax, (cols, unit, what) in zip(axes, groups):
        zero = [labels[c] for c in cols if not live[c]]
        for c in cols:
            if not live[c]:
                continue
            k = c % 3
            drawn_ref = np.any(FR[:, c] != 0)
            ax.plot(t, W[:, c], color=COLORS[k], label=labels[c], **(UNDER_STYLE if drawn_ref else {}))
            if drawn_ref:
                ax.plot(t, FR[:, c], color=COLORS[k], linestyle="--", linewidth=1.3, zorder=3,
                        label=f"{labels[c]} desired")
        ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
        note = ""
        if zero:
            note = f"  ({' = '.join(zero)} ≡ 0)" if len(zero) < 3 else "  (≡ 0: no contact)"
        if len(groups) == 1 and not any(live[3:]):
            note += "; contact moment ≡ 0"
        ax.set_ylabel(f"{what} [{unit}]")
        ax.set_title(f"{what} of the environment on the end effector (world axes){note}")
        _flat_floor(ax, [W[:, c] for c in cols] + [FR[:, c] for c in cols], min_span=1.0)
        _legend(ax, outside=True)
        ax.grid(True, alpha=0.3)
    if robot is not None:
        a = axes[-1]
        tau_ext = joint_wrench_torques(robot, result.q[s], W)
        units = _joint_units(result, tau_ext.shape[1])
        for j in range(tau_ext.shape[1]):
            a.plot(t, tau_ext[:, j], color=COLORS[j % len(COLORS)], label=f"J{j + 1} [{units[j][2]}]")
        used = sorted({u[2] for u in units}, reverse=True)
        a.set_ylabel(f"τ_ext = Jᵀ h [{', '.join(used)}]")
        a.set_title("joint torques of the contact wrench")
        _flat_floor(a, [tau_ext], min_span=1.0)
        _legend(a, outside=True)
        a.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(result, "Interaction wrench", title))
    return fig


@_styled
def parameters(t: ArrayLike, theta_hat: ArrayLike, theta_true: ArrayLike | None = None,
               names: Sequence[str] | None = None, *, units: Sequence[str] | None = None,
               title: str = "Parameter estimates", xlabel: str = "t [s]") -> Figure:
    """Estimated parameters ``θ̂`` (N, p) against time, with the true values dashed.

    Parameters
    ----------
    t : (N,)
        Time [s] (or any abscissa; set ``xlabel``).
    theta_hat : (N, p)
        Estimates.
    theta_true : (p,), optional
        True values.
    names, units : sequences of p str, optional
        Parameter names and units (``"kg m²"``); the unit goes into the y-label.
    title : str
        Figure title; see [`run_title`][acs.plotting.run_title].
    """
    t = np.asarray(t, dtype=float)
    th = np.asarray(theta_hat, dtype=float)
    if th.ndim == 1:
        th = th[:, None]
    if th.shape[0] != t.size:
        raise DimensionError(f"theta_hat: expected {t.size} rows (one per time), got shape {th.shape}")
    p = th.shape[1]
    true = None if theta_true is None else np.asarray(theta_true, dtype=float).reshape(-1)
    if true is not None and true.size != p:
        raise DimensionError(f"theta_true: expected {p} values, got {true.size}")
    names = list(names) if names is not None else [f"θ{i + 1}" for i in range(p)]
    units = list(units) if units is not None else [""] * p
    if len(names) != p or len(units) != p:
        raise DimensionError(f"names and units: expected {p} each, got {len(names)} and {len(units)}")
    cols = 1 if p <= 4 else 2
    rows = int(np.ceil(p / cols))
    fig = Figure(figsize=(6.5 * cols, 2.3 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    s = _stride(t.size)
    for i in range(p):
        ax = axes[i]
        ax.plot(t[s], th[s, i], color=COLORS[i % len(COLORS)], linewidth=1.6, label=f"{names[i]} estimate θ̂")
        ys = [th[s, i]]
        if true is not None:
            ax.axhline(true[i], label=f"true {names[i]} = {true[i]:.4g}", **REF_STYLE)
            ys.append(np.array([true[i]]))
        unit = f" [{units[i]}]" if units[i] else ""
        ax.set_ylabel(f"{names[i]}{unit}")
        if np.ptp(th[:, i]) <= 1e-12 * max(1.0, _peak(th[:, i])):
            ax.text(0.02, 0.5, "θ̂ unchanged: the reference does not excite it", transform=ax.transAxes,
                    ha="left", va="center", fontsize="small", color="0.3")
        _flat_floor(ax, ys, min_span=1e-6)
        _legend(ax)
        ax.grid(True, alpha=0.3)
    for ax in axes[p:]:
        ax.set_visible(False)
    _bottom_tick_labels(axes, p, cols, xlabel)
    fig.suptitle(title)
    return fig


def _bottom_tick_labels(axes: NDArray, p: int, cols: int, xlabel: str) -> None:
    """x-label and tick labels on the lowest visible axes of each column (a grid's unused cells hidden)."""
    for c in range(cols):
        idx = [i for i in range(c, p, cols)]
        if idx:
            ax = axes[idx[-1]]
            ax.set_xlabel(xlabel)
            ax.tick_params(axis="x", labelbottom=True)


_QUANTITIES = {
    "q": ("q", "position", 0),
    "v": ("v", "velocity", 1),
    "error": ("e", "error q_d − q", 0),
    "tau": ("τ", "torque", 2),
}


@_styled
def _references(results: Sequence[Any], longest: Any, quantity: str, j: int,
                labels: Sequence[str]) -> list[tuple[Any, str, str | None]]:
    """Which references ``compare`` draws for column ``j``: one (black, from the longest run) when the
    runs share it, else each run's own in the run's colour (e.g. a step beside a quintic)."""
    def shown(res: Any) -> bool:
        if quantity == "x":
            return res.ref_kind == "pose" and bool(res.x_ref_mask[j])
        return res.ref_kind == "joint"

    def ref_of(res: Any) -> NDArray:
        return {"q": res.q_ref, "v": res.v_ref, "x": res.x_ref}[quantity][:, j]

    runs = [(i, r) for i, r in enumerate(results) if shown(r)]
    if not runs:
        return []

    def same(a: Any, b: Any) -> bool:
        ra, rb = ref_of(a), ref_of(b)
        k = min(ra.size, rb.size)
        return bool(np.allclose(ra[:k], rb[:k], rtol=0, atol=1e-12 * max(1.0, _peak(ra))))

    groups: list[list[int]] = []  # runs sharing one reference
    for i, r in runs:
        for g in groups:
            if same(results[g[0]], r):
                g.append(i)
                break
        else:
            groups.append([i])
    if len(groups) == 1:
        return [(longest if shown(longest) else runs[0][1], "reference", None)]
    out: list[tuple[Any, str, str | None]] = []
    for g in groups:
        owner = max((results[i] for i in g), key=lambda r: r.t.size)
        out.append((owner, "reference of " + ", ".join(labels[i] for i in g), COLORS[g[0] % len(COLORS)]))
    return out


def compare(results: Sequence[Any], labels: Sequence[str], *, quantity: str = "q", joints: Sequence[int] | None = None,
            reference: bool = True, difference: bool | None = None, title: str | None = None) -> Figure:
    """Several runs overlaid, one subplot per joint.

    Parameters
    ----------
    results : sequence of acs.sim.Result
        Runs of the same robot.
    labels : sequence of str
        Legend entries, one per run.
    quantity : {"q", "v", "error", "tau", "x"}
        What to overlay (``x``: the end-effector position, three subplots). Errors are drawn in
        the SI-prefixed unit of the largest one.
    reference : bool
        Draw the reference (``q_d``, or ``x_d`` for ``x``) dashed: black from the longest run when the
        runs share it (so it spans the whole time axis when their horizons differ), else each run's
        own in the run's colour.
    difference : bool, optional
        Add a column with the second run minus the first, in readable units (two runs that
        overlay each other differ visibly there). Default: on for two runs on the same time grid.
    title : str, optional
        Figure title; see [`run_title`][acs.plotting.run_title].
    """
    if len(results) == 0 or len(results) != len(labels):
        raise InputValueError(f"compare: need as many labels as results (got {len(results)} and {len(labels)})")
    if quantity not in (*_QUANTITIES, "x"):
        raise InputValueError(f"quantity: expected one of {sorted([*_QUANTITIES, 'x'])}, got {quantity!r}")
    first = results[0]
    longest = max(results, key=lambda r: float(r.t[-1]) if r.t.size else 0.0)
    if quantity == "x":
        js, names = [0, 1, 2], ["x", "y", "z"]
        unit_of = lambda _j: "m"  # noqa: E731
    else:
        n = first.q.shape[1]
        for r in results:
            if r.q.shape[1] != n:
                raise DimensionError("compare: the runs have different numbers of joints")
        js = _joints(joints, n)
        units = _joint_units(first, n)
        sym, _, ui = _QUANTITIES[quantity]
        names = [f"{sym}{j + 1}" for j in js]
        unit_of = lambda j: units[j][ui]  # noqa: E731
    same_grid = len(results) == 2 and results[0].t.shape == results[1].t.shape \
        and bool(np.array_equal(results[0].t, results[1].t))
    if difference is None:
        difference = same_grid
    elif difference and not same_grid:
        raise InputValueError("compare: difference=True needs two runs on the same time grid")
    if difference:
        cols, rows = 2, len(js)
        fig = Figure(figsize=(13, 2.3 * rows + 1.0), layout="constrained")
        grid = fig.subplots(rows, 2, sharex=True, squeeze=False)
        axes, diff_axes = grid[:, 0], grid[:, 1]
    else:
        cols = 1 if len(js) <= 3 else 2
        rows = int(np.ceil(len(js) / cols))
        fig = Figure(figsize=(6.8 * cols, 2.4 * rows + 1.0), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    log_error = False
    if quantity == "error":  # runs whose errors differ by > 100×: |e| on a log axis, or the small ones vanish
        for j in js:
            peaks = [_peak(r.q_ref[:, j] - r.q[:, j]) for r in results]
            small = min((p for p in peaks if p > 0), default=0.0)
            log_error = log_error or (small > 0 and max(peaks) > 100 * small)
    common: dict[str, float] = {}  # one error unit per base unit in the figure
    if quantity == "error":
        for j in js:
            peaks = [_peak(r.q_ref[:, j] - r.q[:, j]) for r in results]
            common[unit_of(j)] = max([common.get(unit_of(j), 0.0)] + peaks)
    for k, j in enumerate(js):
        ax = axes[k]
        ys, ts = [], []
        for res in results:
            s = _stride(res.t.size)
            ts.append(res.t[s])
            if quantity == "x":
                ys.append(res.x[s, j])
            elif quantity == "error":
                ys.append(res.q_ref[s, j] - res.q[s, j])
            else:
                ys.append(getattr(res, quantity)[s, j])
        unit = unit_of(j)
        peak = max(_peak(y) for y in ys)
        if log_error:
            factor = 1.0
            floor = max(1e-10 * peak, 1e-300)
            for i, (tt, y, lab) in enumerate(zip(ts, ys, labels)):
                ax.semilogy(tt, np.maximum(np.abs(y), floor), color=COLORS[i % len(COLORS)], label=lab)
            lowest = min((_peak(y) for y in ys if _peak(y) > 0), default=peak)
            ax.set_ylim(bottom=max(floor, 1e-3 * lowest))  # each run's top three decades in view
            ax.grid(True, which="minor", alpha=0.15)
        else:
            factor, unit = error_scale(common[unit], unit) if quantity == "error" else (1.0, unit)
            for i, (tt, y, lab) in enumerate(zip(ts, ys, labels)):
                style = {"drawstyle": "steps-post"} if quantity == "tau" else {}
                ax.plot(tt, y * factor, color=COLORS[i % len(COLORS)], linewidth=1.6, label=lab, **style)
        if quantity == "error" and not log_error:
            ax.axhline(0.0, color="0.6", linewidth=0.6, zorder=0)
        if reference and quantity in ("q", "v", "x"):
            for res, lab, color in _references(results, longest, quantity, j, labels):
                s = _stride(res.t.size)
                ref = {"q": res.q_ref, "v": res.v_ref, "x": res.x_ref}[quantity]
                ref_style: dict[str, Any] = (REF_STYLE if color is None
                                             else {**REF_STYLE, "color": color, "linewidth": 1.2})
                ax.plot(res.t[s], ref[s, j], label=lab, **ref_style)
                ys.append(ref[s, j])
        if log_error:
            ax.set_ylabel(f"|{names[k]}| [{unit}] (log)")
        else:
            _flat_floor(ax, [y * factor for y in ys], min_span=2.0 if quantity == "error" and peak < ROUNDOFF else 0.0)
            ax.set_ylabel(f"{names[k]} [{unit}]")
        ax.grid(True, alpha=0.3)
        if k == 0 and (difference or cols == 1):
            _legend(ax, outside=len(labels) > 2 or None)
        elif k == 0:  # two columns of joints: one legend below them, not in the gap between the columns
            handles, names_ = ax.get_legend_handles_labels()
            fig.legend(handles, names_, loc="outside lower center", ncol=min(len(handles), 5), fontsize="small",
                       frameon=False)
        if difference:
            base = unit_of(j)
            s = _stride(results[0].t.size)
            d = ys[1] - ys[0]
            da = diff_axes[k]
            shown = _plot_error(da, results[0].t[s], [d], [f"{labels[1]} − {labels[0]}"], [COLORS[2]], base,
                                symbol="Δ")
            da.set_ylabel(f"Δ{names[k]} [{shown}]")
            da.grid(True, alpha=0.3)
            if k == 0:
                da.set_title(f"difference: {labels[1]} − {labels[0]}")
                axes[0].set_title("overlay")
    if difference:
        axes[-1].set_xlabel("t [s]")
        diff_axes[-1].set_xlabel("t [s]")
    else:
        for ax in axes[len(js):]:
            ax.set_visible(False)
        _bottom_tick_labels(axes, len(js), cols, "t [s]")
    what = "end-effector position" if quantity == "x" else _QUANTITIES[quantity][1]
    if log_error:
        what = "|error q_d − q|, log scale: the runs differ by over 100×"
    fig.suptitle(f"{title} ({what})" if title else f"Comparison of {what}: " + " vs ".join(labels))
    return fig


#: units of the inertial symbols in base-parameter names (seed 001's notation)
_PARAM_UNITS = (("I", "kg m²"), ("m[xyz]", "kg m"), ("m", "kg"), ("f[vc]?|F", "N m s"))


def base_parameter_unit(name: str) -> str:
    """The unit of a base parameter named like ``"β2 = Izz1 + 0.8 mx2 + Izz2"`` (from its first term):
    ``I…`` → kg m², ``mx…`` → kg m, ``m…`` → kg; ``""`` when not recognised."""
    expr = name.split("=", 1)[-1].strip()
    term = re.sub(r"^[-+]?\s*[0-9.eE]*\s*\*?\s*", "", expr)
    for pattern, unit in _PARAM_UNITS:
        if re.match(pattern + r"(?![a-wA-Z])", term) if pattern != "m" else re.match(r"m\d", term):
            return unit
    return ""


def _log_count_axis(ax: Any, counts: NDArray) -> None:
    """A log x-axis labelled at the sample counts as plain integers (no overlapping minor labels)."""
    ax.set_xscale("log")
    ticks = np.unique(counts)
    if ticks.size > 8:
        ticks = ticks[np.unique(np.round(np.linspace(0, ticks.size - 1, 8)).astype(int))]
    ax.xaxis.set_major_locator(FixedLocator(ticks.tolist()))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:,.0f}".replace(",", " ")))
    ax.xaxis.set_minor_formatter(NullFormatter())


@_styled
def identification_estimates(counts: ArrayLike, beta: ArrayLike, beta_true: ArrayLike, names: Sequence[str], *,
                             std: ArrayLike | None = None, units: Sequence[str] | None = None,
                             title: str = "Base-parameter estimates vs number of samples") -> Figure:
    """Seed 001's Figure 3: each estimated base parameter against the number of samples N
    (log axis), the true value dashed, ±2σ band when ``std`` is given.

    ``units`` (one per parameter) default to [`base_parameter_unit`][acs.plotting.base_parameter_unit] of each name."""
    counts = np.asarray(counts, dtype=float)
    beta = np.asarray(beta, dtype=float)
    true = np.asarray(beta_true, dtype=float)
    if beta.shape != (counts.size, true.size):
        raise DimensionError(f"beta: expected shape ({counts.size}, {true.size}), got {beta.shape}")
    p = true.size
    if len(names) != p:
        raise DimensionError(f"names: expected {p}, got {len(names)}")
    units = [base_parameter_unit(nm) for nm in names] if units is None else list(units)
    cols = 3 if p > 6 else 2 if p > 2 else 1
    rows = int(np.ceil(p / cols))
    # many small axes: fixed margins (constrained layout costs seconds for 36 axes)
    wrapped = [textwrap.fill(nm, 46, subsequent_indent="   ") for nm in names]
    lines = max(w.count("\n") + 1 for w in wrapped)
    height = (2.0 + 0.17 * lines) * rows + 1.0
    fig = Figure(figsize=(4.8 * cols, height))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.65 / height, top=1 - (0.75 + 0.17 * lines) / height,
                        hspace=0.45 + 0.12 * lines, wspace=0.32)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    sd = None if std is None else np.asarray(std, dtype=float)
    for i in range(p):
        ax = axes[i]
        c = COLORS[i % len(COLORS)]
        ax.plot(counts, beta[:, i], "o-", color=c, markersize=3, label="estimate β̂")
        if sd is not None:
            ax.fill_between(counts, beta[:, i] - 2 * sd[:, i], beta[:, i] + 2 * sd[:, i], color=c, alpha=0.2,
                            label="±2σ")
        ax.axhline(true[i], label="true β", **REF_STYLE)
        _log_count_axis(ax, counts)
        ax.set_title(wrapped[i], fontsize="small" if len(names[i]) < 30 else "x-small")
        if units[i]:
            ax.set_ylabel(f"[{units[i]}]", fontsize="small")
        ax.grid(True, alpha=0.3, which="both")
        if i == 0:
            ax.legend(loc="best", fontsize="x-small")
    for ax in axes[p:]:
        ax.set_visible(False)
    _bottom_tick_labels(axes, p, cols, "number of samples N")
    fig.suptitle(title)
    return fig


@_styled
def identification_error(counts: ArrayLike, error: ArrayLike, *, slope: float | None = None,
                         labels: Sequence[str] | None = None,
                         title: str = "Relative estimation error vs number of samples") -> Figure:
    """Seed 001's Figure 4: ``‖β̂ − β‖ / ‖β‖`` against N on log–log axes, with the ``1/√N`` line.

    ``error`` may be (M,) or (K, M) for K curves (``labels``)."""
    counts = np.asarray(counts, dtype=float)
    err = np.atleast_2d(np.asarray(error, dtype=float))
    if err.shape[1] != counts.size:
        raise DimensionError(f"error: expected {counts.size} values per curve, got shape {err.shape}")
    labels = list(labels) if labels is not None else ["relative error"] * err.shape[0]
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.subplots()
    for k in range(err.shape[0]):
        ax.loglog(counts, err[k], "o-", color=COLORS[k % len(COLORS)], label=labels[k])
    ref = err[0, 0] * np.sqrt(counts[0] / counts)
    ax.loglog(counts, ref, label="∝ 1/√N (from the first point)", **REF_STYLE)
    _log_count_axis(ax, counts)
    ax.set_xlabel("number of samples N")
    ax.set_ylabel("‖β̂ − β‖ / ‖β‖ [-]")
    ax.set_title(title + (f" (fitted slope {slope:.2f}, ideal −0.5)" if slope is not None else ""))
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="best")
    return fig


def save(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Write ``fig`` as a PNG at ``dpi`` (folders created) and release it; returns the path."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        path = path.with_suffix(".png")
    try:
        save_figure(fig, path, dpi=dpi)  # rendered in memory, then temp file + fsync + rename
    finally:
        import matplotlib.pyplot as plt

        if plt.fignum_exists(getattr(fig, "number", -1)):
            plt.close(fig)
        fig.clear()
    return path


@_styled
def arm_picture(robot: Any, q: ArrayLike | None = None, *, title: str | None = None) -> Figure:
    """The arm at ``q`` (default: its ``home`` pose, else the neutral one) as a 3-D stick drawing.

    Every joint and fixed frame of the model is joined to its parent frame by a segment, so a DH
    arm's offsets ``a`` and ``d`` show as elbows; joints are dots (squares for prismatic ones),
    the end-effector frame is drawn with its x (red), y (green) and z (blue) axes. Two views:
    an oblique one and the side view (the vertical plane through the end effector). Lengths in metres.
    """
    if q is None:
        q = robot.home()
    q = as_vector(q, robot.nq, "q")
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    kinds = {pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT}
    segments = []
    for fid, frame in enumerate(model.frames):
        if frame.type in kinds and fid != 0:
            a = data.oMf[frame.parentFrame].translation
            b = data.oMf[fid].translation
            if np.linalg.norm(b - a) > 1e-9:
                segments.append((a, b))
    ee = data.oMf[robot.ee_frame_id]
    pts = np.array([p for seg in segments for p in seg] + [ee.translation, np.zeros(3)])
    span = float(np.max(np.ptp(pts, axis=0))) or 1.0
    axis_len = 0.15 * span
    joints = [(data.oMi[j].translation, model.joints[j].shortname()) for j in range(1, model.njoints)]
    # the side view looks at the vertical plane through the end effector's azimuth
    horizontal = ee.translation[:2]
    u = np.append(horizontal / np.linalg.norm(horizontal), 0.0) if np.linalg.norm(horizontal) > 1e-6 \
        else np.array([1.0, 0.0, 0.0])

    def side(p: NDArray[np.float64]) -> tuple[float, float]:
        return float(p @ u), float(p[2])

    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    for a, b in segments:
        ax3.plot(*zip(a, b), color="0.35", linewidth=4, solid_capstyle="round")
        ax2.plot(*zip(side(a), side(b)), color="0.35", linewidth=4, solid_capstyle="round")
    for p, kind in joints:
        marker = "s" if "P" in kind else "o"
        ax3.scatter(*p, s=45, marker=marker, color="tab:orange", edgecolor="k", zorder=5, depthshade=False)
        ax2.scatter(*side(p), s=45, marker=marker, color="tab:orange", edgecolor="k", zorder=5)
    for k, color in enumerate(("tab:red", "tab:green", "tab:blue")):
        tip = ee.translation + axis_len * ee.rotation[:, k]
        ax3.plot(*zip(ee.translation, tip), color=color, linewidth=2)
        ax2.plot(*zip(side(ee.translation), side(tip)), color=color, linewidth=2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, 0.55 * span
    ax3.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
            zlim=(min(0.0, lo[2]), min(0.0, lo[2]) + 2 * half), xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=22, azim=-55)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set(xlabel="r [m] (horizontal, towards the end effector)", ylabel="z [m]", title="side view")
    ax2.grid(True, alpha=0.3)
    qtext = ", ".join(f"{v:.3g}" for v in q)
    fig.suptitle(title or f"{robot.name} at q = ({qtext})")
    return fig


def pole_map(poles: Sequence[tuple[str, ArrayLike]], *, title: str = "closed-loop poles") -> Figure:
    """Continuous closed-loop poles [1/s] in the complex plane, one marker per ``(label, poles)``
    (e.g. the loops of ``acs linear``, [`acs.linear.Linearization.poles`][acs.linear.Linearization.poles])."""
    fig = Figure(figsize=(7.5, 5.2), layout="constrained")
    ax = fig.subplots()
    markers = "oxs^vD+*"
    for k, (label, p) in enumerate(poles):
        p = np.asarray(p, dtype=complex)
        ax.plot(p.real, p.imag, markers[k % len(markers)], label=label, markersize=7, fillstyle="none")
    ax.axvline(0, color="k", linewidth=0.8)
    ax.axhline(0, color="k", linewidth=0.5, alpha=0.5)
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [rad/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title)
    return fig


def joint_loops_bode(loops: Sequence[Any], *, dt: float = 1e-3, title: str = "independent joint loops") -> Figure:
    """Bode plots of the joint loops ``L_i = C_i P_i`` ([`acs.linear.JointLoop`][acs.linear.JointLoop]): solid the
    continuous ``loop``, dashed the sampled ``loop_d`` (ZOH at ``dt`` [s]), from 1 rad/s to the
    Nyquist frequency π/dt; magnitude [dB], phase [°]."""
    import control as ct  # python-control: only the linear analysis needs it

    def response(sys: Any) -> tuple[NDArray, NDArray]:
        c = ct.frequency_response(sys, w).complex.ravel()
        return 20 * np.log10(np.abs(c)), np.degrees(np.unwrap(np.angle(c)))

    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    w = np.logspace(0, math.log10(math.pi / dt) - 1e-3, 500)
    for L in loops:
        mag, ph = response(L.loop)
        line, = ax_m.semilogx(w, mag, label=f"J{L.joint}")
        ax_p.semilogx(w, ph, color=line.get_color())
        if L.loop_d is not None:
            mag, ph = response(L.loop_d)
            ax_m.semilogx(w, mag, "--", color=line.get_color(), linewidth=0.9)
            ax_p.semilogx(w, ph, "--", color=line.get_color(), linewidth=0.9)
    ax_m.axhline(0, color="k", linewidth=0.8)
    ax_p.axhline(-180, color="k", linewidth=0.8)
    ax_m.set_ylabel("|L(jω)| [dB]")
    ax_p.set_ylabel("∠L(jω) [°]")
    ax_p.set_xlabel("ω [rad/s]")
    for a in (ax_m, ax_p):
        a.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small", ncol=3, title=f"solid: continuous, dashed: sampled (ZOH, {dt * 1e3:g} ms)")
    fig.suptitle(title)
    return fig


def pole_spread(spread: dict[str, Any], *, title: str = "closed-loop poles over random configurations") -> Figure:
    """The pole spread of [`acs.linear.pole_spread`][acs.linear.pole_spread]: left the decoupled joint model with the
    gains fixed at the design configuration, right the full linearization with the gains updated;
    the design's double pole −ωn starred. Axes Re λ [1/s], Im λ [rad/s]."""
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    panels = [("fixed", "gains fixed at q_f", "C0", "decoupled joint model, gains designed at q_f"),
              ("coupled", "gains updated, coupled arm", "C2", "full linearization, gains updated at q (the design)")]
    for ax, (key, label, color, sub) in zip(fig.subplots(1, 2), panels, strict=True):
        p = np.asarray(spread["poles"][key], dtype=complex)
        ax.plot(p.real, p.imag, ".", alpha=0.5, color=color, label=label)
        ax.plot([-spread["wn"]], [0], "k*", markersize=12, label="design: −ωn (double)")
        ax.set_xlabel("Re λ [1/s]")
        ax.set_ylabel("Im λ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        ax.set_title(sub, fontsize="medium")
    fig.suptitle(title)
    return fig


def double_integrator(t: ArrayLike, e_sim: ArrayLike, e_cont: ArrayLike, e_zoh: ArrayLike, *,
                      title: str = "Inverse dynamics = double integrators",
                      units: Sequence[str] | None = None) -> Figure:
    """Simulated joint error beside the continuous and the sampled double integrators (seed 000
    Fig. 13's check of inverse dynamics): e(t) per joint on top, the two differences below (log).

    Parameters
    ----------
    t : (N,) array_like
        Times [s].
    e_sim, e_cont, e_zoh : (N, n) array_like
        Simulated error, ``ë + Kd ė + Kp e = 0`` (continuous) and its zero-order-hold samples [rad or m].
    units : sequence of str, optional
        Unit per joint (``"rad"`` or ``"m"``; all ``"rad"`` by default).
    """
    t = np.asarray(t, dtype=float)
    e_sim, e_cont, e_zoh = (np.asarray(e, dtype=float) for e in (e_sim, e_cont, e_zoh))
    n = e_sim.shape[1]
    units = list(units) if units is not None else ["rad"] * n
    fig = Figure(figsize=(max(9.0, 3.4 * n), 5.6), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False, sharex=True)
    for i in range(n):
        axes[0, i].plot(t, e_sim[:, i], linewidth=2.2, alpha=0.55, label="simulated")
        axes[0, i].plot(t, e_cont[:, i], "k--", linewidth=1.1, label="ë + Kd ė + Kp e = 0")
        d_cont = np.abs(e_sim[:, i] - e_cont[:, i])
        d_zoh = np.abs(e_sim[:, i] - e_zoh[:, i])
        axes[1, i].semilogy(t, np.maximum(d_cont, 1e-16), label="vs continuous")
        axes[1, i].semilogy(t, np.maximum(d_zoh, 1e-16), label="vs sampled (ZOH)")
        top = max(float(d_cont.max()), float(d_zoh.max()), 1e-15)
        axes[1, i].set_ylim(bottom=max(1e-16, 1e-9 * top))  # the zero at t = 0 would stretch it to 1e-16
        axes[0, i].set_title(f"joint {i + 1}")
        axes[0, i].set_ylabel(f"e{i + 1} = q_d − q [{units[i]}]")
        axes[1, i].set_ylabel(f"|difference| [{units[i]}]")
        axes[1, i].set_xlabel("t [s]")
        for a in axes[:, i]:
            a.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[1, 0].legend(fontsize="small")
    fig.suptitle(title)
    return fig


def linear_analysis(an: Any) -> dict[str, Figure]:
    """The figures of an [`acs.linear.Analysis`][acs.linear.Analysis], keyed by file stem and titled
    ``"<experiment> (<robot>): …"``: ``linear_poles`` (the [`pole_map`][acs.plotting.pole_map] of its cases); with joint
    loops ``linear_bode`` ([`joint_loops_bode`][acs.plotting.joint_loops_bode] at the sampled loops' dt, 1 ms without
    them);
    with a pole spread ``linear_pole_spread`` ([`pole_spread`][acs.plotting.pole_spread])."""
    head = f"{an.experiment} ({an.robot})"
    figs = {"linear_poles": pole_map([(c.label, c.lin.poles) for c in an.cases],
                                     title=f"{head}: closed-loop poles at the equilibrium")}
    if an.loops:
        sampled = an.loops[0].loop_d
        figs["linear_bode"] = joint_loops_bode(
            an.loops, dt=1e-3 if sampled is None else float(sampled.dt),
            title=f"{head}: independent joint loops L_i = K_i (Kp_i + Kv_i s) / (J_eff,i s²)")
    if an.spread:
        figs["linear_pole_spread"] = pole_spread(
            an.spread, title=f"{head}: closed-loop poles over {an.spread['samples']} random configurations")
    return figs
