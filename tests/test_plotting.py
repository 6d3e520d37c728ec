"""Figures: each builds on a small real Result, has labelled axes with units, and saves a PNG."""
from __future__ import annotations

from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np
import pytest

import acs.plotting as P
import acs.trajectory as tr
from acs import dynamics as dyn
from acs.control.base import PoseReference
from acs.errors import AcsError, DimensionError, InputValueError
from acs.robot import load
from acs.sim import Plant, simulate

PNG = b"\x89PNG\r\n\x1a\n"


class PDg:
    def __init__(self, robot, kp=60.0, kd=15.0, at="q"):
        self.robot, self.kp, self.kd, self.at = robot, kp, kd, at

    def reset(self):
        pass

    def __call__(self, t, state, ref):
        g = dyn.gravity(self.robot, state.q if self.at == "q" else ref.q)
        return self.kp * (ref.q - state.q) + self.kd * (ref.v - state.v) + g


@pytest.fixture(scope="module")
def runs():
    robot = load("rpr")
    ref = tr.quintic(np.zeros(3), [0.4, 0.1, -0.3], 0.2)
    a = simulate(Plant(robot), PDg(robot), q0=np.zeros(3), reference=ref, t_final=0.3, dt=0.005, name="pd+g(q)")
    b = simulate(Plant(robot), PDg(robot, at="q_d"), q0=np.zeros(3), reference=ref, t_final=0.3, dt=0.005,
                 name="pd+g(q_d)")
    return robot, a, b


def _check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 5000


def _labels(fig):
    return [ax.get_ylabel() for ax in fig.axes if ax.get_visible()], [ax.get_xlabel() for ax in fig.axes]


def test_joint_tracking(runs, tmp_path):
    robot, a, _ = runs
    fig = P.joint_tracking(a)
    assert len(fig.axes) == 9
    ylabels, xlabels = _labels(fig)
    # the error column is drawn in the unit that fits its peak (the fixture's peaks are ≥ 0.01: rad, m)
    assert min(np.max(np.abs(a.q_ref[:, j] - a.q[:, j])) for j in (0, 1)) >= 1e-2
    assert ylabels[:3] == ["q1 [rad]", "e1 [rad]", "τ1 [N m]"]
    assert ylabels[3:6] == ["q2 [m]", "e2 [m]", "τ2 [N]"]  # the prismatic joint
    np.testing.assert_allclose(fig.axes[4].get_lines()[0].get_ydata(), a.q_ref[:, 1] - a.q[:, 1])
    assert xlabels[-1] == "t [s]"
    assert "pd+g(q)" in fig._suptitle.get_text() and "rpr" in fig._suptitle.get_text()
    # the plotted data are the run's
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_array_equal(line.get_ydata(), a.q[:, 0])
    np.testing.assert_array_equal(fig.axes[0].get_lines()[1].get_ydata(), a.q_ref[:, 0])
    # one figure legend, outside every axes (inside it would cover some joint's curve)
    assert fig.axes[0].get_legend() is None and len(fig.legends) == 1
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["q (measured)", "q_d (reference)"]
    fig.canvas.draw()
    leg = fig.legends[0].get_window_extent()
    assert all(leg.y1 <= ax.get_window_extent().y0 for ax in fig.axes)
    assert fig.axes[0].get_lines()[1].get_linestyle() == "--"  # the reference is dashed
    path = P.save(fig, tmp_path / "joint.png")
    _check_png(path)
    assert P.joint_tracking(a, joints=[2]).axes[0].get_ylabel() == "q3 [rad]"
    with pytest.raises(InputValueError):
        P.joint_tracking(a, joints=[5])


def _by_label(fig):
    return {ax.get_label(): ax for ax in fig.axes}


