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
from collections.abc import Iterator

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import acs  # noqa: E402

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
