"""The simulator: integrator accuracy (energy), zero-order hold, motors, external wrench, friction,
guard, fixed-shape Result and its files. Each check is against an independent computation."""
from __future__ import annotations

import csv
import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from acs import dynamics as dyn
from acs import kinematics as kin
from acs.control.base import PoseReference, Reference
from acs.errors import InputValueError
from acs.robot import load
from acs.robots.link1 import F_VISCOUS, G_GRAVITY, I_JOINT
from acs.sim import JointLimitWarning, LimitViolations, MotorModel, Plant, Result, StepSizeWarning, simulate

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


def _rest(q):
    q = np.asarray(q, dtype=float)
    return Reference(q, np.zeros_like(q), np.zeros_like(q))


def _energies(plant, res):
    E = np.array([plant.energy(q, v) for q, v in zip(res.q, res.v)])
    K = E - np.array([plant.energy(q, np.zeros_like(v)) for q, v in zip(res.q, res.v)])
    return E, K


# ----------------------------------------------------------------------------- energy


def test_free_fall_energy_drift_rk4_below_1e6(irb1600):
    """τ = 0, no friction, no motors: RK4 at 1 ms over 5 s conserves T + U to < 1e-6 relative.

    Relative to the largest kinetic energy of the run (the potential's zero is arbitrary);
    measured 2.3e-8 (E0 = 1310 J, max T = 1311 J)."""
    plant = Plant(irb1600, joint_friction=False)
    res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=5.0, dt=1e-3, log_pose=False)
    assert res.status == "ok" and res.t.size == 5001
    E, K = _energies(plant, res)
    scale = max(abs(E[0]), K.max())
    drift = np.abs(E - E[0]).max() / scale
    assert K.max() > 100.0  # the arm does fall: a real test of the integrator
    assert drift < 1e-6
    # energy is the independent Pinocchio T + U with the facade
    assert E[0] == pytest.approx(dyn.kinetic_energy(irb1600, Q0, V0) + dyn.potential_energy(irb1600, Q0), rel=1e-12)


def test_semi_implicit_euler_drift_shrinks_with_step(irb1600):
    plant = Plant(irb1600, joint_friction=False)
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
    def f(q_, v_):
        return np.array(pin.aba(model, data, q_, v_, tau))

    a1 = f(q, v)
    a2 = f(q + 0.5 * h * v, v + 0.5 * h * a1)
    v2 = v + 0.5 * h * a1
    v3 = v + 0.5 * h * a2
    a3 = f(q + 0.5 * h * v2, v3)
    v4 = v + h * a3
    a4 = f(q + h * v3, v4)
    return q + h / 6 * (v + 2 * v2 + 2 * v3 + v4), v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


