"""A control law the user wrote, loaded from ``FILE.py:NAME`` or ``module:NAME`` and checked.

The law follows the controller protocol of `acs.control.base`: ``tau = law(t, state, ref)``
once per control period, ``reset()`` clearing its internal state, and optionally
``jacobians(q, v, ref)`` (else `acs.linear` takes central differences). ``NAME`` is either

* a **class**, constructed as ``NAME(robot, **params)`` for every run (the course's laws are built
  from a robot the same way: the controller holds its own model). Its parameters are its dataclass
  fields after ``robot``, or the keyword arguments of ``__init__`` after ``robot``, each with its
  default; or
* a **plain function** ``f(t, state, ref, *, k1=..., ...)``, used as is: its keyword arguments with
  defaults after the first three are its parameters; it has no state, so ``reset()`` does nothing.

The parameters become the options ``--param NAME=VALUE`` of the homework, of ``acs linear`` and of
``acs sweep``. Loading a file executes it: that is the point. Whatever goes wrong in the user's
code — a syntax error, a missing ``NAME``, a wrong signature, an exception, a torque of the wrong
shape or not finite — is a `UserLawError` (an `acs.errors.AcsError`: one line
naming the file and the problem on the command line, exit code 2).
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import importlib.util
import inspect
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from .control.base import State
from .errors import AcsError, did_you_mean
from .robot import Robot


class UserLawError(AcsError, ValueError):
    """The user's law could not be loaded, built or run (the message names the file and the problem)."""


def add_lock_argument(p: argparse.ArgumentParser) -> None:
    """``--lock JOINT=VALUE`` (repeatable): a joint of a URDF file locked at a value [rad, m]."""
    p.add_argument("--lock", action="append", default=None, metavar="JOINT=VALUE",
                   help="lock a joint of a URDF file at a value [rad, m] (repeatable; acs.load(path, lock=...))")


def add_controller_arguments(p: argparse.ArgumentParser) -> None:
    """``--controller FILE.py:NAME`` and ``--param NAME=VALUE`` (`acs.user_law`)."""
    p.add_argument("--controller", default=None, metavar="FILE.py:NAME",
                   help="your own law (FILE.py:NAME or module:NAME): a class built as NAME(robot, **params) or a "
                        "function f(t, state, ref, **params); it replaces the homework's law in its loop")
    p.add_argument("--param", action="append", default=None, metavar="NAME=VALUE",
                   help="a parameter of --controller's law (its dataclass fields or keyword arguments; repeatable)")




def parse_pairs(items: Sequence[str] | None, flag: str) -> dict[str, str]:
    """``["a=1", "b=2"]`` (a repeated ``flag``) as ``{"a": "1", "b": "2"}``; a malformed item is refused."""
    out: dict[str, str] = {}
    for item in items or ():
        name, sep, value = str(item).partition("=")
        if not sep or not name.strip() or not value.strip():
            raise UserLawError(f"{flag}: expected NAME=VALUE, got {item!r}")
        if name.strip() in out:
            raise UserLawError(f"{flag}: {name.strip()!r} given twice")
        out[name.strip()] = value.strip()
    return out


def parse_lock(items: Sequence[str] | None) -> dict[str, float] | None:
    """``--lock joint=value`` (repeatable) as ``{joint: value}`` [rad or m]; None when not given."""
    pairs = parse_pairs(items, "--lock")
    out: dict[str, float] = {}
    for name, text in pairs.items():
        try:
            v = float(text)
        except ValueError:
            raise UserLawError(f"--lock {name}={text}: the value is not a number") from None
        if not math.isfinite(v):
            raise UserLawError(f"--lock {name}={text}: the value must be finite")
        out[name] = v
    return out or None


def _convert(text: str, default: Any, where: str) -> Any:
    """A ``--param`` value as the type of the parameter's default (float when it has none)."""
    try:
        if isinstance(default, bool):
            low = text.lower()
            if low not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError(text)
            return low in ("true", "1", "yes")
        if isinstance(default, int):
            return int(text)
        if isinstance(default, str):
            return text
        if isinstance(default, (tuple, list, np.ndarray)):
            vals = tuple(float(x) for x in text.split(","))
            if not all(math.isfinite(x) for x in vals):
                raise ValueError(text)
            return vals
        v = float(text)
        if not math.isfinite(v):
            raise ValueError(text)
        return v
    except ValueError:
        kind = type(default).__name__ if default is not None else "float"
        raise UserLawError(f"{where}: {text!r} is not a {kind}"
                           + (" (numbers separated by commas)" if kind in ("tuple", "list", "ndarray") else ""))\
            from None


