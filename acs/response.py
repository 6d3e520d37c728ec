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


__all__ = ["second_order_response", "settling_text", "settling_time"]