def test_task_tracking_with_pose_reference(rrr, tmp_path):
    robot = rrr
    x = np.array([0.5, 0.2, 0.6])

    class Hold:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            return dyn.gravity(robot, state.q) - 5.0 * state.v

    res = simulate(Plant(robot), Hold(), q0=[0.1, 0.4, -0.3], reference=PoseReference(x, np.zeros(3), np.zeros(3)),
                   t_final=0.1, dt=0.005)
    fig = P.task_tracking(res, title=P.run_title("hw9", "rrr", "hold"))
    assert fig._suptitle.get_text() == "hw9 · rrr — hold"
    ax = _by_label(fig)
    # all-revolute arm, orientation free: pose | errors (+ log norm) | torques + joint positions
    assert sorted(ax) == ["err_norm", "ori", "pos", "pos_err", "q", "tau_rev"]
    assert ax["pos"].get_ylabel() == "position [m]" and ax["ori"].get_ylabel() == "ZYZ angles [rad]"
    assert ax["tau_rev"].get_ylabel() == "τ [N m]" and ax["q"].get_ylabel() == "q [rad]"
    assert ax["err_norm"].get_yscale() == "log"
    # reference lines (dashed, drawn over the measured ones) on the three position columns only
    lines = ax["pos"].get_lines()
    assert len(lines) == 6 and [ln.get_linestyle() for ln in lines[3:]] == ["--"] * 3
    assert len(ax["ori"].get_lines()) == 3 and "not controlled" in ax["ori"].get_title()
    # the errors are x_d − x, in the unit their peak calls for
    err = x - res.x[:, :3]
    factor, unit = P.error_scale(np.max(np.abs(err)), "m")
    assert ax["pos_err"].get_ylabel() == f"position error [{unit}]"
    np.testing.assert_allclose(ax["pos_err"].get_lines()[2].get_ydata(), factor * err[:, 2])
    np.testing.assert_allclose(ax["err_norm"].get_lines()[0].get_ydata()[1:], np.linalg.norm(err, axis=1)[1:])
    _check_png(P.save(fig, tmp_path / "task.png"))
    with pytest.raises(InputValueError):
        P.task_tracking(res, rows=[6])


def test_task_tracking_prismatic_efforts_apart(runs):
    # the RPR arm: revolute torques [N m] and the prismatic joint's force [N] on separate axes
    _, a, _ = runs
    ax = _by_label(P.task_tracking(a, rows=[0, 1, 2, 3]))
    assert ax["tau_rev"].get_ylabel() == "τ [N m]" and ax["tau_pri"].get_ylabel() == "τ [N]"
    assert [ln.get_label() for ln in ax["tau_rev"].get_lines()] == ["τ1", "τ3"]
    assert [ln.get_label() for ln in ax["tau_pri"].get_lines()] == ["τ2"]
    assert ax["ori_err"].get_ylabel().startswith("orientation error [") and "q" not in ax


def test_wrench_cartesian_and_joint(runs, tmp_path):
    robot, a, _ = runs
    # no contact: one force axes saying so (no empty moment axes)
    fig = P.wrench(a)
    assert len(fig.axes) == 1 and fig.axes[0].get_ylabel() == "contact force [N]"
    assert "no contact" in fig.axes[0].get_title()
    # a contact along z with a moment about x, a desired f_z: zero components left out and named
    W = np.zeros_like(a.wrench)
    W[5:, 2] = 20.0
    W[5:, 3] = 0.5
    FR = np.zeros_like(a.force_ref)
    FR[:, 2] = 15.0
    c = replace(a, wrench=W, force_ref=FR)
    fig2 = P.wrench(c, robot=robot)
    assert len(fig2.axes) == 3
    f_ax, m_ax, j_ax = fig2.axes
    assert [ln.get_label() for ln in f_ax.get_lines() if not ln.get_label().startswith("_")] == ["f_z", "f_z desired"]
    assert "f_x = f_y ≡ 0" in f_ax.get_title() and m_ax.get_ylabel() == "contact moment [N m]"
    assert f_ax.get_lines()[1].get_linestyle() == "--"
    assert j_ax.get_ylabel() == "τ_ext = Jᵀ h [N m, N]"  # RPR: both units
    assert [t.get_text() for t in j_ax.get_legend().get_texts()] == ["J1 [N m]", "J2 [N]", "J3 [N m]"]
    np.testing.assert_allclose(j_ax.get_lines()[1].get_ydata(), dyn.joint_wrench_torques(robot, a.q, W)[:, 1])
    _check_png(P.save(fig2, tmp_path / "wrench.png"))


def test_joint_wrench_torques_is_jacobian_transpose(rpr, rng):
    from acs.kinematics import jacobian

    robot = rpr
    Q = np.array([robot.random_q(rng) for _ in range(3)])
    H = rng.normal(size=(3, 6))
    tau = dyn.joint_wrench_torques(robot, Q, H)
    np.testing.assert_allclose(tau[1], jacobian(robot, Q[1]).T @ H[1], rtol=1e-14)


