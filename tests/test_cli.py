"""The ``acs`` command line: help, list, bad names and files (exit 2, one error line), one homework end to end."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from acs import cli
from acs.robot import known_robots

REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "MPLBACKEND": "Agg"}


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = cli.main(list(argv))
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln.startswith("acs: error")]


def test_help_in_a_subprocess():
    proc = subprocess.run([sys.executable, "-m", "acs", "--help"], capture_output=True, text=True, env=ENV,
                          cwd=REPO, timeout=60)
    assert proc.returncode == 0
    assert "usage: acs" in proc.stdout and "hw1" in proc.stdout and "report" in proc.stdout
    assert "Traceback" not in proc.stderr


def test_no_command_prints_help(capsys):
    code, out, _ = run_main(capsys)
    assert code == 0 and "usage: acs" in out


def test_list_names_every_registered_experiment(capsys):
    from acs import experiments

    code, out, _ = run_main(capsys, "list")
    assert code == 0
    names = [ln.split()[0] for ln in out.splitlines() if ln.strip()]
    assert names == list(experiments.load_all())
    assert "hw1" in names


def test_unknown_homework_exits_2_listing_the_known_ones(capsys):
    code, out, err = run_main(capsys, "hw99")
    assert code == 2
    lines = error_lines(err)
    assert len(lines) == 1
    assert "'hw99'" in lines[0] and "'hw1'" in lines[0]
    assert "Traceback" not in err


def test_unknown_robot_exits_2_with_one_line_listing_the_known_names(capsys):
    code, out, err = run_main(capsys, "hw1", "--robot", "no_such_arm")
    assert code == 2
    assert err.strip().count("\n") == 0  # exactly one line
    line = err.strip()
    assert line.startswith("acs: error: unknown robot 'no_such_arm'")
    for name in known_robots():
        assert name in line


def test_missing_urdf_exits_2_naming_the_file(capsys, tmp_path):
    path = tmp_path / "missing.urdf"
    code, _, err = run_main(capsys, "hw1", "--robot", str(path))
    assert code == 2
    assert err.strip().count("\n") == 0
    assert str(path) in err and "no such URDF file" in err


@pytest.mark.parametrize("content, what", [
    ("<robot name='x'><link name='a'>", "malformed XML"),
    ("<notarobot/>", "needs <robot>"),
    ("<robot name='x'></robot>", "no <link>"),
    ("<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='floating'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "type 'floating'"),
])
def test_malformed_urdf_exits_2_naming_the_file_and_the_problem(capsys, tmp_path, content, what):
    path = tmp_path / "bad.urdf"
    path.write_text(content)
    code, _, err = run_main(capsys, "hw1", "--robot", str(path))
    assert code == 2
    assert err.strip().count("\n") == 0
    assert str(path) in err and what in err
    assert "Traceback" not in err


def test_wrong_size_q_exits_2_naming_the_argument(capsys):
    code, _, err = run_main(capsys, "hw1", "--robot", "rrr", "--q", "0.1", "0.2")
    assert code == 2
    assert err.strip() == "acs: error: --q: expected shape (3,), got (2,)"


def test_non_finite_q_exits_2(capsys):
    code, _, err = run_main(capsys, "hw1", "--robot", "rrr", "--q", "0", "nan", "0")
    assert code == 2 and "--q" in err and "not finite" in err


def acs_command() -> list[str]:
    """The installed ``acs`` console script next to this Python, else ``python -m acs``."""
    script = Path(sys.executable).parent / "acs"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "acs"]


def test_hw1_rrr_end_to_end_in_a_subprocess():
    proc = subprocess.run([*acs_command(), "hw1", "--robot", "rrr"], capture_output=True, text=True,
                          env=ENV, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert out.startswith("== hw1 (rrr)")
    for piece in ("DH table", "H_4^0 =", "forward kinematics", "4 solution(s) within the joint limits",
                  "geometric Jacobian", "analytical Jacobian"):
        assert piece in out
    assert "Traceback" not in proc.stderr


def test_hw1_script_and_json_in_a_subprocess():
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "hw01_kinematics.py"), "--robot", "rpr", "--json"],
                          capture_output=True, text=True, env=ENV, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    assert payload["experiment"] == "hw1" and payload["robot"] == "rpr"
    assert payload["metrics"]["status"] == "ok"
    assert len(payload["metrics"]["ik"]["solutions"]) == 2


def test_version_is_the_package_version(capsys):
    import acs
    from acs.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"acs {acs.__version__}"


def test_package_version_matches_the_installed_metadata():
    from importlib.metadata import packages_distributions, version

    import acs

    dists = set(packages_distributions()["acs"])  # the distribution(s) installing the package acs (a checkout's
    assert dists and {version(d) for d in dists} == {acs.__version__}  # egg-info beside an installed one)
