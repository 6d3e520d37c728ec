"""The simulator: integrator accuracy (energy), zero-order hold, motors, external wrench, friction,
guard, fixed-shape Result and its files. Each check is against an independent computation."""
from __future__ import annotations

import csv
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from acs import dynamics as dyn
from acs import kinematics as kin
from acs.control.base import PoseReference, Reference, State
from acs.errors import InputValueError
from acs.robot import load
from acs.robots.link1 import F_VISCOUS, G_GRAVITY, I_JOINT
from acs.sim import MotorModel, Plant, Result, simulate

Q0 = np.array([0.3, 0.5, -0.4, 0.8, 0.6, -0.2])
V0 = np.array([0.5, -0.3, 0.4, 1.0, -0.8, 0.6])


class Zero:
    """τ = 0."""

    def __init__(self, n: int) -> None:
        self.n = n

    def reset(self) -> None:
        pass

    def __call__(self, t, state, ref):
        return np.zeros(self.n)


class Recorder:
    """Returns a seeded random torque per call and records the call times."""

    def __init__(self, n: int, scale: float = 20.0) -> None:
        self.n, self.scale = n, scale
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(7)
        self.times: list[float] = []
        self.taus: list[np.ndarray] = []

    def __call__(self, t, state, ref):
        self.times.append(t)
        tau = self.scale * self.rng.normal(size=self.n)
        self.taus.append(tau)
        return tau


class PDGain:
    """τ = kp (q_d − q) − kd q̇ (any sign: a negative kp destabilises)."""

    def __init__(self, kp: float, kd: float) -> None:
        self.kp, self.kd = kp, kd

    def reset(self) -> None:
        pass

    def __call__(self, t, state, ref):
        return self.kp * (ref.q - state.q) - self.kd * state.v


@pytest.fixture(scope="module")
def irb():
    return load("irb1600")


def _rest(q):
    q = np.asarray(q, dtype=float)
    return Reference(q, np.zeros_like(q), np.zeros_like(q))


def _energies(plant, res):
    E = np.array([plant.energy(q, v) for q, v in zip(res.q, res.v)])
    K = E - np.array([plant.energy(q, np.zeros_like(v)) for q, v in zip(res.q, res.v)])
    return E, K


# ----------------------------------------------------------------------------- energy


def test_free_fall_energy_drift_rk4_below_1e6(irb):
    """τ = 0, no friction, no motors: RK4 at 1 ms over 5 s conserves T + U to < 1e-6 relative.

    Relative to the largest kinetic energy of the run (the potential's zero is arbitrary);
    measured 2.3e-8 (E0 = 1310 J, max T = 1311 J)."""
    plant = Plant(irb, joint_friction=False)
    res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=5.0, dt=1e-3, log_pose=False)
    assert res.status == "ok" and res.t.size == 5001
    E, K = _energies(plant, res)
    scale = max(abs(E[0]), K.max())
    drift = np.abs(E - E[0]).max() / scale
    assert K.max() > 100.0  # the arm does fall: a real test of the integrator
    assert drift < 1e-6
    # energy is the independent Pinocchio T + U with the facade
    assert E[0] == pytest.approx(dyn.kinetic_energy(irb, Q0, V0) + dyn.potential_energy(irb, Q0), rel=1e-12)


def test_semi_implicit_euler_drift_shrinks_with_step(irb):
    plant = Plant(irb, joint_friction=False)
    drifts = []
    for dt in (2e-3, 1e-3, 5e-4):
        res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=1.0, dt=dt, method="euler",
                       log_pose=False)
        E, K = _energies(plant, res)
        drifts.append(np.abs(E - E[0]).max() / max(abs(E[0]), K.max()))
    # first order: halving the step roughly halves the drift
    assert drifts[0] > 1.5 * drifts[1] > 2.25 * drifts[2]
    assert drifts[2] < 1e-2


# ----------------------------------------------------------------------------- zero-order hold


