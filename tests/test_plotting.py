"""Figures: each builds on a small real Result, has labelled axes with units, and saves a PNG."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

import acs.plotting as P
import acs.trajectory as tr
from acs import dynamics as dyn
from acs.control.base import PoseReference
from acs.errors import AcsError, InputValueError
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
    assert ylabels[:3] == ["J1 [rad]", "e1 [rad]", "τ1 [N m]"]
    assert ylabels[3:6] == ["J2 [m]", "e2 [m]", "τ2 [N]"]  # the prismatic joint
    assert xlabels[-1] == "t [s]"
    assert "pd+g(q)" in fig._suptitle.get_text() and "rpr" in fig._suptitle.get_text()
    # the plotted data are the run's
    line = fig.axes[0].get_lines()[0]
    np.testing.assert_array_equal(line.get_ydata(), a.q[:, 0])
    np.testing.assert_array_equal(fig.axes[0].get_lines()[1].get_ydata(), a.q_ref[:, 0])
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["q", "q_d"]
    path = P.save(fig, tmp_path / "joint.png")
    _check_png(path)
    assert P.joint_tracking(a, joints=[2]).axes[0].get_ylabel() == "J3 [rad]"
    with pytest.raises(InputValueError):
        P.joint_tracking(a, joints=[5])


def test_task_tracking_with_pose_reference(tmp_path):
    robot = load("rrr")
    x = np.array([0.5, 0.2, 0.6])

    class Hold:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            return dyn.gravity(robot, state.q) - 5.0 * state.v

    res = simulate(Plant(robot), Hold(), q0=[0.1, 0.4, -0.3], reference=PoseReference(x, np.zeros(3), np.zeros(3)),
                   t_final=0.1, dt=0.005)
    fig = P.task_tracking(res)
    assert len(fig.axes) == 4
    ylabels, _ = _labels(fig)
    assert ylabels == ["position [m]", "error [m]", "ZYZ orientation [rad]", "error [rad]"]
    # reference lines on the three position columns, errors equal x_d − x
    assert len(fig.axes[0].get_lines()) == 6
    np.testing.assert_allclose(fig.axes[1].get_lines()[2].get_ydata(), x[2] - res.x[:, 2])
    _check_png(P.save(fig, tmp_path / "task.png"))


def test_wrench_cartesian_and_joint(runs, tmp_path):
    robot, a, _ = runs
    fig = P.wrench(a)
    assert len(fig.axes) == 2 and fig.axes[0].get_ylabel() == "contact force [N]"
    fig2 = P.wrench(a, robot=robot)
    assert len(fig2.axes) == 3 and "Jᵀ h" in fig2.axes[2].get_ylabel()
    _check_png(P.save(fig2, tmp_path / "wrench.png"))


def test_joint_wrench_torques_is_jacobian_transpose(rng):
    from acs.kinematics import jacobian

    robot = load("rpr")
    Q = np.array([robot.random_q(rng) for _ in range(3)])
    H = rng.normal(size=(3, 6))
    tau = P.joint_wrench_torques(robot, Q, H)
    np.testing.assert_allclose(tau[1], jacobian(robot, Q[1]).T @ H[1], rtol=1e-14)


def test_parameters_and_compare(runs, tmp_path):
    robot, a, b = runs
    t = np.linspace(0, 1, 50)
    th = np.column_stack([5 * (1 - np.exp(-t)), 10 * t, -19.6 * t])
    fig = P.parameters(t, th, [5, 10, -19.6], ["I", "F", "G"], units=["kg m²", "N m s", "N m"])
    assert len(fig.axes) == 3 and fig.axes[0].get_ylabel() == "I [kg m²]"
    assert "true = 5" in fig.axes[0].get_legend().get_texts()[1].get_text()
    _check_png(P.save(fig, tmp_path / "theta.png"))
    cmp = P.compare([a, b], ["PD + g(q)", "PD + g(q_d)"], quantity="error")
    assert len(cmp.axes) == 3 and cmp.axes[1].get_ylabel() == "e2 [m]"
    assert [t.get_text() for t in cmp.axes[0].get_legend().get_texts()] == ["PD + g(q)", "PD + g(q_d)"]
    np.testing.assert_allclose(cmp.axes[0].get_lines()[1].get_ydata(), b.q_ref[:, 0] - b.q[:, 0])
    _check_png(P.save(cmp, tmp_path / "compare.png"))
    assert len(P.compare([a, b], ["a", "b"], quantity="q").axes[0].get_lines()) == 3  # two runs + reference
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
    assert len(a.plot("task").axes) == 4
    with pytest.raises(InputValueError):
        a.plot("nope")
