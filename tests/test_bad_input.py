"""Bad input anywhere on the ``acs`` command line: one clear error line and exit 2 (or a warning and a safe
fallback), never a traceback, an internal error, a hang or NaN in the output.

Each row is (argv, expected exit code, a substring the message must contain). The argv runs in-process
through :func:`acs.cli.main` with ``--quick --no-plots --out <tmp>`` added (``--no-plots`` is left out when
the row picks its own ``--out``, so the figures are really written there). For exit code 0 the substring
must appear in a ``warning:`` line of stderr (or, if it starts with ``stdout:``, in stdout).
"""
from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

from acs import cli

LINK = ('<link name="{name}"><inertial><mass value="1"/><origin xyz="0.5 0 0"/>'
        '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>')
REV = ('<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>'
       '<limit lower="-3" upper="3" effort="100" velocity="2"/></joint>')

URDFS = {
    "broken.urdf": '<robot name="broken"><link name="a"></robot',
    "notxml.urdf": "hello world\n",
    "empty.urdf": '<?xml version="1.0"?><robot name="empty"></robot>',
    "onelink.urdf": '<?xml version="1.0"?><robot name="onelink"><link name="base"/></robot>',
    "branch.urdf": ('<?xml version="1.0"?><robot name="branch"><link name="base"/>' + LINK.format(name="a")
                    + LINK.format(name="b") + REV.format(name="j1", parent="base", child="a")
                    + REV.format(name="j2", parent="base", child="b") + "</robot>"),
    "floating.urdf": ('<?xml version="1.0"?><robot name="floating"><link name="base"/>' + LINK.format(name="a")
                      + '<joint name="j1" type="floating"><parent link="base"/><child link="a"/></joint></robot>'),
    "nomass.urdf": ('<?xml version="1.0"?><robot name="nomass"><link name="base"/><link name="a"/>'
                    + REV.format(name="j1", parent="base", child="a") + "</robot>"),
    # issue 9 §9/§13: the probe's URDFs, each refused with its own message (masses said "move no mass")
    **{f"mass_{tag}.urdf": ('<?xml version="1.0"?><robot name="m"><link name="base"/>'
                            + LINK.format(name="a").replace('<mass value="1"/>', f'<mass value="{value}"/>')
                            + REV.format(name="j1", parent="base", child="a") + "</robot>")
       for tag, value in (("heavy", "heavy"), ("nan", "nan"), ("negative", "-1"))},
    "inertia_nan.urdf": ('<?xml version="1.0"?><robot name="i"><link name="base"/>'
                         + LINK.format(name="a").replace('iyy="0.1"', 'iyy="nan"')
                         + REV.format(name="j1", parent="base", child="a") + "</robot>"),
    "inertia_negative.urdf": ('<?xml version="1.0"?><robot name="i"><link name="base"/>'
                              + LINK.format(name="a").replace('ixx="0.1"', 'ixx="-0.5"')
                              + REV.format(name="j1", parent="base", child="a") + "</robot>"),
    "limits.urdf": ('<?xml version="1.0"?><robot name="l"><link name="base"/>' + LINK.format(name="a")
                    + REV.format(name="j1", parent="base", child="a").replace('lower="-3" upper="3"',
                                                                             'lower="3" upper="-3"') + "</robot>"),
    "mimic.urdf": ('<?xml version="1.0"?><robot name="mm"><link name="base"/>' + LINK.format(name="a")
                   + LINK.format(name="b") + REV.format(name="j1", parent="base", child="a")
                   + REV.format(name="j2", parent="a", child="b").replace("</joint>", '<mimic joint="j1"/></joint>')
                   + "</robot>"),
    "chain70.urdf": ('<?xml version="1.0"?><robot name="long"><link name="base"/>'
                     + "".join(LINK.format(name=f"l{i}") for i in range(70))
                     + "".join(REV.format(name=f"j{i}", parent="base" if i == 0 else f"l{i - 1}", child=f"l{i}")
                               for i in range(70)) + "</robot>"),
    "continuous.urdf": ('<?xml version="1.0"?><robot name="cont"><link name="base"/>' + LINK.format(name="a")
                        + LINK.format(name="b")
                        + REV.format(name="j1", parent="base", child="a").replace(
                            'type="revolute"', 'type="continuous"')
                        + REV.format(name="j2", parent="a", child="b").replace(
                            '<axis xyz="0 0 1"/>', '<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>') + "</robot>"),
}