@pytest.mark.parametrize("substeps", [1, 3])
def test_zero_order_hold_and_substeps(irb1600, substeps):
    """The controller is called once per period at t = k dt; its torque is held over the period
    while the plant takes `substeps` RK4 steps of dt / substeps (checked against a hand RK4)."""
    plant = Plant(irb1600, joint_friction=False)
    ctrl = Recorder(6)
    dt, n_per = 0.01, 20
    res = simulate(plant, ctrl, q0=Q0, v0=V0, reference=_rest(Q0), t_final=n_per * dt, dt=dt, substeps=substeps)
    assert len(ctrl.times) == n_per + 1
    np.testing.assert_allclose(ctrl.times, np.arange(n_per + 1) * dt, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(res.tau, np.array(ctrl.taus))
    model, data = irb1600.model, irb1600.model.createData()
    q, v = Q0.copy(), V0.copy()
    h = dt / substeps
    for k in range(n_per):
        np.testing.assert_allclose(res.q[k], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(res.v[k], v, rtol=0, atol=1e-11)
        np.testing.assert_allclose(res.a[k], pin.aba(model, data, q, v, ctrl.taus[k]), rtol=0, atol=1e-9)
        for _ in range(substeps):
            q, v = _rk4_by_hand(model, data, q, v, ctrl.taus[k], h)
    np.testing.assert_allclose(res.q[-1], q, rtol=0, atol=1e-12)


def test_substeps_improve_accuracy_of_the_held_torque_response(irb1600):
    """With the torque held, more substeps converge to the exact ZOH response (RK4: 4th order)."""
    plant = Plant(irb1600, joint_friction=False)
    ref = simulate(plant, Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.02, substeps=16).q[-1]
    kw = dict(q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.02)
    e1 = np.abs(simulate(plant, Recorder(6), **kw, substeps=1).q[-1] - ref).max()
    e2 = np.abs(simulate(plant, Recorder(6), **kw, substeps=2).q[-1] - ref).max()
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
def test_bad_arguments(irb1600, kwargs, match):
    with pytest.raises(InputValueError, match=match):
        simulate(Plant(irb1600), Zero(6), q0=Q0, reference=_rest(Q0), **kwargs)


def test_whole_ratio_with_rounding_is_accepted(irb1600):
    res = simulate(Plant(irb1600), Zero(6), q0=Q0, reference=_rest(Q0), t_final=0.3, dt=0.1, log_pose=False)
    assert res.t.size == 4  # 0.3 / 0.1 = 2.9999999999999996


def test_guard_stops_diverging_run_with_time_and_joint(irb1600):
    plant = Plant(irb1600, joint_friction=False)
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


def test_guard_on_non_finite_torque(irb1600):
    class NaNAfter:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            tau = np.zeros(6)
            if t >= 0.05:
                tau[2] = np.nan
            return tau

    res = simulate(Plant(irb1600), NaNAfter(), q0=Q0, reference=_rest(Q0), t_final=1.0, dt=0.01)
    assert res.status == "diverged" and res.fail_joint == 2
    assert res.fail_time == pytest.approx(0.05)
    assert "joint 3" in res.message


# ----------------------------------------------------------------------------- Result


def test_result_shapes_and_files(irb1600, tmp_path):
    plant = Plant(irb1600)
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
    np.testing.assert_allclose(res.x[3], kin.pose_vector(irb1600, res.q[3]), atol=1e-12)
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


def test_pose_reference_run_shapes(irb1600):
    class Hold:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            assert isinstance(ref, PoseReference)
            return dyn.gravity(irb1600, state.q)

    target = np.array([0.8, 0.1, 1.0])
    res = simulate(Plant(irb1600), Hold(), q0=Q0, reference=PoseReference(target, np.zeros(3), np.zeros(3)),
                   t_final=0.03, dt=0.01)
    assert res.ref_kind == "pose" and res.x_ref.shape == (4, 6)
    np.testing.assert_array_equal(res.x_ref_mask, [True] * 3 + [False] * 3)
    np.testing.assert_array_equal(res.x_ref[:, :3], np.tile(target, (4, 1)))
    np.testing.assert_array_equal(res.x_ref[:, 3:], res.x[:, 3:])  # unreferenced columns: measured
    np.testing.assert_allclose(res.final_error(), target - res.x[-1, :3])


# ----------------------------------------------------------------------------- plant physics


def test_motor_armature_adds_reflected_inertia(irb1600, rng):
    motors = MotorModel.from_robot(irb1600)
    plant = Plant(irb1600, motors=motors, joint_friction=False)
    J = np.array([m.rotor_inertia for m in irb1600.motors])
    r = np.array([m.gear_ratio for m in irb1600.motors])
    np.testing.assert_allclose(motors.reflected_inertia, r**2 * J, rtol=1e-15)
    for _ in range(3):
        q, v, tau = irb1600.random_q(rng), rng.normal(size=6), 50 * rng.normal(size=6)
        B = dyn.mass_matrix(irb1600, q) + np.diag(r**2 * J)
        expected = np.linalg.solve(B, tau - dyn.nonlinear_effects(irb1600, q, v))
        np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), expected, rtol=1e-9, atol=1e-9)
        # energy includes the rotors: ½ q̇ᵀ (B + diag r²J) q̇ + U
        E = 0.5 * v @ B @ v + dyn.potential_energy(irb1600, q)
        assert plant.energy(q, v) == pytest.approx(E, rel=1e-12)


def test_motor_damping_and_coulomb(irb1600, rng):
    alpha = 0.5
    motors = MotorModel.from_robot(irb1600, alpha=alpha, coulomb=np.full(6, 2.0))
    plant = Plant(irb1600, motors=motors, joint_friction=False)
    J = np.array([m.rotor_inertia for m in irb1600.motors])
    r = np.array([m.gear_ratio for m in irb1600.motors])
    np.testing.assert_allclose(motors.reflected_damping, r**2 * alpha * J, rtol=1e-15)
    q, v, tau = irb1600.random_q(rng), rng.normal(size=6), 30 * rng.normal(size=6)
    friction = r**2 * alpha * J * v + 2.0 * np.tanh(v / 1e-3)
    B = dyn.mass_matrix(irb1600, q) + np.diag(r**2 * J)
    expected = np.linalg.solve(B, tau - friction - dyn.nonlinear_effects(irb1600, q, v))
    np.testing.assert_allclose(plant.acceleration(0.0, q, v, tau), expected, rtol=1e-9, atol=1e-9)


