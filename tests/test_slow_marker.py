"""tests/conftest.py fails an unmarked test that uses more CPU time than the slow limit, and only that.

An inner pytest run in a temporary folder with this suite's conftest and a limit of 0.1 s
(``ACS_SLOW_LIMIT``; the check allows ``SLOW_MARGIN`` = 1.5× it): tests that burn 0.25 s of CPU
in the process or in a child fail unless marked slow; a test that sleeps 0.3 s (wall time, no CPU)
passes, so a loaded machine alone cannot fail a test.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

INNER = '''
import subprocess, sys, time

import pytest

BURN = "import time\\nt = time.process_time()\\nwhile time.process_time() - t < 0.25: pass"


def burn():
    exec(BURN)


def test_burns_unmarked():
    burn()


@pytest.mark.slow
def test_burns_marked():
    burn()


def test_sleeps():
    time.sleep(0.3)


def test_child_burns():
    subprocess.run([sys.executable, "-c", BURN], check=True, timeout=30)


def test_quick():
    assert 1 + 1 == 2
'''


@pytest.mark.slow  # ~3 s of CPU time
def test_unmarked_tests_over_the_cpu_limit_fail(tmp_path: Path) -> None:
    shutil.copy(HERE / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_inner.py").write_text(INNER, encoding="utf-8")
    env = {**os.environ, "ACS_SLOW_LIMIT": "0.1", "PYTHONPATH": str(HERE.parent)}
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                           "-rA", "-W", "ignore::pytest.PytestUnknownMarkWarning", "test_inner.py"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    out = proc.stdout
    outcomes = {name: result for result, name in re.findall(r"^(PASSED|FAILED) test_inner\.py::(\w+)", out,
                                                             flags=re.M)}
    assert outcomes == {"test_burns_unmarked": "FAILED", "test_burns_marked": "PASSED", "test_sleeps": "PASSED",
                        "test_child_burns": "FAILED", "test_quick": "PASSED"}, out
    assert proc.returncode == 1, out
    m = re.search(r"test_inner\.py::test_burns_unmarked took (\d+\.\d) s of CPU time \(setup and call\) without "
                  r"@pytest\.mark\.slow", out)
    assert m is not None and 0.25 <= float(m.group(1)) < 2.0, out
