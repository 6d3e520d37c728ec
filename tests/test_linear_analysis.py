"""The presentation and checks of a set of linearized loops that moved from ``acs/experiments/linear.py``
down into :mod:`acs.linear` (issue 10): :class:`acs.linear.Case`, :class:`acs.linear.Analysis` (its
``metrics``, ``text``, ``fit_checks``), :func:`acs.linear.pole_table`, :func:`acs.linear.tf_text`,
:func:`acs.linear.check_text`, :func:`acs.linear.predicted_boundary`, :func:`acs.linear.boundary_check`,
the held set points :meth:`acs.control.base.Reference.at_rest` / :meth:`~acs.control.base.PoseReference.at_rest`
and the figures :func:`acs.plotting.linear_analysis`.

The loop whose numbers are known by hand: the 1-DoF link of seed 000 (I q̈ + F q̇ + G sin q = τ,
I = 5 kg m², F = 10 N m s/rad) under PD + g(q), τ = Kp (q_d − q) − Kd q̇ + g(q). Gravity cancels with
its derivative, so the continuous closed loop is I s² + (F + Kd) s + Kp = 0: with Kp = 125, Kd = 20,
s² + 6 s + 25 = 0, the poles −3 ± 4j, ωn = 5 rad/s, ζ = 0.6, each mode's 2 % settling ln 50 / 3 s.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

import acs
from acs import linear as lin
from acs import plotting
from acs.control.base import PoseReference, Reference
from acs.control.joint import InverseDynamics, PDGravity, critically_damped_gains
from acs.sim import Plant

I, F, G = 5.0, 10.0, -19.6  # seed 000's link: inertia, viscous friction, gravity coefficient
KP, KD, DT = 125.0, 20.0, 1e-3
Q_D = np.array([0.7])


@pytest.fixture(scope="module")
def link_case(link1):
    return lin.Case.linearize("pd_g", "PD + g on the link", Plant(link1), PDGravity(link1, KP, KD),
                              Reference.at_rest(Q_D), Q_D, DT, "at the set point")


def _sampled_closed_loop(q: float, dt: float, kq: float = -KP + G * math.cos(Q_D[0]), kv: float = -KD) -> np.ndarray:
    """The ZOH loop of the link by hand: A_p = [[0, 1], [−G cos q / I, −F / I]], B_p = [0, 1/I], the
    controller's τ̃ = kq q̃ + kv q̇̃ (PD + g: kq = −Kp + G cos q, kv = −Kd); Φ, Γ from the exponential of
    the augmented matrix."""
    Ap = np.array([[0.0, 1.0], [-G * math.cos(q) / I, -F / I]])
    Bp = np.array([[0.0], [1.0 / I]])
    E = expm(np.block([[Ap, Bp], [np.zeros((1, 3))]]) * dt)
    Phi, Gam = E[:2, :2], E[:2, 2:]
    return Phi + Gam @ np.array([[kq, kv]])


def _id_boundary(dt: float) -> float:
    """The largest stable ωn of exact inverse dynamics (τ = I (−ωn² q̃ − 2ωn q̇̃) + F q̇ + G sin q) on the
    hand-built ZOH loop: where its largest |λ| crosses 1 (brentq to 1e-14), near the double integrator's 1/dt."""
    from scipy.optimize import brentq

    def radius(w: float) -> float:
        A = _sampled_closed_loop(Q_D[0], dt, -I * w**2 + G * math.cos(Q_D[0]), -2 * I * w + F)
        return float(np.max(np.abs(np.linalg.eigvals(A)))) - 1.0

    return brentq(radius, 0.5 / dt, 1.5 / dt, xtol=1e-14, rtol=1e-14)


def test_reference_at_rest_holds_the_set_point():
    r = Reference.at_rest([0.1, 0.2])
    np.testing.assert_array_equal(r.q, [0.1, 0.2])
    np.testing.assert_array_equal(r.v, [0.0, 0.0])
    np.testing.assert_array_equal(r.a, [0.0, 0.0])
    p = PoseReference.at_rest((0.5, 0.0, 0.3))
    assert isinstance(p, PoseReference) and p.force is None
    np.testing.assert_array_equal(p.x, [0.5, 0.0, 0.3])
    np.testing.assert_array_equal(p.xd, np.zeros(3))
    np.testing.assert_array_equal(p.xdd, np.zeros(3))