def test_external_wrench_equals_jacobian_transpose_torque(irb1600, rng):
    """A wrench h = [f; m] on the end effector (world axes, moment about the ee origin) gives the
    same acceleration as τ = Jᵀ h with the geometric Jacobian of acs.kinematics."""
    for _ in range(3):
        h = np.concatenate([30 * rng.normal(size=3), 5 * rng.normal(size=3)])
        q, v, tau = irb1600.random_q(rng), rng.normal(size=6), 20 * rng.normal(size=6)
        pushed = Plant(irb1600, external_wrench=lambda t, h=h: h, joint_friction=False)
        free = Plant(irb1600, joint_friction=False)
        J = kin.jacobian(irb1600, q)
        np.testing.assert_allclose(pushed.acceleration(0.0, q, v, tau), free.acceleration(0.0, q, v, tau + J.T @ h),
                                   rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(pushed.wrench(0.0, q, v), h)


def test_external_wrench_on_another_frame(irb1600, rng):
    q, v = irb1600.random_q(rng), np.zeros(6)
    f = np.array([0.0, 0.0, -40.0, 0.0, 0.0, 0.0])
    pushed = Plant(irb1600, external_wrench=lambda t: f, wrench_frame="link3", joint_friction=False)
    J = kin.jacobian(irb1600, q, "link3")
    np.testing.assert_allclose(pushed.acceleration(0.0, q, v, np.zeros(6)),
                               Plant(irb1600, joint_friction=False).acceleration(0.0, q, v, J.T @ f),
                               rtol=1e-9, atol=1e-9)


def test_link1_viscous_damping_free_decay_matches_ode(link1):
    """link1's URDF damping F = 10 acts: a free decay matches I q̈ + F q̇ + G sin q = 0 solved by
    scipy at tight tolerance (and differs clearly from the undamped run)."""
    robot = link1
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


def test_pose_log_matches_kinematics(irb1600):
    """Result.x is (p, ZYZ) on a continuous branch and Result.xd = J_A(q) q̇ (vectorised post-pass)."""
    res = simulate(Plant(irb1600, joint_friction=False), Recorder(6, 30.0), q0=Q0, v0=V0, reference=_rest(Q0),
                   t_final=0.5, dt=0.01)
    for k in (0, 17, 50):
        x = kin.pose_vector(irb1600, res.q[k])
        np.testing.assert_allclose(res.x[k, :3], x[:3], atol=1e-12)
        # same rotation (the logged angles may differ by 2π: continuous branch)
        np.testing.assert_allclose(kin.rotation_from_zyz(res.x[k, 3:]), kin.rotation_from_zyz(x[3:]), atol=1e-12)
        np.testing.assert_allclose(res.xd[k], kin.analytical_jacobian(irb1600, res.q[k]) @ res.v[k],
                                   rtol=1e-9, atol=1e-9)
    assert np.abs(np.diff(res.x[:, 3:], axis=0)).max() < np.pi  # no 2π jumps


def test_pose_log_at_the_zyz_singularity(ur5):
    """UR5 at home (exact multiples of π/2): the tool axis is vertical (sin ϑ = 0); the log stays finite, keeps
    ψ from the previous sample and reproduces the rotation."""
    robot = ur5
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


def test_direct_and_general_paths_agree(irb1600):
    """The common-path shortcut (rigid plant, RK4, one step) equals the general path (taken when a
    zero external wrench is attached) to rounding."""
    fast = simulate(Plant(irb1600, joint_friction=False), Recorder(6), q0=Q0, v0=V0, reference=_rest(Q0),
                    t_final=0.2, dt=0.01, log_pose=False)
    general = simulate(Plant(irb1600, joint_friction=False, external_wrench=lambda t: np.zeros(6)), Recorder(6), q0=Q0,
                       v0=V0, reference=_rest(Q0), t_final=0.2, dt=0.01, log_pose=False)
    np.testing.assert_allclose(fast.q, general.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.a, general.a, rtol=0, atol=1e-9)


# ----------------------------------------------------------------------------- issue 9 §5: the step-count guard


@pytest.mark.parametrize("substeps", [np.int64(2**62), np.int32(2**31 - 1), np.int64(2**40), 2**62])
def test_huge_numpy_substeps_are_refused_not_run(irb1600, substeps):
    """np.int64(2**62) × 5000 periods wraps to 0 in numpy and once passed the MAX_STEPS guard (the run
    then hung): the guard is computed in Python ints. A SIGALRM makes a regression fail instead of hang."""
    import signal

    def _hang(signum, frame):
        raise TimeoutError("simulate did not refuse the step count within 20 s")

    old = signal.signal(signal.SIGALRM, _hang)
    signal.alarm(20)
    try:
        with pytest.raises(InputValueError, match=r"more than 1000000 integration steps"):
            simulate(Plant(irb1600), Zero(6), q0=Q0, reference=_rest(Q0), t_final=5.0, dt=1e-3, substeps=substeps)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("kwargs, match", [
    (dict(substeps=True), "substeps"), (dict(v_max=float("nan")), "v_max"), (dict(v_max=-1.0), "v_max"),
    (dict(t_final=1e300, dt=1e-300), "integration steps"), (dict(dt=np.float64(np.inf)), "dt")])
def test_more_bad_timing_arguments(irb1600, kwargs, match):
    args = dict(q0=Q0, reference=_rest(Q0), t_final=0.1, dt=0.01)
    args.update(kwargs)
    with pytest.raises(InputValueError, match=match):
        simulate(Plant(irb1600), Zero(6), **args)


# ----------------------------------------------------------------------------- issue 8 §7: joint limits


def _link1_free(limits: str = "warn", **plant_kw):
    """link1 without gravity and friction: τ = 0 gives q(t) = q0 + v0 t exactly (until a stop)."""
    robot = load("link1")
    plant = Plant(robot, joint_friction=False, limits=limits, **plant_kw)
    plant.model.gravity = pin.Motion.Zero()  # the plant's own copy: the loaded robot keeps its gravity
    return plant


def test_limit_violations_are_recorded_with_first_time_and_excess():
    """q = q0 + v0 t crosses q_max = 4π at t* = (q_max − q0)/v0: the first sample beyond is ⌈t*/dt⌉ dt, the
    excess q0 + v0 T − q_max; v0 = 25 rad/s > the 20 rad/s limit from t = 0 by 5 rad/s."""
    plant = _link1_free()
    up = 4 * math.pi
    q0, v0, dt, T = up - 0.3137, 25.0, 1e-3, 0.05
    assert plant.upper[0] == pytest.approx(up, rel=1e-12) and plant.velocity_limit[0] == 20.0
    with pytest.warns(JointLimitWarning) as caught:
        res = simulate(plant, Zero(1), q0=[q0], v0=[v0], reference=_rest([q0]), t_final=T, dt=dt, name="spin")
    np.testing.assert_allclose(res.q[:, 0], q0 + v0 * res.t, rtol=0, atol=1e-12)  # free motion, exactly
    viol = res.violations
    t_star = (up - q0) / v0
    assert viol.position_time[0] == pytest.approx(math.ceil(t_star / dt - 1e-9) * dt, abs=1e-12)
    assert viol.position_excess[0] == pytest.approx(q0 + v0 * T - up, abs=1e-9)
    assert viol.side.tolist() == [1]
    assert viol.velocity_time[0] == 0.0 and viol.velocity_excess[0] == pytest.approx(5.0, abs=1e-9)
    # the same, fixed-shape, in the metrics
    assert res.metrics["limit_violation_time"] == [viol.position_time[0]]
    assert res.metrics["velocity_violation_excess"] == [pytest.approx(5.0, abs=1e-9)]
    assert res.metrics["limit_violations"] == 2
    texts = [str(w.message) for w in caught if w.category is JointLimitWarning]
    assert len(texts) == 2
    assert texts[0].startswith("link1 'spin': joint 1 left its range [-12.57, 12.57] rad through the upper limit "
                               f"at t = {viol.position_time[0]:.4g} s")
    assert "exceeded its velocity limit 20 rad/s at t = 0 s (max |q̇| = 25 rad/s" in texts[1]


def test_no_violation_gives_nan_times_and_no_warning(irb1600):
    with warnings.catch_warnings():
        warnings.simplefilter("error", JointLimitWarning)
        res = simulate(Plant(irb1600), Recorder(6, 1.0), q0=Q0, reference=_rest(Q0), t_final=0.05, dt=0.01)
    assert np.isnan(res.violations.position_time).all() and (res.violations.position_excess == 0).all()
    assert not res.violations.any() and res.metrics["limit_violations"] == 0
    assert len(res.metrics["limit_violation_time"]) == 6  # fixed shape: one entry per joint


def test_limits_off_records_without_warning():
    plant = _link1_free("off")
    with warnings.catch_warnings():
        warnings.simplefilter("error", JointLimitWarning)
        res = simulate(plant, Zero(1), q0=[4 * math.pi - 0.01], v0=[1.0], reference=_rest([0.0]), t_final=0.05, dt=1e-3)
    assert res.violations.position_joints == [0] and res.meta["limits"] == "off"


def test_bad_limit_arguments(irb1600):
    for kw, match in ((dict(limits="clamp"), "limits"), (dict(stop_restitution=0.0), "stop_restitution"),
                      (dict(stop_restitution=1.5), "stop_restitution"), (dict(stop_frequency=-1.0), "stop_frequency")):
        with pytest.raises(InputValueError, match=match):
            Plant(irb1600, **kw)


def _bounce(plant, dt, v0=2.0, gap=0.10137):
    """A free link1 moving at v0 towards its upper stop from `gap` below it: entry time, contact time, exit ratio."""
    up = plant.upper[0]
    res = simulate(plant, Zero(1), q0=[up - gap], v0=[v0], reference=_rest([0.0]), t_final=0.2, dt=dt)
    d, t = res.q[:, 0] - up, res.t
    inside = np.flatnonzero(d > 0)
    i, j = inside[0], inside[-1]
    assert np.all(d[i:j + 1] > 0)  # one contact
    t_in = t[i - 1] + (t[i] - t[i - 1]) * -d[i - 1] / (d[i] - d[i - 1])  # zero crossings, linear interpolation
    t_out = t[j] + (t[j + 1] - t[j]) * d[j] / (d[j] - d[j + 1])
    return res, t_in, t_out - t_in, -res.v[-1, 0] / v0


@pytest.mark.parametrize("e", [0.3, 0.8, 1.0])
def test_hard_stop_bounce_is_the_damped_half_oscillation(e):
    """limits="stop": m δ̈ + 2ζω m δ̇ + ω² m δ = 0 while δ > 0, so the contact lasts π/ω_d (ω_d = ω√(1−ζ²)) and the
    joint leaves at e = exp(−ζπ/√(1−ζ²)) times its entry speed. Default stop (ω_s h = 0.1 at dt = 1 ms):
    the duration agrees to 1e-5, the restitution — first order in h, the damper switches on and off inside
    a step — to 2.5 %; with ω_s = 100 rad/s and h = 0.125 ms (ω_s h = 0.0125) to 0.5 %."""
    plant = _link1_free("stop", stop_restitution=e)
    with pytest.warns(JointLimitWarning, match=r"joint 1 hit its upper hard stop \(12\.57 rad\)"):
        res, t_in, t_c, ratio = _bounce(plant, 1e-3)
    w, z = plant._stop_omega, plant.stop_zeta
    assert w == pytest.approx(0.1 / 1e-3) and plant.stop_restitution == e
    assert math.exp(-z * math.pi / math.sqrt(1 - z * z)) == pytest.approx(e, rel=1e-12)  # ζ from e
    wd = w * math.sqrt(1 - z * z)
    assert t_in == pytest.approx(0.10137 / 2.0, abs=1e-9)
    assert t_c == pytest.approx(math.pi / wd, rel=1e-4)
    assert ratio == pytest.approx(e, rel=0.025)
    # penetration: δ_max = v0/ω_d · exp(−ζω t_p) sin(ω_d t_p) at t_p = atan(√(1−ζ²)/ζ)/ω_d, sampled at dt
    tp = math.atan2(math.sqrt(1 - z * z), z) / wd
    assert res.violations.position_excess[0] == pytest.approx(2.0 / wd * math.exp(-z * w * tp) * math.sin(wd * tp),
                                                              rel=0.03)
    fine = _link1_free("stop", stop_restitution=e, stop_frequency=100.0)
    with pytest.warns(JointLimitWarning):
        _, _, t_c, ratio = _bounce(fine, 1.25e-4)
    assert t_c == pytest.approx(math.pi / (100.0 * math.sqrt(1 - z * z)), rel=1e-5)
    assert ratio == pytest.approx(e, rel=5e-3)


def test_hard_stop_on_the_lower_limit_and_a_too_stiff_stop_is_warned():
    plant = _link1_free("stop", stop_frequency=1e4)  # ω_s h = 10 at 1 ms: unresolvable
    with pytest.warns(StepSizeWarning, match=r"hard stops: stop_frequency = 10000 rad/s .* use a step ≤ 1e-05 s"):
        simulate(plant, Zero(1), q0=[0.0], reference=_rest([0.0]), t_final=0.01, dt=1e-3)
    plant = _link1_free("stop")
    low = plant.lower[0]
    with pytest.warns(JointLimitWarning, match="lower hard stop"):
        res = simulate(plant, Zero(1), q0=[low + 0.05], v0=[-1.0], reference=_rest([0.0]), t_final=0.2, dt=1e-3)
    assert res.violations.side.tolist() == [-1] and res.v[-1, 0] == pytest.approx(0.3, rel=0.025)


def test_hard_stops_hold_the_irb1600_falling_through_its_limits(irb1600):
    """τ = 0 from Q0, V0: without stops the arm falls far through J2/J3's limits; with them every joint
    stays within a small penetration (the stop rings at ω_s = 100 rad/s at 1 ms) and the joints are
    named in the warnings."""
    with pytest.warns(JointLimitWarning):
        free = simulate(Plant(irb1600, joint_friction=False), Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=3.0,
                        dt=1e-3, log_pose=False)
    assert free.violations.position_excess.max() > 0.5
    with pytest.warns(JointLimitWarning, match="hard stop") as caught:
        held = simulate(Plant(irb1600, joint_friction=False, limits="stop"), Zero(6), q0=Q0, v0=V0, reference=_rest(Q0),
                        t_final=3.0, dt=1e-3, log_pose=False)
    assert held.status == "ok"
    assert held.violations.position_joints  # it does hit stops
    # an undamped spring m ω_s² stopping a joint that arrives at speed v penetrates v/ω_s; damping and the
    # other joints' coupling make it less (measured ≤ 0.051 rad, J5 arriving at up to 19 rad/s)
    w = 0.1 / 1e-3
    pen = held.violations.position_excess
    assert np.all(pen <= np.abs(held.v).max(axis=0) / w) and pen.max() < 0.1
    lo, hi = irb1600.lower, irb1600.upper
    assert np.all(held.q >= lo - pen) and np.all(held.q <= hi + pen)
    hit = sorted(int(str(w.message).split("joint ")[1].split()[0]) for w in caught if "hard stop" in str(w.message))
    assert hit == [i + 1 for i in held.violations.position_joints]
    assert np.isnan(held.metrics["energy_drift"])  # the stops' energy is not in the balance


def test_result_violations_survive_npz(tmp_path):
    plant = _link1_free()
    with pytest.warns(JointLimitWarning):
        res = simulate(plant, Zero(1), q0=[4 * math.pi - 0.01], v0=[1.0], reference=_rest([0.0]), t_final=0.05, dt=1e-3)
    back = Result.load_npz(res.save_npz(tmp_path / "r.npz"))
    for k in LimitViolations.FIELDS:
        np.testing.assert_array_equal(getattr(back.violations, k), getattr(res.violations, k), err_msg=k)


# ----------------------------------------------------------------------------- issue 9 §11: energy and step size


def test_energy_drift_metric_equals_an_independent_balance(irb1600):
    """τ = 0, no friction: the recorded drift is max |E − E0| / max(T, |U − U0|) computed here from Pinocchio's
    energies at every sample (1001 ≤ ENERGY_SAMPLES + 1, so the simulator uses every sample too)."""
    plant = Plant(irb1600, joint_friction=False, limits="off")
    for method, dt, lo, hi in (("rk4", 1e-3, 1e-10, 1e-7), ("euler", 1e-3, 1e-3, 5e-2)):
        res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=1.0, dt=dt, method=method,
                       log_pose=False)
        T = np.array([pin.computeKineticEnergy(irb1600.model, irb1600.model.createData(), q, v)
                      for q, v in zip(res.q, res.v)])
        U = np.array([dyn.potential_energy(irb1600, q) for q in res.q])
        E = T + U
        own = np.abs(E - E[0]).max() / max(T.max(), np.abs(U - U[0]).max())
        assert res.metrics["energy_drift"] == pytest.approx(np.abs(E - E[0]).max(), rel=1e-6)
        assert res.metrics["energy_drift_relative"] == pytest.approx(own, rel=1e-6)
        assert lo < own < hi, (method, own)


