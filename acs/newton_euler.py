"""The recursive Newton–Euler algorithm, written by hand, independent of Pinocchio.

Siciliano, Sciavicco, Villani, Oriolo, *Robotics* (2009), §7.5, in the frames of the URDF's
links instead of the DH frames. The URDF is read with yourdfpy (joint origins, axes and
types; link inertials); every link ``L`` of the tree has a frame, its parent ``P`` and the
joint between them: ``R`` (3×3) and ``p`` (3,) place L's frame in P's (the joint's origin
followed by its motion), ``z`` is the joint's unit axis in L's frame. All vectors of link L
are expressed in L's own frame (Siciliano's superscript ``i``).

Forward recursion, from the base (``ω₀ = ω̇₀ = 0``, ``p̈₀ = −g₀``: gravity enters as an
upward acceleration of the base, Siciliano (7.111)):

    ω_L  = Rᵀ ω_P + q̇ z                                           (revolute; Rᵀ ω_P otherwise)
    ω̇_L  = Rᵀ ω̇_P + q̈ z + q̇ (Rᵀ ω_P) × z                           (revolute; Rᵀ ω̇_P otherwise)
    p̈_L  = Rᵀ (p̈_P + ω̇_P × p + ω_P × (ω_P × p)) [+ q̈ z + 2 q̇ ω_L × z  (prismatic)]
    p̈_CL = p̈_L + ω̇_L × r_C + ω_L × (ω_L × r_C)

``p̈_L`` is the acceleration of L's frame origin, ``r_C`` L's centre of mass in its frame.
(A URDF link frame has its origin on its own joint's axis, where a DH frame i has it on
joint i+1's; so the origin's acceleration propagates from the parent's ω, ω̇ and the
constant-in-P offset ``p`` — the same kinematics, written where the vector is constant.)

Backward recursion, from the leaves (``f``, ``μ``: force and moment, about L's frame origin,
that the parent exerts on link L through its joint; Siciliano (7.112)–(7.113)):

    f_L = m_L p̈_CL + Σ_children R_c f_c
    μ_L = Σ_children (R_c μ_c + p_c × R_c f_c) + r_C × m_L p̈_CL + I_L ω̇_L + ω_L × (I_L ω_L)
    τ   = zᵀ μ_L  (revolute)        τ = zᵀ f_L  (prismatic)

with ``I_L`` the inertia about the CoM in L's axes. Fixed joints are links like any other
(``q̇ = q̈ = 0``), so a fixed column, an end-effector frame or a hand needs no merging; joints
locked by the [`Robot`][acs.robot.Robot] (the Panda's fingers) are fixed at their locked
value. Joint friction and rotor inertia are not part of τ, as in [`acs.dynamics`][acs.dynamics].

From RNE runs alone (seed 000 §4.2, "by executing the RNE algorithm with certain input
vectors"):

    g(q)        = RNE(q, 0, 0)
    B(q) e_i    = RNE(q, 0, e_i) − g(q)          (column i)
    C(q, q̇) q̇   = RNE(q, q̇, 0) − g(q)

This module imports neither Pinocchio nor [`acs.lagrange`][acs.lagrange]: it is the third independent
dynamics computation of acs (tested with Pinocchio blocked).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import URDFError, as_vector
from .model_source import DEFAULT_GRAVITY, model_source, urdf_tree


@dataclass(frozen=True)
class _Body:
    """One URDF link and the joint that carries it (depth-first order, root first)."""

    name: str
    joint: str  # name of the joint from the parent ("" for the root)
    parent: int  # index of the parent link, −1 for the root
    R_origin: NDArray[np.float64]  # joint origin rotation in the parent frame
    p_origin: NDArray[np.float64]  # joint origin translation in the parent frame
    kind: str  # "revolute", "prismatic" or "fixed" (a locked joint is "fixed")
    axis: NDArray[np.float64]  # unit joint axis in the joint (= child link) frame
    q_index: int  # column of the joint variable, −1 if fixed
    locked_kind: str  # the original type of a locked joint, "fixed" otherwise
    locked_value: float
    mass: float
    com: NDArray[np.float64]  # CoM in the link frame [m]
    inertia: NDArray[np.float64]  # inertia about the CoM in the link axes [kg m²]


@dataclass(frozen=True)
class LinkQuantities:
    """The forward- and backward-pass quantities of one link, all in that link's frame.

    Attributes
    ----------
    name : str
        URDF link name.
    joint : str
        The joint that carries the link ("" for the root).
    joint_index : int
        Column of that joint in ``q`` (−1 for a fixed or locked joint).
    mass : float
        Link mass [kg].
    omega, omega_dot : (3,) ndarray
        Angular velocity ω [rad/s] and acceleration ω̇ [rad/s²].
    p_ddot : (3,) ndarray
        Linear acceleration of the frame origin, gravity included as −g₀ [m/s²].
    pc_ddot : (3,) ndarray
        Linear acceleration of the centre of mass (same convention) [m/s²].
    force : (3,) ndarray
        f: force exerted on the link by its parent [N].
    moment : (3,) ndarray
        μ: moment exerted on the link by its parent, about the link frame's origin [N m].
    R_world : (3, 3) ndarray
        Orientation of the link frame in the world (to express the vectors in world axes).
    """

    name: str
    joint: str
    joint_index: int
    mass: float
    omega: NDArray[np.float64]
    omega_dot: NDArray[np.float64]
    p_ddot: NDArray[np.float64]
    pc_ddot: NDArray[np.float64]
    force: NDArray[np.float64]
    moment: NDArray[np.float64]
    R_world: NDArray[np.float64]


@dataclass(frozen=True)
class RNEPass:
    """The result of one Newton–Euler run: joint torques and every link's quantities."""

    tau: NDArray[np.float64]
    links: tuple[LinkQuantities, ...]

    def link(self, name: str) -> LinkQuantities:
        """The quantities of the link called ``name``."""
        for lk in self.links:
            if lk.name == name:
                return lk
        raise URDFError(f"no link named {name!r}; links: {[lk.name for lk in self.links]}")


