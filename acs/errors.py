"""Exceptions raised by acs.

Every error a user can cause derives from [`AcsError`][acs.errors.AcsError]; the command line
turns one into a single line on stderr and exit code 2.
"""
from __future__ import annotations

import math
import re
import warnings
from typing import Any, Iterable, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray


class AcsError(Exception):
    """Base class of every error acs raises on bad input or impossible requests."""


class DimensionError(AcsError, ValueError):
    """An array has the wrong shape."""


class InputValueError(AcsError, ValueError):
    """A value is out of its domain (NaN, negative gain, ...)."""


class UnknownNameError(AcsError, KeyError):
    """A name (robot, controller, homework) is not known; the message lists the valid ones."""

    def __str__(self) -> str:  # KeyError quotes its message; we do not want that
        return str(self.args[0]) if self.args else ""


class URDFError(AcsError, ValueError):
    """A URDF file is missing or malformed."""


class SingularityError(AcsError, ValueError):
    """A configuration is singular for the requested computation."""


class UnreachableError(AcsError, ValueError):
    """A target cannot be reached."""


class SimulationError(AcsError, RuntimeError):
    """A simulation diverged or could not be set up."""


class PhysicalConsistencyWarning(UserWarning):
    """Inertial data no body has (principal moments that break the triangle inequality, an inertia
    without mass) that the dynamics still compute with; ``acs.load(..., strict=True)`` refuses them."""