def test_energy_balance_counts_the_work_of_the_held_torque_and_friction(irb1600, link1):
    """With random held torques the balance E − E0 = Σ τ_k·Δq_k is exact for the true solution, so RK4's
    residual stays at integrator level (< 1e-6); leaving the work out would make it O(1). link1 with its
    viscous F = 10 under gravity: the trapezoidal friction loss closes the balance to < 1e-4."""
    res = simulate(Plant(irb1600, joint_friction=False, limits="off"), Recorder(6, 5.0), q0=Q0, reference=_rest(Q0),
                   t_final=1.0, dt=1e-3, log_pose=False)
    assert res.metrics["energy_drift_relative"] < 1e-6
    E = np.array([dyn.kinetic_energy(irb1600, q, v) + dyn.potential_energy(irb1600, q) for q, v in zip(res.q, res.v)])
    assert np.abs(E - E[0]).max() / res.metrics["energy_drift"] > 1e4  # the torques did real work
    res = simulate(Plant(link1, limits="off"), Zero(1), q0=[0.5], reference=_rest([0.0]), t_final=5.0, dt=1e-3)
    assert res.metrics["energy_drift_relative"] < 1e-4


def test_euler_drift_and_a_too_large_step_are_warned(irb1600):
    plant = Plant(irb1600, joint_friction=False, limits="off")
    with pytest.warns(StepSizeWarning, match=r"energy balance drifted by .* with euler at h = 0.001 s"):
        res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=5.0, dt=1e-3, method="euler",
                       log_pose=False)
    assert res.status == "ok" and res.metrics["energy_drift_relative"] > 1e-2  # measured 2.1e-2
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepSizeWarning)
        res = simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=5.0, dt=1e-3, log_pose=False)
    assert res.metrics["energy_drift_relative"] < 1e-6
    w = res.metrics["step_omega"]
    with pytest.warns(StepSizeWarning, match=rf"integration step 0.1 s is too large .* use a step ≤ {0.2 / w:.3g} s"):
        simulate(plant, Zero(6), q0=Q0, v0=V0, reference=_rest(Q0), t_final=0.3, dt=0.1, log_pose=False)