def _rotation(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return c * np.eye(3) + s * K + (1.0 - c) * np.outer(axis, axis)


class NewtonEuler:
    """Inverse dynamics of a URDF arm by the recursive Newton–Euler algorithm.

    Parameters
    ----------
    robot_or_urdf : Robot or path
        A [`acs.robot.Robot`][acs.robot.Robot] (its URDF, locked joints, gravity and joint order are used)
        or the path of a URDF with revolute, continuous, prismatic and fixed joints (joint
        order: depth first from the root; gravity ``(0, 0, −9.81)`` m/s²).
    gravity : (3,) array_like, optional
        Gravity acceleration g₀ in the world frame [m/s²]; overrides the robot's.

    Attributes
    ----------
    n : int
        Number of joint variables.
    joint_names : list of str
        The joints, in the order of ``q``.
    gravity_vector : (3,) ndarray
        g₀ in the world frame [m/s²].
    joint_kinds : list of str
        "revolute" or "prismatic", in the order of ``q``.
    joint_axes : list of (3,) ndarray
        Each joint's unit axis z in its own (child link) frame.
    """

    def __init__(self, robot_or_urdf: Any, *, gravity: ArrayLike | None = None) -> None:
        path, locked, order, self.gravity_vector = model_source(robot_or_urdf, gravity, "NewtonEuler")
        self.urdf_path = path
        self._bodies, self.joint_names = _read_urdf(path, locked, order)
        self.n = len(self.joint_names)
        self.joint_kinds = [""] * self.n
        self.joint_axes = [np.zeros(3)] * self.n
        for b in self._bodies:
            if b.q_index >= 0:
                self.joint_kinds[b.q_index], self.joint_axes[b.q_index] = b.kind, b.axis
        self._children: list[list[int]] = [[] for _ in self._bodies]
        for i, b in enumerate(self._bodies):
            if b.parent >= 0:
                self._children[b.parent].append(i)

    # ------------------------------------------------------------------ the recursion
    def run(self, q: ArrayLike, v: ArrayLike, a: ArrayLike, *, gravity: bool = True) -> RNEPass:
        """One Newton–Euler run: τ and every link's ω, ω̇, p̈, p̈_C, f, μ (link frames).

        Parameters
        ----------
        q, v, a : (n,) array_like
            Joint positions [rad, m], velocities [rad/s, m/s], accelerations [rad/s², m/s²].
        gravity : bool
            Include gravity (``p̈₀ = −g₀``); False runs the recursion with ``g₀ = 0``.
        """
        q, v, a = as_vector(q, self.n, "q"), as_vector(v, self.n, "v"), as_vector(a, self.n, "a")
        nb = len(self._bodies)
        R_rel: list[NDArray[np.float64]] = [np.eye(3)] * nb
        p_rel: list[NDArray[np.float64]] = [np.zeros(3)] * nb
        R_w: list[NDArray[np.float64]] = [np.eye(3)] * nb
        w = [np.zeros(3)] * nb
        wd = [np.zeros(3)] * nb
        pdd = [np.zeros(3)] * nb
        pcdd = [np.zeros(3)] * nb
        base_acc = -self.gravity_vector if gravity else np.zeros(3)
        # forward pass: velocities and accelerations, root to leaves
        for i, b in enumerate(self._bodies):
            if b.parent < 0:
                w[i], wd[i], pdd[i] = np.zeros(3), np.zeros(3), base_acc.copy()
                pcdd[i] = pdd[i] + np.cross(wd[i], b.com) + np.cross(w[i], np.cross(w[i], b.com))
                continue
            kind, qi, qd, qdd = b.kind, 0.0, 0.0, 0.0
            if b.q_index >= 0:
                qi, qd, qdd = q[b.q_index], v[b.q_index], a[b.q_index]
            elif b.locked_kind != "fixed":
                kind, qi = b.locked_kind, b.locked_value  # locked: its motion, no velocity
            R_j, t_j = np.eye(3), np.zeros(3)
            if kind == "revolute":
                R_j = _rotation(b.axis, qi)
            elif kind == "prismatic":
                t_j = b.axis * qi
            R = b.R_origin @ R_j
            p = b.p_origin + b.R_origin @ t_j
            R_rel[i], p_rel[i] = R, p
            R_w[i] = R_w[b.parent] @ R
            wp, wdp, pddp = w[b.parent], wd[b.parent], pdd[b.parent]
            w_in = R.T @ wp
            acc = R.T @ (pddp + np.cross(wdp, p) + np.cross(wp, np.cross(wp, p)))
            z = b.axis
            if b.q_index >= 0 and b.kind == "revolute":
                w[i] = w_in + qd * z
                wd[i] = R.T @ wdp + qdd * z + qd * np.cross(w_in, z)
                pdd[i] = acc
            elif b.q_index >= 0 and b.kind == "prismatic":
                w[i] = w_in
                wd[i] = R.T @ wdp
                pdd[i] = acc + qdd * z + 2.0 * qd * np.cross(w[i], z)
            else:
                w[i], wd[i], pdd[i] = w_in, R.T @ wdp, acc
            pcdd[i] = pdd[i] + np.cross(wd[i], b.com) + np.cross(w[i], np.cross(w[i], b.com))
        # backward pass: forces and moments, leaves to root
        f = [np.zeros(3) for _ in range(nb)]
        mu = [np.zeros(3) for _ in range(nb)]
        tau = np.zeros(self.n)
        for i in range(nb - 1, -1, -1):
            b = self._bodies[i]
            fi = b.mass * pcdd[i]
            mi = np.cross(b.com, b.mass * pcdd[i]) + b.inertia @ wd[i] + np.cross(w[i], b.inertia @ w[i])
            for c in self._children[i]:
                fc = R_rel[c] @ f[c]
                fi = fi + fc
                mi = mi + R_rel[c] @ mu[c] + np.cross(p_rel[c], fc)
            f[i], mu[i] = fi, mi
            if b.q_index >= 0:
                tau[b.q_index] = float(b.axis @ (mi if b.kind == "revolute" else fi))
        links = tuple(LinkQuantities(b.name, b.joint, b.q_index, b.mass, w[i], wd[i], pdd[i], pcdd[i], f[i], mu[i],
                                     R_w[i]) for i, b in enumerate(self._bodies))
        return RNEPass(tau, links)

    # ---------------------------------------------------------------- τ and B, C q̇, g
    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """τ = RNE(q, q̇, q̈) (n,) [N m or N]."""
        return self.run(q, v, a).tau

    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        """g(q) = RNE(q, 0, 0) (n,) [N m or N]."""
        z = np.zeros(self.n)
        return self.run(q, z, z).tau

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """B(q) (n×n): column i = RNE(q, 0, e_i) − g(q) [kg m², kg m, kg]."""
        z = np.zeros(self.n)
        g = self.gravity(q)
        B = np.empty((self.n, self.n))
        for i in range(self.n):
            e = np.zeros(self.n)
            e[i] = 1.0
            B[:, i] = self.run(q, z, e).tau - g
        return B

    def coriolis_vector(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """C(q, q̇) q̇ = RNE(q, q̇, 0) − g(q) (n,) [N m or N]."""
        z = np.zeros(self.n)
        return self.run(q, v, z).tau - self.gravity(q)

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """C(q, q̇) q̇ + g(q) = RNE(q, q̇, 0) (n,)."""
        return self.run(q, v, np.zeros(self.n)).tau

    def links(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> tuple[LinkQuantities, ...]:
        """The per-link forward/backward quantities of RNE(q, q̇, q̈) (see `LinkQuantities`)."""
        return self.run(q, v, a).links

    def __repr__(self) -> str:
        return f"NewtonEuler({str(self.urdf_path)!r}, n={self.n}, joints={self.joint_names})"


# ---------------------------------------------------------------------- URDF reading


def _read_urdf(path: Path, locked: Mapping[str, float], order: list[str] | None) -> tuple[list[_Body], list[str]]:
    """The links of a URDF tree in depth-first order and the movable joints in q order."""
    links, movable = urdf_tree(path, locked, order, "Newton–Euler")
    bodies = [_Body(lk.name, lk.joint, lk.parent, lk.origin[:3, :3].copy(), lk.origin[:3, 3].copy(), lk.kind,
                    lk.axis, lk.q_index, lk.locked_kind, lk.locked_value, lk.mass, lk.com,
                    lk.R_inertia @ lk.inertia @ lk.R_inertia.T)  # inertia about the CoM, link axes
              for lk in links]
    return bodies, movable


__all__ = ["NewtonEuler", "RNEPass", "LinkQuantities", "DEFAULT_GRAVITY"]
