"""The helpers that moved from ``acs/experiments/linear.py`` down into the library (issue 10):
:func:`acs.linear.zero_poles`, :func:`acs.linear.stability_verdict`, :func:`acs.linear.pole_spread`,
:func:`acs.linear.fit_check`, and the figures :func:`acs.plotting.pole_map`,
:func:`acs.plotting.joint_loops_bode`, :func:`acs.plotting.pole_spread`."""
from __future__ import annotations

import math

import numpy as np
import pytest

import acs
from acs import linear as lin
from acs import plotting
from acs.control.base import Reference
from acs.control.joint import InverseDynamics, PDGravity, critically_damped_gains, decoupled_pd_gains
from acs.experiments import linear as el
from acs.experiments.scenarios import HW6_TARGETS, irb_plant
from acs.sim import Plant

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def _hold(q):
    q = np.asarray(q, dtype=float)
    return Reference(q, np.zeros(q.size), np.zeros(q.size))


def test_verdict_names_the_neutral_null_space_of_a_position_task():
    """seed 002's task-space PD (position task, 6 joints): three poles at 0 (docs/linear.md), every
    other pole in the left half plane: marginal, in the continuous and in the sampled model."""
    L = el.analyse("seed002_ts_pd", "irb1600").cases[0].lin
    assert lin.zero_poles(L) == 3
    assert np.sum(np.abs(L.poles) < 1e-9 * np.max(np.abs(L.poles))) == 3
    assert lin.stability_verdict(L, discrete=False) == "marginal: 3 poles at 0"
    assert lin.stability_verdict(L) == "marginal: 3 poles at 0"


def test_verdict_of_a_stable_and_of_an_unstable_loop():
    """hw7's exact inverse dynamics is stable; PD + g(q_d) on the RPR at ωn = 4 is not (docs/linear.md:
    Kp + ∂g/∂q(q_d) has a negative eigenvalue, one real pole in the right half plane)."""
    assert {lin.stability_verdict(c.lin) for c in el.analyse("hw7", "rrr").cases} == {"stable"}
    rpr = acs.load("rpr")
    q_d = np.array(HW6_TARGETS["rpr"])
    kp, kd = decoupled_pd_gains(rpr, q_d, 4.0)
    L = lin.linearize(Plant(rpr), PDGravity(rpr, kp, kd, at="q_d"), q=q_d, reference=_hold(q_d), dt=1e-3)
    assert lin.zero_poles(L) == 0
    assert lin.stability_verdict(L, discrete=False) == "NOT stable"
    assert lin.stability_verdict(L) == "NOT stable"
    right = L.poles[L.poles.real > 0]
    assert right.size == 1 and abs(right[0].imag) == 0.0


def test_pole_spread_reproduces_the_documented_ranges():
    """docs/linear.md: over 60 random set points (seed 2) the coupled poles stay in Re λ ∈ [−160, −17],
    |Im λ| ≤ 15.3; the gains fixed at q_f put the decoupled poles in Re λ ∈ [−131, −7.8], ζ down to 0.50;
    and every decoupled pole solves its joint's J_eff(q) s² + K Kv s + K Kp = 0 (2 per joint and sample)."""
    irb = acs.load("irb1600")
    plant, _ = irb_plant(irb)
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    s = lin.pole_spread(irb, plant, wn=10 * math.pi, q_design=q_f, samples=60, dt=1e-3)
    assert [round(x) for x in s["coupled_re"]] == [-160, -17] and round(s["coupled_im"], 1) == 15.3
    assert round(s["fixed_re"][0]) == -131 and round(s["fixed_re"][1], 1) == -7.8
    assert round(s["fixed_zeta"][0], 2) == 0.50 and s["fixed_zeta"][1] == pytest.approx(1.0, abs=1e-6)
    assert s["poles"]["fixed"].shape == (60 * 2 * irb.nv,) and s["poles"]["coupled"].shape == (60 * 2 * irb.nv,)