@pytest.mark.parametrize("q0, friction", [(math.pi, False), (math.pi, True), (0.0, True), (1.0, False)])
def test_fastest_mode_is_link1s_linearised_pendulum(link1, q0, friction):
    """I q̈ + F q̇ + G sin q = 0 linearised at q0: λ² + (F/I) λ + (G/I) cos q0 = 0; step_omega = max |λ|."""
    res = simulate(Plant(link1, joint_friction=friction, limits="off"), Zero(1), q0=[q0], reference=_rest([q0]),
                   t_final=0.01, dt=1e-3)
    lam = np.roots([1.0, (F_VISCOUS if friction else 0.0) / I_JOINT, G_GRAVITY / I_JOINT * math.cos(q0)])
    assert res.metrics["step_omega"] == pytest.approx(np.abs(lam).max(), rel=1e-6)
    assert res.metrics["step_safe"] == pytest.approx(0.2 / np.abs(lam).max(), rel=1e-6)


def test_divergence_at_a_singular_pose_names_the_singularity(rrr):
    """Task-space inverse dynamics started at the RRR's stretched-out pose (J_p rank 2): the run blows up
    a few periods later, away from the pose; the message names cond(J_A) at the singular sample."""
    from acs.control.task import OperationalSpaceInverseDynamics

    q0 = np.zeros(3)
    s = np.linalg.svd(kin.analytical_jacobian(rrr, q0, warn=False)[:3], compute_uv=False)
    assert s[-1] < 1e-12 * s[0]  # independent: the pose is singular
    x_d = kin.fk(rrr, q0)[:3, 3] + np.array([-0.05, 0.02, -0.03])
    ctl = OperationalSpaceInverseDynamics(rrr, 100.0, 20.0, task="position")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        res = simulate(Plant(rrr), ctl, q0=q0, reference=PoseReference(x_d, np.zeros(3), np.zeros(3)),
                       t_final=1.0, dt=1e-3)
    assert res.status == "diverged"
    assert "the task Jacobian is singular: cond(J_A) = " in res.message
    assert "(rows x, y, z) at t = 0.0000 s, q = [0.0, 0.0, 0.0]" in res.message
    assert "unstable gains" not in res.message
    # a joint-space divergence keeps the old hint
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        bad = simulate(Plant(rrr), PDGain(-500.0, 0.0), q0=[0.1, 0.2, 0.3], reference=_rest([0.1, 0.2, 0.5]),
                       t_final=5.0, dt=1e-3)
    assert bad.status == "diverged" and "unstable gains or too large a step?" in bad.message


