"""Comparisons of runs moved from the experiments into acs.sim: closest_error_difference (seed 002 (c)'s
verdict) against a brute-force loop and hand-made cases; step_halving_deviation (hw10's and hw12's dt, dt/2
and Richardson check) against errors of a known order in dt."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from acs.errors import DimensionError
from acs.sim import closest_error_difference, step_halving_deviation


def _run(x: np.ndarray) -> SimpleNamespace:
    """The two fields the comparison reads: t (N,) and the 6-column pose log x (N, 6)."""
    return SimpleNamespace(t=np.arange(len(x)) * 1e-3, x=x)


def _brute(xa, xb, goal, lo, hi, cols):
    best = None
    for k in range(min(len(xa), len(xb))):
        ea = [goal[i] - xa[k][c] for i, c in enumerate(cols)]
        eb = [goal[i] - xb[k][c] for i, c in enumerate(cols)]
        na, nb = math.sqrt(sum(e * e for e in ea)), math.sqrt(sum(e * e for e in eb))
        if lo <= na <= hi and lo <= nb <= hi:
            d = max(abs(a - b) for a, b in zip(ea, eb))
            best = d if best is None else min(best, d)
    return best


def test_closest_error_difference_is_the_brute_force_minimum(rng):
    goal = np.array([-0.5, 0.5, 0.5])
    t = np.linspace(0.0, 1.0, 401)[:, None]
    # two decaying approaches to the goal from different directions and at different rates, plus noise
    xa = np.zeros((401, 6))
    xb = np.zeros((351, 6))                                          # a shorter run: the common samples count
    xa[:, :3] = goal + np.exp(-3 * t) * [0.01, -0.02, 0.005] + 1e-4 * rng.normal(size=(401, 3))
    xb[:, :3] = goal + np.exp(-2 * t[:351]) * [0.015, -0.01, 0.0] + 1e-4 * rng.normal(size=(351, 3))
    for lo, hi in ((0.0, 1.0), (0.002, 0.01), (0.004, 0.006)):
        want = _brute(xa, xb, goal, lo, hi, (0, 1, 2))
        got = closest_error_difference(_run(xa), _run(xb), goal, (lo, hi))
        assert want is not None and got == pytest.approx(want, rel=1e-12, abs=0)
    # another choice of columns: the error is taken on those columns of x only
    xa[:, 4], xb[:, 4] = 0.3, 0.1
    got = closest_error_difference(_run(xa), _run(xb), [0.5, 0.0], (0.0, 10.0), columns=(2, 4))
    assert got == pytest.approx(_brute(xa, xb, [0.5, 0.0], 0.0, 10.0, (2, 4)), rel=1e-12, abs=0)


def test_closest_error_difference_hand_cases():
    x = np.zeros((3, 6))
    goal = np.zeros(3)
    xa, xb = x.copy(), x.copy()
    xa[:, 0] = [3.0, 2.0, 1.0]                                        # ‖e_a‖ = 3, 2, 1
    xb[:, 1] = [2.5, 2.0, 0.1]                                        # ‖e_b‖ = 2.5, 2, 0.1
    # both norms in [1.5, 3] at samples 0 and 1: max |Δe| = max(3, 2.5) = 3 and max(2, 2) = 2
    assert closest_error_difference(_run(xa), _run(xb), goal, (1.5, 3.0)) == 2.0
    assert closest_error_difference(_run(xa), _run(xb), goal, (2.2, 3.0)) == 3.0     # the bounds are inclusive
    assert closest_error_difference(_run(xa), _run(xb), goal, (0.5, 1.5)) is None    # never both in the band
    with pytest.raises(DimensionError):
        closest_error_difference(_run(xa), _run(xb), [0.0, 0.0], (0.0, 1.0))


def test_step_halving_deviation_on_errors_of_known_order():
    """y(dt) = y + a dt g(t) + b dt² g(t): the deviations are |a dt + b dt²|·max|g|, |a dt/2 + b dt²/4|·max|g|,
    and Richardson's 2 y(dt/2) − y(dt) leaves only −b dt²/2 · g."""
    dt, a, b = 1e-2, 0.3, 5.0
    t, t2 = np.arange(101) * dt, np.arange(201) * dt / 2
    g = np.c_[np.sin(3 * t), np.cos(t)]                                  # max |g| = 1 per column, reached
    g2 = np.c_[np.sin(3 * t2), np.cos(t2)]
    y = np.c_[np.exp(-t), t**2]
    coarse = y + (a * dt + b * dt**2) * g
    fine = np.c_[np.exp(-t2), t2**2] + (a * dt / 2 + b * dt**2 / 4) * g2
    d1, d2, dr = step_halving_deviation(coarse, fine, y)
    assert d1 == pytest.approx(a * dt + b * dt**2, rel=1e-12)
    assert d2 == pytest.approx(a * dt / 2 + b * dt**2 / 4, rel=1e-12)
    assert dr == pytest.approx(b * dt**2 / 2, rel=1e-9)                  # O(dt) removed: 2.5e-4, not 3e-3
    d1, d2, dr = step_halving_deviation(y + a * dt * g, np.c_[np.exp(-t2), t2**2] + a * dt / 2 * g2, y)
    assert dr == pytest.approx(0.0, abs=1e-15)                          # a purely first-order error vanishes
    with pytest.raises(DimensionError):
        step_halving_deviation(coarse, fine[:-2], y)                     # the fine run ended early
