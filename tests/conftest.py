"""Shared fixtures: one loaded robot per arm for the whole session, a seeded generator.

The robot fixtures are session-scoped: ``acs.load`` is cheap (a few ms) but a test file used to
load the same arm in every module fixture and test. A ``Robot`` is a plain dataclass around a
mutable ``pinocchio.Model``, so sharing one is safe only while nobody writes into it; the library
copies the model wherever it changes one (``Plant`` armature, ``perturbed_robot``, the batched
laws), and each fixture checks at teardown that its robot still has the model it was loaded with.
A test that needs to change a robot loads its own copy (``acs.load(name)``).
"""
from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import acs  # noqa: E402

_CPU_KEY = pytest.StashKey[float]()

#: every arm ``acs.load`` knows by name
ARMS = ("rrr", "rpr", "irb1600", "link1", "ur5", "panda")
#: the arms of the three course reports (seeds 000, 001, 002)
REPORT_ARMS = ("rrr", "rpr", "irb1600")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


def _fingerprint(robot: acs.Robot) -> tuple:
    """Everything of a robot a test could change by accident: the model's numbers and the records."""
    m = robot.model
    inertias = [(float(Y.mass), *np.asarray(Y.lever).tolist(), *np.asarray(Y.inertia).ravel().tolist())
                for Y in m.inertias]
    placements = [np.asarray(M.homogeneous).ravel().tolist() for M in m.jointPlacements]
    arrays = [np.asarray(a, dtype=float).tolist() for a in (m.lowerPositionLimit, m.upperPositionLimit,
                                                            m.velocityLimit, m.effortLimit, m.damping,
                                                            m.friction, m.armature, m.gravity.vector)]
    return (robot.name, robot.ee_frame, robot.ee_frame_id, str(robot.urdf_path), m.nq, m.nv, m.nframes,
            inertias, placements, arrays, sorted(robot.named_poses.items()), sorted(robot.locked.items()),
            list(robot.package_dirs), robot.definition)


def _shared(name: str) -> Iterator[acs.Robot]:
    robot = acs.load(name)
    before = _fingerprint(robot)
    yield robot
    assert _fingerprint(robot) == before, (
        f"a test changed the shared {name!r} robot; load a copy with acs.load({name!r}) to change one")


@pytest.fixture(scope="session")
def rrr() -> Iterator[acs.Robot]:
    """The 3-DoF RRR arm of report 000."""
    yield from _shared("rrr")


@pytest.fixture(scope="session")
def rpr() -> Iterator[acs.Robot]:
    """The RPR arm of report 001 (joint 2 prismatic)."""
    yield from _shared("rpr")


@pytest.fixture(scope="session")
def irb1600() -> Iterator[acs.Robot]:
    """The ABB IRB1600 of report 002."""
    yield from _shared("irb1600")


@pytest.fixture(scope="session")
def link1() -> Iterator[acs.Robot]:
    """The single link of the independent-joint homework."""
    yield from _shared("link1")


@pytest.fixture(scope="session")
def ur5() -> Iterator[acs.Robot]:
    """The UR5 of example-robot-data."""
    yield from _shared("ur5")


@pytest.fixture(scope="session")
def panda() -> Iterator[acs.Robot]:
    """The Panda of example-robot-data, fingers locked (7 DoF)."""
    yield from _shared("panda")


@pytest.fixture(scope="session")
def robots(rrr: acs.Robot, rpr: acs.Robot, irb1600: acs.Robot, link1: acs.Robot, ur5: acs.Robot,
           panda: acs.Robot) -> dict[str, acs.Robot]:
    """The shared robots by name (the same objects as the single fixtures)."""
    return {"rrr": rrr, "rpr": rpr, "irb1600": irb1600, "link1": link1, "ur5": ur5, "panda": panda}


@pytest.fixture(scope="session", params=REPORT_ARMS)
def report_arm(request: pytest.FixtureRequest) -> acs.Robot:
    """Each arm of the three reports in turn (test ids ``[rrr]``, ``[rpr]``, ``[irb1600]``)."""
    robot: acs.Robot = request.getfixturevalue(request.param)
    return robot


# ---------------------------------------------------------------------------- the slow marker, checked

