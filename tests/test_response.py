"""acs.response: one settling time (used by the homeworks, the plots and matching the batched runs'
online metric) and the closed-form second-order response."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from acs import plotting
from acs.batch import simulate_batch
from acs.control.batch import BatchPDGravity
from acs.control.joint import decoupled_pd_gains
from acs.response import decay_rate, second_order_response, settling_text, settling_time, step_settling_time
from acs.sim import Plant
from acs.trajectory import step


def test_settling_time_of_a_first_order_decay_is_tau_ln_50() -> None:
    tau, dt = 0.2, 1e-4
    t = np.arange(0, 3, dt)
    e = np.exp(-t / tau)
    ts = settling_time(t, e, 0.02)
    # the first sample inside the 2 % band after the last one outside: τ ln 50 rounded up to the grid
    assert ts == pytest.approx(tau * math.log(50), abs=dt)
    assert settling_time(t, e, 2.0) == 0.0                      # never outside
    assert settling_time(t, np.ones_like(t), 0.5) == math.inf   # still outside at the end
    e_nan = e.copy()
    e_nan[-5] = np.nan                                          # a NaN is outside the band
    assert settling_time(t, e_nan, 0.02) == pytest.approx(t[-4])
    # several columns, one band each, measured from t_start
    E = np.column_stack([e, 2 * e])
    out = settling_time(t, E, np.array([0.02, 0.04]), t_start=0.5)
    assert out.shape == (2,) and out[0] == out[1] == pytest.approx(tau * math.log(50) - 0.5, abs=dt)
    assert settling_text(math.inf, 5.0) == "> 5" and settling_text(1.23456, 5.0) == "1.235"


def test_step_settling_time_is_tau_ln_50_after_the_step_whatever_the_step_size() -> None:
    tau, dt, t_step = 0.2, 1e-4, 0.5
    t = np.arange(0, 3, dt)
    decay = np.where(t < t_step, 1.0, np.exp(-(t - t_step) / tau))
    E = np.column_stack([0.3 * decay, -4.0 * decay, np.zeros_like(t)])  # the band scales with |e(t_step)|
    out = step_settling_time(t, E, t_step)
    # τ ln 50 after the step, rounded up to the grid; a joint that does not move has settled (0)
    np.testing.assert_allclose(out[:2], tau * math.log(50), atol=dt)
    assert out[2] == 0.0
    # a 5 % band: τ ln 20
    np.testing.assert_allclose(step_settling_time(t, E, t_step, tol=0.05)[:2], tau * math.log(20), atol=dt)


def test_decay_rate_of_an_exponential() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    err = 3.0 * np.exp(-0.4 * t)
    assert decay_rate(t, err, 2.0, 7.0) == pytest.approx(0.4, rel=1e-12)
    assert decay_rate(t, err, 2.0, 50.0) == pytest.approx(0.4, rel=1e-12)   # past the end: the last sample
    assert decay_rate(t, 1.0 / err, 2.0, 7.0) == pytest.approx(-0.4, rel=1e-12)  # a growing quantity
    assert math.isnan(decay_rate(t, err, 7.0, 2.0))                         # t2 before t1
    zeroed = err.copy()
    zeroed[700:] = 0.0
    assert math.isnan(decay_rate(t, zeroed, 2.0, 7.0))                      # not positive where it is read


@pytest.mark.parametrize("zeta", [0.3, 1.0, 2.5])
def test_second_order_response_solves_the_ode(zeta: float) -> None:
    wn, e0, ed0 = 7.0, np.array([0.3, -1.0]), np.array([1.5, 0.2])
    t = np.linspace(0, 2, 201)
    closed = second_order_response(e0, ed0, wn, zeta, t)

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        e, ed = x[:2], x[2:]
        return np.concatenate([ed, -2 * zeta * wn * ed - wn**2 * e])

    sol = solve_ivp(f, (0, 2), np.concatenate([e0, ed0]), t_eval=t, rtol=1e-12, atol=1e-14)
    assert closed.shape == (201, 2)
    assert np.max(np.abs(closed - sol.y[:2].T)) < 1e-9


def test_plots_and_batches_use_the_same_settling_time(rrr) -> None:
    q0 = rrr.home()
    q_d = q0 + np.array([0.3, -0.2, 0.25])
    kp, kd = decoupled_pd_gains(rrr, q_d, 10.0)  # each joint critically damped at 10 rad/s when decoupled
    ref = step(q0, q_d, 0.0)
    res = simulate_batch(Plant(rrr), BatchPDGravity(rrr, kp, kd), q0=np.tile(q0, (3, 1)), reference=ref, t_final=1.5,
                         dt=1e-3, settle_from=0.0, settle_band=0.02)
    single = res.result(0)
    e = single.q_ref - single.q
    ours = settling_time(single.t, e, 0.02 * np.abs(e[0]))
    assert np.all(np.isfinite(ours)) and np.all(ours > 0.05)
    # the batched runs compute it online, sample by sample: the same numbers
    assert np.allclose(res.metrics["settling_time"][0], ours, rtol=0, atol=1e-12)
    # plotting.step_response marks the same time on the figure
    for i in range(3):
        info = plotting.step_response(single.t, single.q[:, i], single.q_ref[:, i])
        assert info is not None and info["t_settle"] == pytest.approx(ours[i], abs=1e-12)
