"""Comparisons that fail on NaN: every check acs makes goes through these.

``max(worst, nan)`` is ``worst`` and ``nan > tol`` is False, so a plain comparison lets a NaN
pass as agreement (issue 9 §8: a URDF with ``iyy="nan"`` made hw4 print "largest relative
difference 0.0e+00 … The output is the same"). Here a difference or a value that is not finite
is ``inf`` — larger than every tolerance — and a check on it fails.

>>> from acs.checks import relative_difference, within, worst
>>> relative_difference([1.0, 2.0], [1.0, float("nan")])
inf
>>> within(worst(1e-12, float("nan")), 1e-9)
False
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["finite", "worst", "max_abs_difference", "relative_difference", "within", "exceeds", "fmt_difference"]


def finite(*values: ArrayLike) -> bool:
    """True when every entry of every argument is a finite number (an empty array is finite)."""
    for v in values:
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            return False
        if not np.all(np.isfinite(arr)):
            return False
    return True


def worst(*values: Any) -> float:
    """The largest of ``values`` (numbers or arrays); ``inf`` when any entry is not finite, 0 for none."""
    out = 0.0
    for v in values:
        if v is None:
            continue
        arr = np.asarray(v, dtype=float)
        if arr.size == 0:
            continue
        if not np.all(np.isfinite(arr)):
            return math.inf
        out = max(out, float(arr.max()))
    return out


def max_abs_difference(a: ArrayLike, b: ArrayLike) -> float:
    """``max |a − b|``; ``inf`` when ``a`` or ``b`` holds a non-finite entry (0 for empty arrays)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not finite(a, b):
        return math.inf
    d = np.abs(a - b)
    return float(d.max()) if d.size else 0.0


def relative_difference(a: ArrayLike, b: ArrayLike, *, scale: ArrayLike | None = None, floor: float = 0.0) -> float:
    """``max |a − b| / max(max |scale|, floor)`` (``scale`` defaults to ``a``); ``inf`` on a non-finite value.

    Parameters
    ----------
    a, b : array_like
        The two results (same shape).
    scale : array_like, optional
        What the difference is relative to (default ``a``); its largest magnitude is used.
    floor : float
        Smallest scale, in the unit of ``a`` (a result that vanishes has no scale of its own).

    Returns
    -------
    float
        The relative difference [-]; ``inf`` when ``a``, ``b`` or ``scale`` is not finite, or when
        they differ and the scale is 0.
    """
    diff = max_abs_difference(a, b)
    s = np.asarray(a if scale is None else scale, dtype=float)
    if not math.isfinite(diff) or not finite(s, floor):
        return math.inf
    denom = max(float(np.abs(s).max()) if s.size else 0.0, float(floor))
    if denom == 0.0:
        return 0.0 if diff == 0.0 else math.inf
    return diff / denom


def within(value: Any, tolerance: float) -> bool:
    """``value <= tolerance`` for a finite number; False for NaN, inf or anything not a number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(v) and v <= tolerance


def exceeds(value: Any, tolerance: float) -> bool:
    """``not within(value, tolerance)``: the check fails (NaN and inf always do)."""
    return not within(value, tolerance)


def fmt_difference(value: float, spec: str = ".1e") -> str:
    """``value`` formatted with ``spec``; a non-finite one as ``inf (a value is not finite)``."""
    if not math.isfinite(value):
        return "inf (a value is not finite)"
    return format(value, spec)