def test_fit_check_of_the_exact_inverse_dynamics():
    """hw7's exact inverse dynamics on the rrr: the state map fitted to simulated ±1e-5 responses equals the
    linear sampled model to 1e-11 of its norm, its poles to 1e-10 in z (docs/linear.md: ≤ 9.0e-11); Δs is
    Δz / (|z| dt) to first order, so max |Δs| ≤ 1.01 max |Δz| / (min |z| dt), and
    max |Δs|/|s| ≤ max |Δs| / min |s|."""
    c = el.analyse("hw7", "rrr").cases[0]
    r = lin.fit_check(c.plant, c.controller, c.lin, c.reference)
    assert r["map_error"] <= 1e-11 and r["max_dz"] <= 1e-10
    zmin = float(np.min(np.abs(c.lin.discrete_poles)))
    assert r["max_ds"] <= 1.01 * r["max_dz"] / (zmin * c.lin.dt)
    s_min = float(np.min(np.abs(lin.discrete_to_continuous(c.lin.discrete_poles, c.lin.dt))))
    assert r["max_ds_relative"] <= r["max_ds"] / s_min * (1 + 1e-12)
    L0 = lin.linearize(c.plant, c.controller, q=c.lin.q, reference=c.reference)  # continuous only
    with pytest.raises(acs.errors.InputValueError, match="fit_check"):
        lin.fit_check(c.plant, c.controller, L0, c.reference)


def test_pole_map_plots_every_pole():
    an = el.analyse("hw7", "rrr")
    fig = plotting.pole_map([(c.label, c.lin.poles) for c in an.cases], title="t")
    lines = fig.axes[0].get_lines()[:len(an.cases)]
    for line, c in zip(lines, an.cases, strict=True):
        assert line.get_label() == c.label
        np.testing.assert_array_equal(line.get_xdata(), c.lin.poles.real)
        np.testing.assert_array_equal(line.get_ydata(), c.lin.poles.imag)


def test_bode_crosses_0_db_at_the_gain_crossover():
    """seed002_ijc's joint loops: the plotted continuous |L(jω)| crosses 0 dB at the margins' ω_gc
    (64.66 rad/s, docs/linear.md) to 0.5 %, and the phase there is the phase margin − 180° to 0.5°."""
    from acs.control.joint import IndependentJoint

    irb = acs.load("irb1600")
    plant, _ = irb_plant(irb)
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    ctrl = IndependentJoint(irb, wn=10 * math.pi, zeta=1.0)
    loops = lin.joint_loops(plant, ctrl, q_f - ctrl.steady_state_error(q_f), dt=1e-3)
    fig = plotting.joint_loops_bode(loops, dt=1e-3, title="t")
    ax_m, ax_p = fig.axes[:2]
    solid_m = [ln for ln in ax_m.get_lines() if ln.get_linestyle() == "-" and ln.get_label().startswith("J")]
    solid_p = [ln for ln in ax_p.get_lines() if ln.get_linestyle() == "-"][:len(loops)]
    assert len(solid_m) == len(loops) == irb.nv
    for L, m, p in zip(loops, solid_m, solid_p, strict=True):
        w, mag = np.asarray(m.get_xdata()), np.asarray(m.get_ydata())
        k = int(np.flatnonzero(np.diff(np.sign(mag)))[0])
        w0 = w[k] + (w[k + 1] - w[k]) * mag[k] / (mag[k] - mag[k + 1])
        assert w0 == pytest.approx(L.margins["gain_crossover"], rel=5e-3)
        assert w0 == pytest.approx(64.66, rel=5e-3)
        ph = float(np.interp(w0, w, np.asarray(p.get_ydata())))
        assert ph == pytest.approx(L.margins["phase_margin_deg"] - 180.0, abs=0.5)


def test_pole_spread_figure_plots_both_sets():
    irb = acs.load("irb1600")
    plant, _ = irb_plant(irb)
    q_f = np.array([math.pi, math.pi, math.pi, math.pi / 4, math.pi / 12, 2 * math.pi])
    s = lin.pole_spread(irb, plant, wn=10 * math.pi, q_design=q_f, samples=2, dt=1e-3)
    fig = plotting.pole_spread(s, title="t")
    for ax, key in zip(fig.axes[:2], ("fixed", "coupled"), strict=True):
        pts, star = ax.get_lines()[:2]
        np.testing.assert_array_equal(pts.get_xdata(), s["poles"][key].real)
        np.testing.assert_array_equal(pts.get_ydata(), s["poles"][key].imag)
        assert list(star.get_xdata()) == [-10 * math.pi]


