"""A non-editable install works from any folder: the wheel carries the URDFs, the reports' numbers
and py.typed, and an installed acs runs a homework and loads the UR5 from another directory.

The wheel is built from this tree (``pip wheel --no-deps``) and installed without dependencies into
a fresh venv that borrows this environment's site-packages for Pinocchio & co. (``.pth`` lines:
those packages are imported from there, but acs itself comes from the wheel, which the test checks).
"""
from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

import acs
from acs import dynamics

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (whl,) = out.glob("acs_manipulators-*.whl")
    return whl


def test_wheel_contains_the_package_data(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for arm in ("rrr", "rpr", "irb1600", "link1"):
        assert f"acs/urdf/{arm}.urdf" in names
        # the shipped file is the committed one, byte for byte
        shipped = (ROOT / "acs" / "urdf" / f"{arm}.urdf").read_bytes()
        assert zipfile.ZipFile(wheel).read(f"acs/urdf/{arm}.urdf") == shipped
    assert "acs/data/published.json" in names and "acs/py.typed" in names
    assert any(n.endswith("licenses/LICENSE") for n in names)


def test_installed_wheel_runs_from_another_folder(wheel: Path, tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    # dependencies from this environment (appended to sys.path, after the venv's own site-packages)
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *site.getsitepackages()}
    # an "import" line of a .pth runs: addsitedir also processes the .pth files there (cmeel's, for Pinocchio)
    (purelib / "_acs_test_deps.pth").write_text("".join(f"import site; site.addsitedir({d!r})\n" for d in sorted(deps)))
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(purelib), str(wheel)],
                   check=True, timeout=300, capture_output=True)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "VIRTUAL_ENV"}}
    env["MPLBACKEND"] = "Agg"
    where = subprocess.run([str(py), "-c", "import acs; print(acs.__file__); r = acs.load('ur5'); print(r.nq); "
                            "print(acs.load('rrr').urdf_path)"], cwd=work, env=env, capture_output=True, text=True,
                           timeout=300)
    assert where.returncode == 0, where.stderr[-3000:]
    acs_file, nq, rrr_urdf = where.stdout.split()
    assert Path(acs_file).is_relative_to(purelib), f"acs was imported from {acs_file}, not the wheel"
    assert nq == "6" and Path(rrr_urdf).is_relative_to(purelib)
    hw3 = subprocess.run([str(py), "-m", "acs", "hw3", "--robot", "rrr", "--no-plots", "--json",
                          "--out", str(work / "out")], cwd=work, env=env, capture_output=True, text=True, timeout=600)
    assert hw3.returncode == 0, hw3.stderr[-3000:]
    home = json.loads(hw3.stdout)["metrics"]["gravity_table"][0]
    # the installed command's gravity table = this tree's dynamics (seed 000 §3.3: 0, 358.75, 148.82 N m)
    expected = dynamics.gravity(acs.load("rrr"), home["q"])
    np.testing.assert_allclose(home["acs"], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(home["acs"], [0.0, 358.75, 148.82], atol=5e-3)
