"""The user's own arm and law on the command line: ``--lock joint=value`` on the homeworks, ``acs linear``
and ``acs sweep``; ``--controller FILE.py:NAME`` (or ``module:NAME``) with ``--param`` on hw6, hw7, ``acs
linear hw6|hw7`` and ``acs sweep hw6|hw7`` (:mod:`acs.user_law`); and docs/own_law.md, whose commands
and code are run here."""
from __future__ import annotations

import json
import re
import shlex
import textwrap
from pathlib import Path

import numpy as np
import pytest

import acs
from acs import dynamics as dyn
from acs.cli import main
from acs.control import joint as jc
from acs.experiments.scenarios import HW6_TARGETS

ROOT = Path(__file__).resolve().parents[1]
LAW = ROOT / "docs" / "examples" / "computed_torque.py"
RRR_URDF = ROOT / "acs" / "urdf" / "rrr.urdf"
CT = f"{LAW}:ComputedTorque"


def _panda_urdf() -> Path:
    path = acs.robot.example_robot_data_dir() / "panda_description/urdf/panda.urdf"
    if not path.is_file():
        pytest.skip("example-robot-data's Panda is not installed")
    return path


def _json(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    """``acs ARGV --json`` in this process: exit 0 and its JSON."""
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def _one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """``acs ARGV`` refused: exit 2 and one line on stderr (no traceback)."""
    code = main(argv)
    _, err = capsys.readouterr()
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acs: error: "), err
    return lines[0]


# ------------------------------------------------------------------------------ --lock


@pytest.mark.slow
def test_lock_gives_the_reduced_model_on_the_homework(capsys):
    """hw3 on the Panda's URDF with panda_joint7 locked at 0.3 rad: a 6-joint model whose printed B(q)
    is acs.load(path, lock=...)'s (1e-12) — and not the model locked at 0 (the value is used)."""
    path = _panda_urdf()
    d = _json(["hw3", "--robot", str(path), "--lock", "panda_joint7=0.3", "--quick", "--no-plots"], capsys)
    B = np.array(d["metrics"]["B"])
    q = np.array(d["metrics"]["q"])
    assert B.shape == (6, 6) and q.shape == (6,)
    with pytest.warns(UserWarning, match="panda_finger_joint1"):
        locked = acs.load(path, lock={"panda_joint7": 0.3})
        at_zero = acs.load(path, lock={"panda_joint7": 0.0})
    np.testing.assert_allclose(B, dyn.mass_matrix(locked, q), rtol=0, atol=1e-12)
    assert np.max(np.abs(B - dyn.mass_matrix(at_zero, q))) > 1e-4


@pytest.mark.parametrize("argv, needle", [
    (["hw3", "--lock", "panda_jointX=0"], "unknown joint to lock 'panda_jointX'"),
    (["hw3", "--lock", "panda_joint7"], "--lock: expected NAME=VALUE, got 'panda_joint7'"),
    (["hw3", "--lock", "panda_joint7=abc"], "--lock panda_joint7=abc: the value is not a number"),
    (["hw3", "--lock", "panda_joint7=9"], "lock['panda_joint7']: 9 is outside the joint's limits"),
    (["linear", "hw7", "--lock", "panda_jointX=0"], "unknown joint to lock 'panda_jointX'"),
    (["sweep", "hw7", "--workers", "0", "--lock", "panda_jointX=0"], "unknown joint to lock 'panda_jointX'"),
])
def test_a_bad_lock_is_one_line_exit_2(argv, needle, capsys):
    line = _one_line_error([*argv, "--robot", str(_panda_urdf()), "--no-plots"], capsys)
    assert needle in line


def test_lock_on_a_named_arm_is_refused(capsys):
    assert "not in the named arm 'rrr'" in _one_line_error(["hw7", "--robot", "rrr", "--lock", "j1=0"], capsys)


@pytest.mark.slow
def test_lock_reaches_the_sweep_and_the_linear_analysis(tmp_path, capsys):
    """acs sweep hw7 and acs linear hw7 on the Panda with a wrist joint locked: 6 joints (e_J1..e_J6,
    no e_J7; 12 poles, at −ωn = −10 for the exact inverse dynamics, 1e-6)."""
    path = _panda_urdf()
    out = tmp_path / "sweep"
    assert main(["sweep", "hw7", "--robot", str(path), "--lock", "panda_joint7=0.3", "--grid", "wn=5,10",
                 "--workers", "0", "--quick", "--no-plots", "--out", str(out)]) == 0
    header = (out / "samples.csv").read_text().splitlines()[0].split(",")
    assert "e_J6" in header and "e_J7" not in header
    capsys.readouterr()
    d = _json(["linear", "hw7", "--robot", str(path), "--lock", "panda_joint7=0.3", "--no-plots"], capsys)
    poles = np.array(d["metrics"]["nominal"]["poles"])
    assert poles.shape == (12, 2)
    np.testing.assert_allclose(poles[:, 0], -10.0, atol=1e-6)


# ------------------------------------------------------------------------------ --controller


@pytest.mark.slow
def test_the_computed_torque_law_rests_where_the_courses_inverse_dynamics_does(capsys):
    """hw7 on the RRR's URDF by path with docs/examples' computed-torque law: its simulated run equals the
    course's InverseDynamics on the same loop (final error to 1e-9, peak torque to 1e-6 relative) — the
    same law written in 20 lines through pin.rnea — and both equal the sampled double integrator (to RK4's
    error, 1e-8 on the 0.8 rad step)."""
    d = _json(["hw7", "--robot", str(RRR_URDF), "--controller", CT, "--quick", "--no-plots"], capsys)
    m = d["metrics"]
    assert d["status"] == "ok" and m["controller"] == CT
    assert m["user_params"] == {"wn": 10.0, "zeta": 1.0, "viscous": 1.0, "coulomb": 0.0}
    np.testing.assert_allclose(m["error_user"], m["error_nominal"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(m["peak_tau_user"], m["peak_tau_nominal"], rtol=1e-6)
    q_d = np.array(HW6_TARGETS["rrr"])
    kp, kd = jc.critically_damped_gains(np.full(3, 10.0), 1.0)
    t = np.arange(round(2.0 / 2e-3) + 1) * 2e-3  # hw7 --quick: 2 s at 2 ms
    e_zoh = jc.zoh_double_integrator(t, q_d - acs.load("rrr").home(), np.zeros(3), kp, kd, 2e-3)[-1]
    np.testing.assert_allclose(m["error_user"], e_zoh, rtol=0, atol=1e-8)  # RK4's error on a 0.8 rad step


@pytest.mark.slow
def test_a_function_law_with_params_rests_at_the_pd_offset(tmp_path, capsys):
    """A plain function f(t, state, ref, *, kp, kd) given as module:NAME on hw6, --param kp=10000: a PD without
    g rests where Kp e = g(q_d − e) (the Newton solution of acs.control.joint, 1e-6; kp = 1e4, kd = 1e3 settle
    within hw6's quick 9 s after the step)."""
    (tmp_path / "my_pd.py").write_text(textwrap.dedent("""
        def pd(t, state, ref, *, kp=100.0, kd=30.0):
            return kp * (ref.q - state.q) + kd * (ref.v - state.v)
    """))
    import sys

    sys.path.insert(0, str(tmp_path))
    try:
        d = _json(["hw6", "--robot", "rrr", "--controller", "my_pd:pd", "--param", "kp=10000", "--param",
                   "kd=1000", "--quick", "--no-plots"], capsys)
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("my_pd", None)
    m = d["metrics"]
    assert m["user_params"] == {"kp": 10000.0, "kd": 1000.0}
    robot = acs.load("rrr")
    e = jc.pd_steady_state_error(robot, np.full(3, 10000.0), np.array(HW6_TARGETS["rrr"]))
    np.testing.assert_allclose(m["error_user"], e, rtol=0, atol=1e-6)
    assert np.max(np.abs(e)) > 1e-2  # the offset is there: a law without g leaves one


@pytest.mark.parametrize("experiment", ["hw6", "hw7"])
def test_the_linearization_of_the_users_law_has_its_double_poles(experiment, capsys):
    """acs linear hw6|hw7 with the computed-torque law at ωn = 5 (--param): 6 poles at −5, by central
    differences (a double pole splits as the square root of their error: 1e-3 each; their mean, the
    trace, to 1e-6); hw7's exact inverse dynamics beside it keeps its −10."""
    d = _json(["linear", experiment, "--robot", str(RRR_URDF), "--controller", CT, "--param", "wn=5",
               "--no-plots"], capsys)
    user = d["metrics"]["user"]
    assert user["controller_derivative"].startswith("central")
    p = np.array(user["poles"])
    assert p.shape == (6, 2)
    np.testing.assert_allclose(p[:, 0], -5.0, atol=1e-3)
    np.testing.assert_allclose(p[:, 1], 0.0, atol=1e-3)
    assert abs(p[:, 0].mean() + 5.0) < 1e-6
    if experiment == "hw7":
        np.testing.assert_allclose(np.array(d["metrics"]["nominal"]["poles"])[:, 0], -10.0, atol=1e-9)


@pytest.mark.slow
def test_the_sweep_of_the_users_law_is_the_courses_sweep(tmp_path):
    """acs sweep hw7 --controller over ωn: the law's parameters are the table's columns, and each final
    error, settling time and peak torque is the course's sweep's (its batched InverseDynamics) at that ωn
    (1e-9 absolute; the law runs as a BatchLoop of single runs)."""
    rows = {}
    for key, extra in (("user", ["--controller", CT]), ("course", [])):
        out = tmp_path / key
        assert main(["sweep", "hw7", "--robot", str(RRR_URDF), *extra, "--grid", "wn=2,3", "--workers", "0",
                     "--quick", "--no-plots", "--out", str(out)]) == 0
        lines = (out / "samples.csv").read_text().splitlines()
        head = lines[0].split(",")
        rows[key] = [dict(zip(head, ln.split(","))) for ln in lines[1:]]
        if key == "user":
            assert head[:5] == ["sample", "wn", "zeta", "viscous", "coulomb"]
    assert [r["wn"] for r in rows["user"]] == [r["wn"] for r in rows["course"]] == ["2.0", "3.0"]
    for u, c in zip(rows["user"], rows["course"]):
        for col in ("e_J1", "e_J2", "e_J3", "settling_time", "peak_torque"):
            assert abs(float(u[col]) - float(c[col])) <= 1e-9 * max(1.0, abs(float(c[col]))), (col, u[col], c[col])
        assert abs(float(u["e_J2"])) > 1e-5  # ωn = 2, 3 leave an error at 4 s: the columns say something


BAD_LAWS = {
    "syntax": ("class Law(:\n    pass\n", "Law", "line 1: syntax error"),
    "missing": ("class Other:\n    def __init__(self, robot):\n        pass\n"
                "    def __call__(self, t, state, ref):\n        return state.q\n", "Law", "no 'Law' in"),
    "signature": ("def Law(t, state):\n    return state.q\n", "Law", "a function law is called as f(t, state, ref)"),
    "shape": ("import numpy as np\ndef Law(t, state, ref):\n    return np.zeros(2)\n", "Law",
              "returned shape (2,) at t = 0 s; expected (3,)"),
    "nan": ("import numpy as np\ndef Law(t, state, ref):\n    return np.full(3, np.nan)\n", "Law",
            "returned a torque that is not finite at t = 0 s"),
    "late_nan": ("import numpy as np\ndef Law(t, state, ref):\n    return np.full(3, np.nan if t > 0.5 else 0.0)\n",
                 "Law", "returned a torque that is not finite at t = 0.5"),
    "raises": ("def Law(t, state, ref):\n    raise RuntimeError('boom')\n", "Law",
               "the law raised RuntimeError at t = 0 s: boom"),
    "init": ("class Law:\n    def __init__(self, robot, kp=1.0):\n        raise ValueError('no kp')\n"
             "    def __call__(self, t, state, ref):\n        return state.q\n", "Law",
             "Law(robot, kp=1.0) raised ValueError: no kp"),
    "no_default": ("class Law:\n    def __init__(self, robot, kp):\n        pass\n"
                   "    def __call__(self, t, state, ref):\n        return state.q\n", "Law",
                   "argument 'kp' of Law has no default"),
    "not_callable": ("Law = 3\n", "Law", "Law is a int, not a class or a function"),
    "no_call": ("class Law:\n    def __init__(self, robot):\n        pass\n", "Law", "class Law has no __call__"),
    "import_error": ("import no_such_module_here\n", "Law", "running the file raised ModuleNotFoundError"),
}


@pytest.mark.parametrize("case", sorted(BAD_LAWS))
def test_errors_in_the_users_file_are_one_line_naming_it(case, tmp_path, capsys):
    """Each defect of the user's file: exit 2, one line with the file's name and the problem."""
    text, name, needle = BAD_LAWS[case]
    path = tmp_path / f"law_{case}.py"
    path.write_text(text)
    line = _one_line_error(["hw7", "--robot", "rrr", "--controller", f"{path}:{name}", "--quick", "--no-plots"],
                           capsys)
    assert str(path) in line and needle in line, line


@pytest.mark.parametrize("argv, needle", [
    (["hw7", "--controller", "nowhere.py:Law"], "nowhere.py: no such file"),
    (["hw7", "--controller", "Law"], "expected FILE.py:NAME or module:NAME"),
    (["hw7", "--controller", "no_such_module_xyz:Law"], "cannot import the module"),
    (["hw7", "--controller", CT, "--param", "kq=3"],
     "has no parameter 'kq' (its parameters: wn, zeta, viscous, coulomb)"),
    (["hw7", "--controller", CT, "--param", "wn=fast"], "--param wn: 'fast' is not a float"),
    (["hw7", "--controller", CT, "--param", "wn"], "--param: expected NAME=VALUE"),
    (["hw7", "--param", "wn=3"], "--param: sets a parameter of --controller's law"),
    (["linear", "hw9", "--controller", CT], "acs linear takes your law on hw6, hw7, not on hw9"),
])
def test_bad_controller_options_are_one_line(argv, needle, capsys):
    line = _one_line_error([*argv, "--robot", "rrr", "--no-plots"], capsys)
    assert needle in line, line


def test_controller_is_not_an_option_of_a_homework_without_loops(capsys):
    """hw3 runs no closed loop: --controller is an unknown option there (argparse's one line, exit 2)."""
    with pytest.raises(SystemExit) as exc:
        main(["hw3", "--controller", CT])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "unrecognized arguments: --controller" in err and len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------------------ docs/own_law.md

PAGE = ROOT / "docs" / "own_law.md"


def _blocks(lang: str) -> list[str]:
    return [m[1] for m in re.finditer(rf"```{lang}\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)]


def test_the_page_shows_the_shipped_law_file():
    """The page's law is docs/examples/computed_torque.py, verbatim (what the commands below run)."""
    assert _blocks("python")[0] == LAW.read_text(encoding="utf-8")


@pytest.mark.slow
def test_the_pages_commands_run(monkeypatch, capsys, tmp_path):
    """Every ``acs …`` line of the page's bash blocks runs from the repository's root with exit 0 (its
    ``--out`` folder moved under the test's temporary folder)."""
    monkeypatch.chdir(ROOT)
    lines = [ln for b in _blocks("bash") for ln in b.splitlines() if ln.startswith("acs ")]
    assert len(lines) >= 4
    for ln in lines:
        argv = shlex.split(ln.split("#", 1)[0])[1:]
        argv = [str(tmp_path / a) if i and argv[i - 1] == "--out" else a for i, a in enumerate(argv)]
        assert main([*argv, "--no-plots"]) == 0, (ln, capsys.readouterr().err)
        capsys.readouterr()


@pytest.mark.slow
def test_the_pages_python_runs(monkeypatch):
    """The page's library block (the sweep over ωn through acs.loop) runs and its check holds."""
    monkeypatch.chdir(ROOT)
    for code in _blocks("python")[1:]:
        exec(compile(code, str(PAGE), "exec"), {})  # noqa: S102 - the docs' own code
