"""Fixed-step simulation of a robot under a controller.

The plant is Pinocchio's articulated-body algorithm (ABA) with, when asked, a motor model per
joint (reflected rotor inertia r² J_m as Pinocchio armature, viscous damping r² b_m, smoothed
Coulomb friction), the URDF's viscous joint damping, and an external wrench on a frame (an
environment such as [`acs.environment.PlanarSurface`][acs.environment.PlanarSurface], or a function of time).

``simulate`` calls the controller once per control period ``dt`` and holds its torque
(zero-order hold) while the plant takes ``substeps`` integration steps of ``dt / substeps``
with classical RK4 or semi-implicit Euler. A guard stops the run on NaN/inf or ``|q̇| > v_max``
(naming a singular task Jacobian when that is the cause).

The joint limits are known to the plant: every result records where a joint left its range or
exceeded its velocity limit ([`LimitViolations`][acs.sim.LimitViolations], warned as
[`JointLimitWarning`][acs.sim.JointLimitWarning]), and
``Plant(limits="stop")`` adds spring–damper hard stops. Every result also carries the residual of
its energy balance and the plant's fastest mode against the step ([`StepSizeWarning`][acs.sim.StepSizeWarning]), so a
run that is "ok" but inaccurate says so.
"""
from __future__ import annotations

import csv
import functools
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from . import environment as _env
from . import kinematics as kin
from .control.base import Controller, PoseReference, Reference, State
from .environment import check_integration_step
from .errors import DimensionError, InputValueError, SimulationError, as_positive, as_vector, short_repr
from .io import atomic_open, savez
from .robot import Robot, path_in_limits

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

#: what [`Plant`][acs.sim.Plant] does with the joint limits
LIMIT_MODES = ("warn", "stop", "off")
#: a limit at or beyond this magnitude is "no limit" (URDF continuous joints, Pinocchio's ±1.8e308)
NO_LIMIT = 1e10
#: restitution of the hard stops unless told otherwise (ζ = 0.358)
DEFAULT_RESTITUTION = 0.3
#: hard-stop frequency ω_s as a fraction of 1/h: half the contact rule's ω h (acs.environment.STEP_FRACTION),
#: so a stop engaged at the start does not itself trip the step-size check
STOP_FRACTION = {"rk4": 0.1, "euler": 0.025}
#: a joint counts as outside its range beyond this distance [rad or m], as Robot.within_limits
LIMIT_TOL = 1e-6


class JointLimitWarning(UserWarning):
    """A run left a joint's position range, hit a hard stop, or exceeded a velocity limit."""


class StepSizeWarning(UserWarning):
    """The integration step is too large for the plant's fastest mode, or the energy balance drifted."""