def test_seed002_c_free_wrist_through_its_limits_is_warned_by_the_cli(irb1600, tmp_path, capsys):
    """Seed 002 (c): the task-space run leaves the wrist free and it turns through its limits. The
    experiment's results record it, and `acs … --json` lists one warning per violated joint whose time
    is the first logged sample outside the range (computed here from the result's own q)."""
    import json

    from acs import cli, experiments
    from acs.experiments import Options

    exp = experiments.get("seed002_motor_damping")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        out = exp.run("irb1600", Options(quick=True, plots=False, out_dir=tmp_path,
                                         extra={"alphas": [0.1], "t_final": 0.5}))
    runs = [r for r in out.results.values() if isinstance(r, Result)]
    assert runs and any(r.violations.position_joints for r in runs)
    expected = []
    for r in runs:
        for i in r.violations.position_joints:
            outside = np.flatnonzero((r.q[:, i] < irb1600.lower[i] - 1e-6) | (r.q[:, i] > irb1600.upper[i] + 1e-6))
            expected.append((i + 1, r.t[outside[0]]))
    assert (5, pytest.approx(0.128, abs=1e-9)) in expected  # J5 starts 0.07 rad above its −115° limit
    code = cli.main(["seed002_motor_damping", "--quick", "--no-plots", "--json", "--alphas", "0.1", "--t-final", "0.5",
                     "--out", str(tmp_path / "cli")])
    captured = capsys.readouterr()
    assert code == 0
    listed = json.loads(captured.out)["warnings"]
    for joint, t in expected:
        assert any(f"joint {joint} left its range" in w and f"at t = {t:.4g} s" in w for w in listed), (joint, listed)
        assert f"joint {joint} left its range" in captured.err  # and printed as a warning line


