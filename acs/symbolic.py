"""Closed forms of a DH arm with sympy: H_i^0, J, J_A (ZYZ), T(φ), U, B, C, g and T.

Built from the rows of an [`ArmDefinition`][acs.robots.dh.ArmDefinition] (not from Pinocchio):

    arm = SymbolicArm(acs.robots.DEFINITIONS["rrr"])
    arm.frames()[-1]             # H_4^0 in θ1..θ3 and l1..l4
    arm.jacobian()               # geometric J of the end effector, base axes, rows [ṗ; ω]
    arm.evaluate(arm.potential_energy())   # the report's U(θ) with the definition's numbers
    arm.latex(arm.jacobian())

Geometric parameters (non-zero ``a`` and ``d`` of the table) become symbols (the report's
names for the RRR: l1..l4; generic ``a_i``, ``d_i`` otherwise); twists and angle offsets that
are multiples of π/12 stay exact. Dynamic parameters (masses ``m_i``, CoM coordinates
``c_i = (c_ix, c_iy, c_iz)`` in DH frame i, inertia entries ``I_i,xx`` … about the CoM; the
label i is the DH frame index, shifted by ``BODY_LABEL_OFFSET`` to the report's link numbers) are
symbols for every non-zero value of the definition, so the closed forms are parametric and
``evaluate`` substitutes the definition's values (``values``). Gravity is ``−g0 z_0`` with
``g0 = 9.81`` m/s².

Simplification is selective (``trigsimp`` of kinematic entries, ``expand`` + ``trigsimp`` of
the energies after substitution) and every result is cached per arm: the RRR and RPR models
build in a few seconds; for larger arms (the IRB1600) the kinematics are not simplified by default.
"""
from __future__ import annotations

import functools
import math
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from .errors import as_vector, unknown_name
from .robots import DEFINITIONS
from .robots.dh import ArmDefinition

#: names of the report's geometric parameters: (row index, "a" or "d") → symbol name
PARAMETER_NAMES: dict[str, dict[tuple[int, str], str]] = {
    "rrr": {(0, "d"): "l_1", (1, "a"): "l_2", (2, "a"): "l_3", (3, "a"): "l_4"},
    "rpr": {(0, "d"): "delta_b0", (1, "a"): "delta_01", (2, "d"): "delta_12", (3, "a"): "delta_23"},
}

#: body labels of the dynamic parameters: DH frame index + offset (the RPR report numbers its
#: links from the frame after the fixed base row: its link 1 is DH frame 2)
BODY_LABEL_OFFSET: dict[str, int] = {"rpr": -1}

#: names of the joint variables: the reports' θ_i for the RRR, q_i otherwise
JOINT_PREFIX: dict[str, str] = {"rrr": "theta"}

#: ZYZ Euler angle symbols φ, ϑ, ψ
PHI, VARTHETA, PSI = sp.symbols("varphi vartheta psi", real=True)

G0 = sp.Symbol("g_0", positive=True)
G0_VALUE = 9.81


def _exact_angle(x: float) -> sp.Expr:
    """``x`` as a multiple of π/12 when it is one (to 1e-12), else a Float."""
    k = x / (math.pi / 12)
    if abs(k - round(k)) < 1e-12:
        return sp.pi * sp.Rational(int(round(k)), 12)
    return sp.Float(x)


def _dh(a: sp.Expr, alpha: sp.Expr, d: sp.Expr, theta: sp.Expr) -> sp.Matrix:
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def zyz_rate_matrix() -> sp.Matrix:
    """T(φ) of the ZYZ angles (φ, ϑ, ψ): ω = T(φ) φ̇ (the report's §1.5.2)."""
    return sp.Matrix([[0, -sp.sin(PHI), sp.cos(PHI) * sp.sin(VARTHETA)],
                      [0, sp.cos(PHI), sp.sin(PHI) * sp.sin(VARTHETA)],
                      [1, 0, sp.cos(VARTHETA)]])