@pytest.mark.slow  # ~3 s of CPU time
def test_simulated_boundary_of_the_zoh_double_integrator(rrr):
    """hw7's exact inverse dynamics (Kp = ωn², Kd = 2ωn) at dt = 1 ms is the ZOH double integrator, whose
    sampled loop leaves the unit disc at ωn·dt = 1 (docs/linear.md): on the 1 % grid around 1000 rad/s the
    simulation is stable up to 995 and not from 1005, and its bisected boundary is 1000 to the bisection's
    1e-5 relative; around 500 rad/s every grid point is stable (no unstable one, no bisection)."""
    q_d = np.array(HW6_TARGETS["rrr"])

    def law(w):
        return InverseDynamics(rrr, *critically_damped_gains(np.full(3, w)))

    def run(predicted):
        return lin.simulated_boundary(Plant(rrr), law, equilibrium=lambda w: q_d, reference=_hold(q_d), dt=1e-3,
                                      predicted=predicted)

    s = run(1000.0)
    assert s["largest_stable"] == pytest.approx(995.0, rel=1e-12)
    assert s["smallest_unstable"] == pytest.approx(1005.0, rel=1e-12)
    assert s["difference"] == pytest.approx(5.0, rel=1e-12) and s["grid_step"] == pytest.approx(10.0, rel=1e-12)
    assert abs(s["simulated"] - 1000.0) <= 1e-5 * 1000.0 and s["simulated_difference"] == abs(s["simulated"] - 1000.0)
    low = run(500.0)
    assert low["largest_stable"] == pytest.approx(500.0 * 1.045, rel=1e-12) and low["smallest_unstable"] is None
    assert math.isnan(low["simulated"])


# acs.linear asks the law (its optional ``jacobians`` and ``internal_state``), not its type

class _PDLaw:
    """A user's joint PD written from scratch (no acs class), with or without its own derivative."""

    def __init__(self, kp, kd, *, jac_scale=None):
        self.kp, self.kd, self.jac_scale = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float), jac_scale
        if jac_scale is None:
            self.jacobians = None  # absent: central differences

    def reset(self):
        pass

    def __call__(self, t, state, ref):
        return self.kp * (ref.q - state.q) + self.kd * (ref.v - state.v)

    def jacobians(self, q, v, ref):
        s = self.jac_scale
        return -s * np.diag(self.kp), -s * np.diag(self.kd), s * np.diag(self.kp)


def test_the_law_is_asked_for_its_jacobians(rrr):
    """A law that writes ``jacobians`` is taken at its word (a deliberately scaled derivative shows it is
    used: K_q = −2 Kp), one without it is differentiated by central differences (K_q = −Kp to 1e-7)."""
    kp, kd = np.array([30.0, 20.0, 10.0]), np.array([3.0, 2.0, 1.0])
    q, v, ref = np.array([0.1, 0.2, 0.3]), np.zeros(3), Reference.at_rest([0.1, 0.2, 0.3])
    Kq, Kv, Kr, how = lin.controller_jacobians(_PDLaw(kp, kd, jac_scale=2.0), q, v, ref)
    assert how == "analytic"
    np.testing.assert_array_equal(Kq, -2 * np.diag(kp))
    np.testing.assert_array_equal(Kr, 2 * np.diag(kp))
    Kq, Kv, Kr, how = lin.controller_jacobians(_PDLaw(kp, kd), q, v, ref)
    assert how == "central differences"
    np.testing.assert_allclose(Kq, -np.diag(kp), rtol=0, atol=1e-7)
    np.testing.assert_allclose(Kv, -np.diag(kd), rtol=0, atol=1e-7)
    with pytest.raises(lin.LinearizationError, match="no analytic derivative"):
        lin.controller_jacobians(_PDLaw(kp, kd), q, v, ref, method="analytic")


def test_a_law_with_an_internal_state_is_refused_in_its_own_words(rrr):
    law = _PDLaw(np.ones(3), np.ones(3))
    law.internal_state = "it integrates the error"
    with pytest.raises(lin.LinearizationError, match="it integrates the error"):
        lin.controller_jacobians(law, np.zeros(3), np.zeros(3), Reference.at_rest(np.zeros(3)))


@pytest.mark.parametrize("law", ["pd_gravity", "pd_gravity_qd", "inverse_dynamics"])
def test_course_laws_jacobians_equal_central_differences(rrr, law):
    """Each course law's written derivative against central differences of its callable (1e-5 relative)."""
    q = np.array([0.3, -0.5, 0.8])
    ref = Reference(q + 0.05, np.array([0.1, -0.2, 0.05]), np.zeros(3))
    kp, kd = decoupled_pd_gains(rrr, q, 6.0)
    ctrl = {"pd_gravity": PDGravity(rrr, kp, kd), "pd_gravity_qd": PDGravity(rrr, kp, kd, at="q_d"),
            "inverse_dynamics": InverseDynamics(rrr, *critically_damped_gains(np.full(3, 8.0)),
                                                mass_matrix_scale=0.5, coriolis_scale=0.3, gravity_scale=0.9)}[law]
    v = np.array([0.2, 0.1, -0.3])
    written = ctrl.jacobians(q, v, ref)
    fd = lin.controller_jacobians_fd(ctrl, q, v, ref)
    for a, b in zip(written, fd):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5 * np.max(np.abs(b)))