# the shared config record and the plant's one friction model

def test_sim_config_is_the_validated_timing_of_both_simulators():
    """SimConfig holds simulate's timing rules: whole periods, step count, positive guard, each named."""
    from acs.sim import MAX_STEPS, SimConfig

    cfg = SimConfig(2.0, 1e-3, substeps=4, method="euler", v_max=50)
    assert (cfg.steps, cfg.h, cfg.v_max, type(cfg.substeps)) == (2000, 2.5e-4, 50.0, int)
    for kwargs, match in (({"t_final": 1e300, "dt": 1e-10}, "t_final / dt"), ({"t_final": 1.0, "dt": 0.0}, "dt"),
                          ({"t_final": 1.0005, "dt": 1e-3}, "whole number"),
                          ({"t_final": 1.0, "dt": 1e-3, "substeps": 0}, "substeps"),
                          ({"t_final": 1.0, "dt": 1e-3, "method": "rk45"}, "method"),
                          ({"t_final": 1.0, "dt": 1e-3, "v_max": math.nan}, "v_max"),
                          ({"t_final": float(MAX_STEPS) * 1e-3 + 1.0, "dt": 1e-3}, "integration steps")):
        with pytest.raises(InputValueError, match=match):
            SimConfig(**kwargs)


def test_friction_derivative_is_the_derivative_of_the_friction(irb1600, rng):
    """Plant.friction_derivative (what acs.linear uses) against central differences of Plant.friction."""
    motors = MotorModel.from_robot(irb1600, alpha=0.3, coulomb=np.linspace(0.5, 2.0, 6))
    plant = Plant(irb1600, motors=motors)
    v = rng.normal(scale=2e-3, size=6)  # inside the tanh's smoothing, where the slope changes fastest
    h = 1e-7
    fd = [(plant.friction(v + h * e) - plant.friction(v - h * e))[i] / (2 * h) for i, e in enumerate(np.eye(6))]
    np.testing.assert_allclose(plant.friction_derivative(v), fd, rtol=1e-6)


