"""``print(robot)``: the DH table, joints, limits and masses it prints are the model's own."""
from __future__ import annotations

import math
import re

import pytest

import acs


def _num(text: str) -> float:
    text = text.replace("−", "-")
    m = re.fullmatch(r"(-?)(\d*)π(?:/(\d+))?", text)
    if m:
        return (-1 if m.group(1) else 1) * int(m.group(2) or 1) * math.pi / int(m.group(3) or 1)
    return float(re.sub(r" ?(rad/s|m/s|rad|m)$", "", text))


@pytest.mark.parametrize("name", ["rrr", "rpr", "irb1600"])
def test_dh_rows_printed_are_the_definitions(name: str) -> None:
    robot = acs.load(name)
    lines = str(robot).splitlines()
    start = next(i for i, line in enumerate(lines) if line.split()[:2] == ["row", "joint"]) + 1
    rows = robot.definition.rows
    for row, line in zip(rows, lines[start:start + len(rows)]):
        _, kind, a, alpha, d, theta = line.split()
        assert kind == row.joint
        assert _num(a) == pytest.approx(row.a, abs=5e-4) and _num(alpha) == pytest.approx(row.alpha, abs=1e-12)
        if row.joint != "prismatic":
            assert _num(d) == pytest.approx(row.d, abs=5e-4)
        if row.joint == "revolute":
            offset = theta.split("q", 1)[1].lstrip("0123456789")
            assert (_num(offset.lstrip("+")) if offset else 0.0) == pytest.approx(row.theta, abs=1e-12)


def test_rrr_joints_limits_and_the_reports_masses(rrr) -> None:
    text = str(rrr)
    # seed 000 §2.3–2.4: links of 10 kg, 5 kg and (acs's reading, docs/robots.md) 8.2 kg; a 0.5 kg column
    masses = [float(line.split()[-1]) for line in text.splitlines()
              if line.strip().startswith("joint") and "revolute" in line]
    assert masses == [10.0, 5.0, 8.2]
    assert "total mass 23.7 kg" in text
    assert "hw13_start         (0, 1.571, −1.571)" in text


def test_limits_and_units_of_a_prismatic_joint_and_a_mesh_arm(rpr) -> None:
    line = next(line for line in str(rpr).splitlines() if "prismatic" in line and line.strip().startswith("joint"))
    name, kind, lo, lo_u, hi, hi_u, vmax, v_u, mass = line.split()
    assert (_num(lo), _num(hi), _num(vmax)) == pytest.approx((rpr.lower[1], rpr.upper[1], rpr.velocity_limit[1]),
                                                             abs=5e-4)
    assert (lo_u, hi_u, v_u) == ("m", "m", "m/s")
    panda = str(acs.load("panda"))
    assert "standard DH" not in panda and "locked joints: panda_finger_joint1 = 0" in panda
    assert len([line for line in panda.splitlines() if line.strip().startswith("panda_joint")]) == 7


def test_ik_result_and_simulation_result_reprs(rrr) -> None:
    import numpy as np

    from acs import ik, kinematics, trajectory
    from acs.control.joint import InverseDynamics
    from acs.sim import Plant, simulate

    found = ik.ik(rrr, kinematics.fk(rrr, [0.5, 0.8, -0.6])[:3, 3])
    text = repr(found)
    assert f"{len(found)} solution" in text and "best q = (" in text and f"{found.max_residual:.1e}" in text
    best = [float(x) for x in text.split("best q = (")[1].split(")")[0].split(",")]
    np.testing.assert_allclose(best, found.best, atol=5e-4 * np.abs(found.best).max())
    none = ik.ik(rrr, [100.0, 0.0, 0.0], warn=False)
    assert repr(none).startswith("IKResult(closed-form rrr, position: 0 solutions; unreachable")
    res = simulate(Plant(rrr), InverseDynamics(rrr, 100.0, 20.0), q0=np.zeros(3),
                   reference=trajectory.constant([0.5, 0.8, -0.6]), t_final=1.0, dt=1e-3, name="id")
    text = repr(res)
    assert text.startswith("Result(rrr 'id': ok, 1 s, 1001 samples × 3 joints, final |error| ")
    shown = float(text.split("final |error| ")[1].split()[0])
    assert shown == pytest.approx(np.abs(res.final_error()).max(), rel=1e-2)


def test_unknown_names_are_listed_in_natural_order() -> None:
    from acs.errors import unknown_name

    msg = str(unknown_name("experiment", "hw99", ["hw10", "hw2", "hw1", "seed002_ijc", "hw14"]))
    assert msg.endswith("known: hw1, hw2, hw10, hw14, seed002_ijc")


def test_an_empty_robot_name_is_an_error_in_the_api_too() -> None:
    from acs import experiments
    from acs.errors import InputValueError

    with pytest.raises(InputValueError, match="^robot: an empty name"):
        experiments.get("hw1").run("")