def test_metrics_of_the_link_under_pd_and_gravity(link_case):
    """Poles −3 ± 4j, ωn = 5, ζ = 0.6 to 1e-12 (relative); the sampled loop's largest |λ| equals the
    hand-built ZOH loop's to 1e-12; the predicted settling equals the last period at which the hand-built
    sampled response to a unit displacement leaves the 2 % band (to one period)."""
    an = lin.Analysis("link", "link1", cases=[link_case])
    m = an.metrics()["pd_g"]
    assert m["label"] == "PD + g on the link" and m["q"] == pytest.approx([0.7], abs=0)
    np.testing.assert_allclose(sorted(m["poles"]), [[-3.0, -4.0], [-3.0, 4.0]], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m["wn"], [5.0, 5.0], rtol=1e-12)
    np.testing.assert_allclose(m["zeta"], [0.6, 0.6], rtol=1e-12)
    assert m["max_real"] == pytest.approx(-3.0, rel=1e-12) and m["stable"] and m["stable_sampled"]
    assert m["residual"] <= 1e-12
    Ad = _sampled_closed_loop(0.7, DT)
    assert m["spectral_radius"] == pytest.approx(float(np.max(np.abs(np.linalg.eigvals(Ad)))), rel=1e-12)
    x, last = np.array([1.0, 0.0]), 0
    for k in range(20000):
        if abs(x[0]) > lin.SETTLING_BAND:
            last = k
        x = Ad @ x
    assert m["settling_predicted"] == pytest.approx((last + 1) * DT, abs=1.01 * DT)
    assert m["plant_derivative"] == "analytic" and set(an.metrics()) == {"pd_g"}


def test_pole_table_of_the_link(link_case):
    """One row per conjugate pair: ``−3 ± 4j``, ωn 5, ζ 0.6, t_s mode ln 50 / 3 = 1.304 s (4 digits);
    the title names the loop, its equilibrium and derivatives; the note the verdicts."""
    text = lin.pole_table(link_case)
    lines = text.splitlines()
    assert lines[0] == "PD + g on the link  [pd_g]"
    assert lines[1].startswith("  equilibrium q* = [0.7]  (|q̈| there ") and lines[1].endswith("; at the set point")
    assert lines[2] == "  derivatives: plant analytic, controller analytic"
    rows = [ln.split() for ln in lines if ln.lstrip().startswith("-3")]
    assert len(rows) == 1
    assert rows[0][:3] == ["-3", "±", "4j"]
    assert [float(v) for v in rows[0][3:6]] == [5.0, 0.6, round(math.log(50) / 3, 3)]
    assert "continuous: max Re λ = -3 1/s (stable)" in text
    assert f"max |λ| = {float(np.max(np.abs(np.linalg.eigvals(_sampled_closed_loop(0.7, DT))))):.8f} (stable)" in text


def test_pole_table_shows_a_pole_at_zero_as_real_zero():
    """A pole below 1e-9 of the largest |λ| shows as 0 with ζ undefined (nan, printed —) and t_s ∞; the
    other pole −2 with ωn 2, ζ 1, t_s ln 50 / 2; the verdict names the pole at 0."""
    import control as ct

    A = np.array([[0.0, 1.0], [0.0, -2.0]])  # poles 0 and −2
    closed = ct.ss(A, np.zeros((2, 1)), [[1.0, 0.0]], 0)
    discrete = ct.ss(expm(A * 0.01), np.zeros((2, 1)), [[1.0, 0.0]], 0, 0.01)
    z = np.zeros(1)
    L = lin.Linearization(z, z, z, z, np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.zeros((1, 1)),
                          np.array([[-2.0]]), np.zeros((1, 1)), None, closed, discrete, 0.01, "by hand", "by hand")
    text = lin.pole_table(lin.Case("k", "a free mass with damping", None, None, None, L))
    rows = [ln.split() for ln in text.splitlines()[3:]]
    assert ["0", "0", "—", "inf"] in rows and ["-2", "2", "1", f"{math.log(50) / 2:.4g}"] in rows
    assert "(marginal: 1 poles at 0)" in text and "predicted 2 % settling ∞ s" in text