def _rk4_by_hand(model, data, q, v, tau, h):
    f = lambda q_, v_: np.array(pin.aba(model, data, q_, v_, tau))
    a1 = f(q, v)
    a2 = f(q + 0.5 * h * v, v + 0.5 * h * a1)
    v2 = v + 0.5 * h * a1
    v3 = v + 0.5 * h * a2
    a3 = f(q + 0.5 * h * v2, v3)
    v4 = v + h * a3
    a4 = f(q + h * v3, v4)
    return q + h / 6 * (v + 2 * v2 + 2 * v3 + v4), v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


@pytest.mark.parametrize("substeps", [1, 3])
def test_zero_order_hold_and_substeps(irb, substeps):
    """The controller is called once per period at t = k dt; its torque is held over the period
    while the plant takes `substeps` RK4 steps of dt / substeps (checked against a hand RK4)."""
    plant = Plant(irb, joint_friction=False)
    ctrl = Recorder(6)
    dt, n_per = 0.01, 20
    res = simulate(plant, ctrl, q0=Q0, v0=V0, reference=_rest(Q0), t_final=n_per * dt, dt=dt, substeps=substeps)
    assert len(ctrl.times) == n_per + 1
    np.testing.assert_allclose(ctrl.times, np.arange(n_per + 1) * dt, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(res.tau, np.array(ctrl.taus))
    model, data = irb.model, irb.model.createData()
    q, v = Q0.copy(), V0.copy()
    h = dt / substeps
    for k in range(n_per):
        np.testing.assert_allclose(res.q[k], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(res.v[k], v, rtol=0, atol=1e-11)
        np.testing.assert_allclose(res.a[k], pin.aba(model, data, q, v, ctrl.taus[k]), rtol=0, atol=1e-9)
        for _ in range(substeps):
            q, v = _rk4_by_hand(model, data, q, v, ctrl.taus[k], h)
    np.testing.assert_allclose(res.q[-1], q, rtol=0, atol=1e-12)


def test_substeps_improve_accuracy_of_the_held_torque_response(irb):
    """With the torque held, more substeps converge to the exact ZOH response (RK4: 4th order)."""
    plant = Plant(irb, joint_friction=False)
    ref = simulate(plant, Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.02, substeps=16).q[-1]
    e1 = np.abs(simulate(plant, Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.02, substeps=1).q[-1] - ref).max()
    e2 = np.abs(simulate(plant, Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.02, substeps=2).q[-1] - ref).max()
    assert e1 > 8 * e2 > 0


# ----------------------------------------------------------------------------- bad input and guard


@pytest.mark.parametrize("kwargs, match", [
    (dict(t_final=1.0, dt=0.3), "not a whole number"),
    (dict(t_final=0.0105, dt=0.001), "not a whole number"),
    (dict(t_final=1.0, dt=0.01, substeps=0), "substeps"),
    (dict(t_final=1.0, dt=0.01, substeps=1.5), "substeps"),
    (dict(t_final=1.0, dt=-0.01), "dt"),
    (dict(t_final=1.0, dt=0.01, method="rk45"), "method"),
])
def test_bad_arguments(irb, kwargs, match):
    with pytest.raises(InputValueError, match=match):
        simulate(Plant(irb), Zero(6), q0=Q0, reference=_rest(Q0), **kwargs)


def test_whole_ratio_with_rounding_is_accepted(irb):
    res = simulate(Plant(irb), Zero(6), q0=Q0, reference=_rest(Q0), t_final=0.3, dt=0.1, log_pose=False)
    assert res.t.size == 4  # 0.3 / 0.1 = 2.9999999999999996


def test_guard_stops_diverging_run_with_time_and_joint(irb):
    plant = Plant(irb, joint_friction=False)
    res = simulate(plant, PDGain(kp=-5e4, kd=0.0), q0=Q0, reference=_rest(Q0 + 0.01), t_final=5.0, dt=1e-3,
                   v_max=50.0)
    assert res.status == "diverged"
    assert res.fail_time is not None and 0 < res.fail_time < 5.0
    assert res.fail_joint is not None and 0 <= res.fail_joint < 6
    assert f"joint {res.fail_joint + 1}" in res.message and f"{res.fail_time:.4f}" in res.message
    # the logs stop at the last good sample, every array with the same number of rows
    N = res.t.size
    assert N < 5001 and res.t[-1] == pytest.approx(res.fail_time - 1e-3)
    for name in Result._ARRAYS[1:]:
        arr = getattr(res, name)
        if arr.ndim == 2:
            assert arr.shape[0] == N, name
    assert np.all(np.isfinite(res.q)) and np.abs(res.v).max() <= 50.0


def test_guard_on_non_finite_torque(irb):
    class NaNAfter:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            tau = np.zeros(6)
            if t >= 0.05:
                tau[2] = np.nan
            return tau

    res = simulate(Plant(irb), NaNAfter(), q0=Q0, reference=_rest(Q0), t_final=1.0, dt=0.01)
    assert res.status == "diverged" and res.fail_joint == 2
    assert res.fail_time == pytest.approx(0.05)
    assert "joint 3" in res.message


# ----------------------------------------------------------------------------- Result


def test_result_shapes_and_files(irb, tmp_path):
    plant = Plant(irb)
    res = simulate(plant, Recorder(6, 1.0), q0=Q0, reference=_rest(Q0), t_final=0.05, dt=0.01, name="shapes")
    N = 6
    assert res.t.shape == (N,)
    np.testing.assert_allclose(res.t, np.arange(N) * 0.01, atol=1e-15)
    for name in ("q", "v", "a", "tau", "q_ref", "v_ref", "a_ref"):
        assert getattr(res, name).shape == (N, 6), name
    for name in ("x", "xd", "x_ref", "xd_ref", "force_ref", "wrench"):
        assert getattr(res, name).shape == (N, 6), name
    assert res.x_ref_mask.shape == (6,) and res.ref_kind == "joint"
    # x is the end-effector pose from the facade
    np.testing.assert_allclose(res.x[3], kin.pose_vector(irb, res.q[3]), atol=1e-12)
    np.testing.assert_allclose(res.final_error(), res.q_ref[-1] - res.q[-1])
    assert res.meta["dt"] == 0.01 and res.meta["name"] == "shapes"
    # npz round trip
    res.metrics["peak_tau"] = float(np.abs(res.tau).max())
    back = Result.load_npz(res.save_npz(tmp_path / "run.npz"))
    for name in Result._ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name), err_msg=name)
    assert (back.status, back.ref_kind, back.robot_name, back.fail_time) == ("ok", "joint", "irb1600", None)
    np.testing.assert_equal(back.metrics, res.metrics)  # NaN-aware: the limit metrics hold NaN "never" times
    assert back.meta["method"] == "rk4"
    # csv: header and values
    path = res.save_csv(tmp_path / "run.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    header, table = rows[0], np.array(rows[1:], dtype=float)
    assert header[:3] == ["t", "q1", "q2"] and table.shape == (N, len(header))
    np.testing.assert_allclose(table[:, header.index("q4")], res.q[:, 3], rtol=1e-15)
    np.testing.assert_allclose(table[:, header.index("tau6")], res.tau[:, 5], rtol=1e-15)
    np.testing.assert_allclose(table[:, header.index("x1")], res.x[:, 0], rtol=1e-15)


def test_pose_reference_run_shapes(irb):
    class Hold:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            assert isinstance(ref, PoseReference)
            return dyn.gravity(irb, state.q)

    target = np.array([0.8, 0.1, 1.0])
    res = simulate(Plant(irb), Hold(), q0=Q0, reference=PoseReference(target, np.zeros(3), np.zeros(3)),
                   t_final=0.03, dt=0.01)
    assert res.ref_kind == "pose" and res.x_ref.shape == (4, 6)
    np.testing.assert_array_equal(res.x_ref_mask, [True] * 3 + [False] * 3)
    np.testing.assert_array_equal(res.x_ref[:, :3], np.tile(target, (4, 1)))
    np.testing.assert_array_equal(res.x_ref[:, 3:], res.x[:, 3:])  # unreferenced columns: measured
    np.testing.assert_allclose(res.final_error(), target - res.x[-1, :3])


# ----------------------------------------------------------------------------- plant physics


def test_motor_armature_adds_reflected_inertia(irb, rng):
    motors = MotorModel.from_robot(irb)
    plant = Plant(irb, motors=motors, joint_friction=False)
    J = np.array([m.rotor_inertia for m in irb.motors])
    r = np.array([m.gear_ratio for m in irb.motors])
    np.testing.assert_allclose(motors.reflected_inertia, r**2 * J, rtol=1e-15)
    for _ in range(3):
        q, v, tau = irb.random_q(rng), rng.normal(size=6), 50 * rng.normal(size=6)
        B = dyn.mass_matrix(irb, q) + np.diag(r**2 * J)
        expected = np.linalg.solve(B, tau - dyn.nonlinear_effects(irb, q, v))
        np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), expected, rtol=1e-9, atol=1e-9)
        # energy includes the rotors: ½ q̇ᵀ (B + diag r²J) q̇ + U
        E = 0.5 * v @ B @ v + dyn.potential_energy(irb, q)
        assert plant.energy(q, v) == pytest.approx(E, rel=1e-12)