CASES = [
    # --- robots and URDF files
    (["hw1", "--robot", "nosuch"], 2, "unknown robot 'nosuch'"),
    (["hw3", "--robot", "{tmp}/missing.urdf"], 2, "no such URDF file"),
    (["hw1", "--robot", "{tmp}"], 2, "no such URDF file"),
    (["hw4", "--robot", "{tmp}/broken.urdf"], 2, "malformed XML"),
    (["hw6", "--robot", "{tmp}/notxml.urdf"], 2, "malformed XML"),
    (["hw5", "--robot", "{tmp}/empty.urdf"], 2, "has no <link>"),
    (["hw7", "--robot", "{tmp}/onelink.urdf"], 2, "no movable joint"),
    (["hw9", "--robot", "{tmp}/branch.urdf"], 2, "branches off"),
    (["hw11", "--robot", "{tmp}/floating.urdf"], 2, "type 'floating'"),
    (["hw3", "--robot", "{tmp}/nomass.urdf"], 2, "move no mass"),  # was NaN tables + "B is not positive definite"
    (["hw5", "--robot", "{tmp}/nomass.urdf"], 2, "move no mass"),  # was an internal LinAlgError
    (["ident", "--robot", "{tmp}/nomass.urdf"], 2, "move no mass"),
    (["hw3", "--robot", "{tmp}/mass_heavy.urdf"], 2, "link 'a': mass = 'heavy' is not a number"),
    (["hw3", "--robot", "{tmp}/mass_nan.urdf"], 2, "link 'a': mass = 'nan' is not finite"),
    (["hw3", "--robot", "{tmp}/mass_negative.urdf"], 2, "link 'a': mass = -1 kg is negative"),
    (["hw4", "--robot", "{tmp}/inertia_nan.urdf"], 2, "link 'a': inertia iyy = 'nan' is not finite"),  # was "agrees"
    (["hw6", "--robot", "{tmp}/inertia_negative.urdf"], 2, "link 'a': the inertia is not positive semi-definite"),
    (["hw1", "--robot", "{tmp}/limits.urdf"], 2, "joint 'j1': lower limit 3 > upper limit -3"),
    (["hw1", "--robot", "{tmp}/mimic.urdf"], 2, "mimic joints are not supported"),
    (["hw1", "--robot", "{tmp}/chain70.urdf"], 2, "70 moving joints; acs handles at most 64"),
    (["hw3", "--robot", "{tmp}/continuous.urdf"], 0, "stdout:== hw3 (cont)"),  # was "JointModelRUBY has nq=2"
    (["hw1", "--robot", "{tmp}/continuous.urdf", "--q", "7", "0.5", "--animate"], 0, "stdout:pose.html"),
    (["hw1", "--robot", ""], 2, "argument --robot: must not be empty"),  # was a silent run of rrr
    (["hw1", "--robot", " "], 2, "argument --robot: must not be empty"),
    (["hw1", "--out", ""], 2, "argument --out: must not be empty"),  # was a run into the current folder
    (["report", "--out", ""], 2, "argument --out: must not be empty"),
    (["hw1", "--live", "--host", "every.where"], 2, "--host: expected an IP address"),
    (["hw1", "--host", "0.0.0.0"], 0, "--host is used only with --live; ignored"),
    # --- robots an experiment does not apply to
    (["hw13", "--robot", "link1"], 2, "at least 3 joints"),
    (["hw9", "--robot", "link1"], 2, "at least 3 joints"),
    (["seed001_joint", "--robot", "ur5"], 2, "3-DoF RPR arm, ur5 has 6 joints"),  # was "amplitude: expected (6,)"
    (["seed001_joint", "--robot", "link1"], 2, "3-DoF RPR arm, link1 has 1 joints"),
    (["seed002_ijc", "--robot", "rrr"], 2, "6-DoF IRB1600, rrr has 3 joints"),
    (["seed002_jsid", "--robot", "panda"], 2, "6-DoF IRB1600, panda has 7 joints"),
    (["seed002_ts_pd", "--robot", "ur5"], 2, "use --robot irb1600"),
    (["seed002_motor_damping", "--robot", "panda"], 2, "use --robot irb1600"),
    (["seed002_ts_equivalence", "--robot", "panda"], 2, "square J_A"),
    (["seed002_ts_equivalence", "--robot", "rrr", "--samples", "3"], 0, "stdout:max rel. diff"),  # was "J_A singular"
    (["hw6", "--robot", "panda"], 0, "no steady-state prediction for the PD without g"),  # was exit 2 on defaults
    # --- --q
    (["hw1", "--q", "1", "2"], 2, "--q: expected shape (3,), got (2,)"),
    (["hw3", "--q", "nan", "0", "0"], 2, "--q: entries [0] are not finite"),
    (["hw5", "--q", "0", "inf", "0"], 2, "--q: entries [1] are not finite"),
    (["seed002_ts_pd", "--q", "nan"], 2, "--q: entries [0] are not finite"),  # was silently ignored
    (["seed001_joint", "--q", "1", "2", "3", "4"], 2, "q_d: expected shape (3,), got (4,)"),
    # a revolute joint is judged modulo 2π (the RRR's ±π holds every angle); the RPR's prismatic J2 is not
    (["hw4", "--robot", "rpr", "--q", "0", "100", "0"], 0, "--q[1] = 100.0000 is outside joint 2's limits"),
    (["seed002_ts_equivalence", "--q", "1", "--samples", "1"], 0, "--q is not used by seed002_ts_equivalence"),
    # --- the experiments' own flags
    (["hw2", "--v", "1", "2"], 2, "--v: expected shape (3,), got (2,)"),
    (["hw4", "--a", "nan", "1", "1"], 2, "--a: must be finite, got nan"),  # the scaffold validates the flag
    (["ident", "--noise", "-1"], 2, "--noise: must be zero or positive [N m], got -1"),
    (["ident", "--samples", "0"], 2, "--samples: must be at least 20, got 0"),
    (["ident", "--duration", "nan"], 2, "--duration: must be finite, got nan"),
    (["ident", "--seed", "-1"], 2, "--seed: must be zero or positive, got -1"),  # was an internal ValueError
    (["hw6", "--wn", "0"], 2, "--wn: must be positive [rad/s], got 0"),
    (["hw6", "--kp", "-1"], 2, "kp: gains must be non-negative"),
    (["hw6", "--kp", "1", "2"], 2, "kp: expected a scalar or shape (3,), got (2,)"),
    (["hw6", "--kd", "nan"], 2, "--kd: must be finite, got nan"),
    (["hw6", "--noise", "-1"], 2, "--noise: must be zero or positive [rad], got -1"),
    (["hw7", "--zeta", "-1"], 2, "--zeta: must be zero or positive, got -1"),
    (["hw7", "--wn", "nan"], 2, "--wn: must be finite, got nan"),
    (["seed001_joint", "--wn", "-1"], 2, "--wn: must be positive [rad/s], got -1"),
    (["hw9", "--t-final", "0"], 2, "--t-final: must be positive [s], got 0"),  # the config's option()
    (["hw10", "--t-final", "0.0013"], 2, "not a whole number of control periods"),
    (["seed001_os_pd", "--t-final", "nan"], 2, "--t-final: must be finite, got nan"),
    (["hw9", "--t-final", "1e6"], 2, "more than 1000000 integration steps"),  # was a hang
    (["seed002_ts_pd", "--t-final", "1e7"], 2, "more than 1000000 integration steps"),  # was a MemoryError
    (["hw9", "--target", "10", "10", "10"], 2, "is not reachable by rrr"),
    (["hw10", "--target", "1", "2"], 2, "--target: expected 3 numbers"),
    (["hw9", "--robot", "irb1600", "--target", "1", "2", "3"], 2,
     "expected 6 numbers (x, y, z, phi, theta, psi), got 3"),
    (["hw12", "--q", "0", "0", "0"], 2, "the free-space step from q0 = [0.0, 0.0, 0.0] failed"),  # was internal error
    (["hw10", "--q", "0", "0", "0"], 2, "the set-point run from q0 = [0.0, 0.0, 0.0] failed"),  # was internal error
    (["hw10", "--robot", "ur5", "--q", "0", "0", "0", "0", "0", "0"], 2, "the set-point run from q0"),
    (["hw9", "--target", "nan", "0", "0"], 2, "--target: must be finite"),
    (["hw10", "--task", "pose"], 2, "cannot control them all"),
    (["seed002_ts_equivalence", "--samples", "0"], 2, "--samples: must be at least 1, got 0"),
    (["seed002_ts_equivalence", "--samples", "100000000"], 2, "--samples: must be at most 100000"),
    (["ident", "--samples", "100000000"], 2, "--samples: must be at most 100000, got 1e+08"),
    (["seed002_ts_pd", "--t-final", "0.0013"], 2, "not a whole number of control periods"),
    (["seed002_motor_damping", "--alphas", "-1"], 2, "--alphas: must be zero or positive [1/s], got -1"),
    (["seed002_motor_damping", "--t-final", "0"], 2, "--t-final: must be positive [s], got 0"),
    (["hw11", "--ke", "-1"], 2, "--ke: must be zero or positive [N/m], got -1"),
    (["hw12", "--ke", "nan"], 2, "--ke: must be finite, got nan"),
    (["hw13", "--ke", "-1"], 2, "--ke: must be zero or positive [N/m], got -1"),
    (["hw14", "--ke", "inf"], 2, "--ke: must be finite, got inf"),
    (["hw11", "--ke", "1e12"], 2, "more than 200"),  # was an hours-long run (~6000 substeps)
    (["hw13", "--ke", "1e12"], 2, "more than 200"),
    (["hw11", "--damping", "1e6"], 2, "lower the stiffness or the damping"),
    (["hw12", "--substeps", "0"], 2, "--substeps: must be at least 1, got 0"),
    (["hw14", "--substeps", "100000"], 2, "--substeps: must be at most 200, got 100000"),
    (["hw11", "--damping", "-1"], 2, "--damping: must be zero or positive [N s/m], got -1"),
    (["hw12", "--rest", "nan"], 2, "--rest: must be finite, got nan"),
    (["hw13", "--rest", "100"], 2, "is not reachable by rrr"),
    (["hw13", "--ke", "1"], 2, "needs a penetration f_d/k_e = 100 m"),  # was a bare "acs: hw13: diverged"
    (["hw14", "--ke", "1"], 2, "needs a penetration f_d/k_e = 100 m"),
    # --- output folders that cannot be written (plots on)
    (["hw9", "--out", "{tmp}/afile/sub"], 2, "afile exists and is not a folder"),
    (["hw9", "--animate", "--out", "/proc/acs_no_such_dir"], 2, "/proc/acs_no_such_dir"),
    (["report", "--only", "nosuch"], 2, "unknown homework 'nosuch'"),
    (["report", "--only", "hw1", "--out", "/proc/acs_no_such_dir"], 2, "cannot write the report"),
    # --- usage errors
    (["nosuchcmd"], 2, "invalid choice: 'nosuchcmd'"),
    (["hw6", "--kp", "abc"], 2, "invalid float value: 'abc'"),
    (["hw1", "--bogus"], 2, "unrecognized arguments: --bogus"),
]


