"""A hand-written Lagrangian model of a serial arm, independent of Pinocchio.

The URDF is read with yourdfpy (joint origins, axes and types; link inertials). Its own
forward kinematics gives, for every link with mass, the world position of the centre of
mass ``p_C``, the world orientation ``R_C`` of its inertia axes and the CoM Jacobians
``Jp`` (3×n) and ``Jo`` (3×n). Then (Siciliano et al., *Robotics*, §7.2):

    B(q)    = Σ_l  m_l Jp_lᵀ Jp_l + Jo_lᵀ R_C I_l R_Cᵀ Jo_l
    U(q)    = −Σ_l m_l g₀ᵀ p_C,l
    g(q)    = ∂U/∂q = −Σ_l m_l Jp_lᵀ g₀              (exact: Jp_l = ∂p_C,l/∂q)
    c_ijk   = ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i)   (Christoffel, first kind)
    C_ij    = Σ_k c_ijk q̇_k
    τ       = B q̈ + C q̇ + g

``∂B/∂q`` is computed by the complex step: the kinematics above are written so that they
run unchanged on complex numbers (cos, sin, products, no conjugation, no abs), and
``∂B/∂q_k = Im B(q + i h e_k) / h`` with ``h = 1e-30``. Its truncation error is
``O(h²) ≈ 1e-60`` relative and there is no subtractive cancellation, so the derivative is
exact to rounding — the same accuracy as an analytic derivative of our own kinematics.

Fixed joints are folded into the chain: a link behind fixed joints moves with the nearest
movable joint before it, which is the same as merging its inertia into that body (the sum
over links is unchanged by merging). Joints locked by the ``Robot`` (the Panda's fingers)
are fixed at their locked value. Joint friction (URDF ``<dynamics damping>``) is not part
of B, C, g, as in [`acs.dynamics`][acs.dynamics].

This module must not import Pinocchio: it is the independent half of the cross-checks.
"""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import URDFError, as_vector
from .model_source import DEFAULT_GRAVITY, UrdfLink, model_source, urdf_tree
from .robots.dh import write_urdf

if TYPE_CHECKING:
    from .robots.dh import ArmDefinition

#: complex-step size of ∂B/∂q
COMPLEX_STEP = 1e-30
#: per link with mass: (name, m, p_C, R_C I R_Cᵀ, Jp, Jo) in the world frame
_ComJacobians = tuple[str, float, NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any]]


def _skew(w: NDArray[Any]) -> NDArray[Any]:
    return np.array([[0.0 * w[0], -w[2], w[1]], [w[2], 0.0 * w[0], -w[0]], [-w[1], w[0], 0.0 * w[0]]])


def _motion(kind: str, axis: NDArray[np.float64], q: Any) -> NDArray[Any]:
    """Homogeneous motion of a joint by ``q`` (Rodrigues; complex-safe)."""
    dtype = np.result_type(q, float)
    T = np.eye(4, dtype=dtype)
    if kind == "revolute":
        c, s = np.cos(q), np.sin(q)
        K = _skew(axis)
        T[:3, :3] = c * np.eye(3) + s * K + (1.0 - c) * np.outer(axis, axis)
    elif kind == "prismatic":
        T[:3, 3] = axis * q
    return T


