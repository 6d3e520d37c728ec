"""Matplotlib figures of simulation results, shaped like the reports' figures.

Every function *returns* a :class:`matplotlib.figure.Figure` built without pyplot (no global
figure registry, nothing is ever shown); :func:`save` writes it as a PNG. Time is on the
horizontal axis in seconds; joint quantities carry rad (revolute) or m (prismatic) units.

- :func:`joint_tracking` — per joint: ``q`` and ``q_d``, the error ``q_d − q``, the torque ``τ``.
- :func:`task_tracking` — end-effector position and ZYZ orientation against the reference, errors.
- :func:`wrench` — the environment's force and moment on the end effector (and ``τ_ext = Jᵀ h``
  per joint when the robot is given).
- :func:`parameters` — estimated parameters ``θ̂(t)`` against the true ``θ`` (adaptive control).
- :func:`compare` — several runs overlaid (e.g. PD + g(q) against PD + g(q_d)).
- :func:`identification_estimates`, :func:`identification_error` — seed 001's Figures 3–4.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from .errors import DimensionError, InputValueError

#: longest series drawn; longer logs are decimated (every k-th sample) for speed and file size
MAX_POINTS = 4000
REF_STYLE = dict(color="k", linestyle="--", linewidth=1.0)
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink")


def _stride(N: int) -> slice:
    return slice(None, None, max(1, int(np.ceil(N / MAX_POINTS))))


def _joint_units(result: Any, n: int) -> list[tuple[str, str, str]]:
    """(position, velocity, effort) units per joint from ``result.meta['joint_types']``."""
    types = list(getattr(result, "meta", {}).get("joint_types", []) or [])
    out = []
    for i in range(n):
        kind = types[i] if i < len(types) else "revolute"
        out.append(("m", "m/s", "N") if kind == "prismatic" else ("rad", "rad/s", "N m"))
    return out


def _title(result: Any, what: str, title: str | None) -> str:
    if title:
        return title
    meta = getattr(result, "meta", {}) or {}
    parts = [p for p in (meta.get("name"), getattr(result, "robot_name", ""), meta.get("controller")) if p]
    head = " · ".join(str(p) for p in parts)
    status = getattr(result, "status", "ok")
    tail = "" if status == "ok" else f"  [{status} at t = {result.fail_time:.3f} s]"
    return f"{what}: {head}{tail}" if head else f"{what}{tail}"


def _joints(joints: Sequence[int] | None, n: int) -> list[int]:
    if joints is None:
        return list(range(n))
    js = [int(j) for j in joints]
    bad = [j for j in js if not 0 <= j < n]
    if bad:
        raise InputValueError(f"joints: indices {bad} out of range 0..{n - 1}")
    return js


def joint_tracking(result: Any, *, joints: Sequence[int] | None = None, title: str | None = None) -> Figure:
    """Per joint (one row each): ``q`` and ``q_d``, the error ``e = q_d − q``, the torque ``τ``.

    Parameters
    ----------
    result : acs.sim.Result
    joints : sequence of int, optional
        Joint indices (0-based) to draw; default all.
    title : str, optional
        Figure title (default: run name, robot and controller).
    """
    n = result.q.shape[1]
    js = _joints(joints, n)
    units = _joint_units(result, n)
    s = _stride(result.t.size)
    t = result.t[s]
    fig = Figure(figsize=(13, 1.9 * len(js) + 1.0), layout="constrained")
    axes = fig.subplots(len(js), 3, sharex=True, squeeze=False)
    joint_ref = result.ref_kind == "joint"
    for row, j in enumerate(js):
        pu, _, eu = units[j]
        ax_q, ax_e, ax_t = axes[row]
        ax_q.plot(t, result.q[s, j], color=COLORS[0], label="q")
        if joint_ref:
            ax_q.plot(t, result.q_ref[s, j], label="q_d", **REF_STYLE)
            ax_e.plot(t, result.q_ref[s, j] - result.q[s, j], color=COLORS[3], label="q_d − q")
        else:
            ax_e.text(0.5, 0.5, "task-space reference\n(see task_tracking)", ha="center", va="center",
                      transform=ax_e.transAxes, color="0.4")
        ax_t.plot(t, result.tau[s, j], color=COLORS[2], drawstyle="steps-post", label="τ")
        ax_q.set_ylabel(f"J{j + 1} [{pu}]")
        ax_e.set_ylabel(f"e{j + 1} [{pu}]")
        ax_t.set_ylabel(f"τ{j + 1} [{eu}]")
        for ax in (ax_q, ax_e, ax_t):
            ax.grid(True, alpha=0.3)
        if row == 0:
            ax_q.set_title("position: measured and reference")
            ax_e.set_title("tracking error q_d − q")
            ax_t.set_title("joint torque (held over each period)")
            ax_q.legend(loc="best", fontsize="small")
            if joint_ref:
                ax_e.legend(loc="best", fontsize="small")
            ax_t.legend(loc="best", fontsize="small")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(_title(result, "Joint tracking", title))
    return fig


def task_tracking(result: Any, *, title: str | None = None) -> Figure:
    """End-effector position [m] and ZYZ angles [rad] against the pose reference, and the errors.

    Reference curves are drawn only for the columns the reference sets (``result.x_ref_mask``);
    for a joint-space run the pose is drawn alone.
    """
    s = _stride(result.t.size)
    t = result.t[s]
    mask = np.asarray(result.x_ref_mask, dtype=bool) if result.ref_kind == "pose" else np.zeros(6, dtype=bool)
    fig = Figure(figsize=(12, 7), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    groups = ((slice(0, 3), ("x", "y", "z"), "m", "position"), (slice(3, 6), ("φ", "ϑ", "ψ"), "rad", "ZYZ orientation"))
    for row, (cols, labels, unit, what) in enumerate(groups):
        ax_x, ax_e = axes[row]
        any_ref = False
        for k, (c, lab) in enumerate(zip(range(cols.start, cols.stop), labels)):
            ax_x.plot(t, result.x[s, c], color=COLORS[k], label=lab)
            if mask[c]:
                any_ref = True
                ax_x.plot(t, result.x_ref[s, c], color=COLORS[k], linestyle="--", linewidth=1.0, label=f"{lab}_d")
                ax_e.plot(t, result.x_ref[s, c] - result.x[s, c], color=COLORS[k], label=f"{lab}_d − {lab}")
        ax_x.set_ylabel(f"{what} [{unit}]")
        ax_e.set_ylabel(f"error [{unit}]")
        ax_x.set_title(f"end-effector {what}" + ("" if any_ref else " (not referenced)"))
        ax_e.set_title(f"{what} error")
        ax_x.legend(loc="best", fontsize="small", ncol=2)
        if any_ref:
            ax_e.legend(loc="best", fontsize="small")
        else:
            ax_e.text(0.5, 0.5, "no reference on these coordinates", ha="center", va="center",
                      transform=ax_e.transAxes, color="0.4")
        for ax in (ax_x, ax_e):
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(_title(result, "Task-space tracking", title))
    return fig


def joint_wrench_torques(robot: Any, q: ArrayLike, wrenches: ArrayLike) -> NDArray[np.float64]:
    """``τ_ext[k] = J(q_k)ᵀ h_k`` (N, n): the joint torques of the end-effector wrenches."""
    from .kinematics import jacobian

    Q = np.atleast_2d(np.asarray(q, dtype=float))
    H = np.atleast_2d(np.asarray(wrenches, dtype=float))
    if Q.shape[0] != H.shape[0] or H.shape[1] != 6:
        raise DimensionError(f"q and wrenches: expected (N, n) and (N, 6), got {Q.shape} and {H.shape}")
    return np.array([jacobian(robot, Q[k]).T @ H[k] for k in range(Q.shape[0])])


def wrench(result: Any, *, robot: Any = None, title: str | None = None) -> Figure:
    """The environment's wrench on the end effector (world axes): force [N], moment [N m]; with
    ``robot`` also the joint torques ``τ_ext = Jᵀ h`` it causes. The desired force
    (``result.force_ref``) is drawn dashed where it is non-zero."""
    s = _stride(result.t.size)
    t = result.t[s]
    rows = 3 if robot is not None else 2
    fig = Figure(figsize=(11, 2.8 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax, cols, labels, unit, what in ((axes[0], range(0, 3), ("f_x", "f_y", "f_z"), "N", "contact force"),
                                         (axes[1], range(3, 6), ("m_x", "m_y", "m_z"), "N m", "contact moment")):
        for k, (c, lab) in enumerate(zip(cols, labels)):
            ax.plot(t, result.wrench[s, c], color=COLORS[k], label=lab)
            if np.any(result.force_ref[:, c] != 0):
                ax.plot(t, result.force_ref[s, c], color=COLORS[k], linestyle="--", linewidth=1.0, label=f"{lab} desired")
        ax.set_ylabel(f"{what} [{unit}]")
        ax.set_title(f"{what} on the end effector (world axes)")
        ax.legend(loc="best", fontsize="small", ncol=3)
        ax.grid(True, alpha=0.3)
    if robot is not None:
        tau_ext = joint_wrench_torques(robot, result.q[s], result.wrench[s])
        units = _joint_units(result, tau_ext.shape[1])
        for j in range(tau_ext.shape[1]):
            axes[2].plot(t, tau_ext[:, j], color=COLORS[j % len(COLORS)], label=f"J{j + 1} [{units[j][2]}]")
        axes[2].set_ylabel("τ_ext = Jᵀ h [N m or N]")
        axes[2].set_title("joint torques of the contact wrench")
        axes[2].legend(loc="best", fontsize="small", ncol=3)
        axes[2].grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(result, "Interaction wrench", title))
    return fig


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
    cols = 1 if p <= 4 else 2
    rows = int(np.ceil(p / cols))
    fig = Figure(figsize=(6.5 * cols, 2.2 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    s = _stride(t.size)
    for i in range(p):
        ax = axes[i]
        ax.plot(t[s], th[s, i], color=COLORS[i % len(COLORS)], label=f"{names[i]} estimate")
        if true is not None:
            ax.axhline(true[i], label=f"{names[i]} true = {true[i]:.4g}", **REF_STYLE)
        unit = f" [{units[i]}]" if units[i] else ""
        ax.set_ylabel(f"{names[i]}{unit}")
        ax.legend(loc="best", fontsize="small")
        ax.grid(True, alpha=0.3)
    for ax in axes[p:]:
        ax.set_visible(False)
    for ax in axes[max(0, p - cols):p]:
        ax.set_xlabel(xlabel)
    fig.suptitle(title)
    return fig


_QUANTITIES = {
    "q": ("q", "position", 0),
    "v": ("v", "velocity", 1),
    "error": ("e", "error q_d − q", 0),
    "tau": ("τ", "torque", 2),
}


def compare(results: Sequence[Any], labels: Sequence[str], *, quantity: str = "q", joints: Sequence[int] | None = None,
            reference: bool = True, title: str | None = None) -> Figure:
    """Several runs overlaid, one subplot per joint.

    Parameters
    ----------
    results : sequence of acs.sim.Result
        Runs of the same robot.
    labels : sequence of str
        Legend entries, one per run.
    quantity : {"q", "v", "error", "tau", "x"}
        What to overlay (``x``: the end-effector position, three subplots).
    reference : bool
        Draw the first run's reference (``q_d``, or ``x_d`` for ``x``) dashed.
    """
    if len(results) == 0 or len(results) != len(labels):
        raise InputValueError(f"compare: need as many labels as results (got {len(results)} and {len(labels)})")
    if quantity not in (*_QUANTITIES, "x"):
        raise InputValueError(f"quantity: expected one of {sorted([*_QUANTITIES, 'x'])}, got {quantity!r}")
    first = results[0]
    if quantity == "x":
        js, names = [0, 1, 2], ["x", "y", "z"]
        unit_of = lambda j: "m"  # noqa: E731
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
    cols = 1 if len(js) <= 3 else 2
    rows = int(np.ceil(len(js) / cols))
    fig = Figure(figsize=(6.5 * cols, 2.3 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for k, j in enumerate(js):
        ax = axes[k]
        for i, (res, lab) in enumerate(zip(results, labels)):
            s = _stride(res.t.size)
            if quantity == "x":
                y = res.x[s, j]
            elif quantity == "error":
                y = res.q_ref[s, j] - res.q[s, j]
            else:
                y = getattr(res, quantity)[s, j]
            style = {"drawstyle": "steps-post"} if quantity == "tau" else {}
            ax.plot(res.t[s], y, color=COLORS[i % len(COLORS)], label=lab, **style)
        if reference and quantity in ("q", "v", "x"):
            s = _stride(first.t.size)
            ref = {"q": first.q_ref, "v": first.v_ref, "x": first.x_ref}[quantity]
            show = quantity != "x" or (first.ref_kind == "pose" and first.x_ref_mask[j])
            if show and (quantity == "x" or first.ref_kind == "joint"):
                ax.plot(first.t[s], ref[s, j], label="reference", **REF_STYLE)
        ax.set_ylabel(f"{names[k]} [{unit_of(j)}]")
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(loc="best", fontsize="small")
    for ax in axes[len(js):]:
        ax.set_visible(False)
    for ax in axes[max(0, len(js) - cols):len(js)]:
        ax.set_xlabel("t [s]")
    what = "end-effector position" if quantity == "x" else _QUANTITIES[quantity][1]
    fig.suptitle(title or f"Comparison of {what}: " + " vs ".join(labels))
    return fig


def identification_estimates(counts: ArrayLike, beta: ArrayLike, beta_true: ArrayLike, names: Sequence[str], *,
                             std: ArrayLike | None = None, title: str = "Base-parameter estimates vs number of samples") -> Figure:
    """Seed 001's Figure 3: each estimated base parameter against the number of samples N
    (log axis), the true value dashed, ±2σ band when ``std`` is given."""
    counts = np.asarray(counts, dtype=float)
    beta = np.asarray(beta, dtype=float)
    true = np.asarray(beta_true, dtype=float)
    if beta.shape != (counts.size, true.size):
        raise DimensionError(f"beta: expected shape ({counts.size}, {true.size}), got {beta.shape}")
    p = true.size
    cols = 3 if p > 6 else 2 if p > 2 else 1
    rows = int(np.ceil(p / cols))
    # many small axes: fixed margins (constrained layout costs seconds for 36 axes)
    fig = Figure(figsize=(4.3 * cols, 2.0 * rows + 0.8))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.6 / (2.0 * rows + 0.8) + 0.02,
                        top=1 - 0.75 / (2.0 * rows + 0.8), hspace=0.5, wspace=0.25)
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    sd = None if std is None else np.asarray(std, dtype=float)
    for i in range(p):
        ax = axes[i]
        ax.semilogx(counts, beta[:, i], "o-", color=COLORS[i % len(COLORS)], markersize=3, label="estimate")
        if sd is not None:
            ax.fill_between(counts, beta[:, i] - 2 * sd[:, i], beta[:, i] + 2 * sd[:, i], color=COLORS[i % len(COLORS)],
                            alpha=0.2, label="±2σ")
        ax.axhline(true[i], label=f"true {true[i]:.4g}", **REF_STYLE)
        ax.set_title(names[i], fontsize="small" if len(names[i]) < 45 else "x-small")
        ax.grid(True, alpha=0.3, which="both")
        if i == 0:
            ax.legend(loc="best", fontsize="x-small")
    for ax in axes[p:]:
        ax.set_visible(False)
    for ax in axes[max(0, p - cols):p]:
        ax.set_xlabel("number of samples N")
    fig.suptitle(title)
    return fig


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
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for k in range(err.shape[0]):
        ax.loglog(counts, err[k], "o-", color=COLORS[k % len(COLORS)], label=labels[k])
    ref = err[0, 0] * np.sqrt(counts[0] / counts)
    ax.loglog(counts, ref, label="∝ 1/√N", **REF_STYLE)
    ax.set_xlabel("number of samples N")
    ax.set_ylabel("‖β̂ − β‖ / ‖β‖ [-]")
    ax.set_title(title + (f" (fitted slope {slope:.2f})" if slope is not None else ""))
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="best")
    return fig


def save(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Write ``fig`` as a PNG at ``dpi`` (folders created) and release it; returns the path."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        path = path.with_suffix(".png")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    except OSError as exc:
        from .errors import AcsError

        raise AcsError(f"cannot write the figure {path}: {exc.strerror or exc}") from None
    finally:
        import matplotlib.pyplot as plt

        if plt.fignum_exists(getattr(fig, "number", -1)):
            plt.close(fig)
        fig.clear()
    return path
