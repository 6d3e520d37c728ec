"""Fixed-step simulation of a robot under a controller.

The plant is Pinocchio's articulated-body algorithm (ABA) with, when asked, a motor model per
joint (reflected rotor inertia r² J_m as Pinocchio armature, viscous damping r² b_m, smoothed
Coulomb friction), the URDF's viscous joint damping, and an external wrench on a frame (an
environment such as :class:`acs.environment.PlanarSurface`, or a function of time).

``simulate`` calls the controller once per control period ``dt`` and holds its torque
(zero-order hold) while the plant takes ``substeps`` integration steps of ``dt / substeps``
with classical RK4 or semi-implicit Euler. A guard stops the run on NaN/inf or ``|q̇| > v_max``.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import kinematics as kin
from .control.base import Controller, PoseReference, Reference, State
from .errors import InputValueError, SimulationError, as_vector
from .robot import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class MotorModel:
    """Motor and transmission per joint (arrays of shape (n,)).

    Parameters
    ----------
    rotor_inertia : J_m, motor side [kg m²]
    gear_ratio : r (motor angle / joint angle)
    damping : b_m, motor-side viscous damping [N m s/rad]
    coulomb : Coulomb friction at the joint [N m], smoothed as ``coulomb * tanh(v / coulomb_smoothing)``
    coulomb_smoothing : [rad/s]
    """

    rotor_inertia: NDArray[np.float64]
    gear_ratio: NDArray[np.float64]
    damping: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    coulomb_smoothing: float = 1e-3

    def __post_init__(self) -> None:
        n = len(np.atleast_1d(self.rotor_inertia))
        for name in ("rotor_inertia", "gear_ratio", "damping", "coulomb"):
            arr = as_vector(getattr(self, name), n, f"MotorModel.{name}")
            if np.any(arr < 0):
                raise InputValueError(f"MotorModel.{name}: must be non-negative, got {arr.tolist()}")
            object.__setattr__(self, name, arr)
        if not self.coulomb_smoothing > 0:
            raise InputValueError(f"MotorModel.coulomb_smoothing: must be positive, got {self.coulomb_smoothing}")

    @classmethod
    def from_robot(cls, robot: Robot, *, alpha: float | None = None, coulomb: ArrayLike | None = None) -> "MotorModel":
        """The robot's motors (``robot.motors``); ``alpha`` sets b_m = α J_m (seed 002 (c))."""
        if robot.motors is None:
            raise InputValueError(f"{robot.name} has no motor data (only the shipped irb1600 has)")
        J = np.array([m.rotor_inertia for m in robot.motors])
        r = np.array([m.gear_ratio for m in robot.motors])
        if alpha is not None:
            if not (math.isfinite(alpha) and alpha >= 0):
                raise InputValueError(f"alpha: must be a non-negative number, got {alpha}")
            b = alpha * J
        else:
            b = np.array([m.damping for m in robot.motors])
        c = np.zeros(robot.nv) if coulomb is None else as_vector(coulomb, robot.nv, "coulomb")
        return cls(J, r, b, c)

    @property
    def reflected_inertia(self) -> NDArray[np.float64]:
        """r² J_m [kg m²], added to the diagonal of B(q)."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def reflected_damping(self) -> NDArray[np.float64]:
        """r² b_m [N m s/rad], joint-side viscous damping."""
        return self.gear_ratio**2 * self.damping


class Environment(Protocol):
    """Something that pushes on the end effector."""

    def wrench(self, t: float, T_WE: NDArray[np.float64], twist: NDArray[np.float64]) -> NDArray[np.float64]:
        """Wrench (6,) ``[f; m]`` exerted on the frame, world axes, moment about the frame origin."""
        ...


class Plant:
    """The simulated robot: rigid-body dynamics plus motors, friction and external wrenches.

    Parameters
    ----------
    robot : Robot
    motors : MotorModel, optional
        Adds r² J_m to B(q)'s diagonal and r² b_m viscous damping (+ Coulomb) at the joints.
    joint_friction : bool
        Apply the URDF's viscous joint damping ``robot.damping``.
    environment : Environment, optional
        Contact model acting on ``wrench_frame``.
    wrench_frame : str or int, optional
        Frame the environment / external wrench acts on (default: the end effector).
    external_wrench : callable t -> (6,), optional
        A prescribed wrench on ``wrench_frame`` (world axes, about the frame origin), added to the
        environment's.
    """

    def __init__(self, robot: Robot, *, motors: MotorModel | None = None, joint_friction: bool = True,
                 environment: Environment | None = None, wrench_frame: str | int | None = None,
                 external_wrench: Callable[[float], ArrayLike] | None = None) -> None:
        self.robot = robot
        self.model = robot.model.copy()
        self.motors = motors
        n = robot.nv
        if motors is not None:
            if motors.rotor_inertia.shape != (n,):
                raise InputValueError(f"motors: expected {n} motors, got {motors.rotor_inertia.shape[0]}")
            self.model.armature = np.array(robot.model.armature) + motors.reflected_inertia
        damping = np.array(robot.damping) if joint_friction else np.zeros(n)
        if motors is not None:
            damping = damping + motors.reflected_damping
        self.viscous = damping
        self.has_friction = bool(np.any(damping != 0))
        self.coulomb = motors.coulomb if motors is not None else np.zeros(n)
        self.coulomb_eps = motors.coulomb_smoothing if motors is not None else 1e-3
        self.has_coulomb = bool(np.any(self.coulomb != 0))
        self.environment = environment
        self.external_wrench = external_wrench
        self.frame_id = kin.frame_id(robot, wrench_frame)
        self.joint_id = self.model.frames[self.frame_id].parentJoint
        self.has_wrench = environment is not None or external_wrench is not None
        self.data = self.model.createData()
        self._rigid_model = robot.model.copy()
        self._rigid_model.armature = np.zeros(n)
        self._rigid_data = self._rigid_model.createData()
        self._fext = [pin.Force.Zero() for _ in range(self.model.njoints)]

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def wrench(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """The wrench (6,) on the wrench frame at ``(t, q, v)``: world axes, about the frame origin."""
        if not self.has_wrench:
            return np.zeros(6)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        T = pin.updateFramePlacement(model, data, self.frame_id).homogeneous
        w = np.zeros(6)
        if self.environment is not None:
            twist = pin.getFrameVelocity(model, data, self.frame_id, _LWA).vector
            w += np.asarray(self.environment.wrench(t, T, twist), dtype=float)
        if self.external_wrench is not None:
            w += np.asarray(self.external_wrench(t), dtype=float)
        return w

    def _joint_forces(self, wrench: NDArray[np.float64]) -> list[pin.Force]:
        """The wrench on the frame as the list of Pinocchio external forces (joint-local)."""
        data = self.data
        p = data.oMf[self.frame_id].translation
        f = wrench[:3]
        f_world = pin.Force(f, wrench[3:] + np.cross(p, f))  # about the world origin
        self._fext[self.joint_id] = data.oMi[self.joint_id].actInv(f_world)
        return self._fext

    def friction(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Joint friction torque (opposing motion) at velocity ``v``."""
        tau_f = self.viscous * v
        if self.has_coulomb:
            tau_f = tau_f + self.coulomb * np.tanh(v / self.coulomb_eps)
        return tau_f

    def acceleration(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64],
                     tau: NDArray[np.float64]) -> NDArray[np.float64]:
        """q̈ from ABA with armature, friction and the external wrench."""
        if self.has_friction or self.has_coulomb:
            tau = tau - self.friction(v)
        if self.has_wrench:
            w = self.wrench(t, q, v)  # leaves the kinematics of (q, v) in data
            return pin.aba(self.model, self.data, q, v, tau, self._joint_forces(w))
        return pin.aba(self.model, self.data, q, v, tau)

    def _fast_acceleration(self) -> Callable[[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                                             NDArray[np.float64]]:
        """``acc(t, q, v, tau)`` for the integrator: :meth:`acceleration` without its branches when the
        plant is plain rigid-body dynamics (or has only viscous friction)."""
        model, data, aba = self.model, self.data, pin.aba
        if self.has_wrench or self.has_coulomb:
            return self.acceleration
        if self.has_friction:
            viscous = self.viscous
            return lambda t, q, v, tau: aba(model, data, q, v, tau - viscous * v)
        return lambda t, q, v, tau: aba(model, data, q, v, tau)

    def energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """Kinetic (links and rotors) plus potential energy [J]."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        # rigid links from a model without armature, rotors ½ Σ armature q̇² explicitly (Pinocchio
        # versions differ on whether computeKineticEnergy includes the armature)
        kinetic = pin.computeKineticEnergy(self._rigid_model, self._rigid_data, q, v)
        kinetic += 0.5 * float(np.sum(np.array(self.model.armature) * v * v))
        from .dynamics import potential_energy  # bodies fixed to the base included

        return float(kinetic + potential_energy(self.robot, q, data=self.data))


# ----------------------------------------------------------------------------- result


@dataclass
class Result:
    """Fixed-shape time series of a run: N = n + 1 rows (up to a divergence), ``t[k] = k dt``.

    ``tau[k]`` is the torque held over ``[t_k, t_{k+1})``; ``a[k]`` the acceleration at sample k.
    ``x`` is the end-effector pose (position [m] + ZYZ angles [rad], continuous branch), ``xd`` its
    rate ``[ṗ; φ̇]``; ``x_ref``/``xd_ref`` the pose reference padded to 6 columns (unreferenced
    columns copy the measured ones, ``x_ref_mask`` tells which are set); ``wrench`` the environment's
    wrench on the end effector (world axes).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    q_ref: NDArray[np.float64]
    v_ref: NDArray[np.float64]
    a_ref: NDArray[np.float64]
    x: NDArray[np.float64]
    xd: NDArray[np.float64]
    x_ref: NDArray[np.float64]
    xd_ref: NDArray[np.float64]
    x_ref_mask: NDArray[np.bool_]
    force_ref: NDArray[np.float64]
    wrench: NDArray[np.float64]
    ref_kind: str = "joint"
    status: str = "ok"
    message: str = ""
    fail_time: float | None = None
    fail_joint: int | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    robot_name: str = ""

    _ARRAYS = ("t", "q", "v", "a", "tau", "q_ref", "v_ref", "a_ref", "x", "xd", "x_ref", "xd_ref",
               "x_ref_mask", "force_ref", "wrench")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def final_error(self) -> NDArray[np.float64]:
        """``q_ref[-1] − q[-1]`` for a joint-space run, ``(x_ref − x)[-1]`` on the referenced columns otherwise."""
        if self.ref_kind == "joint":
            return self.q_ref[-1] - self.q[-1]
        return (self.x_ref[-1] - self.x[-1])[self.x_ref_mask]

    def save_npz(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        scalars = {"ref_kind": self.ref_kind, "status": self.status, "message": self.message,
                   "fail_time": np.nan if self.fail_time is None else self.fail_time,
                   "fail_joint": -1 if self.fail_joint is None else self.fail_joint,
                   "robot_name": self.robot_name}
        import json

        np.savez_compressed(path, **arrays, **{k: np.array(v) for k, v in scalars.items()},
                            metrics=np.array(json.dumps(self.metrics, default=float)),
                            meta=np.array(json.dumps(self.meta, default=str)))
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> "Result":
        import json

        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.array(z[k]) for k in cls._ARRAYS}
            ft = float(z["fail_time"])
            fj = int(z["fail_joint"])
            return cls(**arrays, ref_kind=str(z["ref_kind"]), status=str(z["status"]), message=str(z["message"]),
                       fail_time=None if math.isnan(ft) else ft, fail_joint=None if fj < 0 else fj,
                       metrics=json.loads(str(z["metrics"])), meta=json.loads(str(z["meta"])),
                       robot_name=str(z["robot_name"]))

    def save_csv(self, path: str | Path) -> Path:
        """One row per sample: t, q_i, v_i, a_i, tau_i, q_ref_i, x_j, x_ref_j, wrench_j."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        n = self.q.shape[1]
        cols: list[tuple[str, NDArray[np.float64]]] = [("t", self.t[:, None])]
        for name in ("q", "v", "a", "tau", "q_ref"):
            cols.append((name, getattr(self, name)))
        for name in ("x", "x_ref", "wrench"):
            cols.append((name, getattr(self, name)))
        header = ["t"]
        for name, arr in cols[1:]:
            header += [f"{name}{i + 1}" for i in range(arr.shape[1])]
        table = np.hstack([arr for _, arr in cols])
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(table.tolist())
        del n
        return path

    def plot(self, kind: str = "joint"):
        """A matplotlib figure of the run (``joint``, ``task`` or ``wrench``); see :mod:`acs.plotting`."""
        from . import plotting

        funcs = {"joint": "joint_tracking", "task": "task_tracking", "wrench": "wrench"}
        if kind not in funcs:
            raise InputValueError(f"kind: expected one of {sorted(funcs)}, got {kind!r}")
        return getattr(plotting, funcs[kind])(self)


# --------------------------------------------------------------------------- simulate


def _as_reference(reference: Any) -> Callable[[float], Reference | PoseReference]:
    if isinstance(reference, (Reference, PoseReference)):
        return lambda t, _r=reference: _r
    if callable(reference):
        return reference
    raise InputValueError(f"reference: expected a Reference, a PoseReference or a callable t -> reference, "
                          f"got {type(reference).__name__}")


def _pad6(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    x = np.asarray(x, dtype=float).reshape(-1)
    mask = np.zeros(6, dtype=bool)
    mask[: x.size] = True
    out = np.zeros(6)
    out[: x.size] = x
    return out, mask


def _torque_failure(tau: NDArray[np.float64], t: float) -> tuple[str, str, float, int]:
    bad = int(np.flatnonzero(~np.isfinite(tau))[0])
    return "diverged", f"controller torque not finite at t = {t:.4f} s on joint {bad + 1}", t, bad


def _rk4_tables(h: float) -> tuple[NDArray[np.float64], ...]:
    """Classical RK4 for q̈ = f(q, q̇) as linear maps of ``Z = [q, v, a1, a2, a3, a4]`` (rows).

    Stage k evaluates ``a_k = f(q_k, v_k)`` with ``(q_k, v_k) = C_k Z``::

        q2 = q + h/2 v,              v2 = v + h/2 a1
        q3 = q + h/2 v2 = q + h/2 v + h²/4 a1,   v3 = v + h/2 a2
        q4 = q + h v3  = q + h v + h²/2 a2,      v4 = v + h a3
        q⁺ = q + h/6 (v + 2 v2 + 2 v3 + v4) = q + h v + h²/6 (a1 + a2 + a3)
        v⁺ = v + h/6 (a1 + 2 a2 + 2 a3 + a4)
    """
    hh = 0.5 * h
    C2 = np.zeros((2, 6)); C2[0, 0] = 1; C2[0, 1] = hh; C2[1, 1] = 1; C2[1, 2] = hh
    C3 = np.zeros((2, 6)); C3[0, 0] = 1; C3[0, 1] = hh; C3[0, 2] = hh * hh; C3[1, 1] = 1; C3[1, 3] = hh
    C4 = np.zeros((2, 6)); C4[0, 0] = 1; C4[0, 1] = h; C4[0, 3] = h * hh; C4[1, 1] = 1; C4[1, 4] = h
    CF = np.zeros((2, 6)); CF[0, 0] = 1; CF[0, 1] = h; CF[0, 2:5] = h * h / 6.0
    CF[1, 1] = 1; CF[1, 2:6] = (h / 6.0) * np.array([1.0, 2.0, 2.0, 1.0])
    return C2, C3, C4, CF


def rk4_step(f: Callable[[NDArray[np.float64], NDArray[np.float64], float], NDArray[np.float64]],
             Z: NDArray[np.float64], tables: tuple[NDArray[np.float64], ...], h: float) -> NDArray[np.float64]:
    """Stages 2–4 and the update of classical RK4 on the stacked ``Z = [q, v, a1, a2, a3, a4]`` (6, m).

    The caller fills rows 0–2 (q, v and ``a1 = f(q, v)``); ``f(q_k, v_k, s)`` returns stage k's
    acceleration (shape of ``q_k``) at the time offset ``s`` (h/2, h/2, h). Returns ``CF Z`` (2, m):
    the rows q⁺, v⁺. One run (:func:`simulate`) has m = n; a batch (:func:`acs.batch.simulate_batch`)
    m = n·B, rollout-major, so both take the very same stage arithmetic (the 2×6 products give each
    column the same bits whatever m).
    """
    C2, C3, C4, CF = tables
    hh = 0.5 * h
    S = C2.dot(Z)
    Z[3] = f(S[0], S[1], hh)
    S = C3.dot(Z)
    Z[4] = f(S[0], S[1], hh)
    S = C4.dot(Z)
    Z[5] = f(S[0], S[1], h)
    return CF.dot(Z)


def euler_step(q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64],
               h: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Semi-implicit (symplectic) Euler: ``v⁺ = v + h a``, ``q⁺ = q + h v⁺`` (any shape)."""
    v = v + h * a
    return q + h * v, v


#: most integration steps (control periods × substeps) one :func:`simulate` call accepts
MAX_STEPS = 1_000_000


def simulate(plant: Plant, controller: Controller, *, q0: ArrayLike, v0: ArrayLike | None = None,
             reference: Any, t_final: float, dt: float, substeps: int = 1, method: str = "rk4",
             v_max: float = 1e3, name: str = "", log_pose: bool = True) -> Result:
    """Simulate ``plant`` under ``controller`` from ``(q0, v0)`` for ``t_final`` seconds.

    Parameters
    ----------
    plant : Plant
    controller : Controller
        Called once per control period as ``controller(t, State(q, v, wrench), reference(t))``.
    q0, v0 : array_like
        Initial configuration and velocity (``v0`` default zero).
    reference : callable or Reference or PoseReference
        ``reference(t)`` or a constant reference.
    t_final : float
        Duration [s]; ``t_final / dt`` must be a whole number.
    dt : float
        Control period [s].
    substeps : int
        Integration steps per control period (step ``dt / substeps``).
    method : {"rk4", "euler"}
        Classical Runge–Kutta 4 or semi-implicit (symplectic) Euler.
    v_max : float
        Guard: the run stops when any ``|q̇_i|`` exceeds it [rad/s or m/s] or a value is not finite.
    log_pose : bool
        Log the end-effector pose and rate (a post-pass; off saves time in benchmarks).
    """
    robot = plant.robot
    n = plant.nv
    q = robot.check_q(q0, "q0").copy()
    v = np.zeros(n) if v0 is None else robot.check_v(v0, "v0").copy()
    for val, label in ((t_final, "t_final"), (dt, "dt")):
        if not (isinstance(val, (int, float, np.integer, np.floating)) and not isinstance(val, bool)
                and math.isfinite(val) and val > 0):
            raise InputValueError(f"{label}: must be a positive number, got {val!r}")
    if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
        raise InputValueError(f"substeps: must be a whole number >= 1 (the integration step may not exceed the "
                              f"control period), got {substeps!r}")
    if method not in ("rk4", "euler"):
        raise InputValueError(f"method: expected 'rk4' or 'euler', got {method!r}")
    ratio = t_final / dt
    steps = int(round(ratio))
    if steps < 1 or abs(ratio - steps) > 1e-9 * max(1.0, ratio):
        raise InputValueError(f"t_final / dt = {t_final!r} / {dt!r} = {ratio:.6g} is not a whole number of control "
                              "periods; choose t_final as a multiple of dt")
    if steps * substeps > MAX_STEPS:
        raise InputValueError(f"t_final / dt = {t_final:g} s / {dt:g} s = {steps} control periods"
                              + (f" × {substeps} substeps" if substeps > 1 else "")
                              + f": more than {MAX_STEPS} integration steps (hours of run time); shorten t_final")
    ref_fn = _as_reference(reference)
    controller.reset()

    N = steps + 1
    t_log = np.arange(N) * dt
    Q = np.empty((N, n)); V = np.empty((N, n)); A = np.empty((N, n)); TAU = np.empty((N, n))
    QR = np.zeros((N, n)); VR = np.zeros((N, n)); AR = np.zeros((N, n))
    XR = np.zeros((N, 6)); XDR = np.zeros((N, 6)); FR = np.zeros((N, 6)); W = np.zeros((N, 6))
    mask = np.zeros(6, dtype=bool)
    ref_kind = "joint"

    h = dt / substeps
    hh = 0.5 * h
    Z = np.zeros((6, n))
    tables = _rk4_tables(h)
    acc = plant._fast_acceleration()
    model, data, aba = plant.model, plant.data, pin.aba
    direct = method == "rk4" and substeps == 1 and not (plant.has_wrench or plant.has_coulomb or plant.has_friction)
    has_wrench = plant.has_wrench
    rk4 = method == "rk4"
    vmax2 = v_max * v_max
    zero6 = np.zeros(6)
    status, message, fail_time, fail_joint = "ok", "", None, None
    last = N - 1
    # the hot loop: every numpy call on a 6-vector costs ~0.3-1 µs, so RK4 is written as four 2×6
    # matrix products on the stacked Z = [q, v, a1, a2, a3, a4] (see _rk4_tables) instead of ~23
    # vector operations, and the guards are single dot products (NaN and inf propagate into them).
    # benchmarks/sim_speed.py measures the result against a bare loop and MuJoCo.
    for k in range(N):
        t = k * dt
        wrench = plant.wrench(t, q, v) if has_wrench else zero6
        ref = ref_fn(t)
        tau = np.asarray(controller(t, State(q, v, wrench), ref), dtype=float)
        if tau.shape != (n,):
            raise SimulationError(f"controller {type(controller).__name__} returned shape {tau.shape}, expected ({n},)")
        Q[k] = q; V[k] = v; TAU[k] = tau
        if has_wrench:
            W[k] = wrench
        if type(ref) is Reference or isinstance(ref, Reference):
            QR[k] = ref.q; VR[k] = ref.v; AR[k] = ref.a
        else:
            ref_kind = "pose"
            XR[k], mask = _pad6(ref.x)
            XDR[k], _ = _pad6(ref.xd)
            if ref.force is not None:
                FR[k], _ = _pad6(ref.force)
        if k == N - 1:
            A[k] = acc(t, q, v, tau)
            tt = float(tau.dot(tau))
            if tt != tt or tt == math.inf:
                status, message, fail_time, fail_joint = _torque_failure(tau, t)
            break
        if direct:  # rigid-body plant, RK4, one step per period: Pinocchio called directly
            Z[0] = q; Z[1] = v
            A[k] = Z[2] = aba(model, data, q, v, tau)  # a non-finite τ shows up here, then in v
            S = rk4_step(lambda q_, v_, s_: aba(model, data, q_, v_, tau), Z, tables, h)
            q = S[0]; v = S[1]
        else:
            a1 = A[k] = acc(t, q, v, tau)
        for sub in range(0 if direct else substeps):
            ts = t + sub * h
            if sub:
                a1 = acc(ts, q, v, tau)
            if rk4:
                # Z = [q, v, a1, a2, a3, a4]; each stage's (q, v) and the update are one 2×6 product
                Z[0] = q; Z[1] = v; Z[2] = a1
                S = rk4_step(lambda q_, v_, s_: acc(ts + s_, q_, v_, tau), Z, tables, h)
                q = S[0]; v = S[1]
            else:
                q, v = euler_step(q, v, a1, h)
        vv = float(v.dot(v))
        if vv > vmax2 or vv != vv:  # cheap test first; the exact one only when it trips
            bad_mask = ~np.isfinite(v) | ~np.isfinite(q) | (np.abs(v) > v_max)
            if not np.all(np.isfinite(tau)):  # the controller's torque was the cause
                status, message, fail_time, fail_joint = _torque_failure(tau, t)
                A[k] = np.nan
                last = k
                break
            if bad_mask.any():
                bad = int(np.flatnonzero(bad_mask)[0])
                status, fail_time, fail_joint = "diverged", (k + 1) * dt, bad
                message = (f"simulation diverged at t = {(k + 1) * dt:.4f} s on joint {bad + 1} "
                           f"(|q̇| = {abs(v[bad]):.3g} > v_max = {v_max:g}, or not finite); unstable gains or too "
                           "large a step?")
                last = k
                break
    rows = slice(0, last + 1)
    Q, V, A, TAU = Q[rows], V[rows], A[rows], TAU[rows]
    QR, VR, AR, XR, XDR, FR, W = QR[rows], VR[rows], AR[rows], XR[rows], XDR[rows], FR[rows], W[rows]
    t_log = t_log[rows]
    X = np.zeros((last + 1, 6)); XD = np.zeros((last + 1, 6))
    if log_pose:
        X, XD = _pose_log(robot, Q, V)
    XR = np.where(mask, XR, X)
    XDR = np.where(mask, XDR, XD)
    meta = {"robot": robot.name, "controller": type(controller).__name__, "dt": dt, "substeps": substeps,
            "method": method, "name": name, "t_final": t_final, "joint_types": robot.joint_types}
    env = plant.environment
    if env is not None and hasattr(env, "rest"):  # a planar surface: where the viewer draws it
        meta["surface_z"] = float(env.rest)
        meta["surface_side"] = str(getattr(env, "side", "below"))
    return Result(t_log, Q, V, A, TAU, QR, VR, AR, X, XD, XR, XDR, mask, FR, W, ref_kind=ref_kind,
                  status=status, message=message, fail_time=fail_time, fail_joint=fail_joint, meta=meta,
                  robot_name=robot.name)


def _pose_log(robot: Robot, Q: NDArray[np.float64], V: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """End-effector pose (p, ZYZ on a continuous branch) and rate (ṗ, φ̇) for every sample.

    Pinocchio gives the frame placement and twist per sample; the ZYZ angles, their unwrapping and
    φ̇ = T(φ)⁻¹ ω are computed for all samples at once; samples at the ZYZ singularity (sin ϑ ≈ 0)
    are patched one by one (ψ kept from the previous sample, least-squares rates).
    """
    model, data, fid = robot.model, robot.new_data(), robot.ee_frame_id
    N = Q.shape[0]
    P = np.empty((N, 3))
    R = np.empty((N, 3, 3))
    LIN = np.empty((N, 3))
    ANG = np.empty((N, 3))
    fk, place, vel = pin.forwardKinematics, pin.updateFramePlacement, pin.getFrameVelocity
    for k in range(N):
        fk(model, data, Q[k], V[k])
        T = place(model, data, fid)
        P[k] = T.translation
        R[k] = T.rotation
        tw = vel(model, data, fid, _LWA)
        LIN[k] = tw.linear
        ANG[k] = tw.angular
    s = np.hypot(R[:, 0, 2], R[:, 1, 2])
    c = np.clip(R[:, 2, 2], -1.0, 1.0)
    phi = np.column_stack([np.arctan2(R[:, 1, 2], R[:, 0, 2]), np.arctan2(s, c), np.arctan2(R[:, 2, 1], -R[:, 2, 0])])
    singular = np.flatnonzero(s <= kin.ZYZ_SINGULAR_TOL)
    for k in singular:  # only φ ± ψ is defined there: keep ψ from the previous sample (zyz_from_rotation)
        phi[k] = kin.zyz_from_rotation(R[k], previous=phi[k - 1] if k > 0 else None)
    phi = np.unwrap(phi, axis=0)  # the branch nearest the previous sample
    X = np.hstack([P, phi])
    ca, sa, cb, sb = np.cos(phi[:, 0]), np.sin(phi[:, 0]), np.cos(phi[:, 1]), np.sin(phi[:, 1])
    # φ̇ = T(φ)⁻¹ ω in closed form: T = [[0, −sa, ca sb], [0, ca, sa sb], [1, 0, cb]]
    wx, wy, wz = ANG[:, 0], ANG[:, 1], ANG[:, 2]
    rate_singular = np.abs(sb) <= kin.ZYZ_SINGULAR_TOL
    sb_safe = np.where(rate_singular, 1.0, sb)
    psi_dot = (ca * wx + sa * wy) / sb_safe
    theta_dot = -sa * wx + ca * wy
    phi_dot = wz - cb * psi_dot
    XD = np.column_stack([LIN, phi_dot, theta_dot, psi_dot])
    for k in np.flatnonzero(rate_singular):  # least-squares rates at the singularity
        XD[k, 3:] = np.linalg.lstsq(kin.zyz_rate_matrix(phi[k]), ANG[k], rcond=None)[0]
    return X, XD
