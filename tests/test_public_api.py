"""The public surface: ``import acs`` then ``acs.<module>`` works for every submodule and shows in ``dir()``;
no public function or constructor has a mutable default argument (python-control's rule)."""
from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import acs


def _modules() -> list[str]:
    return sorted(m.name for m in pkgutil.walk_packages(acs.__path__, "acs.") if ".experiments" not in m.name
                  and not m.name.endswith("__main__"))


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


MUTABLE = (list, dict, set, bytearray)


@pytest.mark.parametrize("module", _modules())
def test_no_mutable_default_arguments(module: str) -> None:
    mod = importlib.import_module(module)
    bad = []
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module:
            continue
        funcs = [obj] if inspect.isfunction(obj) else \
            [m for m in vars(obj).values() if inspect.isfunction(m)] if inspect.isclass(obj) else []
        for f in funcs:
            for p in inspect.signature(f).parameters.values():
                d = p.default
                if isinstance(d, MUTABLE) or (d is not inspect.Parameter.empty and type(d).__module__.startswith(
                        ("numpy", "pinocchio")) and not isinstance(d, (int, float, bool, str))):
                    bad.append(f"{module}.{f.__qualname__}({p.name}={d!r})")
    assert not bad, "mutable default arguments: " + ", ".join(bad)