def test_motor_damping_and_coulomb(irb, rng):
    alpha = 0.5
    motors = MotorModel.from_robot(irb, alpha=alpha, coulomb=np.full(6, 2.0))
    plant = Plant(irb, motors=motors, joint_friction=False)
    J = np.array([m.rotor_inertia for m in irb.motors])
    r = np.array([m.gear_ratio for m in irb.motors])
    np.testing.assert_allclose(motors.reflected_damping, r**2 * alpha * J, rtol=1e-15)
    q, v, tau = irb.random_q(rng), rng.normal(size=6), 30 * rng.normal(size=6)
    friction = r**2 * alpha * J * v + 2.0 * np.tanh(v / 1e-3)
    B = dyn.mass_matrix(irb, q) + np.diag(r**2 * J)
    expected = np.linalg.solve(B, tau - friction - dyn.nonlinear_effects(irb, q, v))
    np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), expected, rtol=1e-9, atol=1e-9)


def test_external_wrench_equals_jacobian_transpose_torque(irb, rng):
    """A wrench h = [f; m] on the end effector (world axes, moment about the ee origin) gives the
    same acceleration as τ = Jᵀ h with the geometric Jacobian of acs.kinematics."""
    for _ in range(3):
        h = np.concatenate([30 * rng.normal(size=3), 5 * rng.normal(size=3)])
        q, v, tau = irb.random_q(rng), rng.normal(size=6), 20 * rng.normal(size=6)
        pushed = Plant(irb, external_wrench=lambda t, h=h: h, joint_friction=False)
        free = Plant(irb, joint_friction=False)
        J = kin.jacobian(irb, q)
        np.testing.assert_allclose(pushed.acceleration(0.0, q, v, tau), free.acceleration(0.0, q, v, tau + J.T @ h),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(pushed.wrench(0.0, q, v), h)


def test_external_wrench_on_another_frame(irb, rng):
    q, v = irb.random_q(rng), np.zeros(6)
    f = np.array([0.0, 0.0, -40.0, 0.0, 0.0, 0.0])
    pushed = Plant(irb, external_wrench=lambda t: f, wrench_frame="link3", joint_friction=False)
    J = kin.jacobian(irb, q, "link3")
    np.testing.assert_allclose(pushed.acceleration(0.0, q, v, np.zeros(6)),
                               Plant(irb, joint_friction=False).acceleration(0.0, q, v, J.T @ f), rtol=1e-9, atol=1e-9)


def test_link1_viscous_damping_free_decay_matches_ode():
    """link1's URDF damping F = 10 acts: a free decay matches I q̈ + F q̇ + G sin q = 0 solved by
    scipy at tight tolerance (and differs clearly from the undamped run)."""
    robot = load("link1")
    q0 = math.pi - 0.6  # near the stable "down" position (q = 0 points up, G < 0)
    res = simulate(Plant(robot), Zero(1), q0=[q0], v0=[0.5], reference=_rest([q0]), t_final=3.0, dt=1e-3,
                   log_pose=False)

    def rhs(t, y):
        return [y[1], -(F_VISCOUS * y[1] + G_GRAVITY * math.sin(y[0])) / I_JOINT]

    sol = solve_ivp(rhs, (0.0, 3.0), [q0, 0.5], t_eval=res.t, rtol=1e-12, atol=1e-13, method="DOP853")
    np.testing.assert_allclose(res.q[:, 0], sol.y[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.v[:, 0], sol.y[1], rtol=0, atol=1e-9)
    # the link's own gravity term is G sin q: the plant's acceleration at rest, τ = 0
    plant = Plant(robot, joint_friction=False)
    assert plant.acceleration(0.0, np.array([0.7]), np.zeros(1), np.zeros(1))[0] == pytest.approx(
        -G_GRAVITY * math.sin(0.7) / I_JOINT, rel=1e-9)
    undamped = simulate(plant, Zero(1), q0=[q0], v0=[0.5], reference=_rest([q0]), t_final=3.0, dt=1e-3, log_pose=False)
    assert np.abs(undamped.q[:, 0] - res.q[:, 0]).max() > 0.1


def test_pose_log_matches_kinematics(irb):
    """Result.x is (p, ZYZ) on a continuous branch and Result.xd = J_A(q) q̇ (vectorised post-pass)."""
    res = simulate(Plant(irb, joint_friction=False), Recorder(6, 30.0), q0=Q0, v0=V0, reference=_rest(Q0),
                   t_final=0.5, dt=0.01)
    for k in (0, 17, 50):
        x = kin.pose_vector(irb, res.q[k])
        np.testing.assert_allclose(res.x[k, :3], x[:3], atol=1e-12)
        # same rotation (the logged angles may differ by 2π: continuous branch)
        np.testing.assert_allclose(kin.rotation_from_zyz(res.x[k, 3:]), kin.rotation_from_zyz(x[3:]), atol=1e-12)
        np.testing.assert_allclose(res.xd[k], kin.analytical_jacobian(irb, res.q[k]) @ res.v[k], rtol=1e-9, atol=1e-9)
    assert np.abs(np.diff(res.x[:, 3:], axis=0)).max() < np.pi  # no 2π jumps


def test_pose_log_at_the_zyz_singularity():
    """UR5 at home (exact multiples of π/2): the tool axis is vertical (sin ϑ = 0); the log stays finite, keeps ψ from the
    previous sample and reproduces the rotation."""
    robot = load("ur5")
    q_home = np.array([0.0, -0.5, 0.5, -0.5, -0.5, 0.0]) * math.pi  # home, exactly
    assert abs(math.sin(kin.pose_vector(robot, q_home)[4])) < 1e-6

    class Hold:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            return dyn.gravity(robot, state.q) + 50.0 * (ref.q - state.q) - 5.0 * state.v

    res = simulate(Plant(robot), Hold(), q0=q_home, reference=_rest(q_home), t_final=0.05, dt=0.01)
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.xd))
    for k in range(res.t.size):
        np.testing.assert_allclose(kin.rotation_from_zyz(res.x[k, 3:]), kin.fk(robot, res.q[k])[:3, :3], atol=1e-9)


def test_direct_and_general_paths_agree(irb):
    """The common-path shortcut (rigid plant, RK4, one step) equals the general path (taken when a
    zero external wrench is attached) to rounding."""
    fast = simulate(Plant(irb, joint_friction=False), Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0),
                    t_final=0.2, dt=0.01, log_pose=False)
    general = simulate(Plant(irb, joint_friction=False, external_wrench=lambda t: np.zeros(6)), Recorder(6), q0=Q0,
                       v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.01, log_pose=False)
    np.testing.assert_allclose(fast.q, general.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.a, general.a, rtol=0, atol=1e-9)
