"""The sampled double integrator of hw7 (acs.control.joint.zoh_double_integrator) and its figure
(acs.plotting.double_integrator), moved down from the experiment module: checked against the
closed-loop matrix power and the continuous solution."""
from __future__ import annotations

import numpy as np
import pytest

from acs import plotting
from acs.control.joint import second_order_error, zoh_double_integrator
from acs.errors import InputValueError


def _matrix_power_response(N, e0, de0, kp, kd, dt):
    """e_k from x_{k+1} = (A − B K) x_k, A = [[1, dt], [0, 1]], B = [dt²/2, dt], K = [Kp, Kd] (per joint)."""
    out = np.empty((N, len(e0)))
    for i in range(len(e0)):
        A = np.array([[1.0, dt], [0.0, 1.0]])
        B = np.array([[0.5 * dt * dt], [dt]])
        M = A - B @ np.array([[kp[i], kd[i]]])
        x0 = np.array([e0[i], de0[i]])
        out[:, i] = [(np.linalg.matrix_power(M, k) @ x0)[0] for k in range(N)]
    return out


def test_zoh_double_integrator_is_the_closed_loop_matrix_power():
    dt, N = 2e-3, 400
    e0, de0 = np.array([0.3, -0.2, 0.05]), np.array([0.0, 0.4, -1.0])
    kp, kd = np.array([100.0, 400.0, 2500.0]), np.array([20.0, 30.0, 100.0])  # critically, under-, critically damped
    E = zoh_double_integrator(np.arange(N) * dt, e0, de0, kp, kd, dt)
    assert E.shape == (N, 3)
    np.testing.assert_array_equal(E[0], e0)
    np.testing.assert_allclose(E, _matrix_power_response(N, e0, de0, kp, kd, dt), rtol=0, atol=1e-12)


def test_zoh_double_integrator_tends_to_the_continuous_one_at_first_order():
    e0, de0, kp, kd = np.array([0.4]), np.array([0.0]), np.array([100.0]), np.array([20.0])
    devs = []
    for dt in (2e-3, 1e-3):
        t = np.arange(round(1.0 / dt) + 1) * dt
        zoh = zoh_double_integrator(t, e0, de0, kp, kd, dt)
        devs.append(np.max(np.abs(zoh - second_order_error(t, e0, de0, kp, kd))))
    assert devs[1] < 1e-2 * 0.4
    assert devs[0] / devs[1] == pytest.approx(2.0, rel=0.05)  # O(dt): halving dt halves the difference


def test_zoh_double_integrator_refuses_a_bad_period():
    with pytest.raises(InputValueError, match="dt"):
        zoh_double_integrator(np.arange(3), [0.1], [0.0], [1.0], [2.0], 0.0)


def test_double_integrator_figure():
    t = np.linspace(0.0, 1.0, 51)
    e_cont = second_order_error(t, [0.3, 0.1], [0.0, 0.0], [100.0, 100.0], [20.0, 20.0])
    e_zoh = zoh_double_integrator(t, np.array([0.3, 0.1]), np.zeros(2), np.full(2, 100.0), np.full(2, 20.0), 0.02)
    fig = plotting.double_integrator(t, e_zoh + 1e-6, e_cont, e_zoh, title="check", units=["rad", "m"])
    axes = fig.get_axes()
    assert len(axes) == 4 and fig._suptitle.get_text() == "check"
    assert axes[0].get_ylabel() == "e1 = q_d − q [rad]"
    labels = [a.get_ylabel() for a in axes]
    assert "|difference| [m]" in labels