class SymbolicArm:
    """Sympy closed forms of a DH arm.

    Parameters
    ----------
    definition : ArmDefinition
        The arm (rows, inertials, end-effector pose).
    simplify : bool, optional
        ``trigsimp`` the kinematic entries (frames, Jacobians); default: for arms of at most
        three joints (the IRB1600's simplified J takes ~20 s, its raw one 0.1 s).

    Attributes
    ----------
    q : list of sympy.Symbol
        Joint variables (θ_i for the RRR, q_i otherwise) [rad or m].
    qd : list of sympy.Symbol
        Joint velocities.
    values : dict
        Every parameter symbol → its value in the definition (SI units).
    """

    def __init__(self, definition: ArmDefinition, *, simplify: bool | None = None) -> None:
        self.definition = definition
        n = definition.n_joints
        self.simplify = n <= 3 if simplify is None else bool(simplify)
        prefix = JOINT_PREFIX.get(definition.name, "q")
        self.q = list(sp.symbols(f"{prefix}_1:{n + 1}", real=True))
        self.qd = list(sp.symbols(f"{prefix}dot_1:{n + 1}", real=True))
        names = PARAMETER_NAMES.get(definition.name, {})
        self.values: dict[sp.Symbol, float] = {G0: G0_VALUE}
        self._rows: list[tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]] = []
        k = 0
        for i, row in enumerate(definition.rows):
            a = self._param(names.get((i, "a"), f"a_{i + 1}"), row.a)
            d = self._param(names.get((i, "d"), f"d_{i + 1}"), row.d)
            alpha, theta = _exact_angle(row.alpha), _exact_angle(row.theta)
            if row.joint == "revolute":
                theta = theta + self.q[k]
                k += 1
            elif row.joint == "prismatic":
                d = d + self.q[k]
                k += 1
            self._rows.append((a, alpha, d, theta))
        self._inertials: list[tuple[int, sp.Expr, sp.Matrix, sp.Matrix]] = []  # (frame, m, c, I)
        bodies = [(0, definition.base)] + [(i + 1, lk) for i, lk in enumerate(definition.links)]
        offset = BODY_LABEL_OFFSET.get(definition.name, 0)
        for frame, lk in bodies:
            if lk is None or lk.mass == 0.0:
                continue
            label = frame + offset
            m = self._param(f"m_{label}", lk.mass)
            c = sp.Matrix([self._param(f"c_{label}{ax}", v) for ax, v in zip("xyz", lk.com)])
            Inum = lk.inertia_matrix
            I = sp.zeros(3, 3)
            for r in range(3):
                for s in range(r, 3):
                    e = self._param(f"I_{label}{'xyz'[r]}{'xyz'[s]}", Inum[r, s])
                    I[r, s] = I[s, r] = e
            self._inertials.append((frame, m, c, I))
        self._cache: dict[str, Any] = {}

    # ------------------------------------------------------------------ helpers
    def _param(self, name: str, value: float) -> sp.Expr:
        if abs(value) < 1e-15:
            return sp.Integer(0)
        s = sp.Symbol(name, real=True)
        self.values[s] = float(value)
        return s

    def _cached(self, key: str, build: Callable[[], Any]) -> Any:
        if key not in self._cache:
            self._cache[key] = build()
        return self._cache[key]

    def _exact_values(self) -> dict[sp.Symbol, sp.Rational]:
        return {s: sp.Rational(repr(v)) for s, v in self.values.items()}

    def evaluate(self, expr: Any, *, simplify: bool = True) -> Any:
        """``expr`` with the definition's parameter values substituted (q kept symbolic).

        The values go in as exact rationals (the decimal expansion of each float), so that
        sin² + cos² and the other cancellations are exact; the result is shown in floats.
        """
        out = sp.sympify(expr).xreplace(self._exact_values())
        if simplify:
            f = lambda e: sp.trigsimp(sp.expand(e))  # noqa: E731
            out = out.applyfunc(f) if isinstance(out, sp.MatrixBase) else f(out)
        return _tidy(out)

    def closed_forms(self) -> dict[str, Any]:
        """U, g, B, C, T with the definition's values: the homeworks' printed closed forms.

        Exact values are substituted, each entry is brought to its canonical Fourier form
        (products of sines and cosines turned into sums until none is left: exact
        cancellation, fast), C is differentiated from that B, and each entry is shown in the
        shortest of its Fourier, product (cos²) and factored forms. Cached.
        """

        def build() -> dict[str, Any]:
            vals = self._exact_values()
            n = len(self.q)
            U = _fourier(self.potential_energy().xreplace(vals))
            g = sp.Matrix([sp.expand(sp.diff(U, s)) for s in self.q])
            B = self.mass_matrix().xreplace(vals).applyfunc(_fourier)
            dB = [[[sp.diff(B[i, j], self.q[k]) for k in range(n)] for j in range(n)] for i in range(n)]
            C = sp.Matrix(n, n, lambda i, j: sp.expand(sum(
                sp.Rational(1, 2) * (dB[i][j][k] + dB[i][k][j] - dB[j][k][i]) * self.qd[k] for k in range(n))))
            qd = sp.Matrix(self.qd)
            T = sp.expand((qd.T * B * qd)[0, 0] / 2)
            return {"U": _tidy(U), "g": _tidy(g), "B": _tidy(B), "C": _tidy(C), "T": _tidy(T)}

        return self._cached("closed_forms", build)

    def numeric(self, expr: Any, q: Sequence[float], qd: Sequence[float] | None = None) -> np.ndarray:
        """Value of ``expr`` at the definition's parameters and the joint state ``(q, q̇)``."""
        n = len(self.q)
        qv = as_vector(q, n, "q")
        subs: dict[sp.Symbol, Any] = {s: sp.Float(v) for s, v in self.values.items()}
        subs.update({s: sp.Float(float(x)) for s, x in zip(self.q, qv)})
        if qd is not None:
            qdv = as_vector(qd, n, "qd")
            subs.update({s: sp.Float(float(x)) for s, x in zip(self.qd, qdv)})
        val = sp.sympify(expr).xreplace(subs).evalf()
        if isinstance(val, sp.MatrixBase):
            return np.array(val.tolist(), dtype=float)
        return np.array(float(val))

    def function(self, expr: Any, *, with_velocity: bool = False) -> Callable[..., np.ndarray]:
        """A numpy function ``f(q)`` (or ``f(q, qd)``) of ``expr`` with the definition's values."""
        e = sp.sympify(expr).xreplace({s: sp.Float(v) for s, v in self.values.items()})
        args = [self.q, self.qd] if with_velocity else [self.q]
        f = sp.lambdify(args, e, "numpy")
        return lambda *a: np.array(f(*[list(np.asarray(x, dtype=float)) for x in a]), dtype=float)

    @staticmethod
    def latex(expr: Any) -> str:
        """LaTeX of ``expr`` (matrices as ``pmatrix``)."""
        return sp.latex(expr, mat_str="pmatrix", mat_delim="")

    @staticmethod
    def sstr(expr: Any) -> str:
        """Plain text of ``expr`` (``sympy.sstr``: ``l_2*cos(theta_2)``), as the homeworks print it."""
        return str(sp.sstr(expr))

    @staticmethod
    def entries(M: Any) -> list[list[str]]:
        """Every entry of the matrix ``M`` as [`sstr`][acs.symbolic.SymbolicArm.sstr] text, row by row."""
        return [[SymbolicArm.sstr(M[i, j]) for j in range(M.cols)] for i in range(M.rows)]

    @staticmethod
    def entry_lines(name: str, M: Any, *, skip_zeros: bool = True) -> list[str]:
        """``"  name[i,j] = entry"`` for each entry of the matrix ``M`` (indices from 1, row by row);
        zero entries are left out unless ``skip_zeros`` is false, and ``"  name = 0"`` stands for a
        matrix with none left."""
        lines = [f"  {name}[{i + 1},{j + 1}] = {SymbolicArm.sstr(M[i, j])}" for i in range(M.rows)
                 for j in range(M.cols) if not skip_zeros or M[i, j] != 0]
        return lines or [f"  {name} = 0"]

    @staticmethod
    def coefficients(expr: Any) -> dict[str, float]:
        """Term → coefficient of ``expr`` expanded (``sympy.expand(expr).as_coefficients_dict()``):
        each term as [`sstr`][acs.symbolic.SymbolicArm.sstr] text, the constant term under ``"1"``."""
        return {("1" if k == 1 else SymbolicArm.sstr(k)): float(v)
                for k, v in sp.expand(expr).as_coefficients_dict().items()}

    # --------------------------------------------------------------- kinematics
    def frames(self, *, simplify: bool | None = None) -> list[sp.Matrix]:
        """``[H_0^0, H_1^0, …, H_n^0]`` (4×4 each), products of the DH rows."""
        simplify = self.simplify if simplify is None else simplify

        def build() -> list[sp.Matrix]:
            out = [sp.eye(4)]
            for row in self._rows:
                H = out[-1] * _dh(*row)
                out.append(H.applyfunc(sp.trigsimp) if simplify else H)
            return out

        return self._cached(f"frames{simplify}", build)

    def ee_pose(self, *, simplify: bool | None = None) -> sp.Matrix:
        """End-effector pose ``H_n^0 · H_ee^n``."""
        simplify = self.simplify if simplify is None else simplify
        E = sp.Matrix(self.definition.ee).applyfunc(lambda x: sp.nsimplify(x, [sp.pi]))
        H = self.frames(simplify=simplify)[-1] * E
        return H.applyfunc(sp.trigsimp) if simplify else H

    def _joint_axes(self, simplify: bool) -> list[tuple[str, sp.Matrix, sp.Matrix]]:
        """(type, z_{i-1}, p_{i-1}) of each actuated row."""
        frames = self.frames(simplify=simplify)
        return [(row.joint, frames[i][:3, 2], frames[i][:3, 3])
                for i, row in enumerate(self.definition.rows) if row.joint != "fixed"]

    def _point_jacobian(self, p: sp.Matrix, upto: int, simplify: bool) -> tuple[sp.Matrix, sp.Matrix]:
        """(Jp, Jo) of a point p attached to the body of DH frame ``upto``.

        ``Jp = ∂p/∂q`` (the exact geometric position Jacobian, compact when p is simplified);
        ``Jo`` has column z_{k−1} for each revolute joint before the body, 0 otherwise.
        """
        n = len(self.q)
        Jp = p.jacobian(self.q)
        Jo = sp.zeros(3, n)
        k = 0
        for i, row in enumerate(self.definition.rows):
            if row.joint == "fixed":
                continue
            if i < upto:
                kind, z, _ = self._joint_axes(simplify)[k]
                if kind == "revolute":
                    Jo[:, k] = z
            k += 1
        return Jp, Jo

    def jacobian(self, *, simplify: bool | None = None) -> sp.Matrix:
        """Geometric Jacobian (6×n) of the end effector in the base axes, rows ``[ṗ; ω]``."""
        simplify = self.simplify if simplify is None else simplify

        def build() -> sp.Matrix:
            p = self.ee_pose(simplify=simplify)[:3, 3]
            Jp, Jo = self._point_jacobian(p, len(self.definition.rows), simplify)
            J = Jp.col_join(Jo)
            return J.applyfunc(sp.factor_terms) if simplify else J

        return self._cached(f"J{simplify}", build)

    def analytical_jacobian(self, *, simplify: bool | None = None) -> sp.Matrix:
        """``J_A = T_A(φ)⁻¹ J`` (6×n) in q and the ZYZ angles (φ, ϑ, ψ) of the end effector."""
        simplify = self.simplify if simplify is None else simplify

        def build() -> sp.Matrix:
            T = zyz_rate_matrix()
            Tinv = T.inv().applyfunc(sp.trigsimp)
            J = self.jacobian(simplify=simplify)
            JA = J[:3, :].col_join(Tinv * J[3:, :])
            return JA.applyfunc(sp.trigsimp) if simplify else JA

        return self._cached(f"JA{simplify}", build)

    # ------------------------------------------------------------------ dynamics
    def com_jacobians(self) -> list[tuple[sp.Expr, sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix, sp.Matrix]]:
        """For each body with mass: ``(m, p_C, R I Rᵀ, Jp, Jo, R)`` in base axes."""

        def build() -> list[tuple[sp.Expr, ...]]:
            frames = self.frames()
            out = []
            for frame, m, c, I in self._inertials:
                H = frames[frame]
                R = H[:3, :3]
                pc = R * c + H[:3, 3]
                Jp, Jo = self._point_jacobian(pc, frame, self.simplify)
                out.append((m, pc, R * I * R.T, Jp, Jo, R))
            return out

        return self._cached("com", build)

    def potential_energy(self) -> sp.Expr:
        """U(q) = Σ m g0 z_C [J] (gravity −g0 z_0), parametric."""
        return self._cached("U", lambda: sp.expand(sum((m * G0 * pc[2] for m, pc, *_ in self.com_jacobians()),
                                                       sp.Integer(0))))

    def mass_matrix(self) -> sp.Matrix:
        """B(q) = Σ m Jpᵀ Jp + Joᵀ R I Rᵀ Jo (n×n), parametric, expanded (not trigsimp-ed: slow with symbols)."""

        def build() -> sp.Matrix:
            n = len(self.q)
            B = sp.zeros(n, n)
            for m, _, Iw, Jp, Jo, _ in self.com_jacobians():
                B += m * Jp.T * Jp + Jo.T * Iw * Jo
            return B.applyfunc(sp.expand)

        return self._cached("B", build)

    def gravity(self) -> sp.Matrix:
        """g(q) = ∂U/∂q (n×1)."""
        U = self.potential_energy()
        return self._cached("g", lambda: sp.Matrix([sp.diff(U, s) for s in self.q]))

    def christoffel(self) -> list[list[list[sp.Expr]]]:
        """``c[i][j][k] = ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i)``."""

        def build() -> list[list[list[sp.Expr]]]:
            B = self.mass_matrix()
            n = len(self.q)
            dB = [[[sp.diff(B[i, j], self.q[k]) for k in range(n)] for j in range(n)] for i in range(n)]
            return [[[sp.Rational(1, 2) * (dB[i][j][k] + dB[i][k][j] - dB[j][k][i]) for k in range(n)]
                     for j in range(n)] for i in range(n)]

        return self._cached("c", build)

    def coriolis_matrix(self) -> sp.Matrix:
        """C(q, q̇) (n×n), ``C_ij = Σ_k c_ijk q̇_k``."""

        def build() -> sp.Matrix:
            c = self.christoffel()
            n = len(self.q)
            return sp.Matrix(n, n, lambda i, j: sp.expand(sum(c[i][j][k] * self.qd[k] for k in range(n))))

        return self._cached("C", build)

    def kinetic_energy(self) -> sp.Expr:
        """T(q, q̇) = ½ q̇ᵀ B q̇ [J]."""
        qd = sp.Matrix(self.qd)
        return self._cached("T", lambda: sp.expand((qd.T * self.mass_matrix() * qd)[0, 0] / 2))

    def summary(self, *, numeric: bool = True) -> dict[str, Any]:
        """The closed forms a homework prints: H_n^0, J, U, g, B (``numeric``: with the definition's values)."""
        if numeric:
            cf = self.closed_forms()
            return {"H": self.frames()[-1], "J": self.jacobian(), "U": cf["U"], "g": cf["g"], "B": cf["B"]}
        return {"H": self.frames()[-1], "J": self.jacobian(), "U": self.potential_energy(), "g": self.gravity(),
                "B": self.mass_matrix()}