@dataclass
class UserLaw:
    """A loaded law: where it came from, how it is built and its parameters with their defaults.

    ``build(robot, params)`` gives a controller (the protocol's); `factory` binds a robot for
    `acs.loop.Loop`'s ``law``.
    """

    spec: str
    name: str
    obj: Any
    is_class: bool
    defaults: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.name} ({self.spec})"

    def parameters(self, values: Mapping[str, str] | None = None) -> dict[str, Any]:
        """The defaults with ``--param`` texts converted to their types (an unknown name lists the valid ones)."""
        out = dict(self.defaults)
        for key, text in (values or {}).items():
            if key not in self.defaults:
                known = ", ".join(self.defaults) or "none"
                raise UserLawError(f"--param {key}: {self.spec} has no parameter {key!r}"
                                   f"{did_you_mean(key, list(self.defaults))} (its parameters: {known})")
            out[key] = _convert(text, self.defaults[key], f"--param {key}")
        return out

    def build(self, robot: Robot, params: Mapping[str, Any]) -> "CheckedLaw":
        """The law for ``robot`` at ``params``, wrapped so that its errors and bad torques name the file."""
        if self.is_class:
            try:
                inner = self.obj(robot, **params)
            except AcsError:
                raise
            except Exception as exc:  # noqa: BLE001 - the user's code: any error is told in one line
                raise UserLawError(f"{self.spec}: {self.name}(robot, {_kw(params)}) raised "
                                   f"{type(exc).__name__}: {exc}") from None
        else:
            fn = self.obj

            def inner(t: float, state: State, ref: Any) -> Any:
                return fn(t, state, ref, **params)
        return CheckedLaw(inner, self.spec, robot.nv)

    def factory(self, robot: Robot) -> Callable[[Mapping[str, Any]], "CheckedLaw"]:
        """``params -> controller`` for `acs.loop.Loop`'s ``law``."""
        return lambda p: self.build(robot, p)

    def check(self, robot: Robot, params: Mapping[str, Any], q: NDArray[np.float64], ref: Any) -> None:
        """Build the law and call it once at rest at ``q`` under ``ref``: its errors are told before a run."""
        law = self.build(robot, params)
        law.reset()
        law(0.0, State(np.asarray(q, dtype=float), np.zeros(robot.nv)), ref)
        law.reset()


def _kw(params: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in params.items())


class CheckedLaw:
    """The user's controller behind the protocol, with every call checked: an exception of the user's
    code, a torque that is not ``(n,)`` or not finite is a `UserLawError` naming the file and the
    time. Other attributes (``jacobians``, ``internal_state``, the law's own fields) are the law's."""

    def __init__(self, inner: Any, spec: str, n: int) -> None:
        self._inner = inner
        self._spec = spec
        self._n = n

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._inner, name)

    def reset(self) -> None:
        method = getattr(self._inner, "reset", None)
        if method is None:
            return
        try:
            method()
        except Exception as exc:  # noqa: BLE001 - the user's code
            raise UserLawError(f"{self._spec}: reset() raised {type(exc).__name__}: {exc}") from None

    def __call__(self, t: float, state: State, ref: Any) -> NDArray[np.float64]:
        try:
            tau = self._inner(t, state, ref)
        except AcsError:
            raise
        except Exception as exc:  # noqa: BLE001 - the user's code
            raise UserLawError(f"{self._spec}: the law raised {type(exc).__name__} at t = {t:g} s: {exc}") from None
        try:
            arr = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise UserLawError(f"{self._spec}: the law returned {type(tau).__name__} at t = {t:g} s, not a vector "
                               f"of {self._n} torques") from None
        if arr.shape != (self._n,):
            raise UserLawError(f"{self._spec}: the law returned shape {arr.shape} at t = {t:g} s; expected "
                               f"({self._n},), one torque per joint")
        if not np.all(np.isfinite(arr)):
            raise UserLawError(f"{self._spec}: the law returned a torque that is not finite at t = {t:g} s: "
                               f"{np.round(arr, 6).tolist()}")
        return arr


