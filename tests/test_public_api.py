"""The public surface: ``import acs`` then ``acs.<module>`` works for every submodule and shows in ``dir()``;
no public function, nor any method of a public class, in any module of acs (acs.experiments and the CLI
included) has a mutable default argument (python-control's rule)."""
from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import pkgutil
import types
from pathlib import PurePath

import numpy as np
import pytest

import acs


def _modules() -> list[str]:
    """Every module of acs, acs.experiments and the private ``_run``-style modules included."""
    return sorted(m.name for m in pkgutil.walk_packages(acs.__path__, "acs.") if not m.name.endswith("__main__"))


def test_every_submodule_is_an_attribute_and_listed() -> None:
    names = [m.name for m in pkgutil.iter_modules(acs.__path__) if m.name != "__main__"]
    listed = dir(acs)
    assert "annotations" not in listed
    for name in names:
        assert name in listed, name
        assert getattr(acs, name) is importlib.import_module(f"acs.{name}")
    for name in ("base", "joint", "adaptive", "task", "interaction"):
        assert name in dir(acs.control) and getattr(acs.control, name) is importlib.import_module(f"acs.control.{name}")
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        acs.nope  # noqa: B018


#: the sentinel a dataclass ``__init__`` shows for a ``field(default_factory=...)``: a fresh value per call
_FACTORY = getattr(dataclasses, "_HAS_DEFAULT_FACTORY", None)


def _immutable(d: object) -> bool:
    """True for a default value no call can change: an allow-list (None, numbers, strings, enums, types,
    functions, slices, paths, tuples and frozensets of those, frozen dataclasses of those)."""
    if d is None or d is Ellipsis or d is _FACTORY:
        return True
    if isinstance(d, (bool, int, float, complex, str, bytes, range, slice, enum.Enum, type, PurePath)):
        return True
    if isinstance(d, (types.FunctionType, types.BuiltinFunctionType, types.MethodType)):
        return True
    if isinstance(d, (tuple, frozenset)):
        return all(_immutable(x) for x in d)
    if dataclasses.is_dataclass(d):
        return bool(d.__dataclass_params__.frozen) and all(  # type: ignore[attr-defined]
            _immutable(getattr(d, f.name)) for f in dataclasses.fields(d))
    return False  # list, dict, set, bytearray, numpy arrays, Pinocchio objects, plain instances


def _callables(obj: object) -> list[types.FunctionType]:
    """A function, or every method a class defines itself (plain, static, class methods, property getters)."""
    if inspect.isfunction(obj):
        return [obj]
    if not inspect.isclass(obj):
        return []
    out = []
    for m in vars(obj).values():
        if isinstance(m, (staticmethod, classmethod)):
            m = m.__func__
        elif isinstance(m, property):
            m = m.fget
        if inspect.isfunction(m):
            out.append(m)
    return out


def _mutable_defaults(module: str) -> list[str]:
    mod = importlib.import_module(module)
    bad = []
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module:
            continue  # private, or imported (checked in its own module)
        for f in _callables(obj):
            for p in inspect.signature(f).parameters.values():
                if p.default is not inspect.Parameter.empty and not _immutable(p.default):
                    bad.append(f"{module}.{f.__qualname__}({p.name}={p.default!r})")
    return bad


def test_the_modules_checked_include_the_experiments_and_the_cli() -> None:
    mods = _modules()
    for name in ("acs.experiments", "acs.experiments.joint_control", "acs.cli", "acs.report", "acs.control.joint",
                 "acs.robots.dh"):
        assert name in mods, name


def test_the_mutable_default_check_flags_what_it_should() -> None:
    @dataclasses.dataclass
    class Open:
        x: int = 0

    @dataclasses.dataclass(frozen=True)
    class Frozen:
        x: tuple[int, ...] = (1, 2)

    for bad in ([], {}, set(), bytearray(b"x"), np.zeros(2), Open(), (1, [2]), Frozen(x=[1])):  # type: ignore[arg-type]
        assert not _immutable(bad), bad
    for good in (None, 0, 1.5, "s", b"b", (1, (2.0, "x")), frozenset({1}), slice(0, 6), PurePath("a"), Frozen(), len,
                 Open, enum.Enum("E", "A").A):
        assert _immutable(good), good


@pytest.mark.parametrize("module", _modules())
def test_no_mutable_default_arguments(module: str) -> None:
    """No public function, nor any method of a public class, of any acs module has a mutable default."""
    bad = _mutable_defaults(module)
    assert not bad, "mutable default arguments: " + ", ".join(bad)