def _cross(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class Lagrangian:
    """Joint-space dynamics ``B q̈ + C q̇ + g = τ`` from a URDF, by the Lagrange formulation.

    Parameters
    ----------
    robot_or_urdf : Robot or path
        A [`acs.robot.Robot`][acs.robot.Robot] (its URDF, its locked joints, its gravity and its joint
        order are used) or the path of a URDF of a serial chain of revolute/prismatic joints
        (joint order: depth first from the root; gravity ``(0, 0, −9.81)`` m/s²).
    gravity : (3,) array_like, optional
        Gravity acceleration in the world frame [m/s²]; overrides the robot's.

    Attributes
    ----------
    n : int
        Number of joint variables.
    joint_names : list of str
        The joints, in the order of ``q``.
    gravity_vector : (3,) ndarray
        g₀ in the world frame [m/s²].

    Notes
    -----
    The methods carry the names of [`acs.dynamics`][acs.dynamics] (without the ``robot`` argument):
    ``mass_matrix``, ``coriolis_matrix``, ``gravity``, ``nonlinear_effects``,
    ``inverse_dynamics``, ``forward_dynamics``, ``kinetic_energy``, ``potential_energy``,
    ``mass_matrix_derivatives``, ``christoffel``.
    """

    def __init__(self, robot_or_urdf: Any, *, gravity: ArrayLike | None = None) -> None:
        path, locked, order, self.gravity_vector = model_source(robot_or_urdf, gravity, "Lagrangian")
        self.urdf_path = path
        self._links, self.joint_names = self._parse(path, locked, order)
        self.n = len(self.joint_names)
        self._massive = [i for i, lk in enumerate(self._links) if lk.mass > 0.0 or np.any(lk.inertia != 0.0)]
        # ancestors[i]: movable joints (q indices) between the root and link i, root first
        anc: list[list[int]] = []
        for lk in self._links:
            a = list(anc[lk.parent]) if lk.parent >= 0 else []
            if lk.q_index >= 0:
                a.append(lk.q_index)
            anc.append(a)
        self._ancestors = anc
        self._kinds = [""] * self.n
        for lk in self._links:
            if lk.q_index >= 0:
                self._kinds[lk.q_index] = lk.kind

    @classmethod
    def from_definition(cls, arm: ArmDefinition, *, gravity: ArrayLike | None = None) -> Lagrangian:
        """The Lagrangian of an arm definition, e.g. a shipped arm with some links' inertials
        replaced: ``dataclasses.replace(DEFINITIONS["rrr"], links=...)``. Its URDF is written by
        [`write_urdf`][acs.robots.dh.write_urdf] to a temporary folder, read once and removed (``urdf_path``
        names the removed file)."""
        with tempfile.TemporaryDirectory(prefix=f"acs_{arm.name}_") as tmp:
            path = Path(tmp) / f"{arm.name}.urdf"
            path.write_text(write_urdf(arm))
            return cls(path, gravity=gravity)

    # ------------------------------------------------------------------ URDF reading
    @staticmethod
    def _parse(path: Path, locked: Mapping[str, float], order: list[str] | None) -> tuple[list[UrdfLink], list[str]]:
        out, movable = urdf_tree(path, locked, order, "the Lagrangian")
        # a serial chain: every movable joint must be an ancestor of the next one
        chain_ok = True
        for lk in out:
            if lk.q_index >= 0:
                p, seen = lk.parent, []
                while p >= 0:
                    if out[p].q_index >= 0:
                        seen.append(out[p].q_index)
                    p = out[p].parent
                if sorted(seen) != list(range(len(seen))) or len(seen) != lk.q_index:
                    chain_ok = False
        if not chain_ok:
            raise URDFError(f"{path}: the movable joints do not form one serial chain in the order {movable}")
        return out, movable

    # ---------------------------------------------------------------- kinematics
    def _check_q(self, q: ArrayLike, name: str = "q") -> NDArray[np.float64]:
        return as_vector(q, self.n, name)

    def _kinematics(self, q: NDArray[Any]) -> tuple[list[NDArray[Any]], list[NDArray[Any]], list[NDArray[Any]]]:
        """Link poses (world), joint axes and joint origins (world), indexed by q column."""
        dtype = q.dtype
        poses: list[NDArray[Any]] = []
        z = [np.zeros(3, dtype=dtype)] * self.n
        p = [np.zeros(3, dtype=dtype)] * self.n
        for lk in self._links:
            parent = poses[lk.parent] if lk.parent >= 0 else np.eye(4, dtype=dtype)
            T_joint = parent @ lk.origin
            if lk.q_index >= 0:
                z[lk.q_index] = T_joint[:3, :3] @ lk.axis
                p[lk.q_index] = T_joint[:3, 3]
                T = T_joint @ _motion(lk.kind, lk.axis, q[lk.q_index])
            elif lk.locked_kind != "fixed":
                T = T_joint @ _motion(lk.locked_kind, lk.axis, lk.locked_value)
            else:
                T = T_joint
            poses.append(T)
        return poses, z, p

    def link_poses(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """World pose (4×4) of every URDF link at ``q``, by this module's own kinematics."""
        q = self._check_q(q)
        poses, _, _ = self._kinematics(q)
        return {lk.name: T for lk, T in zip(self._links, poses)}

    @property
    def bodies(self) -> list[UrdfLink]:
        """The links with mass, in the order of [`com_jacobians`][acs.lagrange.Lagrangian.com_jacobians], as read from
        the URDF: ``name``,
        ``mass`` [kg], ``com`` in the link frame [m], ``inertia`` about the CoM in the axes ``R_inertia``
        of the link frame [kg m²], …"""
        return [self._links[i] for i in self._massive]

    def com_jacobians(self, q: ArrayLike) -> list[_ComJacobians]:
        """For each link with mass: ``(name, m, p_C, R_C I R_Cᵀ, Jp, Jo)`` in the world frame."""
        q = np.asarray(q)
        return self._com_jacobians(q if q.dtype.kind == "c" else self._check_q(q))

    def _com_jacobians(self, q: NDArray[Any]) -> list[_ComJacobians]:
        poses, z, p = self._kinematics(q)
        out = []
        for i in self._massive:
            lk = self._links[i]
            T = poses[i]
            pc = T[:3, :3] @ lk.com + T[:3, 3]
            Rc = T[:3, :3] @ lk.R_inertia
            Iw = Rc @ lk.inertia @ Rc.T
            Jp = np.zeros((3, self.n), dtype=q.dtype)
            Jo = np.zeros((3, self.n), dtype=q.dtype)
            for j in self._ancestors[i]:
                if self._kinds[j] == "revolute":
                    Jp[:, j] = _cross(z[j], pc - p[j])
                    Jo[:, j] = z[j]
                else:
                    Jp[:, j] = z[j]
            out.append((lk.name, lk.mass, pc, Iw, Jp, Jo))
        return out

    # ------------------------------------------------------------------- dynamics
    def _mass_matrix(self, q: NDArray[Any]) -> NDArray[Any]:
        B = np.zeros((self.n, self.n), dtype=q.dtype)
        for _, m, _, Iw, Jp, Jo in self._com_jacobians(q):
            B += m * (Jp.T @ Jp) + Jo.T @ Iw @ Jo
        return B

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """B(q) (n×n) [kg m², kg m, kg]: Σ m Jpᵀ Jp + Joᵀ R I Rᵀ Jo."""
        B = self._mass_matrix(self._check_q(q))
        return 0.5 * (B + B.T)

    def mass_matrix_derivatives(self, q: ArrayLike) -> NDArray[np.float64]:
        """``dB[i, j, k] = ∂B_ij/∂q_k`` (n×n×n) by the complex step (exact to rounding)."""
        q = self._check_q(q)
        h = COMPLEX_STEP
        out = np.empty((self.n, self.n, self.n))
        for k in range(self.n):
            qc = q.astype(complex)
            qc[k] += 1j * h
            out[:, :, k] = self._mass_matrix(qc).imag / h
        return 0.5 * (out + out.transpose(1, 0, 2))

    def christoffel(self, q: ArrayLike) -> NDArray[np.float64]:
        """``c[i, j, k] = ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i)``; ``C_ij = Σ_k c_ijk q̇_k``."""
        dB = self.mass_matrix_derivatives(q)
        return 0.5 * (dB + dB.transpose(0, 2, 1) - dB.transpose(2, 0, 1))

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """C(q, q̇) (n×n) from the Christoffel symbols of the first kind (Ḃ − 2C skew)."""
        v = self._check_q(v, "v")
        return self.christoffel(q) @ v

    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        """g(q) = ∂U/∂q = −Σ m Jpᵀ g₀ (n,) [N m or N]."""
        q = self._check_q(q)
        g = np.zeros(self.n)
        for _, m, _, _, Jp, _ in self._com_jacobians(q):
            g -= m * (Jp.T @ self.gravity_vector)
        return g

    def potential_energy(self, q: ArrayLike) -> float:
        """U(q) = −Σ m g₀ᵀ p_C [J], zero with every CoM at the world origin's height."""
        q = self._check_q(q)
        return float(-sum(m * (self.gravity_vector @ pc) for _, m, pc, _, _, _ in self._com_jacobians(q)))

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """T = Σ ½ m |Jp q̇|² + ½ (Jo q̇)ᵀ R I Rᵀ (Jo q̇) [J] (link by link, not through B)."""
        q, v = self._check_q(q), self._check_q(v, "v")
        t = 0.0
        for _, m, _, Iw, Jp, Jo in self._com_jacobians(q):
            vc, w = Jp @ v, Jo @ v
            t += 0.5 * m * float(vc @ vc) + 0.5 * float(w @ Iw @ w)
        return t

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """n(q, q̇) = C(q, q̇) q̇ + g(q) (n,)."""
        v = self._check_q(v, "v")
        return self.coriolis_matrix(q, v) @ v + self.gravity(q)

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """τ = B(q) q̈ + C(q, q̇) q̇ + g(q) (n,)."""
        a = self._check_q(a, "a")
        return self.mass_matrix(q) @ a + self.nonlinear_effects(q, v)

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """q̈ = B⁻¹ (τ − C q̇ − g) (n,)."""
        tau = self._check_q(tau, "tau")
        return np.asarray(np.linalg.solve(self.mass_matrix(q), tau - self.nonlinear_effects(q, v)), dtype=np.float64)

    def __repr__(self) -> str:
        return f"Lagrangian({str(self.urdf_path)!r}, n={self.n}, joints={self.joint_names})"


__all__ = ["Lagrangian", "COMPLEX_STEP", "DEFAULT_GRAVITY"]