#: a test without ``@pytest.mark.slow`` must stay below this CPU time [s] (CONTRIBUTING: "more than 5 s");
#: the environment variable ACS_SLOW_LIMIT sets another (the check's own test uses a small one)
SLOW_LIMIT = float(os.environ.get("ACS_SLOW_LIMIT", "5.0"))
#: the check fails an unmarked test only above ``SLOW_MARGIN × SLOW_LIMIT`` of CPU time: CPU time does
#: not count the waits of a loaded machine, but a busy core still runs slower (caches, clock), by up to
#: about a third on the shared 2-core machines this suite runs on
SLOW_MARGIN = 1.5


def _cpu_seconds() -> float:
    """CPU time of this process plus its finished children (the CLI subprocesses and browsers a test waits for)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Iterator[None]:
    start = _cpu_seconds()
    yield
    item.stash[_CPU_KEY] = _cpu_seconds() - start


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item: pytest.Item) -> Iterator[None]:
    start = _cpu_seconds()
    yield
    item.stash[_CPU_KEY] = item.stash.get(_CPU_KEY, 0.0) + _cpu_seconds() - start


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """Fail a passing test that is not marked ``slow`` but took more than the limit of CPU time.

    The time is the test's setup (fixtures it is the first to use included) and call, measured with
    :func:`time.process_time` in the process that runs it (an xdist worker or the main process), so
    a machine loaded by other jobs does not make it fail: only the test's own work counts.
    """
    outcome = yield
    report = outcome.get_result()
    if call.when != "call":
        return
    cpu = item.stash.get(_CPU_KEY, 0.0)
    item.user_properties.append(("cpu_seconds", round(cpu, 3)))  # in --junitxml, to find the slow ones
    slow = item.get_closest_marker("slow") is not None
    log = os.environ.get("ACS_TEST_CPU_LOG")  # or a line per test in this file, as the tests finish
    if log:
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{cpu:.3f} {'slow' if slow else '-'} {item.nodeid}\n")
    if report.passed and not slow and cpu > SLOW_MARGIN * SLOW_LIMIT:
        report.outcome = "failed"
        report.longrepr = (f"{item.nodeid} took {cpu:.1f} s of CPU time (setup and call) without "
                           f"@pytest.mark.slow: mark it slow, or make it check the same thing in less than "
                           f"{SLOW_LIMIT:g} s (the check allows {SLOW_MARGIN:g}× for a loaded machine)")


# ---------------------------------------------------------------------------- xdist: expensive module fixtures once

#: module fixtures that take seconds to build (a report, a wheel, a docs site, a browser, a set of runs):
#: the tests of a module that use one form one xdist group, so that ``--dist loadgroup`` (pyproject's
#: addopts) runs them on one worker and the fixture is built once, not once per worker
SHARED_FIXTURES = ("quick_report", "earlier_report", "wheel", "site", "browser", "seed002_runs", "runs")
#: of those, the session fixtures (defined here, shared by several modules): one group across the modules
SESSION_FIXTURES = ("site",)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        used = [name for name in SHARED_FIXTURES if name in getattr(item, "fixturenames", ())]
        if used:  # the session-wide docs site: one group for every module that reads it
            group = used[0] if used[0] in SESSION_FIXTURES else f"{item.nodeid.split('::')[0]}:{used[0]}"
            item.add_marker(pytest.mark.xdist_group(group))


#: the checkout (the docs site is built from its mkdocs.yml)
ROOT = Path(__file__).resolve().parents[1]


def _katex_at_hand() -> bool:
    """KaTeX for the docs' math: given (ACS_KATEX_DIR), fetched before (out/katex-*), or npm to fetch it."""
    import shutil
    import sys

    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import mkdocs_hooks
    finally:
        sys.path.pop(0)
    folder = ROOT / "out" / f"katex-{mkdocs_hooks.KATEX_VERSION}"
    return bool(os.environ.get("ACS_KATEX_DIR") or (folder / "katex.min.js").is_file() or shutil.which("npm"))


@pytest.fixture(scope="session")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The docs site, built once by ``mkdocs build --strict`` into a temporary folder (skipped with the reason
    where the docs extra or KaTeX is missing); its tests share one xdist group (SHARED_FIXTURES)."""
    import subprocess
    import sys

    pytest.importorskip("mkdocs", reason="the docs extra (mkdocs-material, mkdocstrings) builds the site")
    pytest.importorskip("material", reason="the docs extra (mkdocs-material) builds the site")
    if not _katex_at_hand():
        pytest.skip("the docs' math needs KaTeX: install npm (apt-get install npm) or set ACS_KATEX_DIR")
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(ROOT / "mkdocs.yml"),
                           "-d", str(out)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stderr[-4000:]}"
    return out
