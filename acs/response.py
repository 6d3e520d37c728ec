"""Measures of a time response: the settling time into a band (one definition for the homeworks,
the plots and the batched runs) and the closed-form response of a second-order error system.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray


def settling_time(t: NDArray[np.float64], err: NDArray[np.float64], band: float | NDArray[np.float64], *,
                  t_start: float = 0.0) -> float | NDArray[np.float64]:
    """The time after ``t_start`` from which ``err`` stays within ``band`` (``|err| ≤ band``), measured
    from ``t_start``: 0 when it never leaves, ``inf`` when it is still outside at the end. A NaN
    error counts as outside. ``err`` is (N,) or (N, m) (one settling time per column; ``band`` a
    number or one per column)."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(err, dtype=float)
    k0 = int(np.searchsorted(t, t_start - 1e-12))
    t, e = t[k0:], e[k0:]
    single = e.ndim == 1
    E = e[:, None] if single else e
    bands = np.broadcast_to(np.asarray(band, dtype=float), (E.shape[1],))
    out = np.zeros(E.shape[1])
    for i in range(E.shape[1]):
        outside = np.flatnonzero(~(np.abs(E[:, i]) <= bands[i]))
        if outside.size:
            k = outside[-1] + 1
            out[i] = (t[k] if k < t.size else math.inf) - t_start
    return float(out[0]) if single else out


def settling_text(ts: float, t_final: float) -> str:
    """A settling time for a table: ``"> t_final"`` when the run never settled (``ts`` is inf)."""
    return f"> {t_final:g}" if math.isinf(ts) else f"{ts:.4g}"


def second_order_response(e0: Any, ed0: Any, wn: float, zeta: float, t: Any) -> NDArray[np.float64]:
    """Solution of ``ë + 2ζω_n ė + ω_n² e = 0`` from ``(e0, ė0)`` at the times ``t``, (N, m)."""
    t = np.asarray(t, dtype=float)[:, None]
    e0 = np.asarray(e0, dtype=float).reshape(1, -1)
    ed0 = np.asarray(ed0, dtype=float).reshape(1, -1)
    if abs(zeta - 1.0) < 1e-12:
        return (e0 + (ed0 + wn * e0) * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * math.sqrt(1 - zeta**2)
        return np.exp(-zeta * wn * t) * (e0 * np.cos(wd * t) + (ed0 + zeta * wn * e0) / wd * np.sin(wd * t))
    s = wn * math.sqrt(zeta**2 - 1)
    r1, r2 = -zeta * wn + s, -zeta * wn - s
    c1 = (ed0 - r2 * e0) / (r1 - r2)
    return c1 * np.exp(r1 * t) + (e0 - c1) * np.exp(r2 * t)


def step_settling_time(t: NDArray[np.float64], err: NDArray[np.float64], t_start: float = 0.0,
                       tol: float = 0.02) -> NDArray[np.float64]:
    """The settling time of a step response: per column, [`settling_time`][acs.response.settling_time] into the band
    ``tol · |err(t_start)|`` (the 2 % settling time by default).

    Parameters
    ----------
    t : (N,) ndarray
        Times [s], increasing.
    err : (N, m) ndarray
        The error of each joint, e.g. ``q_ref − q`` [rad | m].
    t_start : float
        The time of the step [s].
    tol : float
        The band as a fraction of the error at ``t_start``.

    Returns
    -------
    (m,) ndarray
        Seconds after ``t_start``; 0 for a column whose error at ``t_start`` is 0, ``inf`` for one
        still outside its band at the end.
    """
    e = np.asarray(err, dtype=float)
    band = tol * np.abs(e[int(np.searchsorted(t, t_start - 1e-12))])
    return np.where(band == 0, 0.0, settling_time(t, e, band, t_start=t_start))


def decay_rate(t: NDArray[np.float64], err: NDArray[np.float64], t1: float, t2: float) -> float:
    """The exponential rate λ of a decaying positive quantity between two times: ``err ∝ exp(−λ t)``
    fitted through its samples at (the first sample at or after) ``t1`` and ``t2``.

    Parameters
    ----------
    t : (N,) ndarray
        Times [s], increasing.
    err : (N,) ndarray
        The quantity (a norm, an error magnitude), > 0 where it is read.
    t1, t2 : float
        The two times [s]; ``t2`` past the end reads the last sample.

    Returns
    -------
    float
        λ [1/s] (negative for a growing quantity); NaN when the two samples coincide or one is not
        positive.
    """
    k1, k2 = int(np.searchsorted(t, t1)), int(np.searchsorted(t, t2))
    k2 = min(k2, len(t) - 1)
    if k2 <= k1 or err[k1] <= 0 or err[k2] <= 0:
        return float("nan")
    return float(-(math.log(err[k2]) - math.log(err[k1])) / (t[k2] - t[k1]))


__all__ = ["decay_rate", "second_order_response", "settling_text", "settling_time", "step_settling_time"]