def natural_key(name: str) -> tuple:
    """Sort key that orders embedded numbers by value: ``hw2`` before ``hw10``."""
    return tuple(int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", str(name)))


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """Build an [`UnknownNameError`][acs.errors.UnknownNameError] listing the valid names (in natural order: hw2
    before hw10),
    with the closest ones first when there are any ([`did_you_mean`][acs.errors.did_you_mean])."""
    valid = list(valid)
    return UnknownNameError(f"unknown {kind} {name!r}{did_you_mean(name, valid)}; "
                            f"known: {', '.join(sorted(valid, key=natural_key))}")


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """``" (did you mean 'hw6'?)"`` for the names of ``valid`` closest to ``name`` (difflib, case
    ignored), else ``""``."""
    import difflib

    lower: dict[str, str] = {}
    for v in valid:
        lower.setdefault(str(v).lower(), str(v))
    close = difflib.get_close_matches(str(name).lower(), list(lower), n=3, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(repr(lower[c]) for c in close) + "?)"


# ------------------------------------------------------------------------------ validators
# The one place where the public boundary checks its arguments (the CLI and the API share them):
# each raises an AcsError subclass whose message starts with the argument's name.

#: most joints (vector length) a size argument may ask for (acs refuses bigger models at load time)
MAX_JOINTS = 1000

#: largest magnitude [`as_positive`][acs.errors.as_positive] / [`as_finite_scalar`][acs.errors.as_finite_scalar]
#: accept by default: beyond it
#: products with ordinary quantities overflow float64 (1e308) — no physical quantity of acs is that large
MAX_MAGNITUDE = 1e100

_ComplexWarning = getattr(np, "exceptions", np).ComplexWarning  # numpy < 1.25: np.ComplexWarning


def as_real_array(x: ArrayLike, name: str, expected: str = "real numbers") -> NDArray[np.float64]:
    """``x`` as a float array; complex numbers, strings, None and objects are refused (never cast)."""
    if type(x) is np.ndarray:  # the hot path: arrays of real numbers convert without a warning
        kind = x.dtype.kind
        if kind in "fiu":
            return x if kind == "f" and x.dtype.itemsize == 8 else x.astype(float)
        if kind == "c":
            raise InputValueError(f"{name}: expected real numbers, got complex {short_repr(x)}")
    elif type(x) is float or type(x) is int:
        return np.asarray(x, dtype=float)
    if isinstance(x, (str, bytes)) or x is None:
        raise InputValueError(f"{name}: expected {expected}, got {short_repr(x)}")
    try:
        complex_ = np.iscomplexobj(x)
    except (TypeError, ValueError) as exc:  # a ragged nesting
        raise InputValueError(f"{name}: expected {expected}, got {short_repr(x)}") from exc
    if complex_:
        raise InputValueError(f"{name}: expected real numbers, got complex {short_repr(x)}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", _ComplexWarning)
            arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError, _ComplexWarning) as exc:
        raise InputValueError(f"{name}: expected {expected}, got {short_repr(x)}") from exc
    return arr


def short_repr(x: object, limit: int = 80) -> str:
    """``repr(x)`` on one line, cut at ``limit`` characters (messages are one line)."""
    text = " ".join(repr(x).split())
    return text if len(text) <= limit else text[:limit] + "…"


def as_vector(x: ArrayLike, n: int, name: str, *, finite: bool = True,
              max_abs: float = MAX_MAGNITUDE) -> NDArray[np.float64]:
    """Return ``x`` as a float vector of shape ``(n,)`` or raise a clear error.

    Parameters
    ----------
    x : array_like
        The value to check (real numbers; complex values, strings and None are refused).
    n : int
        Expected length.
    name : str
        Name of the argument, used in the message (``q: expected shape (6,), got (3,)``).
    finite : bool
        Reject NaN and infinity, and entries larger than ``max_abs`` in magnitude (their products
        overflow float64).
    """
    if (type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,) and finite
            and bool((np.abs(x) <= max_abs).all())):  # the hot path: one pass catches NaN, inf and huge
        return x
    arr = as_real_array(x, name, f"{n} numbers")
    if arr.ndim == 2 and 1 in arr.shape and arr.size == n:
        arr = arr.reshape(n)
    if arr.shape != (n,):
        raise DimensionError(f"{name}: expected shape ({n},), got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = [i for i in range(n) if not math.isfinite(arr[i])]
        raise InputValueError(f"{name}: entries {bad} are not finite ({arr[bad].tolist()})")
    if finite and arr.size and float(np.max(np.abs(arr))) > max_abs:
        bad = [i for i in range(n) if abs(arr[i]) > max_abs]
        raise InputValueError(f"{name}: entries {bad} are larger than {max_abs:g} in magnitude "
                              f"({short_repr(arr[bad].tolist())}; overflow)")
    return arr


def as_matrix(x: ArrayLike, shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    """Return ``x`` as a finite float matrix of ``shape``; a scalar or a vector gives a diagonal."""
    arr = as_real_array(x, name, f"a number, a vector or a {shape[0]}×{shape[1]} matrix")
    if arr.ndim == 0 and shape[0] == shape[1]:
        arr = np.diag(np.full(shape[0], float(arr)))
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape == (shape[0],):
        arr = np.diag(arr)
    if arr.shape != shape:
        raise DimensionError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{name}: has non-finite entries")
    if arr.size and float(np.max(np.abs(arr))) > MAX_MAGNITUDE:
        raise InputValueError(f"{name}: has entries larger than {MAX_MAGNITUDE:g} in magnitude (overflow)")
    return arr


def as_finite_scalar(x: object, name: str, *, max_abs: float = MAX_MAGNITUDE) -> float:
    """``x`` as a finite real number with ``|x| ≤ max_abs``, or an [`InputValueError`][acs.errors.InputValueError]
    naming ``name``.

    Booleans, strings, None and complex numbers are refused (``float("nan")`` would parse);
    numpy scalars and 0-d arrays are accepted.
    """
    if isinstance(x, (bool, np.bool_)) or isinstance(x, (str, bytes)) or x is None:
        raise InputValueError(f"{name}: expected a number, got {short_repr(x)}")
    arr = as_real_array(cast(ArrayLike, x), name, "a number")  # refuses what is not array-like
    if arr.ndim != 0:
        if arr.size == 1 and arr.ndim == 1:
            arr = arr.reshape(())
        else:
            raise DimensionError(f"{name}: expected a number, got shape {arr.shape}")
    val = float(arr)
    if not math.isfinite(val):
        raise InputValueError(f"{name}: must be finite, got {short_repr(x)}")
    if abs(val) > max_abs:
        raise InputValueError(f"{name}: |{name}| = {abs(val):g} is larger than {max_abs:g}"
                              + (" (overflow)" if max_abs >= MAX_MAGNITUDE else ""))
    return val


def as_positive(x: object, name: str, *, allow_zero: bool = False, max_abs: float = MAX_MAGNITUDE) -> float:
    """``x`` as a finite number ``> 0`` (``≥ 0`` with ``allow_zero``) and ``≤ max_abs``."""
    val = as_finite_scalar(x, name, max_abs=max_abs)
    if val < 0 or (val == 0 and not allow_zero):
        raise InputValueError(f"{name}: must be {'≥ 0' if allow_zero else '> 0'}, got {short_repr(x)}")
    return val


def as_int(x: object, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``x`` as a Python ``int`` (an ``int`` or numpy integer; not a bool, a float or a string) in bounds."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        raise InputValueError(f"{name}: expected a whole number, got {short_repr(x)}")
    val = int(x)
    if minimum is not None and val < minimum:
        raise InputValueError(f"{name}: must be ≥ {minimum}, got {val}")
    if maximum is not None and val > maximum:
        raise InputValueError(f"{name}: must be ≤ {maximum}, got {val}")
    return val


def as_bool(x: object, name: str) -> bool:
    """``x`` as a ``bool`` (a Python or numpy boolean only: ``"no"`` or ``2.5`` are refused, not truthy)."""
    if not isinstance(x, (bool, np.bool_)):
        raise InputValueError(f"{name}: expected True or False, got {short_repr(x)}")
    return bool(x)


def as_index_list(x: object, name: str, *, minimum: int = 0, maximum: int | None = None) -> list[int]:
    """``x`` (a sequence or 1-D integer array of whole numbers) as a list of Python ints in bounds."""
    seq = x if isinstance(x, (list, tuple, range, np.ndarray)) else None
    try:
        one_d = seq is not None and np.ndim(seq) == 1
    except (TypeError, ValueError):  # a ragged nesting
        one_d = False
    if seq is None or not one_d:
        raise InputValueError(f"{name}: expected a sequence of whole numbers, got {short_repr(x)}")
    return [as_int(v, name, minimum=minimum, maximum=maximum) for v in seq]


def as_rotation(x: ArrayLike, name: str = "R", *, tol: float | None = 1e-6) -> NDArray[np.float64]:
    """``x`` as a finite 3×3 float matrix (orthonormality checked to ``tol`` when ``tol`` is not None)."""
    arr = as_real_array(x, name, "a 3×3 rotation matrix")
    if arr.shape != (3, 3):
        raise DimensionError(f"{name}: expected a 3×3 rotation matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{name}: has non-finite entries")
    if float(np.max(np.abs(arr))) > 1.0 + (tol or 1e-6):
        raise InputValueError(f"{name}: not a rotation matrix (an entry exceeds 1 in magnitude)")
    if tol is not None and (not np.allclose(arr.T @ arr, np.eye(3), atol=tol) or abs(np.linalg.det(arr) - 1) > tol):
        raise InputValueError(f"{name}: not a rotation matrix (RᵀR ≠ I or det R ≠ 1 to {tol:g})")
    return arr


def finite_result(out: NDArray[Any], what: str, **inputs: ArrayLike) -> NDArray[np.float64]:
    """Return ``out`` if every entry is finite; otherwise an [`InputValueError`][acs.errors.InputValueError] naming
    the input
    of largest magnitude among ``inputs`` (finite inputs whose result overflows float64)."""
    if np.all(np.isfinite(out)):
        return out
    sizes = {k: float(np.max(np.abs(np.asarray(v, dtype=float)), initial=0.0)) for k, v in inputs.items()}
    culprit = max(sizes, key=lambda k: sizes[k]) if sizes else "input"
    listed = ", ".join(f"|{k}| ≤ {v:.3g}" for k, v in sizes.items())
    raise InputValueError(f"{culprit}: {what} is not finite (float overflow) for these inputs ({listed}); "
                          "use smaller values (or a longer duration)")