def _positive_number(x: Any, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) or not (
            math.isfinite(x) and x > 0):
        raise InputValueError(f"{name}: must be a positive finite number, got {x!r}")
    return float(x)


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
    limits : {"warn", "stop", "off"}
        What the joint limits of ``robot`` do. Every [`simulate`][acs.sim.simulate] result records where the run
        left a joint's position range or exceeded its velocity limit ([`LimitViolations`][acs.sim.LimitViolations]);
        ``"warn"`` (default) also emits one [`JointLimitWarning`][acs.sim.JointLimitWarning] per violated joint,
        ``"off"``
        only records. ``"stop"`` adds a one-sided spring–damper hard stop at each finite position
        limit (see [`stop_torque`][acs.sim.Plant.stop_torque]) and warns when a joint hits it. Velocity limits are never
        enforced (a drive's saturation is the controller's business), only recorded.
    stop_restitution : float
        Coefficient of restitution e ∈ (0, 1] of the hard stops: the exit speed is e times the
        entry speed of a joint hitting its stop (damping ratio ζ = −ln e / √(π² + ln² e)).
    stop_frequency : float, optional
        Natural frequency ω_s [rad/s] of the hard stops. Default: chosen by [`simulate`][acs.sim.simulate] from
        its integration step h as ``STOP_FRACTION[method] / h`` (RK4: ω_s h = 0.1, about 30 steps per
        contact), so the stop is as stiff as the step resolves.

    Examples
    --------
    Without torque the arm falls: q̈ = −B(q)⁻¹ g(q).

    >>> import numpy as np, acs
    >>> from acs.dynamics import gravity, mass_matrix
    >>> from acs.sim import Plant
    >>> robot = acs.load("rrr")
    >>> plant = Plant(robot)
    >>> q, v = np.array([0.0, np.pi / 4, -np.pi / 2]), np.zeros(3)
    >>> a = plant.acceleration(0.0, q, v, np.zeros(3))
    >>> bool(np.allclose(a, -np.linalg.solve(mass_matrix(robot, q), gravity(robot, q))))
    True
    """

    def __init__(self, robot: Robot, *, motors: MotorModel | None = None, joint_friction: bool = True,
                 environment: Environment | None = None, wrench_frame: str | int | None = None,
                 external_wrench: Callable[[float], ArrayLike] | None = None, limits: str = "warn",
                 stop_restitution: float = DEFAULT_RESTITUTION, stop_frequency: float | None = None) -> None:
        if limits not in LIMIT_MODES:
            raise InputValueError(f"limits: expected one of {', '.join(repr(m) for m in LIMIT_MODES)}, got {limits!r}")
        e = _positive_number(stop_restitution, "stop_restitution")
        if e > 1.0:
            raise InputValueError(f"stop_restitution: must be in (0, 1] (1 = elastic), got {stop_restitution!r}")
        if stop_frequency is not None:
            stop_frequency = _positive_number(stop_frequency, "stop_frequency")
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
        # joint limits: ±inf where the model has none (Pinocchio stores ±1.8e308 or 0 for "unset")
        lo, hi, vl = robot.lower, robot.upper, robot.velocity_limit
        self.lower = np.where(np.isfinite(lo) & (np.abs(lo) < NO_LIMIT), lo, -np.inf)
        self.upper = np.where(np.isfinite(hi) & (np.abs(hi) < NO_LIMIT), hi, np.inf)
        self.velocity_limit = np.where(np.isfinite(vl) & (vl > 0) & (vl < NO_LIMIT), vl, np.inf)
        self.limits = limits
        self.stop_restitution = e
        #: damping ratio ζ of the stops from the restitution: e = exp(−ζπ/√(1−ζ²))
        self.stop_zeta = abs(math.log(e)) / math.sqrt(math.pi**2 + math.log(e) ** 2)
        self.stop_frequency = stop_frequency
        self._stop_omega = stop_frequency
        self.has_stops = limits == "stop" and bool(np.any(np.isfinite(self.lower) | np.isfinite(self.upper)))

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
        tau_f = friction_torque(v, self.viscous, self.coulomb if self.has_coulomb else None, self.coulomb_eps)
        assert tau_f is not None  # the viscous term is always given
        return tau_f

    def friction_derivative(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """``∂τ_f/∂q̇`` (its diagonal, n) of [`friction`][acs.sim.Plant.friction] at ``v``: ``b + c/ε sech²(q̇/ε)`` [N
        m s/rad]."""
        dfric = np.array(self.viscous, dtype=float).copy() if self.has_friction else np.zeros(self.nv)
        if self.has_coulomb:
            u = np.exp(-2.0 * np.abs(v / self.coulomb_eps))  # sech²(x) = 4 e^{−2|x|} / (1 + e^{−2|x|})², no overflow
            dfric = dfric + self.coulomb / self.coulomb_eps * 4.0 * u / (1.0 + u) ** 2
        return dfric

    def set_step(self, h: float, method: str = "rk4") -> float:
        """Size the hard stops for integration step ``h`` [s] (called by [`simulate`][acs.sim.simulate]); returns ω_s
        [rad/s].

        Without an explicit ``stop_frequency`` the stops get ``ω_s = STOP_FRACTION[method] / h``; an
        explicit one larger than that is kept but warned about ([`StepSizeWarning`][acs.sim.StepSizeWarning]).
        """
        safe = STOP_FRACTION[method] / h
        if self.stop_frequency is None:
            self._stop_omega = safe
        else:
            self._stop_omega = self.stop_frequency
            if self.has_stops and self.stop_frequency > 2 * safe:
                warnings.warn(f"hard stops: stop_frequency = {self.stop_frequency:g} rad/s with integration step "
                              f"{h:.3g} s (ω_s h = {self.stop_frequency * h:.2f}) is stiffer than the step resolves; "
                              f"use a step ≤ {STOP_FRACTION[method] / self.stop_frequency:.3g} s", StepSizeWarning,
                              stacklevel=3)
        return float(self._stop_omega)

    def stop_torque(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Torque (n,) of the hard stops at ``(q, v)`` [N m or N]; zero inside the limits.

        A joint past a limit by δ > 0 (δ = q − q_max or q_min − q) moving into it at δ̇ feels
        ``∓ m_i (ω_s² δ + 2 ζ ω_s δ̇)``: a linear spring–damper acting only beyond the limit, with
        m_i = 1 / (B⁻¹)_ii the joint's apparent inertia at q (rotors included; the other joints
        free), so every joint's stop rings at ω_s whatever the arm's pose. The damper may pull
        briefly as the joint leaves (a linear Kelvin–Voigt stop); that makes a 1-DoF bounce the
        textbook damped half-oscillation: contact for π/ω_d, ω_d = ω_s √(1 − ζ²), exit speed
        e = exp(−ζπ/√(1 − ζ²)) times the entry speed.
        """
        out = np.zeros(self.nv)
        over = q - self.upper
        under = self.lower - q
        if not (over.max() > 0.0 or under.max() > 0.0):
            return out
        if self._stop_omega is None:
            raise SimulationError("hard stops: no stop frequency (give Plant(stop_frequency=...) or run simulate)")
        w, z = self._stop_omega, self.stop_zeta
        m = 1.0 / np.diag(pin.computeMinverse(self.model, self.data, q))
        up, dn = over > 0.0, under > 0.0
        out[up] = -m[up] * (w * w * over[up] + 2.0 * z * w * v[up])
        out[dn] = m[dn] * (w * w * under[dn] - 2.0 * z * w * v[dn])
        return out

    def acceleration(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64],
                     tau: NDArray[np.float64]) -> NDArray[np.float64]:
        """q̈ from ABA with armature, friction, the hard stops and the external wrench."""
        if self.has_friction or self.has_coulomb:
            tau = tau - self.friction(v)
        if self.has_stops:
            tau = tau + self.stop_torque(q, v)
        if self.has_wrench:
            w = self.wrench(t, q, v)  # leaves the kinematics of (q, v) in data
            return pin.aba(self.model, self.data, q, v, tau, self._joint_forces(w))
        return pin.aba(self.model, self.data, q, v, tau)

    def _aba_only(self) -> bool:
        """Whether q̈ is ``pin.aba(model, data, q, v, τ)`` alone: no friction, hard stop or wrench."""
        return not (self.has_wrench or self.has_coulomb or self.has_stops or self.has_friction)

    def _fast_acceleration(self) -> Callable[[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                                             NDArray[np.float64]]:
        """``acc(t, q, v, tau)`` for the integrator: [`acceleration`][acs.sim.Plant.acceleration] without its branches
        when the
        plant is plain rigid-body dynamics (or has only viscous friction)."""
        model, data, aba = self.model, self.data, pin.aba
        if self.has_wrench or self.has_coulomb or self.has_stops:
            return self.acceleration
        if self.has_friction:
            viscous = self.viscous
            return lambda _t, q, v, tau: aba(model, data, q, v, tau - viscous * v)
        return lambda _t, q, v, tau: aba(model, data, q, v, tau)

    def energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """Kinetic (links and rotors) plus potential energy [J]."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        # rigid links from a model without armature, rotors ½ Σ armature q̇² explicitly (Pinocchio
        # versions differ on whether computeKineticEnergy includes the armature)
        kinetic, potential = self._energy_parts(q, v)
        fixed = self.model.inertias[0]  # bodies merged into the universe (as acs.dynamics.potential_energy)
        return float(kinetic + potential - fixed.mass * float(np.dot(self.model.gravity.linear, fixed.lever)))

    def _energy_parts(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> tuple[float, float]:
        """(T, U) [J] without argument checks: links and rotors, and Pinocchio's U of the moving bodies
        under the plant's own gravity."""
        kinetic = pin.computeKineticEnergy(self._rigid_model, self._rigid_data, q, v)
        kinetic += 0.5 * float(np.dot(np.asarray(self.model.armature) * v, v))
        return float(kinetic), float(pin.computePotentialEnergy(self.model, self.data, q))


# ----------------------------------------------------------------------------- limits


@dataclass(frozen=True)
class LimitViolations:
    """Where a run left its joints' ranges or exceeded their velocity limits: arrays of shape (n,).

    A joint is outside its range at a logged sample when ``q_i < lower_i − LIMIT_TOL`` or
    ``q_i > upper_i + LIMIT_TOL``; over its velocity limit when ``|q̇_i| > velocity_limit_i + LIMIT_TOL``.
    A revolute joint with a limited range cannot wrap, but ``q`` and ``q + 2πk`` are one pose: its path
    is judged in the one turn ``2πk`` that puts its start inside the range (nearest it when none does,
    [`acs.robot.path_in_limits`][acs.robot.path_in_limits]), so a run that starts at 2.1561 rad on the IRB1600's J3
    (−245° … +65°) starts inside, at −4.1271 rad, and a path that then crosses +65° still leaves it
    ([`simulate`][acs.sim.simulate] judges so unless the plant has hard stops, which act on the range as written).
    Times are of the first such sample (NaN: never), excesses the largest distance beyond the limit
    over the run (0: never) [rad, m, rad/s or m/s]. ``side`` is −1 when the first violation was of
    the lower limit, +1 of the upper, 0 never. Infinite limits mean none. Only logged samples (every
    ``dt``) are examined.
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    velocity_limit: NDArray[np.float64]
    position_time: NDArray[np.float64]
    position_excess: NDArray[np.float64]
    side: NDArray[np.int64]
    velocity_time: NDArray[np.float64]
    velocity_excess: NDArray[np.float64]

    FIELDS = ("lower", "upper", "velocity_limit", "position_time", "position_excess", "side", "velocity_time",
              "velocity_excess")

    @classmethod
    def from_log(cls, t: NDArray[np.float64], Q: NDArray[np.float64], V: NDArray[np.float64],
                 lower: NDArray[np.float64], upper: NDArray[np.float64],
                 velocity_limit: NDArray[np.float64], *,
                 wraps: NDArray[np.bool_] | None = None) -> "LimitViolations":
        """The violations of the logged samples ``t (N,)``, ``Q, V (N, n)``; ``wraps`` (n,) marks the joints
        whose range is judged modulo 2π ([`acs.robot.Robot.wraps`][acs.robot.Robot.wraps]; default none)."""
        n = Q.shape[1]
        if wraps is not None:
            Q = path_in_limits(Q, lower, upper, wraps)
        below = np.where(np.isfinite(lower), lower - Q, -np.inf)  # > 0: under the lower limit by that much
        above = np.where(np.isfinite(upper), Q - upper, -np.inf)
        fast = np.where(np.isfinite(velocity_limit), np.abs(V) - velocity_limit, -np.inf)
        pt, pe, side = np.full(n, np.nan), np.zeros(n), np.zeros(n, dtype=np.int64)
        vt, ve = np.full(n, np.nan), np.zeros(n)
        for i in range(n):
            out = (below[:, i] > LIMIT_TOL) | (above[:, i] > LIMIT_TOL)
            if out.any():
                k = int(np.argmax(out))
                pt[i] = t[k]
                pe[i] = float(max(below[:, i].max(), above[:, i].max()))
                side[i] = -1 if below[k, i] > LIMIT_TOL else 1
            over = fast[:, i] > LIMIT_TOL
            if over.any():
                vt[i] = t[int(np.argmax(over))]
                ve[i] = float(fast[:, i].max())
        return cls(np.asarray(lower, float), np.asarray(upper, float), np.asarray(velocity_limit, float),
                   pt, pe, side, vt, ve)

    @property
    def position_joints(self) -> list[int]:
        """0-based joints that left their range."""
        return [int(i) for i in np.flatnonzero(self.side != 0)]

    @property
    def velocity_joints(self) -> list[int]:
        """0-based joints that exceeded their velocity limit."""
        return [int(i) for i in np.flatnonzero(np.isfinite(self.velocity_time))]

    def any(self) -> bool:
        return bool(self.position_joints or self.velocity_joints)

    def metrics(self) -> dict[str, Any]:
        """The fixed-shape entries [`simulate`][acs.sim.simulate] puts in ``Result.metrics`` (lists of n numbers)."""
        return {"limit_violation_time": self.position_time.tolist(),
                "limit_violation_excess": self.position_excess.tolist(),
                "limit_violation_side": self.side.tolist(),
                "velocity_violation_time": self.velocity_time.tolist(),
                "velocity_violation_excess": self.velocity_excess.tolist(),
                "limit_violations": len(self.position_joints) + len(self.velocity_joints)}

    def messages(self, label: str, joint_types: list[str] | None = None, *, mode: str = "warn") -> list[str]:
        """One sentence per violated limit, e.g. ``irb1600 'alpha=0.1': joint 6 left its range …``."""
        n = self.side.size
        types = joint_types or ["revolute"] * n
        out = []
        for i in self.position_joints:
            u = "m" if types[i] == "prismatic" else "rad"
            lim = self.lower[i] if self.side[i] < 0 else self.upper[i]
            which = "lower" if self.side[i] < 0 else "upper"
            if mode == "stop":
                out.append(f"{label}: joint {i + 1} hit its {which} hard stop ({lim:.4g} {u}) at t = "
                           f"{self.position_time[i]:.4g} s, penetrating up to {self.position_excess[i]:.3g} {u}")
            else:
                out.append(f"{label}: joint {i + 1} left its range [{self.lower[i]:.4g}, {self.upper[i]:.4g}] {u} "
                           f"through the {which} limit at t = {self.position_time[i]:.4g} s and went up to "
                           f"{self.position_excess[i]:.4g} {u} beyond it (the limits are not enforced; "
                           "Plant(limits='stop') adds hard stops)")
        for i in self.velocity_joints:
            u = "m/s" if types[i] == "prismatic" else "rad/s"
            out.append(f"{label}: joint {i + 1} exceeded its velocity limit {self.velocity_limit[i]:.4g} {u} at "
                       f"t = {self.velocity_time[i]:.4g} s (max |q̇| = "
                       f"{self.velocity_limit[i] + self.velocity_excess[i]:.4g} {u}; not enforced)")
        return out


# ----------------------------------------------------------------------------- result


@dataclass
class Result:
    """Fixed-shape time series of a run: N = n + 1 rows (up to a divergence), ``t[k] = k dt``.

    ``tau[k]`` is the torque held over ``[t_k, t_{k+1})``; ``a[k]`` the acceleration at sample k.
    ``x`` is the end-effector pose (position [m] + ZYZ angles [rad], continuous branch), ``xd`` its
    rate ``[ṗ; φ̇]``; ``x_ref``/``xd_ref`` the pose reference padded to 6 columns (unreferenced
    columns copy the measured ones, ``x_ref_mask`` tells which are set); ``wrench`` the environment's
    wrench on the end effector (world axes). ``violations`` records the joint- and velocity-limit
    violations ([`LimitViolations`][acs.sim.LimitViolations], also in ``metrics``); ``metrics`` holds the energy balance
    and the step check too (see [`simulate`][acs.sim.simulate]).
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
    violations: LimitViolations | None = None

    _ARRAYS = ("t", "q", "v", "a", "tau", "q_ref", "v_ref", "a_ref", "x", "xd", "x_ref", "xd_ref",
               "x_ref_mask", "force_ref", "wrench")

    def __repr__(self) -> str:
        n = self.q.shape[1] if self.q.ndim == 2 else 0
        duration = float(self.t[-1]) if self.t.size else 0.0
        run_name = self.meta.get("name")
        label = " ".join(p for p in (self.robot_name, repr(run_name) if run_name else "") if p)
        text = f"Result({label or 'run'}: {self.status}, {duration:g} s, {self.t.size} samples × {n} joints"
        if self.t.size and self.status == "ok":
            err = self.final_error()
            unit = "rad" if self.ref_kind == "joint" else "m, rad"
            text += f", final |error| {float(np.max(np.abs(err))) if err.size else 0.0:.3g} {unit}"
        elif self.message:
            text += f"; {self.message.splitlines()[0][:120]}"
        return text + ")"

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
        if path.suffix != ".npz":  # what np.savez does to a file name
            path = path.with_name(path.name + ".npz")
        arrays: dict[str, Any] = {k: getattr(self, k) for k in self._ARRAYS}
        scalars = {"ref_kind": self.ref_kind, "status": self.status, "message": self.message,
                   "fail_time": np.nan if self.fail_time is None else self.fail_time,
                   "fail_joint": -1 if self.fail_joint is None else self.fail_joint,
                   "robot_name": self.robot_name}
        import json

        if self.violations is not None:
            arrays.update({f"violations_{k}": getattr(self.violations, k) for k in LimitViolations.FIELDS})
        arrays.update({k: np.array(v) for k, v in scalars.items()})
        savez(path, **arrays,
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
            viol = None
            if "violations_side" in z.files:
                viol = LimitViolations(**{k: np.array(z[f"violations_{k}"]) for k in LimitViolations.FIELDS})
            return cls(**arrays, violations=viol, ref_kind=str(z["ref_kind"]), status=str(z["status"]),
                       message=str(z["message"]), fail_time=None if math.isnan(ft) else ft,
                       fail_joint=None if fj < 0 else fj,
                       metrics=json.loads(str(z["metrics"])), meta=json.loads(str(z["meta"])),
                       robot_name=str(z["robot_name"]))

    def save_csv(self, path: str | Path) -> Path:
        """One row per sample: t, q_i, v_i, a_i, tau_i, q_ref_i, x_j, x_ref_j, wrench_j."""
        path = Path(path)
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
        with atomic_open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(table.tolist())
        del n
        return path

    def plot(self, kind: str = "joint"):
        """A matplotlib figure of the run (``joint``, ``task`` or ``wrench``); see [`acs.plotting`][acs.plotting]."""
        from . import plotting

        funcs = {"joint": "joint_tracking", "task": "task_tracking", "wrench": "wrench"}
        if kind not in funcs:
            raise InputValueError(f"kind: expected one of {sorted(funcs)}, got {kind!r}")
        return getattr(plotting, funcs[kind])(self)


def closest_error_difference(res_a: Result, res_b: Result, goal: ArrayLike, band: tuple[float, float], *,
                             columns: tuple[int, ...] = (0, 1, 2)) -> float | None:
    """How close two runs' error tables come while both errors are of a given size.

    The error of each run is ``e(t) = goal − x(t)`` on ``columns`` of the pose log; over the
    common samples ``k`` at which *both* norms ``‖e_a(t_k)‖`` and ``‖e_b(t_k)‖`` lie in
    ``band = (lo, hi)`` (inclusive), the smallest largest-component difference
    ``min_k max_i |e_a,i(t_k) − e_b,i(t_k)|``: could the two runs, stopped at one common time with
    an error of that size, print the same table?

    Parameters
    ----------
    res_a, res_b : Result
        Two runs on the same time grid (the shorter one's samples are used).
    goal : array_like
        The target on ``columns`` (len(columns),) [m, rad].
    band : (float, float)
        Lowest and highest error norm ``lo ≤ ‖e‖ ≤ hi`` a sample may have.
    columns : tuple of int
        Columns of ``Result.x`` (default: the position).

    Returns
    -------
    float or None
        The difference (in the units of ``x``), or None when no sample has both norms in the band.
    """
    lo, hi = band
    cols = list(columns)
    goal = as_vector(goal, len(cols), "goal")
    n = min(len(res_a.t), len(res_b.t))
    ea, eb = goal - res_a.x[:n, cols], goal - res_b.x[:n, cols]
    na, nb = np.linalg.norm(ea, axis=1), np.linalg.norm(eb, axis=1)
    both = (na >= lo) & (na <= hi) & (nb >= lo) & (nb <= hi)
    if not both.any():
        return None
    return float(np.min(np.max(np.abs(ea - eb), axis=1)[both]))


def step_halving_deviation(coarse: ArrayLike, fine: ArrayLike, exact: ArrayLike) -> tuple[float, float, float]:
    """How far a quantity simulated at ``dt`` and at ``dt/2`` is from its exact history, before and
    after Richardson extrapolation.

    The zero-order hold makes the error of a fixed-step run O(dt): halving the step halves it, and
    the first-order Richardson extrapolation ``2 y(dt/2) − y(dt)`` removes it, leaving what the
    model (or the integrator, at higher order) gets wrong.

    Parameters
    ----------
    coarse : (N, ...) array_like
        The quantity logged by the run at ``dt``.
    fine : (2N − 1, ...) array_like
        The same quantity logged by the run at ``dt/2`` (its every other sample lies on the coarse grid).
    exact : (N, ...) array_like
        The exact history on the coarse grid (e.g. a closed-form response).

    Returns
    -------
    (float, float, float)
        ``max |y(dt) − y|``, ``max |y(dt/2) − y|`` and ``max |2 y(dt/2) − y(dt) − y|`` over the coarse grid.
    """
    c, ex = np.asarray(coarse, dtype=float), np.asarray(exact, dtype=float)
    f = np.asarray(fine, dtype=float)[::2]
    if c.shape != f.shape or c.shape != ex.shape:
        raise DimensionError(f"coarse, fine, exact: expected the fine run's every other sample and the exact history "
                              f"on the coarse grid {c.shape}, got {f.shape} and {ex.shape}")
    return float(np.max(np.abs(c - ex))), float(np.max(np.abs(f - ex))), float(np.max(np.abs(2 * f - c - ex)))


# --------------------------------------------------------------------------- simulate


def _as_reference(reference: Any) -> Callable[[float], Reference | PoseReference]:
    if isinstance(reference, (Reference, PoseReference)):
        constant: Reference | PoseReference = reference

        def fixed(_t: float) -> Reference | PoseReference:
            return constant

        return fixed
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


@dataclass
class _Log:
    """The preallocated time series of one run (``N`` rows), filled sample by sample by
    [`simulate`][acs.sim.simulate]."""

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    tau: NDArray[np.float64]
    q_ref: NDArray[np.float64]
    v_ref: NDArray[np.float64]
    a_ref: NDArray[np.float64]
    x_ref: NDArray[np.float64]
    xd_ref: NDArray[np.float64]
    force_ref: NDArray[np.float64]
    wrench: NDArray[np.float64]
    mask: NDArray[np.bool_]
    ref_kind: str = "joint"

    @classmethod
    def allocate(cls, N: int, n: int, dt: float) -> "_Log":
        """Rows for ``N`` samples of ``n`` joints at ``t[k] = k dt``; q, v, a, τ uninitialised."""
        return cls(t=np.asarray(np.arange(N) * dt, dtype=np.float64),
                   q=np.empty((N, n)), v=np.empty((N, n)), a=np.empty((N, n)), tau=np.empty((N, n)),
                   q_ref=np.zeros((N, n)), v_ref=np.zeros((N, n)), a_ref=np.zeros((N, n)),
                   x_ref=np.zeros((N, 6)), xd_ref=np.zeros((N, 6)), force_ref=np.zeros((N, 6)),
                   wrench=np.zeros((N, 6)), mask=np.zeros(6, dtype=bool))

    def record(self, k: int, q: NDArray[np.float64], v: NDArray[np.float64], tau: NDArray[np.float64],
               wrench: NDArray[np.float64] | None, ref: Reference | PoseReference) -> None:
        """Sample ``k``: the state, the held torque, the wrench (``None``: no wrench acts) and the reference."""
        self.q[k] = q
        self.v[k] = v
        self.tau[k] = tau
        if wrench is not None:
            self.wrench[k] = wrench
        if type(ref) is Reference or isinstance(ref, Reference):
            self.q_ref[k] = ref.q
            self.v_ref[k] = ref.v
            self.a_ref[k] = ref.a
        else:
            self.ref_kind = "pose"
            self.x_ref[k], self.mask = _pad6(ref.x)
            self.xd_ref[k], _ = _pad6(ref.xd)
            if ref.force is not None:
                self.force_ref[k], _ = _pad6(ref.force)

    def task_mask(self) -> NDArray[np.bool_] | None:
        """The referenced pose rows of a task-space run, ``None`` for a joint-space run."""
        return self.mask if self.ref_kind == "pose" else None

    def head(self, last: int) -> "_Log":
        """The rows up to and including sample ``last`` (views)."""
        rows = slice(0, last + 1)
        return _Log(t=self.t[rows], q=self.q[rows], v=self.v[rows], a=self.a[rows], tau=self.tau[rows],
                    q_ref=self.q_ref[rows], v_ref=self.v_ref[rows], a_ref=self.a_ref[rows], x_ref=self.x_ref[rows],
                    xd_ref=self.xd_ref[rows], force_ref=self.force_ref[rows], wrench=self.wrench[rows],
                    mask=self.mask, ref_kind=self.ref_kind)


@dataclass(frozen=True)
class _Failure:
    """Why a run stopped early: `Result.status`, ``message``, ``fail_time`` [s], ``fail_joint`` (0-based)."""

    status: str
    message: str
    time: float
    joint: int


def _torque_failure(tau: NDArray[np.float64], t: float) -> _Failure:
    bad = int(np.flatnonzero(~np.isfinite(tau))[0])
    return _Failure("diverged", f"controller torque not finite at t = {t:.4f} s on joint {bad + 1}", t, bad)


def _rk4_tables(h: float) -> tuple[NDArray[np.float64], ...]:
    """Classical RK4 for q̈ = f(q, q̇) as linear maps of ``Z = [q, v, a1, a2, a3, a4]`` (rows).

    Stage k evaluates ``a_k = f(q_k, v_k)`` with ``(q_k, v_k) = C_k Z``:

        q2 = q + h/2 v,              v2 = v + h/2 a1
        q3 = q + h/2 v2 = q + h/2 v + h²/4 a1,   v3 = v + h/2 a2
        q4 = q + h v3  = q + h v + h²/2 a2,      v4 = v + h a3
        q⁺ = q + h/6 (v + 2 v2 + 2 v3 + v4) = q + h v + h²/6 (a1 + a2 + a3)
        v⁺ = v + h/6 (a1 + 2 a2 + 2 a3 + a4)
    """
    hh = 0.5 * h
    h6 = h / 6.0
    c = h * h / 6.0
    C2 = np.array([[1.0, hh, 0.0, 0.0, 0.0, 0.0], [0.0, 1.0, hh, 0.0, 0.0, 0.0]])
    C3 = np.array([[1.0, hh, hh * hh, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, hh, 0.0, 0.0]])
    C4 = np.array([[1.0, h, 0.0, h * hh, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, h, 0.0]])
    CF = np.array([[1.0, h, c, c, c, 0.0], [0.0, 1.0, h6, h6 * 2.0, h6 * 2.0, h6]])
    return C2, C3, C4, CF


def rk4_step(f: Callable[[NDArray[np.float64], NDArray[np.float64], float], NDArray[np.float64]],
             Z: NDArray[np.float64], tables: tuple[NDArray[np.float64], ...], h: float) -> NDArray[np.float64]:
    """Stages 2–4 and the update of classical RK4 on the stacked ``Z = [q, v, a1, a2, a3, a4]`` (6, m).

    The caller fills rows 0–2 (q, v and ``a1 = f(q, v)``); ``f(q_k, v_k, s)`` returns stage k's
    acceleration (shape of ``q_k``) at the time offset ``s`` (h/2, h/2, h). Returns ``CF Z`` (2, m):
    the rows q⁺, v⁺. One run ([`simulate`][acs.sim.simulate]) has m = n; a batch
    ([`acs.batch.simulate_batch`][acs.batch.simulate_batch])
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


def _advance(acc: Callable[[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
             t: float, q: NDArray[np.float64], v: NDArray[np.float64], tau: NDArray[np.float64], *,
             Z: NDArray[np.float64], tables: tuple[NDArray[np.float64], ...], h: float, substeps: int,
             rk4: bool) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """One control period from ``(q, v)`` at ``t``: ``substeps`` steps of ``h`` with the torque ``tau`` held.

    Returns ``(q⁺, v⁺, a)``, ``a = acc(t, q, v, tau)`` the acceleration at the start of the period (the
    logged one). Every RK4 step is [`rk4_step`][acs.sim.rk4_step] on the scratch ``Z`` (6, n), stage k evaluated as
    ``acc(t_s + s_k, q_k, v_k, tau)``; semi-implicit Euler is [`euler_step`][acs.sim.euler_step].
    """
    a_start = a1 = acc(t, q, v, tau)  # a non-finite τ shows up here, then in v
    for sub in range(substeps):
        ts = t + sub * h
        if sub:
            a1 = acc(ts, q, v, tau)
        if rk4:
            Z[0] = q
            Z[1] = v
            Z[2] = a1

            def stage(q_: NDArray[np.float64], v_: NDArray[np.float64], s_: float,
                      ts: float = ts) -> NDArray[np.float64]:
                return acc(ts + s_, q_, v_, tau)

            S = rk4_step(stage, Z, tables, h)
            q = S[0]
            v = S[1]
        else:
            q, v = euler_step(q, v, a1, h)
    return q, v, a_start


def _divergence(k: int, dt: float, q: NDArray[np.float64], v: NDArray[np.float64], tau: NDArray[np.float64],
                v_max: float, robot: Robot, log: _Log) -> _Failure | None:
    """The exact guard after control period ``k`` (run when the cheap test on |q̇|² trips): a non-finite
    torque (then ``log.a[k]`` is set to NaN), a non-finite or too fast joint, or ``None`` (a false alarm:
    |q̇| > v_max but no single joint beyond it)."""
    bad_mask = ~np.isfinite(v) | ~np.isfinite(q) | (np.abs(v) > v_max)
    if not np.all(np.isfinite(tau)):  # the controller's torque was the cause
        log.a[k] = np.nan
        return _torque_failure(tau, k * dt)
    if not bad_mask.any():
        return None
    bad = int(np.flatnonzero(bad_mask)[0])
    message = (f"simulation diverged at t = {(k + 1) * dt:.4f} s on joint {bad + 1} "
               f"(|q̇| = {abs(v[bad]):.3g} > v_max = {v_max:g}, or not finite); "
               + _divergence_cause(robot, log.q[: k + 1], log.t[: k + 1], log.task_mask()))
    return _Failure("diverged", message, (k + 1) * dt, bad)


def _run_meta(plant: Plant, controller: Controller, *, dt: float, substeps: int, method: str, name: str,
              t_final: float) -> dict[str, Any]:
    """``Result.meta``: how the run was made, and where the viewer draws a planar surface."""
    robot = plant.robot
    meta = {"robot": robot.name, "controller": type(controller).__name__, "dt": dt, "substeps": substeps,
            "method": method, "name": name, "t_final": t_final, "joint_types": robot.joint_types,
            "limits": plant.limits}
    env = plant.environment
    if env is not None and hasattr(env, "rest"):  # a planar surface: where the viewer draws it
        meta["surface_z"] = float(env.rest)
        meta["surface_side"] = str(getattr(env, "side", "below"))
    return meta


def _result(plant: Plant, log: _Log, failure: _Failure | None, meta: dict[str, Any], step_check: dict[str, float],
            *, log_pose: bool) -> Result:
    """The [`Result`][acs.sim.Result] of a finished run: the pose log, the limit violations and the energy balance."""
    robot = plant.robot
    N = log.t.size
    X = np.zeros((N, 6))
    XD = np.zeros((N, 6))
    if log_pose:
        X, XD = _pose_log(robot, log.q, log.v)
    # hard stops act on the range as written, so their run is judged there; a free run in its start's turn
    violations = LimitViolations.from_log(log.t, log.q, log.v, plant.lower, plant.upper, plant.velocity_limit,
                                          wraps=None if plant.has_stops else robot.wraps)
    stops_engaged = plant.has_stops and bool(violations.position_joints)
    drift, drift_rel = _energy_balance(plant, log.t, log.q, log.v, log.tau, skip=stops_engaged)
    metrics: dict[str, Any] = {**violations.metrics(), **step_check, "energy_drift": drift,
                               "energy_drift_relative": drift_rel}
    return Result(t=log.t, q=log.q, v=log.v, a=log.a, tau=log.tau, q_ref=log.q_ref, v_ref=log.v_ref, a_ref=log.a_ref,
                  x=X, xd=XD, x_ref=np.where(log.mask, log.x_ref, X), xd_ref=np.where(log.mask, log.xd_ref, XD),
                  x_ref_mask=log.mask, force_ref=log.force_ref, wrench=log.wrench, ref_kind=log.ref_kind,
                  status="ok" if failure is None else failure.status,
                  message="" if failure is None else failure.message,
                  fail_time=None if failure is None else failure.time,
                  fail_joint=None if failure is None else failure.joint,
                  meta=meta, metrics=metrics, robot_name=robot.name, violations=violations)


#: most integration steps (control periods × substeps) one [`simulate`][acs.sim.simulate] call accepts
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class SimConfig:
    """The timing and guard of a run, shared by [`simulate`][acs.sim.simulate] and
    [`acs.batch.simulate_batch`][acs.batch.simulate_batch].

    Built validated (every field named in its error): ``t_final`` and ``dt`` positive and finite with
    ``t_final / dt`` a whole number of control periods, ``substeps`` a whole number ≥ 1, at most
    `MAX_STEPS` integration steps, ``method`` ``"rk4"`` or ``"euler"``, ``v_max`` positive.

    Parameters
    ----------
    t_final : float
        Duration [s].
    dt : float
        Control period [s] (the torque is held over it).
    substeps : int
        Integration steps per control period.
    method : {"rk4", "euler"}
    v_max : float
        Divergence guard [rad/s or m/s].
    """

    t_final: float
    dt: float
    substeps: int = 1
    method: str = "rk4"
    v_max: float = 1e3

    def __post_init__(self) -> None:
        t_final, dt, substeps, v_max, _ = _check_timing(self.t_final, self.dt, self.substeps, self.v_max, self.method)
        object.__setattr__(self, "t_final", t_final)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "substeps", substeps)
        object.__setattr__(self, "v_max", v_max)

    @property
    def steps(self) -> int:
        """Control periods ``round(t_final / dt)`` (the log has ``steps + 1`` samples)."""
        return int(round(self.t_final / self.dt))

    @property
    def h(self) -> float:
        """Integration step ``dt / substeps`` [s]."""
        return self.dt / self.substeps


def friction_torque(v: NDArray[np.float64], viscous: NDArray[np.float64] | None,
                    coulomb: NDArray[np.float64] | None, eps: float) -> NDArray[np.float64] | None:
    """Joint friction (opposing motion) at velocity ``v``: ``viscous·v + coulomb·tanh(v / eps)``.

    The plant's one friction model, used by [`Plant.friction`][acs.sim.Plant.friction] on a single state and by
    [`acs.batch.simulate_batch`][acs.batch.simulate_batch] on stacked rollouts (``viscous``, ``coulomb`` tiled to
    ``v``'s
    length); a term given as None is absent, and None is returned when both are.
    """
    if coulomb is not None:
        fc = coulomb * np.tanh(v / eps)
        return fc if viscous is None else viscous * v + fc
    if viscous is not None:
        return viscous * v
    return None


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

    Returns
    -------
    Result
        Besides the time series, ``violations`` (joint- and velocity-limit violations, also in
        ``metrics``) and in ``metrics``: ``step_omega`` (the plant's fastest mode at the start
        [1/s]), ``step_safe`` (the step that mode allows [s]), ``energy_drift`` [J] and
        ``energy_drift_relative`` (the energy-balance residual, NaN where it is not computed).
        A violated limit emits a [`JointLimitWarning`][acs.sim.JointLimitWarning] (unless ``plant.limits == "off"``), a
        step too large for the plant's fastest mode or an energy drift above
        `ENERGY_DRIFT_TOL` a [`StepSizeWarning`][acs.sim.StepSizeWarning].

    Examples
    --------
    Computed torque on a perfect model tracks a quintic to the integration error.

    >>> import numpy as np, acs
    >>> from acs.control import InverseDynamics
    >>> from acs.sim import Plant, simulate
    >>> from acs.trajectory import quintic
    >>> robot = acs.load("rrr")
    >>> ref = quintic([0.0, 0.0, 0.0], [0.0, 0.5, -0.5], 1.0)
    >>> res = simulate(Plant(robot), InverseDynamics(robot, 100.0, 20.0), q0=robot.home(), reference=ref,
    ...                t_final=1.0, dt=1e-3)
    >>> res.status, res.t.shape, res.q.shape
    ('ok', (1001,), (1001, 3))
    >>> bool(np.abs(res.q - res.q_ref).max() < 1e-4)
    True
    """
    robot = plant.robot
    n = plant.nv
    q = robot.check_q(q0, "q0").copy()
    v = np.zeros(n) if v0 is None else robot.check_v(v0, "v0").copy()
    cfg = SimConfig(t_final, dt, substeps, method, v_max)
    t_final, dt, substeps, v_max, steps = cfg.t_final, cfg.dt, cfg.substeps, cfg.v_max, cfg.steps
    if plant.environment is not None:  # the command line's contact step rule: refuse if unstable, warn if inaccurate
        check_integration_step(robot, q, plant.environment, float(dt), int(substeps), method=method)
    ref_fn = _as_reference(reference)
    controller.reset()
    h = dt / substeps
    plant.set_step(h, method)  # sizes the hard stops (limits="stop") for this step
    N = steps + 1
    log = _Log.allocate(N, n, dt)
    acc = plant._fast_acceleration()
    # the hot loop: every numpy call on a 6-vector costs ~0.3-1 µs, so RK4 is written as four 2×6
    # matrix products on the stacked Z = [q, v, a1, a2, a3, a4] (see _rk4_tables) instead of ~23
    # vector operations, and the guard is a single dot product (NaN and inf propagate into it).
    # benchmarks/sim_speed.py measures the result against a bare loop and MuJoCo.
    Z, tables = np.zeros((6, n)), _rk4_tables(h)
    advance = functools.partial(_advance, Z=Z, tables=tables, h=h, substeps=substeps, rk4=method == "rk4")
    # one RK4 step per period (the common case): _advance's stages written out below, the stage
    # function made once (it reads the period's t and tau), the log's rows written in place, the State
    # filled without its dataclass __init__ — the same operations in the same order
    single = method == "rk4" and substeps == 1
    t, tau = 0.0, np.zeros(n)

    direct = plant._aba_only()
    if direct:  # a stage is one pin.aba call
        aba, model, data = pin.aba, plant.model, plant.data

        def stage(q_: NDArray[np.float64], v_: NDArray[np.float64],
                  s_: float) -> NDArray[np.float64]:  # noqa: ARG001 (rk4_step's signature; ABA has no time)
            return aba(model, data, q_, v_, tau)
    else:
        def stage(q_: NDArray[np.float64], v_: NDArray[np.float64], s_: float) -> NDArray[np.float64]:
            return acc(t + s_, q_, v_, tau)

    Q, V, A, TAU, W, Q_REF, V_REF, A_REF = log.q, log.v, log.a, log.tau, log.wrench, log.q_ref, log.v_ref, log.a_ref
    new_record, shape = object.__new__, (n,)
    has_wrench, zero6, vmax2 = plant.has_wrench, np.zeros(6), v_max * v_max
    failure: _Failure | None = None
    step_check: dict[str, float] = {}
    last = N - 1
    # an overflow (a state growing past 1e154) gives inf, which the divergence guard below reports
    with np.errstate(over="ignore"):
        for k in range(N):
            t = k * dt
            wrench = plant.wrench(t, q, v) if has_wrench else zero6
            ref = ref_fn(t)
            state = new_record(State)  # State(q, v, wrench): a frozen record without checks
            fields = state.__dict__
            fields["q"] = q
            fields["v"] = v
            fields["wrench"] = wrench
            tau = np.asarray(controller(t, state, ref), dtype=float)
            if tau.shape != shape:
                raise SimulationError(f"controller {type(controller).__name__} returned shape {tau.shape}, "
                                      f"expected ({n},)")
            if ref.__class__ is Reference:  # log.record's joint-space case
                Q[k] = q
                V[k] = v
                TAU[k] = tau
                if has_wrench:
                    W[k] = wrench
                Q_REF[k] = ref.q
                V_REF[k] = ref.v
                A_REF[k] = ref.a
            else:
                log.record(k, q, v, tau, wrench if has_wrench else None, ref)
            if k == 0:  # once: is the step small enough for the plant's fastest mode (torque held)?
                step_check = _check_step_size(acc, q, v, tau, method)
            if k == last:
                A[k] = acc(t, q, v, tau)
                tt = float(tau.dot(tau))
                if tt != tt or tt == math.inf:
                    failure = _torque_failure(tau, t)
                break
            if single:
                # a non-finite τ shows up here, then in v
                a = aba(model, data, q, v, tau) if direct else acc(t, q, v, tau)
                Z[0] = q
                Z[1] = v
                Z[2] = a
                S = rk4_step(stage, Z, tables, h)
                A[k] = a
                q = S[0]
                v = S[1]
            else:
                q, v, A[k] = advance(acc, t, q, v, tau)
            vv = float(v.dot(v))
            if vv > vmax2 or vv != vv:  # cheap test first; the exact one only when it trips
                failure = _divergence(k, dt, q, v, tau, v_max, robot, log)
                if failure is not None:
                    last = k
                    break
    meta = _run_meta(plant, controller, dt=dt, substeps=substeps, method=method, name=name, t_final=t_final)
    result = _result(plant, log.head(last), failure, meta, step_check, log_pose=log_pose)
    label = f"{robot.name} {name!r}" if name else f"{robot.name} ({type(controller).__name__})"
    _warn_about(label, plant, result, h, method)
    return result


def _check_timing(t_final: Any, dt: Any, substeps: Any, v_max: Any,
                  method: Any) -> tuple[float, float, int, float, int]:
    """Validate the timing arguments of [`simulate`][acs.sim.simulate]; ``(t_final, dt, substeps, v_max, steps)`` as
    Python floats and ints (numpy integers wrap silently: ``np.int64(2**62) * 5000 == 0`` once let a huge
    ``substeps`` past the `MAX_STEPS` guard and hung the loop)."""
    for val, label in ((t_final, "t_final"), (dt, "dt")):
        if not (isinstance(val, (int, float, np.integer, np.floating)) and not isinstance(val, (bool, np.bool_))
                and math.isfinite(val) and val > 0):
            raise InputValueError(f"{label}: must be a positive number, got {short_repr(val)}")
    if not (isinstance(substeps, (int, np.integer)) and not isinstance(substeps, (bool, np.bool_))
            and substeps >= 1):
        raise InputValueError(f"substeps: must be a whole number >= 1 (the integration step may not exceed the "
                              f"control period), got {short_repr(substeps)}")
    v_max = as_positive(v_max, "v_max")  # NaN would switch the divergence guard off, −1 act as 1
    if method not in ("rk4", "euler"):
        raise InputValueError(f"method: expected 'rk4' or 'euler', got {short_repr(method)}")
    substeps = int(substeps)
    t_final, dt, v_max = float(t_final), float(dt), float(v_max)
    ratio = t_final / dt
    if not math.isfinite(ratio) or ratio > 10 * MAX_STEPS:
        raise InputValueError(f"t_final / dt = {t_final:g} s / {dt:g} s = {ratio:.6g} control periods: more than "
                              f"{MAX_STEPS} integration steps (hours of run time); shorten t_final")
    steps = int(round(ratio))
    if steps < 1 or abs(ratio - steps) > 1e-9 * max(1.0, ratio):
        raise InputValueError(f"t_final / dt = {t_final!r} / {dt!r} = {ratio:.6g} is not a whole number of control "
                              "periods; choose t_final as a multiple of dt")
    if steps * substeps > MAX_STEPS:  # Python ints: no overflow
        raise InputValueError(f"t_final / dt = {t_final:g} s / {dt:g} s = {steps} control periods"
                              + (f" × {substeps} substeps" if substeps > 1 else "")
                              + f": more than {MAX_STEPS} integration steps (hours of run time); shorten t_final")
    return t_final, dt, substeps, v_max, steps


# ----------------------------------------------------------------------- checks of a run

#: the step rule of [`acs.environment`][acs.environment] (ω h ≤ 0.2 for RK4, 0.05 for semi-implicit Euler)
STEP_FRACTION = _env.STEP_FRACTION
#: relative energy-balance residual above which [`simulate`][acs.sim.simulate] warns (RK4 at 1 ms: ~1e-8)
ENERGY_DRIFT_TOL = 1e-3
#: most samples at which the energy is evaluated (evenly spaced, the last included)
ENERGY_SAMPLES = 1000
#: cond(J_A) of the task rows above which a diverged task-space run is blamed on a singularity
SINGULAR_COND = 1e4


def fastest_mode(acc: Callable[..., NDArray[np.float64]], q: NDArray[np.float64], v: NDArray[np.float64],
                 tau: NDArray[np.float64], t: float = 0.0) -> float:
    """Largest |λ| [1/s] of the plant's dynamics ``(q̇, q̈ = acc(t, q, v, τ))`` linearised at ``(q, v)``
    with the torque ``τ`` held (central differences): the rate the integrator has to resolve."""
    if not callable(acc):
        raise InputValueError(f"acc: expected a function acc(t, q, v, tau) -> q̈, got {type(acc).__name__}")
    q = as_vector(q, np.size(q), "q")
    n = q.size
    v, tau = as_vector(v, n, "v"), as_vector(tau, n, "tau")
    Aq = np.empty((n, n))
    Av = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps = 1e-6 * max(1.0, abs(q[j]))
        Aq[:, j] = (acc(t, q + e, v, tau) - acc(t, q - e, v, tau)) / (2 * eps)
        e[j] = eps = 1e-6 * max(1.0, abs(v[j]))
        Av[:, j] = (acc(t, q, v + e, tau) - acc(t, q, v - e, tau)) / (2 * eps)
    M = np.block([[np.zeros((n, n)), np.eye(n)], [Aq, Av]])
    if not np.all(np.isfinite(M)):
        return math.nan
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _check_step_size(acc: Callable[..., NDArray[np.float64]], q: NDArray[np.float64], v: NDArray[np.float64],
                     tau: NDArray[np.float64], method: str) -> dict[str, float]:
    """``step_omega`` (the fastest mode at the start, 1/s) and ``step_safe`` (STEP_FRACTION[method] / ω, s)."""
    if not np.all(np.isfinite(tau)):
        return {"step_omega": math.nan, "step_safe": math.nan}
    w = fastest_mode(acc, q, v, tau)
    safe = math.inf if not w > 0 else STEP_FRACTION[method] / w
    return {"step_omega": w, "step_safe": safe}


def _divergence_cause(robot: Robot, Q: NDArray[np.float64], t: NDArray[np.float64],
                      task_mask: NDArray[np.bool_] | None) -> str:
    """The likely cause of a divergence, for the message: a singular task Jacobian or the gains/step.

    For a task-space run (``task_mask`` = the referenced rows of x) cond(J_A) of those rows is
    evaluated over the samples before the failure (the last 200, or the last 10 % of the run if
    longer, at most 400 evaluations): a law that divides by J_A's smallest singular value blows up
    within a few periods of passing a singular pose, when the arm has already left it. The worst
    one above `SINGULAR_COND` is named in the message.
    """
    if task_mask is not None and task_mask.any():
        rows = np.flatnonzero(task_mask)
        N = len(Q)
        k0 = max(0, N - max(200, N // 10))
        best_k, best_c = N - 1, 0.0
        for k in sorted({*range(k0, N, max(1, (N - k0) // 400)), N - 1}):
            JA = kin.analytical_jacobian(robot, Q[k], warn=False)[rows]
            s = np.linalg.svd(JA, compute_uv=False)
            c = math.inf if not s[-1] > 0 else float(s[0] / s[-1])
            if c >= best_c:
                best_k, best_c = k, c
        if best_c > SINGULAR_COND:
            names = ", ".join(("x", "y", "z", "φ", "ϑ", "ψ")[i] for i in rows)
            return (f"the task Jacobian is singular: cond(J_A) = {best_c:.3g} (rows {names}) at t = {t[best_k]:.4f} s, "
                    f"q = {np.round(Q[best_k], 4).tolist()}; a task-space law inverts J_A, so start and aim away "
                    "from the singularity")
    return "unstable gains or too large a step?"


def _energy_balance(plant: Plant, t: NDArray[np.float64], Q: NDArray[np.float64], V: NDArray[np.float64],
                    TAU: NDArray[np.float64], *, skip: bool = False) -> tuple[float, float]:
    """Residual of the energy balance ``E(t) − E(0) = W_τ(t) − D(t)``: (max |residual| [J], relative).

    ``W_τ = Σ_j τ_j · (q_{j+1} − q_j)`` is the exact work of the held torques (τ is constant over each
    period); ``D`` the friction loss ``∫ (F_v q̇ + F_c tanh(q̇/ε)) · q̇ dt`` by the trapezoidal rule over
    the logged samples; E = T + U of [`Plant.energy`][acs.sim.Plant.energy] at up to `ENERGY_SAMPLES` samples.
    The relative figure divides by the largest of the run's kinetic energy, potential change, work
    and loss. A conservative, unforced, unactuated run thus measures the integrator's drift; NaN
    when an environment or external wrench acts or a hard stop was engaged (their energy is not
    modelled) or the run has fewer than two samples.
    """
    N = Q.shape[0]
    if skip or plant.has_wrench or N < 2:
        return math.nan, math.nan
    if not (np.all(np.isfinite(Q)) and np.all(np.isfinite(V)) and np.all(np.isfinite(TAU))):
        return math.nan, math.nan
    work = np.concatenate([[0.0], np.cumsum(np.einsum("ij,ij->i", TAU[:-1], np.diff(Q, axis=0)))])
    loss = np.zeros(N)
    if plant.has_friction or plant.has_coulomb:
        power = np.einsum("ij,ij->i", plant.viscous * V, V)
        if plant.has_coulomb:
            power += np.einsum("ij,ij->i", plant.coulomb * np.tanh(V / plant.coulomb_eps), V)
        loss[1:] = np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))
    idx = np.unique(np.linspace(0, N - 1, min(N, ENERGY_SAMPLES + 1)).round().astype(int))
    # Plant._energy_parts sample by sample, its per-call conversions hoisted (the same operations, ~2 µs a sample)
    rigid_model, rigid_data, model, data = plant._rigid_model, plant._rigid_data, plant.model, plant.data
    kinetic_energy, potential_energy = pin.computeKineticEnergy, pin.computePotentialEnergy
    armature = np.asarray(plant.model.armature)
    rotors = bool(np.any(armature != 0))  # without rotors their term is + 0.0
    T = np.empty(idx.size)
    U = np.empty(idx.size)
    for i, k in enumerate(idx.tolist()):
        q, v = Q[k], V[k]
        T[i] = kinetic_energy(rigid_model, rigid_data, q, v)
        if rotors:
            T[i] += 0.5 * float((armature * v).dot(v))
        U[i] = potential_energy(model, data, q)
    E = T + U
    resid = E - E[0] - work[idx] + loss[idx]
    scale = max(float(np.max(T)), float(np.max(np.abs(U - U[0]))), float(np.max(np.abs(work[idx]))),
                float(np.max(loss[idx])))
    drift = float(np.max(np.abs(resid)))
    return drift, (drift / scale if scale > 0 else 0.0)


def _warn_about(label: str, plant: Plant, result: Result, h: float, method: str) -> None:
    """The warnings of a finished run: one per violated limit, the step size, the energy drift (stack level:
    the caller of [`simulate`][acs.sim.simulate])."""
    violations, metrics = result.violations, result.metrics
    if plant.limits != "off" and violations is not None:
        for msg in violations.messages(label, plant.robot.joint_types, mode=plant.limits):
            warnings.warn(msg, JointLimitWarning, stacklevel=3)
    w, safe = metrics.get("step_omega", math.nan), metrics.get("step_safe", math.nan)
    if math.isfinite(w) and h > safe * (1 + 1e-9):
        warnings.warn(f"{label}: integration step {h:.3g} s is too large for the plant's fastest mode at the start "
                      f"(|λ| = {w:.4g} 1/s, |λ| h = {w * h:.3g} > {STEP_FRACTION[method]:g} for {method}); use a step "
                      f"≤ {safe:.3g} s (more substeps{' or method=rk4' if method == 'euler' else ''})",
                      StepSizeWarning, stacklevel=3)
    rel = metrics.get("energy_drift_relative", math.nan)
    if math.isfinite(rel) and rel > ENERGY_DRIFT_TOL:
        warnings.warn(f"{label}: the energy balance drifted by {metrics['energy_drift']:.4g} J "
                      f"({100 * rel:.3g} % of the run's energy scale) with {method} at h = {h:.3g} s: the "
                      "integrator's error, not physics; use "
                      + ("method='rk4' or " if method == "euler" else "") + "a smaller step",
                      StepSizeWarning, stacklevel=3)


def _pose_log(robot: Robot, Q: NDArray[np.float64],
             V: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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
    # a log wants the exact angles and rates as close to the singularity as atan2 and T(φ)⁻¹ give them: the
    # extraction's singular branch (ZYZ_SINGULAR_TOL² = 1e-6, as zyz_from_rotation), not the controllers' damping
    branch = kin.ZYZ_SINGULAR_TOL**2
    singular = np.flatnonzero(s <= branch)
    for i in singular:  # only φ ± ψ is defined there: keep ψ from the previous sample (zyz_from_rotation)
        phi[i] = kin.zyz_from_rotation(R[i], previous=phi[i - 1] if i > 0 else None)
    phi = np.unwrap(phi, axis=0)  # the branch nearest the previous sample
    X = np.hstack([P, phi])
    ca, sa, cb, sb = np.cos(phi[:, 0]), np.sin(phi[:, 0]), np.cos(phi[:, 1]), np.sin(phi[:, 1])
    # φ̇ = T(φ)⁻¹ ω in closed form: T = [[0, −sa, ca sb], [0, ca, sa sb], [1, 0, cb]]
    wx, wy, wz = ANG[:, 0], ANG[:, 1], ANG[:, 2]
    rate_singular = np.abs(sb) <= branch
    sb_safe = np.where(rate_singular, 1.0, sb)
    psi_dot = (ca * wx + sa * wy) / sb_safe
    theta_dot = -sa * wx + ca * wy
    phi_dot = wz - cb * psi_dot
    XD = np.column_stack([LIN, phi_dot, theta_dot, psi_dot])
    for i in np.flatnonzero(rate_singular):  # least-squares rates at the singularity
        XD[i, 3:] = np.linalg.lstsq(kin.zyz_rate_matrix(phi[i]), ANG[i], rcond=None)[0]
    return X, XD