def test_parameters_and_compare(runs, tmp_path):
    robot, a, b = runs
    t = np.linspace(0, 1, 50)
    th = np.column_stack([5 * (1 - np.exp(-t)), 10 * t, -19.6 * t])
    fig = P.parameters(t, th, [5, 10, -19.6], ["I", "F", "G"], units=["kg m²", "N m s", "N m"])
    assert len(fig.axes) == 3 and fig.axes[0].get_ylabel() == "I [kg m²]"
    assert fig.axes[1].get_ylabel() == "F [N m s]"
    assert not fig.axes[0].texts
    # an estimate that never moves is said to be unexcited, not left to look like a bug
    frozen = P.parameters(t, np.column_stack([th[:, 0], np.full(t.size, 7.0)]), [5, 10], ["I", "m_1"])
    assert [x.get_text() for x in frozen.axes[1].texts] == ["θ̂ unchanged: the reference does not excite it"]
    assert "true I = 5" in fig.axes[0].get_legend().get_texts()[1].get_text()
    with pytest.raises(DimensionError):
        P.parameters(t, th, [5, 10, -19.6], ["I", "F"])
    _check_png(P.save(fig, tmp_path / "theta.png"))
    cmp = P.compare([a, b], ["PD + g(q)", "PD + g(q_d)"], quantity="error", difference=False)
    peak2 = max(np.max(np.abs(r.q_ref[:, 1] - r.q[:, 1])) for r in (a, b))
    assert len(cmp.axes) == 3 and cmp.axes[1].get_ylabel() == f"e2 [{P.error_scale(peak2, 'm')[1]}]"
    assert [t.get_text() for t in cmp.axes[0].get_legend().get_texts()] == ["PD + g(q)", "PD + g(q_d)"]
    f0 = P.error_scale(max(np.max(np.abs(r.q_ref[:, 0] - r.q[:, 0])) for r in (a, b)), "rad")[0]
    np.testing.assert_allclose(cmp.axes[0].get_lines()[1].get_ydata(), f0 * (b.q_ref[:, 0] - b.q[:, 0]))
    _check_png(P.save(cmp, tmp_path / "compare.png"))
    assert len(P.compare([a, b], ["a", "b"], quantity="q").axes[0].get_lines()) == 3  # two runs + reference
    # two runs on one grid: a difference column (b − a) beside the overlay, in readable units
    dif = P.compare([a, b], ["g(q)", "g(q_d)"], quantity="q")
    assert len(dif.axes) == 6 and dif.axes[1].get_title() == "difference: g(q_d) − g(q)"
    d1 = b.q[:, 1] - a.q[:, 1]
    factor, unit = P.error_scale(np.max(np.abs(d1)), "m")
    assert dif.axes[3].get_ylabel() == f"Δq2 [{unit}]"
    np.testing.assert_allclose(dif.axes[3].get_lines()[0].get_ydata(), factor * d1)
    with pytest.raises(InputValueError):
        P.compare([a, b, a], ["a", "b", "c"], difference=True)
    # errors 10⁴× apart: |e| on log axes (on a linear one the small run would be a flat line at 0)
    tiny = replace(a, q=a.q_ref - 1e-4 * (a.q_ref - a.q))
    lg = P.compare([a, tiny], ["PD", "ID"], quantity="error", difference=False)
    assert [ax.get_yscale() for ax in lg.axes] == ["log"] * 3 and lg.axes[0].get_ylabel() == "|e1| [rad] (log)"
    np.testing.assert_allclose(lg.axes[0].get_lines()[1].get_ydata()[1:], 1e-4 * np.abs(a.q_ref - a.q)[1:, 0])
    assert "log scale" in lg._suptitle.get_text()
    same_order = P.compare([a, b], ["g(q)", "g(q_d)"], quantity="error", difference=False)
    assert same_order.axes[0].get_yscale() == "linear"  # errors of one order stay on linear axes
    # horizons differ: the reference is the longest run's, over the whole time axis
    short = replace(a, **{k: getattr(a, k)[:20] for k in a._ARRAYS if k != "x_ref_mask"})
    ref_line = P.compare([short, b], ["short", "b"], quantity="q").axes[0].get_lines()[-1]
    assert ref_line.get_label() == "reference" and ref_line.get_linestyle() == "--"
    np.testing.assert_array_equal(ref_line.get_xdata(), b.t)
    with pytest.raises(InputValueError):
        P.compare([a, b], ["only one"])
    with pytest.raises(InputValueError):
        P.compare([a], ["a"], quantity="jerk")


def test_identification_figures(tmp_path):
    counts = np.array([10, 100, 1000])
    err = 0.1 / np.sqrt(counts)
    fig = P.identification_error(counts, err, slope=-0.5)
    assert fig.axes[0].get_xscale() == "log" and fig.axes[0].get_yscale() == "log"
    assert "N" in fig.axes[0].get_xlabel()
    beta = np.array([[1.1, 2.2], [1.01, 2.02], [1.0, 2.0]])
    fig2 = P.identification_estimates(counts, beta, [1.0, 2.0], ["β1", "β2"], std=0.1 * np.ones((3, 2)))
    assert sum(ax.get_visible() for ax in fig2.axes) == 2
    _check_png(P.save(fig, tmp_path / "err.png"))
    _check_png(P.save(fig2, tmp_path / "est.png"))