def _import(spec: str) -> tuple[Any, str]:
    """The module of ``FILE.py:NAME`` or ``module:NAME``, and NAME."""
    target, sep, name = str(spec).rpartition(":")
    if not sep or not target or not name.isidentifier():
        raise UserLawError(f"--controller {spec!r}: expected FILE.py:NAME or module:NAME")
    if target.endswith(".py") or "/" in target or "\\" in target:
        path = Path(target)
        if not path.is_file():
            raise UserLawError(f"{target}: no such file")
        mod_name = f"acs_user_law_{abs(hash(str(path.resolve())))}"
        loader_spec = importlib.util.spec_from_file_location(mod_name, path)
        if loader_spec is None or loader_spec.loader is None:
            raise UserLawError(f"{target}: not a Python file")
        module = importlib.util.module_from_spec(loader_spec)
        sys.modules[mod_name] = module  # dataclasses look their module up while the file runs
        try:
            loader_spec.loader.exec_module(module)
        except SyntaxError as exc:
            del sys.modules[mod_name]
            raise UserLawError(f"{target}: line {exc.lineno}: syntax error: {exc.msg}") from None
        except Exception as exc:  # noqa: BLE001 - the user's code, run at its import
            del sys.modules[mod_name]
            raise UserLawError(f"{target}: running the file raised {type(exc).__name__}: {exc}") from None
        return module, name
    try:
        return importlib.import_module(target), name
    except SyntaxError as exc:
        raise UserLawError(f"{target}: line {exc.lineno}: syntax error: {exc.msg}") from None
    except ImportError as exc:
        raise UserLawError(f"{target}: cannot import the module: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - the user's code, run at its import
        raise UserLawError(f"{target}: importing the module raised {type(exc).__name__}: {exc}") from None


def _class_defaults(spec: str, cls: type) -> dict[str, Any]:
    if dataclasses.is_dataclass(cls):
        fields = [f for f in dataclasses.fields(cls) if f.init]
        if not fields or fields[0].name != "robot":
            raise UserLawError(f"{spec}: the dataclass's first field must be 'robot' (it is built as "
                               f"{cls.__name__}(robot, **params))")
        out = {}
        for f in fields[1:]:
            if f.default is not dataclasses.MISSING:
                out[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                out[f.name] = f.default_factory()
            else:
                raise UserLawError(f"{spec}: field {f.name!r} has no default (every parameter needs one)")
        return out
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):
        raise UserLawError(f"{spec}: cannot read the signature of {cls.__name__}") from None
    params = list(sig.parameters.values())
    if not params or params[0].kind not in (inspect.Parameter.POSITIONAL_ONLY,
                                            inspect.Parameter.POSITIONAL_OR_KEYWORD):
        raise UserLawError(f"{spec}: {cls.__name__}(robot, **params): __init__ must take the robot first")
    out = {}
    for p in params[1:]:
        if p.kind in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD):
            continue
        if p.default is inspect.Parameter.empty:
            raise UserLawError(f"{spec}: argument {p.name!r} of {cls.__name__} has no default "
                               "(every parameter needs one)")
        out[p.name] = p.default
    return out


def _function_defaults(spec: str, fn: Callable[..., Any]) -> dict[str, Any]:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        raise UserLawError(f"{spec}: cannot read the signature of {getattr(fn, '__name__', fn)!r}") from None
    params = list(sig.parameters.values())
    positional = [p for p in params if p.kind in (inspect.Parameter.POSITIONAL_ONLY,
                                                  inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    if len(positional) < 3 and not any(p.kind is inspect.Parameter.VAR_POSITIONAL for p in params):
        raise UserLawError(f"{spec}: a function law is called as f(t, state, ref); it takes "
                           f"{len(positional)} positional argument(s)")
    out = {}
    for p in params[3:] if len(positional) >= 3 else []:
        if p.kind in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD):
            continue
        if p.default is inspect.Parameter.empty:
            raise UserLawError(f"{spec}: argument {p.name!r} has no default (every parameter needs one)")
        out[p.name] = p.default
    return out


def load_law(spec: str) -> UserLaw:
    """Load ``FILE.py:NAME`` or ``module:NAME`` (see the module): its parameters read from its signature."""
    module, name = _import(spec)
    if not hasattr(module, name):
        names = [k for k, v in vars(module).items() if not k.startswith("_") and callable(v)]
        raise UserLawError(f"{spec}: no {name!r} in {spec.rpartition(':')[0]}{did_you_mean(name, names)}")
    obj = getattr(module, name)
    if inspect.isclass(obj):
        if not any("__call__" in vars(k) for k in obj.__mro__ if k is not object):
            raise UserLawError(f"{spec}: class {name} has no __call__(t, state, ref)")
        return UserLaw(spec, name, obj, True, _class_defaults(spec, obj))
    if callable(obj):
        return UserLaw(spec, name, obj, False, _function_defaults(spec, obj))
    raise UserLawError(f"{spec}: {name} is a {type(obj).__name__}, not a class or a function")


def user_loop(loop: Any, law: UserLaw, values: Mapping[str, str] | None = None, *, key: str = "user") -> Any:
    """``loop`` (an `acs.loop.Loop` of a homework) with the user's law in place of the course's:
    the same arm, plant, reference, start and timing; the law's parameters (``values``: ``--param`` texts);
    the equilibrium the set point (the law is asked nothing more); no batched twin. The law is built and
    called once at the start, so that its errors are told before a run."""
    from dataclasses import replace

    params = law.parameters(values)
    ref0 = loop.reference(0.0) if callable(loop.reference) else loop.reference
    law.check(loop.robot, params, loop.q0, ref0)
    return replace(loop, name=key, label=f"your law {law.name}", law=law.factory(loop.robot), params=params,
                   equilibrium=None, batch_law=None, units={k: "" for k in params},
                   note=f"{law.label} on the loop of {loop.name}: {loop.note}")


__all__ = ["CheckedLaw", "UserLaw", "UserLawError", "add_controller_arguments", "add_lock_argument", "load_law",
           "parse_lock", "parse_pairs", "user_loop"]
