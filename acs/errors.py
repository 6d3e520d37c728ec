"""Exceptions raised by acs.

Every error a user can cause derives from :class:`AcsError`; the command line
turns one into a single line on stderr and exit code 2.
"""
from __future__ import annotations

import math
from typing import Iterable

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


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """Build an :class:`UnknownNameError` listing the valid names."""
    return UnknownNameError(f"unknown {kind} {name!r}; known: {', '.join(sorted(valid, key=natural_key))}")


def natural_key(name: str) -> list[object]:
    """Sort key in natural order: digits compare as numbers (``hw2`` before ``hw10``)."""
    import re

    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", str(name))]


def as_vector(x: ArrayLike, n: int, name: str, *, finite: bool = True) -> NDArray[np.float64]:
    """Return ``x`` as a float vector of shape ``(n,)`` or raise a clear error.

    Parameters
    ----------
    x : array_like
        The value to check.
    n : int
        Expected length.
    name : str
        Name of the argument, used in the message (``q: expected shape (6,), got (3,)``).
    finite : bool
        Reject NaN and infinity.
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputValueError(f"{name}: expected {n} numbers, got {x!r}") from exc
    if arr.ndim == 2 and 1 in arr.shape and arr.size == n:
        arr = arr.reshape(n)
    if arr.shape != (n,):
        raise DimensionError(f"{name}: expected shape ({n},), got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = [i for i in range(n) if not math.isfinite(arr[i])]
        raise InputValueError(f"{name}: entries {bad} are not finite ({arr[bad].tolist()})")
    return arr


def as_matrix(x: ArrayLike, shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    """Return ``x`` as a finite float matrix of ``shape``; a scalar or a vector gives a diagonal."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0 and shape[0] == shape[1]:
        arr = arr * np.eye(shape[0])
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape == (shape[0],):
        arr = np.diag(arr)
    if arr.shape != shape:
        raise DimensionError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputValueError(f"{name}: has non-finite entries")
    return arr