def test_save_never_leaves_pyplot_figures_and_reports_unwritable(runs, tmp_path):
    _, a, _ = runs
    before = plt.get_fignums()
    P.save(P.joint_tracking(a), tmp_path / "sub" / "dir" / "j")  # suffix added, folders made
    assert (tmp_path / "sub" / "dir" / "j.png").is_file()
    assert plt.get_fignums() == before
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(AcsError, match="cannot write"):
        P.save(P.joint_tracking(a), blocker / "x.png")


def test_result_plot_delegates(runs):
    _, a, _ = runs
    assert len(a.plot("joint").axes) == 9
    assert len(a.plot("task").axes) == 6
    assert len(a.plot("wrench").axes) == 1
    with pytest.raises(InputValueError):
        a.plot("nope")


def test_error_scale_and_round_off_is_drawn_flat(runs):
    assert P.error_scale(0.25, "m") == (1.0, "m")
    assert P.error_scale(0.01, "rad") == (1.0, "rad")
    assert P.error_scale(4e-3, "m") == (1e3, "mm")
    assert P.error_scale(5e-5, "rad") == (1e6, "µrad")
    assert P.error_scale(3e-12, "m") == (1e9, "nm")
    assert P.error_scale(0.0, "rad") == (1e9, "nrad")
    # an exact tracking (error at round-off) is flat on a ±1 nm axis with its peak written, not noise
    _, a, _ = runs
    exact = replace(a, q_ref=a.q + 1e-13 * np.sin(np.arange(a.t.size))[:, None])
    fig = P.joint_tracking(exact)
    ax_e = fig.axes[1]
    assert ax_e.get_ylabel() == "e1 [nrad]"
    lo, hi = ax_e.get_ylim()
    assert hi - lo >= 2.0
    assert any("zero to round-off" in t.get_text() for t in ax_e.texts)
    # a torque constant to round-off keeps a y-range of at least 0.1 % of its value
    flat = replace(a, tau=np.full_like(a.tau, 150.0) + 1e-11 * np.cos(np.arange(a.t.size))[:, None])
    lo, hi = P.joint_tracking(flat).axes[2].get_ylim()
    assert hi - lo >= 0.15 and lo < 150.0 < hi


def test_many_entry_legends_sit_outside_the_axes(runs):
    _, a, b = runs
    labels = ["r1", "r2", "r3", "r4"]
    fig = P.compare([a, b, a, b], labels, quantity="tau")
    fig.canvas.draw()
    ax = fig.axes[0]
    leg = ax.get_legend().get_window_extent()
    box = ax.get_window_extent()
    assert leg.x0 >= box.x1  # right of the data, covering none of it
    assert [t.get_text() for t in ax.get_legend().get_texts()] == labels


def test_run_title_and_base_parameter_units():
    assert P.run_title("hw6", "irb1600", "PD + g(q)") == "hw6 · irb1600 — PD + g(q)"
    assert P.base_parameter_unit("β2 = Izz1 + 0.8 mx2 + Izz2 + Iyy3") == "kg m²"
    assert P.base_parameter_unit("β1 = mx1 + mx2") == "kg m"
    assert P.base_parameter_unit("β3 = m2 + m3") == "kg"
    assert P.base_parameter_unit("β9 = something") == ""


def test_identification_axes_are_readable():
    counts = np.array([20, 100, 500])
    beta = np.array([[1.1, 2.2, 0.3], [1.01, 2.02, 0.31], [1.0, 2.0, 0.3]])
    fig = P.identification_estimates(counts, beta, [1.0, 2.0, 0.3], ["β1 = m2 + m3", "β2 = mx3", "β3 = Izz3"])
    fig.canvas.draw()
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == ["[kg]", "[kg m]", "[kg m²]"]
    # sample counts as plain integers, no minor labels; the lowest axes of each column are labelled
    assert [t.get_text() for t in visible[-1].get_xticklabels()] == ["20", "100", "500"]
    assert all(t.get_text() == "" for t in visible[-1].xaxis.get_minorticklabels())
    assert visible[1].get_xlabel() == "number of samples N" and visible[-1].get_xlabel() == "number of samples N"