def test_tf_text_of_known_transfer_functions():
    import control as ct

    assert lin.tf_text(ct.tf([2.0, 0.0, 3.0], [1.0, 5.0, 0.0, 0.0])) == "(2 s^2 + 3) / (1 s^3 + 5 s^2)"
    assert lin.tf_text(ct.tf([1.23456789], [4.0, 0.5])) == "(1.2346) / (4 s + 0.5)"


def test_fit_checks_of_the_link_match_the_linear_model(link_case):
    """The state map fitted to simulated ±1e-5 responses equals the sampled model to 1e-9 of its norm and
    its poles to 1e-9 in z (the quadratic part cancels in the symmetric difference); the printout has one
    row per loop with those numbers."""
    an = lin.Analysis("link", "link1", cases=[link_case])
    checks = an.fit_checks()
    assert set(checks) == {"pd_g"}
    c = checks["pd_g"]
    assert c["map_error"] <= 1e-9 and c["max_dz"] <= 1e-9 and c["max_ds"] <= 1e-9 / (0.99 * DT)
    text = lin.check_text(checks)
    assert text.splitlines()[0].startswith("Prediction vs simulation: poles fitted")
    row = next(ln.split() for ln in text.splitlines() if ln.lstrip().startswith("pd_g"))
    assert [float(v) for v in row[1:]] == [float(f"{c[k]:.3g}") for k in
                                           ("max_dz", "max_ds", "max_ds_relative", "map_error")]


def test_check_text_prints_the_boundary_line():
    b = {"law": "L", "predicted_wn": 1000.0, "dt": 1e-3, "grid_step": 10.0, "largest_simulated_stable_wn": 995.0,
         "smallest_simulated_unstable_wn": 1005.0, "difference": 5.0, "simulated_wn": 1000.004,
         "simulated_difference": 0.004}
    line = lin.check_text({"boundary": b}).splitlines()[-1]
    assert line == ("Divergence boundary (L, dt = 0.001 s): predicted ωn = 1000 rad/s; simulated on a 1 % grid: "
                    "stable up to 995, diverging from 1005; difference 5 rad/s (grid step 10); simulated boundary by "
                    "bisection 1000.004 rad/s, 0.004 rad/s from the prediction")


def _id_law(link1):
    return lambda w: InverseDynamics(link1, *critically_damped_gains(np.full(1, w)), viscous=link1.damping)


def test_predicted_boundary_of_exact_inverse_dynamics(link1):
    """Exact inverse dynamics with Kp = ωn², Kd = 2ωn on the link: the predicted boundary equals the one of
    the hand-built ZOH loop (:func:`_id_boundary`) to the bisection's relative tol; it lies within 1 % of
    the ZOH double integrator's ωn dt = 1 (the link's friction, compensated only at the samples, shifts it)."""
    law = _id_law(link1)
    for dt, tol in ((1e-2, 1e-7), (2e-3, 1e-6)):
        w = lin.predicted_boundary(Plant(link1), law, equilibrium=lambda _w: Q_D, reference=Reference.at_rest(Q_D),
                                   dt=dt, tol=tol)
        assert w == pytest.approx(_id_boundary(dt), rel=2 * tol)
        assert w * dt == pytest.approx(1.0, rel=1e-2)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")  # the unstable grid points' runs warn of their energy drift
