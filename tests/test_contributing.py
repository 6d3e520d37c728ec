"""CONTRIBUTING.md's "Adding a homework" example is code that runs on the scaffold and does what it says."""
from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import numpy as np

from acs import experiments
from acs.errors import InputValueError
from acs.experiments import Options, Status

ROOT = Path(__file__).resolve().parents[1]


def _example() -> str:
    text = (ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    (code,) = [b for b in blocks if "@register(\"hw15\"" in b]
    return "\n".join(line[3:] if line.startswith("   ") else line for line in code.splitlines())


def test_the_contributing_example_registers_and_runs(tmp_path) -> None:
    experiments.load_all()
    mod = types.ModuleType("acs.experiments._contributing_example")
    mod.__package__ = "acs.experiments"
    sys.modules[mod.__name__] = mod
    try:
        exec(compile(_example(), "CONTRIBUTING.md", "exec"), mod.__dict__)  # noqa: S102 - our own docs
        exp = experiments.get("hw15")
        out = exp.run("rrr", Options(out_dir=tmp_path, plots=False))
        # PD + g(q) holds the set point: the error after 9 s at ωn = 4 rad/s is below the example's 1e-6 rad
        assert out.status is Status.OK, out.message
        assert out.metrics["status"] == "ok"
        e = np.asarray(out.metrics["final_error"])
        assert e.shape == (3,) and np.max(np.abs(e)) < 1e-6
        (c,) = out.comparisons
        assert c.agrees is True and c.acs == e[1]
        assert "Steady-state error" in out.text and "e(t_f) [rad]" in out.text
        # the config is a flag with its range: a negative ωn is refused naming --wn
        try:
            exp.run("rrr", Options(plots=False, extra={"wn": -1.0}))
        except InputValueError as exc:
            assert "--wn" in str(exc) and "positive" in str(exc)
        else:
            raise AssertionError("a negative --wn was accepted")
    finally:
        experiments.REGISTRY.pop("hw15", None)
        sys.modules.pop(mod.__name__, None)