def _sin2_to_cos2(e: sp.Expr) -> sp.Expr:
    return e.replace(lambda x: x.is_Pow and x.exp == 2 and isinstance(x.base, sp.sin),
                     lambda x: 1 - sp.cos(x.base.args[0]) ** 2)


def _fourier(e: sp.Expr) -> sp.Expr:
    """Canonical trigonometric-polynomial form: products of sin/cos → sums (TR8) to a fixed point."""
    from sympy.simplify.fu import TR8

    e = sp.expand(e)
    for _ in range(8):
        f = sp.expand(TR8(e))
        if f == e:
            break
        e = f
    return e


def _tidy_one(e: sp.Expr) -> sp.Expr:
    """The shortest of: factored product form, product (cos²) form, as is, expanded (ties: in that
    order), in floats with 15 digits."""
    e = sp.sympify(e)
    prod = sp.expand(_sin2_to_cos2(sp.expand(sp.expand_trig(e))))
    cands = [sp.factor_terms(prod), prod, e, sp.expand(e)]
    cands = [c.evalf(15) for c in cands]
    # a prefactor like 1e-17 * (1e17 x + …) is an artefact: prefer the other forms then
    ok = [x for x in cands if all(1e-9 < abs(a) < 1e9 for a in x.atoms(sp.Float) if a != 0)] or cands
    return min(ok, key=sp.count_ops)


def _tidy(e: Any) -> Any:
    if isinstance(e, sp.MatrixBase):
        return e.applyfunc(_tidy_one)
    return _tidy_one(e)


def symbolic_arm(name: str) -> SymbolicArm:
    """The cached [`SymbolicArm`][acs.symbolic.SymbolicArm] of a shipped DH arm (``rrr``, ``rpr``, ``irb1600``,
    ``link1``)."""
    if not isinstance(name, str) or name not in DEFINITIONS:
        raise unknown_name("DH arm", str(name), DEFINITIONS)
    return _symbolic_arm(name)


@functools.lru_cache(maxsize=8)
def _symbolic_arm(name: str) -> SymbolicArm:
    return SymbolicArm(DEFINITIONS[name])


__all__ = ["SymbolicArm", "symbolic_arm", "zyz_rate_matrix", "PHI", "VARTHETA", "PSI", "G0",
           "PARAMETER_NAMES", "BODY_LABEL_OFFSET"]