def test_boundary_check_of_exact_inverse_dynamics(link1):
    """The same loop through :func:`boundary_check` at dt = 10 ms: predicted w* as above; on the grid
    w* (1 + 0.01 k + 0.005) the simulation is stable up to 0.995 w* and diverges from 1.005 w*, and its
    bisected boundary is w* to 2e-5 relative."""
    law = _id_law(link1)
    c = lin.Case.linearize("id", "inverse dynamics", Plant(link1), law(10.0), Reference.at_rest(Q_D), Q_D, 1e-2)
    b = lin.boundary_check(c, law)
    w = b["predicted_wn"]
    assert b["law"] == "inverse dynamics" and b["dt"] == 1e-2
    assert w == pytest.approx(_id_boundary(1e-2), rel=2e-7)
    assert b["largest_simulated_stable_wn"] == pytest.approx(0.995 * w, rel=1e-12)
    assert b["smallest_simulated_unstable_wn"] == pytest.approx(1.005 * w, rel=1e-12)
    assert abs(b["simulated_wn"] - w) <= 2e-5 * w and b["simulated_difference"] == abs(b["simulated_wn"] - w)
    L0 = lin.linearize(c.plant, c.controller, q=Q_D, reference=c.reference)
    with pytest.raises(acs.errors.InputValueError, match="boundary_check"):
        lin.boundary_check(lin.Case("id", "id", c.plant, c.controller, c.reference, L0), law)


def test_text_and_figures_of_an_analysis(link_case):
    """The printout starts with the analysis's name and holds the case's pole table, the boundary line
    (ωn·dt to 5 digits) and the notes; the figures: the pole map of the cases' poles."""
    an = lin.Analysis("link", "link1", cases=[link_case], boundary={"what": "w", "value": 500.0, "dt": DT},
                      notes=["a note"])
    text = an.text()
    assert text.startswith("Linear analysis of link on link1: x = (q − q*, q̇)")
    assert lin.pole_table(link_case) in text
    assert "Sampled-loop stability boundary: w = 500 (|λ| = 1 at dt = 0.001 s; ωn·dt = 0.5)" in text
    assert text.endswith("a note")
    assert an.metrics()["stability_boundary"] == {"what": "w", "value": 500.0, "dt": DT}
    figs = plotting.linear_analysis(an)
    assert list(figs) == ["linear_poles"]
    line = figs["linear_poles"].axes[0].get_lines()[0]
    assert line.get_label() == "PD + g on the link"
    np.testing.assert_array_equal(line.get_xdata(), link_case.lin.poles.real)
    np.testing.assert_array_equal(line.get_ydata(), link_case.lin.poles.imag)
    assert figs["linear_poles"].axes[0].get_title() == "link (link1): closed-loop poles at the equilibrium"


@pytest.mark.filterwarnings("ignore:No artists with labels:UserWarning")  # no cases: an empty pole map
def test_joint_loops_in_the_metrics_text_and_figures(irb1600):
    """seed 002's independent joint loops: each loop's closed-loop poles in the metrics are the roots of
    J_eff s² + (K Kv + B_eff) s + K Kp (their sum and product to 1e-12 relative), their table has one row
    per joint and the J1 transfer function; the Bode figure is drawn at the sampled loops' dt (1 ms)."""
    from acs.control.joint import IndependentJoint
    from acs.experiments.scenarios import irb_plant

    plant, _ = irb_plant(irb1600)
    q = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    ctrl = IndependentJoint(irb1600, wn=10 * math.pi)
    an = lin.Analysis("ijc", "irb1600", loops=lin.joint_loops(plant, ctrl, q, dt=1e-3))
    recs = an.metrics()["joint_loops"]
    assert [r["joint"] for r in recs] == list(range(1, 7))
    for r, L in zip(recs, an.loops, strict=True):  # a double pole: compare its sum and product (well conditioned)
        p = np.array([complex(*z) for z in r["closed_poles"]])
        assert p.sum() == pytest.approx(-(r["K"] * r["kv"] + L.B_eff) / r["J_eff"], rel=1e-12)
        assert p.prod() == pytest.approx(r["K"] * r["kp"] / r["J_eff"], rel=1e-12)
        assert {"gain_margin_db", "phase_margin_deg", "gain_margin_db_sampled", "phase_margin_deg_sampled"} <= set(r)
    text = an.text()
    assert f"e.g. J1: L(s) = {lin.tf_text(an.loops[0].loop)}" in text
    assert sum(ln.lstrip().startswith("J") and ln.split()[0] in {f"J{i}" for i in range(1, 7)}
               for ln in text.splitlines()) == 6
    figs = plotting.linear_analysis(an)
    assert list(figs) == ["linear_poles", "linear_bode"]
    assert "(ZOH, 1 ms)" in figs["linear_bode"].axes[0].get_legend().get_title().get_text()
