"""Environments the end effector can touch: a planar, frictionless, elastic surface.

The surface is the plane ``z = z_r`` of the world (``rest``); the material lies on one
``side`` of it (``"below"``: a floor, the default; ``"above"``: a ceiling). When the end
effector's origin penetrates it by ``δ > 0`` the surface pushes back along its outward
normal ``n`` (``+z`` for a floor) with

    f = (k_e δ − d_e δ̇)⁺ n,        δ = n · (x_r − p),   δ̇ = −n · ṗ

— a linear spring (stiffness ``k_e`` [N/m]) with an optional dashpot (``d_e`` [N s/m]),
unilateral (it pushes, never pulls: the force is clipped at zero). The force acts at the
end-effector origin, so the moment about that origin is zero. The wrench is returned in the
simulator's convention (``docs/notation.md``): ``h = [f; m]`` exerted *by the environment on
the end effector*, world axes.

A stiff contact needs a small integration step: [`contact_frequency`][acs.environment.contact_frequency],
[`safe_step`][acs.environment.safe_step] and [`choose_substeps`][acs.environment.choose_substeps] size it from ``k_e``
and the effective mass
``m_n = 1 / (nᵀ J_p B⁻¹ J_pᵀ n)`` of the arm along the normal (the normal entry of the
operational-space inertia Λ). [`check_step`][acs.environment.check_step] warns, naming the safe step, when a step
is too large.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .dynamics import effective_mass
from .errors import InputValueError, SimulationError, as_finite_scalar, as_int, as_positive

#: safe integration step as a fraction of 1/ω_c (ω_c = √(k_e/m_n)): ω_c h ≤ 0.2 keeps RK4
#: (stable to ω h ≈ 2.8) accurate to ~1e-5 per period of the contact oscillation and
#: semi-implicit Euler (stable to ω h = 2) well inside its limit
STEP_FRACTION = {"rk4": 0.2, "euler": 0.05}


@dataclass(frozen=True)
class PlanarSurface:
    """A frictionless elastic plane ``z = rest`` (world), pushing along its normal when penetrated.

    Parameters
    ----------
    stiffness : float
        k_e [N/m], ≥ 0.
    rest : float
        Height z_r of the undeformed surface in the world [m].
    damping : float
        d_e [N s/m], ≥ 0; acts only while in contact, and the total force never pulls.
    side : {"below", "above"}
        Where the material is: ``"below"`` (a floor, normal +z) or ``"above"`` (a ceiling,
        normal −z).
    """

    stiffness: float
    rest: float = 0.0
    damping: float = 0.0
    side: Literal["below", "above"] = "below"

    def __post_init__(self) -> None:
        for name in ("stiffness", "rest", "damping"):
            object.__setattr__(self, name, as_finite_scalar(getattr(self, name), f"PlanarSurface.{name}"))
        if self.stiffness < 0:
            raise InputValueError(f"PlanarSurface.stiffness: k_e must be ≥ 0 N/m, got {self.stiffness:g} "
                                  "(a negative stiffness would pull the end effector into the surface)")
        if self.damping < 0:
            raise InputValueError(f"PlanarSurface.damping: d_e must be ≥ 0 N s/m, got {self.damping:g}")
        if not isinstance(self.side, str) or self.side not in ("below", "above"):
            raise InputValueError(f"PlanarSurface.side: expected 'below' or 'above', got {self.side!r}")

    # -- geometry ----------------------------------------------------------------------
    @property
    def normal(self) -> NDArray[np.float64]:
        """Outward unit normal n (world): the direction the surface pushes."""
        return np.array([0.0, 0.0, 1.0 if self.side == "below" else -1.0])

    def penetration(self, p: ArrayLike) -> float:
        """δ = n · (x_r − p) [m]: positive inside the material, negative (the gap) outside."""
        p = np.asarray(p, dtype=float)
        return float(self.normal[2] * (self.rest - p[2]))

    def in_contact(self, p: ArrayLike) -> bool:
        return self.penetration(p) > 0.0

    # -- the Environment protocol --------------------------------------------------------
    def force(self, p: ArrayLike, pdot: ArrayLike | None = None) -> NDArray[np.float64]:
        """Contact force f (3,) on the end effector at position ``p`` moving with ``pdot`` [N]."""
        delta = self.penetration(p)
        if delta <= 0.0:
            return np.zeros(3)
        rate = 0.0 if pdot is None else -float(self.normal @ np.asarray(pdot, dtype=float)[:3])
        mag = float(np.maximum(0.0, self.stiffness * delta + self.damping * rate))  # a NaN stays NaN
        return mag * self.normal

    def wrench(self, t: float,  # noqa: ARG002 (the protocol's signature)
               T_WE: ArrayLike, twist: ArrayLike) -> NDArray[np.float64]:
        """Wrench (6,) ``[f; m]`` on the end effector, world axes, moment about the ee origin (zero).

        Parameters
        ----------
        t : float
            Time [s] (unused: the surface does not move).
        T_WE : (4, 4)
            Pose of the end effector in the world.
        twist : (6,)
            ``[ṗ; ω]`` of the end effector, world axes [m/s, rad/s].
        """
        T = np.asarray(T_WE, dtype=float)
        h = np.zeros(6)
        h[:3] = self.force(T[:3, 3], np.asarray(twist, dtype=float)[:3])
        return h

    def max_stiffness(self) -> float:
        """k_e [N/m] (the simulator uses it to check the integration step)."""
        return self.stiffness

    def equilibrium(self, kp: float, z_d: float) -> float:
        """Height where a task-space spring ``kp`` [N/m] pulling to ``z_d`` balances the surface.

        ``z = (k_p z_d + k_e z_r) / (k_p + k_e)`` when ``z_d`` lies inside the material, else
        ``z_d`` (no contact). This is the constrained direction of
        ``x = (K_P + K_e)⁻¹ (K_P x_d + K_e x_r)``.
        """
        kp = as_positive(kp, "kp", allow_zero=True)
        z_d = as_finite_scalar(z_d, "z_d")
        if self.penetration([0.0, 0.0, z_d]) <= 0.0 or self.stiffness == 0.0:
            return float(z_d)
        return float((kp * z_d + self.stiffness * self.rest) / (kp + self.stiffness))


# ------------------------------------------------------------------------------ stiffness vs step


def contact_frequency(stiffness: float, mass: float, damping: float = 0.0) -> float:
    """Largest rate [rad/s] of the contact dynamics ``m δ̈ + d_e δ̇ + k_e δ = 0``.

    ``max(√(k_e/m), d_e/m)`` — the undamped frequency, or the dashpot's rate when it is larger.
    """
    stiffness = as_positive(stiffness, "stiffness", allow_zero=True)
    damping = as_positive(damping, "damping", allow_zero=True)
    if isinstance(mass, (float, np.floating)) and mass == math.inf:
        return 0.0  # acs.dynamics.effective_mass: the arm cannot move along the normal
    mass = as_positive(mass, "mass")
    return max(math.sqrt(stiffness / mass), damping / mass)


def safe_step(stiffness: float, mass: float, damping: float = 0.0, *, method: str = "rk4") -> float:
    """The largest integration step [s] this module deems safe: ``STEP_FRACTION[method] / ω_c``."""
    if not isinstance(method, str) or method not in STEP_FRACTION:
        raise InputValueError(f"method: expected one of {sorted(STEP_FRACTION)}, got {method!r}")
    w = contact_frequency(stiffness, mass, damping)
    return math.inf if w == 0.0 else STEP_FRACTION[method] / w


def choose_substeps(dt: float, h_safe: float) -> int:
    """The fewest substeps ``s`` with ``dt / s ≤ h_safe``."""
    dt = as_positive(dt, "dt")
    if isinstance(h_safe, (float, np.floating)) and h_safe == math.inf:
        return 1
    h_safe = as_positive(h_safe, "h_safe")
    return max(1, int(math.ceil(dt / h_safe - 1e-9)))


@dataclass(frozen=True)
class StepChoice:
    """How a contact simulation was discretised, and why (printed by the experiments)."""

    dt: float            # control period [s]
    substeps: int        # integration steps per period
    h: float             # integration step dt/substeps [s]
    h_safe: float        # the safe step for this stiffness and mass [s]
    mass: float          # effective mass along the normal [kg]
    omega: float         # contact frequency [rad/s]
    stiffness: float     # k_e [N/m]

    def describe(self) -> str:
        return (f"contact: k_e = {self.stiffness:g} N/m, effective mass along n m_n = {self.mass:.4g} kg, "
                f"ω_c = √(k_e/m_n) = {self.omega:.4g} rad/s → safe step {self.h_safe:.3g} s; "
                f"dt = {self.dt:g} s with {self.substeps} substeps (h = {self.h:.3g} s, "
                f"ω_c h = {self.omega * self.h:.3f})")


#: most integration substeps per control period [`plan_contact_steps`][acs.environment.plan_contact_steps] accepts
#: (more would run for hours)
MAX_SUBSTEPS = 200


def plan_contact_steps(robot, q: ArrayLike, surface: PlanarSurface, dt: float, *, method: str = "rk4",
                       min_substeps: int = 1, substeps: int | None = None) -> StepChoice:
    """Substeps for a contact simulation at configuration ``q`` (the contact configuration).

    The effective mass is taken without rotor inertias (lighter, hence a conservative step).
    ``substeps`` (a user's choice, e.g. ``--substeps``) replaces the planned count in the returned
    choice, after [`check_step`][acs.environment.check_step] warned if its step ``dt / substeps`` is larger than the
    safe one;
    the plan itself (and its refusal beyond `MAX_SUBSTEPS`) is made as without it.
    """
    dt = as_positive(dt, "dt")
    min_substeps = as_int(min_substeps, "min_substeps", minimum=1, maximum=MAX_SUBSTEPS)
    m = effective_mass(robot, q, surface.normal)
    w = contact_frequency(surface.stiffness, m, surface.damping)
    h_safe = safe_step(surface.stiffness, m, surface.damping, method=method)
    s = max(min_substeps, choose_substeps(dt, h_safe))
    if s > MAX_SUBSTEPS:
        k_max = surface.stiffness * (MAX_SUBSTEPS / s) ** 2
        raise SimulationError(f"contact: k_e = {surface.stiffness:g} N/m (m_n = {m:.4g} kg, safe step {h_safe:.3g} s) "
                              f"needs {s} substeps of the dt = {dt:g} s control period, more than {MAX_SUBSTEPS}; "
                              + (f"use a stiffness below about {k_max:.3g} N/m" if surface.damping == 0
                                 else "lower the stiffness or the damping d_e"))
    if substeps is not None:
        substeps = as_int(substeps, "substeps", minimum=1)
        check_step(dt / substeps, surface, m, method=method)
        s = substeps
    return StepChoice(dt, s, dt / s, h_safe, m, w, surface.stiffness)


def check_step(h: float, surface: PlanarSurface, mass: float, *, method: str = "rk4") -> bool:
    """Warn (``UserWarning``) when the integration step ``h`` is too large for the contact; True if fine."""
    h = as_positive(h, "h")
    h_safe = safe_step(surface.stiffness, mass, surface.damping, method=method)
    if h > h_safe * (1 + 1e-9):
        w = contact_frequency(surface.stiffness, mass, surface.damping)
        warnings.warn(f"integration step {h:.3g} s is too large for contact stiffness k_e = {surface.stiffness:g} N/m "
                      f"with effective mass {mass:.4g} kg (ω_c h = {w * h:.2f}); use a step ≤ {h_safe:.3g} s "
                      f"(more substeps)", UserWarning, stacklevel=2)
        return False
    return True


#: ω_c h beyond which the integrator is unstable on the contact oscillation: RK4's stability region
#: reaches 2√2 ≈ 2.83 on the imaginary axis (2.79 on the real one), semi-implicit Euler's ω h = 2
STABILITY_LIMIT = {"rk4": 2.78, "euler": 2.0}


def check_integration_step(robot, q: ArrayLike, environment: object, dt: float, substeps: int, *,
                           method: str = "rk4") -> StepChoice | None:
    """The contact step check [`acs.sim.simulate`][acs.sim.simulate] applies (the same rule as the command line's).

    For an environment with ``max_stiffness()`` (a [`PlanarSurface`][acs.environment.PlanarSurface]) the contact
    frequency
    ``ω_c`` is taken with the effective mass along its normal at ``q`` (the start configuration;
    without rotor inertias, so conservative). The integration step ``h = dt / substeps`` is

    * refused ([`SimulationError`][acs.errors.SimulationError]) when ``ω_c h`` exceeds the integrator's stability limit
      (`STABILITY_LIMIT`): the run would report a made-up contact force;
    * warned about (``UserWarning``, as [`check_step`][acs.environment.check_step]) when it exceeds the safe step
      (`STEP_FRACTION`): stable, but inaccurate.

    Returns the [`StepChoice`][acs.environment.StepChoice] describing the step, or None for an environment without a
    stiffness.
    """
    dt = as_positive(dt, "dt")
    substeps = as_int(substeps, "substeps", minimum=1)
    k_of = getattr(environment, "max_stiffness", None)
    if k_of is None or not callable(k_of):
        return None
    stiffness = as_positive(k_of(), "environment stiffness", allow_zero=True)
    damping = as_positive(getattr(environment, "damping", 0.0), "environment damping", allow_zero=True)
    normal = getattr(environment, "normal", (0.0, 0.0, 1.0))
    if stiffness == 0.0 and damping == 0.0:
        return None
    if not isinstance(method, str) or method not in STEP_FRACTION:
        raise InputValueError(f"method: expected one of {sorted(STEP_FRACTION)}, got {method!r}")
    mass = effective_mass(robot, q, normal)
    w = contact_frequency(stiffness, mass, damping)
    h = dt / substeps
    h_safe = math.inf if w == 0.0 else STEP_FRACTION[method] / w
    choice = StepChoice(dt, int(substeps), h, h_safe, mass, w, stiffness)
    if w * h > STABILITY_LIMIT[method]:
        needed = choose_substeps(dt, h_safe)
        raise SimulationError(
            f"substeps: the integration step dt/substeps = {h:.3g} s is beyond {method}'s stability limit for the "
            f"contact (k_e = {stiffness:g} N/m, effective mass m_n = {mass:.4g} kg at q0, ω_c = {w:.4g} rad/s, "
            f"ω_c h = {w * h:.3g} > {STABILITY_LIMIT[method]:g}): the contact force would be made up; use "
            f"substeps ≥ {needed} (a step ≤ {h_safe:.3g} s; acs.environment.plan_contact_steps chooses it)"
            + (f" or a stiffness below {stiffness * (STABILITY_LIMIT[method] / (w * h)) ** 2:.3g} N/m"
               if damping == 0 else ""))
    if h > h_safe * (1 + 1e-9):
        warnings.warn(f"integration step {h:.3g} s is too large for contact stiffness k_e = {stiffness:g} N/m "
                      f"with effective mass {mass:.4g} kg (ω_c h = {w * h:.2f}); use a step ≤ {h_safe:.3g} s "
                      f"(more substeps)", UserWarning, stacklevel=3)
    return choice