def test_step_response_against_closed_forms():
    t = np.linspace(0.0, 10.0, 100001)
    # first order, time constant 0.5 s: the 2 % band is reached at τ ln 50
    y = 1.0 - np.exp(-t / 0.5)
    info = P.step_response(t, y, np.ones_like(t))
    assert info["t_settle"] == pytest.approx(0.5 * np.log(50.0), abs=2e-4) and info["overshoot"] == 0.0
    # second order, ζ = 0.3, ωn = 4: overshoot exp(−ζπ/√(1−ζ²)), peak at π/ω_d
    z, wn = 0.3, 4.0
    wd = wn * np.sqrt(1 - z * z)
    y = 2.0 * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / np.sqrt(1 - z * z) * np.sin(wd * t)))
    info = P.step_response(t, y, np.full_like(t, 2.0))
    assert info["overshoot"] == pytest.approx(100 * np.exp(-z * np.pi / np.sqrt(1 - z * z)), rel=1e-6)
    assert info["t_peak"] == pytest.approx(np.pi / wd, abs=2e-4)
    # a step at t = 1 s, a reference that is a trajectory, a run that never settles
    r = np.where(t >= 1.0, 1.0, 0.0)
    y = np.where(t >= 1.0, 1.0 - np.exp(-(t - 1.0) / 0.5), 0.0)
    assert P.step_response(t, y, r)["t_settle"] == pytest.approx(1.0 + 0.5 * np.log(50.0), abs=2e-4)
    assert P.step_response(t, np.sin(t), np.sin(t)) is None
    assert P.step_response(t, 0.5 * (1 - np.exp(-t)), np.ones_like(t))["t_settle"] == np.inf


@pytest.mark.slow  # ~2 s of CPU time
def test_joint_tracking_marks_the_step_and_zooms_on_the_transient(rpr):
    robot = rpr
    ref = tr.step(np.zeros(3), [0.3, 0.05, -0.2], 0.5)
    res = simulate(Plant(robot), PDg(robot, kp=100.0, kd=20.0), q0=np.zeros(3), reference=ref, t_final=20.0, dt=0.001)
    fig = P.joint_tracking(res)
    settle = [P.step_response(res.t, res.q[:, j], res.q_ref[:, j])["t_settle"] for j in range(3)]
    lo, hi = fig.axes[0].get_xlim()
    assert lo == 0.0 and hi == pytest.approx(0.5 + 2.5 * (max(settle) - 0.5)) and hi < 5.0
    assert "of the 20 s run" in fig._suptitle.get_text()
    vlines = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == ":"]
    assert len(vlines) == 1 and vlines[0].get_xdata()[0] == pytest.approx(settle[0])
    # a run that does not settle within a quarter of its length keeps the whole axis
    short = simulate(Plant(robot), PDg(robot, kp=100.0, kd=20.0), q0=np.zeros(3), reference=ref, t_final=2.0, dt=0.001)
    assert P.joint_tracking(short).axes[0].get_xlim()[1] >= 2.0


def test_compare_draws_each_runs_own_reference_when_they_differ(runs):
    robot, a, _ = runs
    b = simulate(Plant(robot), PDg(robot), q0=np.zeros(3), reference=tr.constant([0.4, 0.1, -0.3]), t_final=0.3,
                 dt=0.005)
    labels = [ln.get_label() for ln in P.compare([a, b], ["quintic", "step"], difference=False).axes[0].get_lines()]
    assert "reference of quintic" in labels and "reference of step" in labels
    same = [ln.get_label() for ln in P.compare([a, a], ["one", "two"], difference=False).axes[0].get_lines()]
    assert same.count("reference") == 1 and not any(lab.startswith("reference of") for lab in same)


def test_one_error_unit_per_figure(rpr):
    """Rows whose errors differ by 1000× share the unit of the largest (no mrad beside µrad)."""
    robot = rpr
    ref = tr.step(np.zeros(3), [0.3, 0.0, 3e-4], 0.05)  # joint 1: 0.3 rad step, joint 3: 0.3 mrad step
    res = simulate(Plant(robot), PDg(robot, kp=100.0, kd=20.0), q0=np.zeros(3), reference=ref, t_final=0.5, dt=0.001)
    fig = P.joint_tracking(res)
    labels = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel().startswith("e")]
    assert labels[0] == "e1 [rad]" and labels[2] == "e3 [rad]"  # joint 3 alone would be drawn in mrad/µrad
    assert P.error_scale(3e-4, "rad")[1] != "rad"
    cmp = P.compare([res, res], ["a", "b"], quantity="error", difference=False)
    rows = [ax.get_ylabel() for ax in cmp.axes if ax.get_visible() and ax.get_ylabel()]
    assert rows[0].endswith("[rad]") and rows[2].endswith("[rad]")  # the revolute joints share one unit
