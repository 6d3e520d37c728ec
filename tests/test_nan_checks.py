"""A check that meets a NaN fails (issue 9 §8).

``max(worst, nan)`` is ``worst`` and ``nan > tol`` is False: hw4 printed "largest relative
difference 0.0e+00 … The output is the same", status ok, for a URDF with ``iyy="nan"`` (every
Lagrangian torque NaN); hw3 printed "agrees to nan relative". The helpers of :mod:`acs.checks`
make any non-finite difference ``inf``, and every command is run here with a NaN injected into
the computation it checks (a monkeypatched dynamics function: the URDF loader refuses NaN
inertias itself) and must end not ok — exit 1 with its status, or exit 2 with one acs error —
never 0, never an internal error.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

import acs.control.task as tc
import acs.dynamics as dyn
import acs.identification as idf
from acs import checks, cli, experiments
from acs.experiments import Comparison, Experiment, NoConfig, Options, Status
from acs.experiments import kinematics as exp_kin
from acs.lagrange import Lagrangian

NAN = float("nan")


# ------------------------------------------------------------------------------ the helpers


def test_relative_difference_is_the_formula_and_inf_on_non_finite() -> None:
    assert checks.relative_difference([1.0, 2.0], [1.0, 2.5]) == 0.25  # 0.5 / max|a| = 0.5 / 2
    assert checks.relative_difference([0.1, 0.0], [0.1, 0.2], floor=1.0) == pytest.approx(0.2, rel=1e-15)
    assert checks.relative_difference([1.0], [1.0], scale=[NAN]) == math.inf
    for bad in (NAN, math.inf, -math.inf):
        assert checks.relative_difference([1.0, bad], [1.0, 2.0]) == math.inf
        assert checks.relative_difference([1.0, 2.0], [bad, 2.0]) == math.inf
        assert checks.relative_difference([1.0], [1.0], floor=bad) == math.inf
    assert checks.relative_difference([0.0], [0.0]) == 0.0
    assert checks.relative_difference([0.0], [1e-300]) == math.inf  # a difference with no scale at all
    assert checks.max_abs_difference(np.zeros((2, 2)), np.full((2, 2), 3.0)) == 3.0


def test_worst_and_within_never_let_nan_pass() -> None:
    assert max(1e-12, NAN) == 1e-12  # the bug: Python's max drops a NaN that comes second
    assert checks.worst(1e-12, NAN) == math.inf and checks.worst(NAN, 1e-12) == math.inf
    assert checks.worst(1e-12, np.array([3e-12, 2e-12]), None) == 3e-12
    assert checks.worst() == 0.0
    assert not (NAN > 1e-9)  # the other half of the bug
    assert checks.exceeds(NAN, 1e-9) and checks.exceeds(math.inf, 1e-9) and checks.exceeds("x", 1e-9)
    assert checks.within(1e-10, 1e-9) and not checks.within(2e-9, 1e-9)
    assert checks.within(1e-10, NAN) is False  # a NaN tolerance passes nothing
    assert checks.fmt_difference(math.inf) == "inf (a value is not finite)" and checks.fmt_difference(2e-3) == "2.0e-03"


def test_a_nan_comparison_never_agrees_and_fails_the_run() -> None:
    c = Comparison("x", NAN, 1.0, tolerance=1e30)
    assert c.agrees is False and c.not_a_number
    assert Comparison("x", math.inf, 1.0, tolerance=1e30).agrees is False
    assert Comparison("x", 1.004, 1.0).agrees is True and Comparison("x", 1.006, 1.0).agrees is False  # 0.5 %
    assert Comparison("x", "a text", 1.0).agrees is None and not Comparison("x", "a text", 1.0).not_a_number

    def nan_exp(run, cfg) -> None:
        run.compare("a torque [N m]", NAN, 2.0, "", 1e-9)
        run.compare("ok one", 2.0, 2.0)

    out = Experiment("zz_nan", "NaN", nan_exp, ("rrr",), "test", config=NoConfig).run("rrr", Options(plots=False))
    assert out.status is Status.FAILED and not out.status.passed
    assert out.metrics["status"] == "failed" and out.message == "not a number: a torque [N m]"


# ------------------------------------------------------------------------------ every command


def _nan_like(func):
    def wrapped(*args, **kwargs):
        return np.full_like(np.asarray(func(*args, **kwargs), dtype=float), NAN)

    return wrapped


def _nan_ik_residuals(func):
    def wrapped(*args, **kwargs):
        res = func(*args, **kwargs)
        return dataclasses.replace(res, residuals=np.full_like(res.residuals, NAN))

    return wrapped


def _nan_estimate(func):
    def wrapped(*args, **kwargs):
        res = func(*args, **kwargs)
        return dataclasses.replace(res, beta=np.full_like(res.beta, NAN))

    return wrapped


#: the model terms every controller takes from Pinocchio (the plant itself uses pin.aba)
CONTROLLER_TERMS = ("computeGeneralizedGravity", "rnea", "nonLinearEffects", "computeJointTorqueRegressor")

#: command -> [(object, attribute, wrapper)]: where the NaN goes in
INJECTIONS = {
    "hw1": [(exp_kin, "ik", _nan_ik_residuals)],                   # IK residual NaN
    "hw2": [(Lagrangian, "kinetic_energy", _nan_like)],            # the iyy="nan": T_Lagrange NaN
    "hw3": [(Lagrangian, "mass_matrix", _nan_like)],               # "agrees to nan relative"
    "hw4": [(Lagrangian, "inverse_dynamics", _nan_like)],          # "largest relative difference 0.0e+00"
    "hw5": [(dyn, "inverse_dynamics", _nan_like)],                 # RNEA side of τ = Jᵀ F
    "ident": [(idf, "estimate", _nan_estimate)],                   # β̂ NaN
    "seed002_ts_equivalence": [(tc, "decoupling_torque", _nan_like)],
}
SIMULATED = [n for n in experiments.load_all() if n not in INJECTIONS]


def _inject(monkeypatch, name: str) -> None:
    if name in INJECTIONS:
        for obj, attr, wrap in INJECTIONS[name]:
            monkeypatch.setattr(obj, attr, wrap(getattr(obj, attr)))
    else:  # a simulated study: the controllers' model terms are NaN
        for attr in CONTROLLER_TERMS:
            monkeypatch.setattr(pin, attr, _nan_like(getattr(pin, attr)))


def test_every_command_has_an_injection() -> None:
    assert set(INJECTIONS) | set(SIMULATED) == set(experiments.load_all())
    assert {"hw6", "hw7", "hw8", "hw9", "hw10", "hw11", "hw12", "hw13", "hw14"} <= set(SIMULATED)


def _run(capsys, name: str, tmp_path) -> tuple[int, str, str]:
    code = cli.main([name, "--quick", "--no-plots", "--out", str(tmp_path / name)])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("name", sorted(INJECTIONS))
def test_a_check_command_fails_on_nan(name, monkeypatch, capsys, tmp_path) -> None:
    assert _run(capsys, name, tmp_path)[0] == 0  # the command passes without the NaN
    _inject(monkeypatch, name)
    code, out, err = _run(capsys, name, tmp_path)
    assert code in (1, 2), out + err
    assert "internal error" not in err and "Traceback" not in err
    status_lines = [ln for ln in err.splitlines() if ln.startswith(("acs: error:", f"acs: {name}:"))]
    assert len(status_lines) == 1, err
    assert "agrees to nan" not in out and "0.0e+00" not in out.split("largest relative difference")[-1][:60]


def test_hw4_on_nan_torques_says_they_differ(monkeypatch, capsys, tmp_path) -> None:
    _inject(monkeypatch, "hw4")
    code, out, err = _run(capsys, "hw4", tmp_path)
    assert code == 1
    summary = next(ln for ln in out.splitlines() if ln.startswith("largest relative difference"))
    assert "inf (a value is not finite)" in summary and "they DIFFER" in summary
    assert "the same, as seed 000" not in out
    assert err.strip().splitlines()[-1] == ("acs: hw4: failed: Newton–Euler, Pinocchio and Lagrangian torques differ "
                                            "by inf (a value is not finite)")


def test_hw3_on_a_nan_mass_matrix_says_it_differs(monkeypatch, capsys, tmp_path) -> None:
    _inject(monkeypatch, "hw3")
    code, out, err = _run(capsys, "hw3", tmp_path)
    assert code == 1 and "Lagrangian (acs.lagrange) DIFFERS: inf (a value is not finite) relative" in out
    assert "Lagrangian and Pinocchio disagree" in err


@pytest.mark.parametrize("name", SIMULATED)
def test_a_simulated_command_fails_on_nan_model_terms(name, monkeypatch, capsys, tmp_path) -> None:
    _inject(monkeypatch, name)
    code, out, err = _run(capsys, name, tmp_path)
    assert code in (1, 2), out + err
    assert "internal error" not in err and "Traceback" not in err, err


def test_a_nan_contact_force_stays_nan() -> None:
    """``max(0.0, nan)`` is 0.0: a NaN state once gave a zero contact force; now the NaN shows."""
    from acs.environment import PlanarSurface

    s = PlanarSurface(1e4, rest=0.0, damping=10.0)
    np.testing.assert_array_equal(s.force([0.0, 0.0, -0.01], [0.0, 0.0, -0.1]), [0.0, 0.0, 1e4 * 0.01 + 10.0 * 0.1])
    assert np.isnan(s.force([0.0, 0.0, -0.01], [0.0, 0.0, NAN])[2])
    assert np.isnan(s.force([0.0, 0.0, NAN])[2])
    np.testing.assert_array_equal(s.force([0.0, 0.0, 0.01]), np.zeros(3))  # out of contact: no force


def test_a_nan_error_never_counts_as_settled() -> None:
    from acs.experiments._run import settling_time

    t = np.arange(5) * 0.1
    assert settling_time(t, np.array([1.0, 0.5, 0.01, 0.01, 0.01]), 0.02) == pytest.approx(0.2)
    assert settling_time(t, np.array([1.0, 0.5, 0.01, 0.01, NAN]), 0.02) == math.inf
    assert settling_time(t, np.array([1.0, NAN, 0.01, 0.01, 0.01]), 0.02) == pytest.approx(0.2)


def test_the_urdf_writer_refuses_a_nan_definition() -> None:
    """``_rpy`` read ``abs(nan) < 1`` as gimbal lock and wrote a finite angle for a NaN frame."""
    from acs.errors import InputValueError
    from acs.robots import DEFINITIONS
    from acs.robots.dh import Inertial, write_urdf

    rrr = DEFINITIONS["rrr"]
    write_urdf(rrr)  # the shipped definition writes
    bad_row = dataclasses.replace(rrr.rows[1], alpha=NAN)
    with pytest.raises(InputValueError, match="write_urdf: a frame of the definition is not finite"):
        write_urdf(dataclasses.replace(rrr, rows=(rrr.rows[0], bad_row, *rrr.rows[2:])))
    links = list(rrr.links)
    links[1] = Inertial(NAN, links[1].com, links[1].inertia)
    with pytest.raises(InputValueError, match="write_urdf: an inertial of the definition is not finite"):
        write_urdf(dataclasses.replace(rrr, links=tuple(links)))