def test_plain_plant_stages_equal_the_general_acceleration_bit_for_bit(rrr):
    """A plant that is ABA alone integrates its RK4 stages with pin.aba directly; the same arm with hard
    stops it never reaches (Plant.acceleration: zero stop torque added) gives the very same run."""
    from acs.control.joint import PDGravity
    from acs.trajectory import quintic

    q_d = rrr.home() + np.array([0.3, -0.2, 0.25])
    ref = quintic(rrr.home(), q_d, 0.5)
    runs = []
    for limits in ("warn", "stop"):
        plant = Plant(rrr, joint_friction=False, limits=limits)
        assert plant._aba_only() is (limits == "warn")
        runs.append(simulate(plant, PDGravity(rrr, 400.0, 40.0), q0=rrr.home(), reference=ref, t_final=0.8, dt=1e-3))
    plain, general = runs
    assert not general.violations.any()
    for field in ("q", "v", "a", "tau", "q_ref", "v_ref", "a_ref"):
        assert getattr(plain, field).tobytes() == getattr(general, field).tobytes(), field
    assert plain.metrics["energy_drift"] == general.metrics["energy_drift"]


def test_a_state_that_overflows_is_a_divergence_without_numpy_warnings(rrr):
    """ζ = 7.5e61 (found by the fuzzer) drives q̇ past 1e154 within a few steps: v·v overflows to inf, which
    the divergence guard reports (status 'diverged'), with no RuntimeWarning from numpy."""
    from acs import experiments
    from acs import loop as acs_loop

    lp = experiments.get("hw6").loops(rrr)["pd_gravity"].with_timing(t_final=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        warnings.simplefilter("ignore", StepSizeWarning)
        res = acs_loop.simulate(lp, zeta=7.5e61)
    assert not res.ok and res.status == "diverged"