@pytest.fixture(scope="module")
def urdf_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bad_urdf")
    for name, text in URDFS.items():
        (d / name).write_text(text)
    (d / "afile").write_text("a file, not a folder\n")
    return d


def _argv(row: list[str], tmp: Path, out: Path) -> list[str]:
    argv = [a.replace("{tmp}", str(tmp)) for a in row]
    own_out = "--out" in argv
    if argv[0] == "report":
        argv += ["--quick", "--no-animate"]
    else:
        argv += ["--quick"] + ([] if own_out else ["--no-plots"])
    if not own_out:
        argv += ["--out", str(out)]
    return argv


@pytest.mark.parametrize("row, code, needle", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_input(row, code, needle, urdf_dir, tmp_path, capsys):
    argv = _argv(row, urdf_dir, tmp_path / "out")
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        try:
            got = cli.main(argv)
        except SystemExit as exc:  # argparse's usage errors go through parser.exit
            got = int(exc.code)
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    problems = [ln for ln in lines if not ln.startswith("warning:")]
    assert "Traceback" not in cap.err and "internal error" not in cap.err, cap.err
    assert not re.search(r"\bnan\b", cap.out, re.IGNORECASE), cap.out
    assert got == code, cap.err
    if code == 2:
        assert len(problems) == 1, cap.err
        assert problems[0].startswith("acs: error: ") and needle in problems[0], problems[0]
    else:
        assert problems == [], cap.err
        if needle.startswith("stdout:"):
            assert needle[len("stdout:"):] in cap.out
        else:
            assert any(ln.startswith("warning:") and needle in ln for ln in lines), cap.err
