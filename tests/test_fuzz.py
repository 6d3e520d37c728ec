"""Fuzz the public API (issue 9 §12): every public function and constructor, fed bad arguments.

For each target one argument at a time (or none) is replaced by a hostile value — NaN, ±inf,
1e308, complex numbers (also with a zero imaginary part), wrong shapes, empty arrays, strings,
None, booleans, floats where a whole number is due, huge integers, objects — and the call must
either

* raise an :class:`~acs.errors.AcsError` subclass whose message names the argument, or
* return a result with no NaN or infinity anywhere (arrays, floats, dataclass fields; a
  simulation :class:`~acs.sim.Result` that is not ``ok`` has declared its failure; a batch or a
  sweep is judged by its rollouts or samples that are ``ok``, the others having declared theirs).

Some arguments have a grammar of their own (``--grid`` texts, ``--mass-error`` percentages, CSV
files for ``read_table``): their targets draw from a list of hostile texts besides the generic values.

Any other exception (TypeError, IndexError, LinAlgError, a RuntimeWarning turned into an error,
Boost.Python's ArgumentError, …) fails the test. Object arguments (the robot, a plant, a
controller, a regressor) are not fuzzed: duck typing is by design.

Hypothesis runs derandomized (a fixed seed, no example database) with ``ACS_FUZZ_EXAMPLES``
examples per target (default 6: about 1000 calls, well under a minute); e.g.
``ACS_FUZZ_EXAMPLES=40 pytest tests/test_fuzz.py -s`` runs longer and prints the tally
(calls / acs errors / non-acs exceptions / silent NaN / hangs). ``ACS_FUZZ_COLLECT=1`` records every
failure instead of stopping at the first (for a probe re-run), and ``ACS_FUZZ_REPORT=path``
writes the tally as JSON; a call running past ``ACS_FUZZ_CALL_TIMEOUT`` seconds (default 60) counts as a hang.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import signal
import tempfile
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable
from xml.sax.saxutils import quoteattr

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import acs
from acs import batch, sim, sweep
from acs import dynamics as dyn
from acs import environment as env
from acs import identification as ident
from acs import ik as ikm
from acs import kinematics as kin
from acs import linear as lin
from acs import trajectory as traj
from acs.control import adaptive, interaction, joint, task
from acs.control import batch as cbatch
from acs.control.base import PoseReference, Reference, State
from acs.errors import AcsError, InputValueError
from acs.experiments import scenarios
from acs.lagrange import Lagrangian
from acs.model_source import check_xml_shape
from acs.newton_euler import NewtonEuler

EXAMPLES = int(os.environ.get("ACS_FUZZ_EXAMPLES", "6"))
COLLECT = os.environ.get("ACS_FUZZ_COLLECT", "") not in ("", "0")
REPORT = os.environ.get("ACS_FUZZ_REPORT", "")
#: seconds one call may take before it counts as a hang (0: no limit; needs SIGALRM, i.e. not Windows)
CALL_TIMEOUT = float(os.environ.get("ACS_FUZZ_CALL_TIMEOUT", "60"))

settings.register_profile(
    "acs-fuzz", max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
    suppress_health_check=list(HealthCheck), print_blob=True)
FUZZ = settings.get_profile("acs-fuzz")

TALLY: Counter[str] = Counter()
FAILURES: list[str] = []

# ------------------------------------------------------------------------------ the arms

RRR = acs.load("rrr")
IRB = acs.load("irb1600")
Q3 = np.array([0.3, 0.6, -0.9])
Q6 = np.array([0.1, -0.3, 0.4, 0.2, 0.7, -0.2])
V3 = np.array([0.2, -0.1, 0.3])
V6 = np.array([0.1, 0.2, -0.1, 0.3, -0.2, 0.1])
T_RRR = kin.fk(RRR, Q3)
T_IRB = kin.fk(IRB, Q6)
X6 = kin.pose_vector(IRB, Q6)
P3 = T_RRR[:3, 3].copy()


class _Unfuzzed:
    """Wraps an argument that is passed as is (an object argument: not fuzzed)."""

    def __init__(self, value: Any) -> None:
        self.value = value


def fixed(value: Any) -> _Unfuzzed:
    return _Unfuzzed(value)


# ------------------------------------------------------------------------------ hostile values

_GENERIC = [None, "x", "", "nan", True, object(), {"a": 1}, [], [1.0, [2.0, 3.0]], 1 + 2j, b"1",
            float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 2**70]


def _hostile_scalar(valid: float) -> st.SearchStrategy:
    return st.one_of(
        st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, -1.0, 0.0, 1e-300, 2.5, -2.5,
                         1 + 1j, np.complex128(1.0), np.float64(math.nan), np.array(math.nan), "1.0", None,
                         True, [1.0, 2.0], np.array([1.0]), np.zeros((2, 2)), 2**70, -(2**70)]),
        st.floats(allow_nan=True, allow_infinity=True),
    )


def _hostile_int(valid: int) -> st.SearchStrategy:
    return st.sampled_from([2.5, -1, 0, 1.0, 2**63, -(2**63), np.int64(2**62), np.int32(2**31 - 1), "3", None,
                            True, math.nan, 1e308, 1 + 0j, [3], np.array(3.0)])


def _hostile_array(valid: np.ndarray) -> st.SearchStrategy:
    shape = valid.shape
    wrong = [shape[:-1] + (shape[-1] + 1,), shape[:-1] + (max(shape[-1] - 1, 0),), shape + (2,), (0,), ()]
    special = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300])

    @st.composite
    def one_bad_entry(draw):
        arr = valid.astype(float).copy()
        idx = tuple(draw(st.integers(0, s - 1)) for s in shape) if arr.size else ()
        if arr.size:
            arr[idx] = draw(special)
        return arr

    return st.one_of(
        one_bad_entry(),
        st.sampled_from([valid.astype(complex), valid + 1j, valid.tolist() + [] if valid.ndim else valid,
                         np.full(shape, math.nan), np.full(shape, 1e308), np.zeros(wrong[0]), np.zeros(wrong[1]),
                         np.zeros(wrong[2]), np.zeros((0,)), np.array(1.0), np.array(["a"] * max(valid.size, 1)),
                         valid.astype(object), np.array(valid, dtype=np.float32)]),
        hnp.arrays(np.float64, shape, elements=st.floats(allow_nan=True, allow_infinity=True)),
        hnp.arrays(np.complex128, shape, elements=st.complex_numbers(max_magnitude=10.0)),
        st.sampled_from(_GENERIC),
    )


def hostile(valid: Any) -> st.SearchStrategy:
    """Hostile values of the same kind as ``valid``, plus generic wrong types."""
    if isinstance(valid, bool):
        return st.sampled_from([None, "yes", 2.5, math.nan, [True], 1 + 0j])
    if isinstance(valid, (int, np.integer)):
        return st.one_of(_hostile_int(int(valid)), st.sampled_from(_GENERIC))
    if isinstance(valid, (float, np.floating)):
        return st.one_of(_hostile_scalar(float(valid)), st.sampled_from(_GENERIC))
    if isinstance(valid, str):
        return st.sampled_from(["", "nonsense", " rrr", 3, None, ["a"], 1.5, math.nan])
    if isinstance(valid, (list, tuple)) and valid and all(isinstance(v, (int, float)) for v in valid):
        return _hostile_array(np.asarray(valid, dtype=float))
    if isinstance(valid, np.ndarray):
        return _hostile_array(valid)
    if isinstance(valid, slice):
        return st.sampled_from([slice(0, 0), slice(5, 2), slice(0, 7), slice(None, None, -1), slice(0, 3, 0),
                                [7], [-1], [0, 0], [], [1.5], ["x"], "rows", 3, None])
    return st.sampled_from(_GENERIC)


# ------------------------------------------------------------------------------ the check


def nonfinite(value: Any, path: str = "result", depth: int = 0) -> list[str]:
    """Paths inside ``value`` holding NaN, infinity or complex numbers."""
    if depth > 6:
        return []
    if isinstance(value, sim.Result):
        if value.status != "ok":
            return []  # a declared failure: its message says what happened
        return [p for k in value._ARRAYS for p in nonfinite(getattr(value, k), f"{path}.{k}", depth + 1)]
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "c":
            return [f"{path} is complex"]
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            return [f"{path} has non-finite entries"]
        if value.dtype.kind == "O":
            return [p for i, v in enumerate(value.ravel()[:50]) for p in nonfinite(v, f"{path}[{i}]", depth + 1)]
        return []
    if isinstance(value, (complex, np.complexfloating)):
        return [f"{path} is complex"]
    if isinstance(value, (float, np.floating)):
        return [] if math.isfinite(value) else [f"{path} = {value}"]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in nonfinite(v, f"{path}[{k!r}]", depth + 1)]
    if isinstance(value, (list, tuple)):
        return [p for i, v in enumerate(value) for p in nonfinite(v, f"{path}[{i}]", depth + 1)]
    if dataclasses.is_dataclass(value) and not isinstance(value, type) and not isinstance(value, acs.Robot):
        return [p for f in dataclasses.fields(value) for p in nonfinite(getattr(value, f.name), f"{path}.{f.name}",
                                                                          depth + 1)]
    return []


class _Hang(BaseException):
    """A call ran past ``ACS_FUZZ_CALL_TIMEOUT`` (BaseException: not swallowed by ``except Exception``)."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    if not seconds or not hasattr(signal, "SIGALRM"):
        yield
        return

    def _raise(signum, frame):
        raise _Hang()

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Target:
    """A public callable, valid keyword arguments, and the names an error about each may use."""

    name: str
    call: Callable[..., Any]
    args: dict[str, Any]
    aliases: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: a documented infinite return value is allowed (``effective_mass``: "the arm cannot move along n")
    allow_inf: bool = False
    #: hostile values of an argument's own grammar, drawn beside :func:`hostile`'s (``--grid`` texts, CSV files)
    extra: dict[str, list[Any]] = field(default_factory=dict)

    def fuzzable(self) -> list[str]:
        return [k for k, v in self.args.items() if not isinstance(v, _Unfuzzed)]


def check(target: Target, corrupt: str | None, bad: Any) -> None:
    kwargs = {k: (v.value if isinstance(v, _Unfuzzed) else v) for k, v in target.args.items()}
    if corrupt is not None:
        kwargs[corrupt] = bad
    label = f"{target.name}({corrupt}={bad!r})" if corrupt else f"{target.name}(valid arguments)"
    TALLY["calls"] += 1
    problem = None
    try:
        with warnings.catch_warnings(), _time_limit(CALL_TIMEOUT):
            warnings.simplefilter("ignore")
            warnings.simplefilter("error", RuntimeWarning)  # overflow / invalid value inside acs
            out = target.call(**kwargs)
    except _Hang:
        TALLY["hangs"] += 1
        problem = f"{label}: still running after {CALL_TIMEOUT:g} s (a hang)"
    except AcsError as exc:
        TALLY["acs errors"] += 1
        names = (corrupt, *target.aliases.get(corrupt, ())) if corrupt else ()
        text = str(exc)
        if corrupt is not None and not any(n in text for n in names):
            TALLY["acs errors not naming the argument"] += 1
            problem = f"{label}: {type(exc).__name__} does not name {corrupt!r}: {text}"
        elif not text.strip() or "\n" in text.strip():
            problem = f"{label}: {type(exc).__name__} message is not one line: {text!r}"
    except Exception as exc:  # noqa: BLE001 - the point of the test
        TALLY["non-acs exceptions"] += 1
        problem = f"{label}: raised {type(exc).__module__}.{type(exc).__name__}: {str(exc)[:300]}"
    else:
        bad_paths = [] if target.allow_inf and isinstance(out, float) and out == math.inf else nonfinite(out)
        if bad_paths:
            TALLY["silent NaN/inf/complex"] += 1
            problem = f"{label}: returned non-finite values: {', '.join(bad_paths[:4])}"
        else:
            TALLY["finite results"] += 1
    if problem:
        if COLLECT:
            FAILURES.append(problem)
        else:
            pytest.fail(problem, pytrace=False)


# ------------------------------------------------------------------------------ the targets


def _controller_step(ctrl_factory: Callable[..., Any], robot: acs.Robot, q: np.ndarray, v: np.ndarray,
                     ref_factory: Callable[..., Any]) -> Callable[..., Any]:
    """Build a controller from the fuzzed constructor arguments and call it once with a valid state."""

    def run(**kw: Any) -> Any:
        ref_kw = {k[4:]: kw.pop(k) for k in list(kw) if k.startswith("ref_")}
        c = ctrl_factory(robot, **kw)
        c.reset()
        return c(0.0, State(q.copy(), v.copy(), np.zeros(6)), ref_factory(**ref_kw))

    return run


#: "not given" for the reference helpers below (None is one of the fuzzed values, so it cannot mean default)
_ZERO = object()


def _zeros(value: Any, n: int) -> Any:
    """A fresh zero vector for a rate not given, else the value as given (possibly hostile)."""
    return np.zeros(n) if value is _ZERO else value


def _pose_ref(x=X6, xd=_ZERO, xdd=_ZERO, force=None) -> PoseReference:
    return PoseReference(x, _zeros(xd, 6), _zeros(xdd, 6), force)


def _pose_ref3(x=P3 + 0.01, xd=_ZERO, xdd=_ZERO, force=None) -> PoseReference:
    return PoseReference(x, _zeros(xd, 3), _zeros(xdd, 3), force)


def _joint_ref(q=Q3 + 0.1, v=_ZERO, a=_ZERO) -> Reference:
    return Reference(q, _zeros(v, 3), _zeros(a, 3))


def _simulate(**kw: Any) -> Any:
    plant_kw = {k: kw.pop(k) for k in ("environment", "motors", "wrench_frame") if k in kw}
    plant = sim.Plant(RRR, **plant_kw)
    controller = joint.PDGravity(RRR, 200.0, 30.0)
    return sim.simulate(plant, controller, **kw)


def _sample(make: Callable[..., Any]) -> Callable[..., Any]:
    def run(**kw: Any) -> Any:
        t = kw.pop("t", np.array([0.0, 0.05, 0.3, 2.0]))
        tr = make(**kw)
        return tr.sample(t), tr(0.1)

    return run


def _surface(stiffness=1e4, rest=0.0, damping=0.0, side="below"):
    s = env.PlanarSurface(stiffness, rest=rest, damping=damping, side=side)
    T = np.eye(4)
    T[2, 3] = s.rest - 0.001 * s.normal[2]  # 1 mm inside the material
    return s.wrench(0.0, T, np.array([0.0, 0.0, -0.1, 0.0, 0.0, 0.0])), s.equilibrium(100.0, -0.01)


_URDF_NAMES = ("l1", "j1")  # a refusal names the link or the joint whose data it refuses
_URDF_ARGS: dict[str, Any] = {"mass": 1.0, "ixx": 0.01, "iyy": 0.02, "izz": 0.02, "ixy": 0.0, "com_x": 0.25,
                              "axis_z": 1.0, "lower": -3.0, "upper": 3.0, "effort": 100.0, "velocity": 2.0,
                              "origin_z": 0.1}


def _urdf_arm(**values: Any) -> str:
    """A two-link arm (0.5 m links, z axes) whose link l1 and joint j1 take ``values`` as written in the XML."""
    v = {**_URDF_ARGS, **values}
    a = {k: quoteattr(str(x)) for k, x in v.items()}  # a hostile value is the attribute's text, XML-escaped
    com = quoteattr(f"{v['com_x']} 0 0")
    origin = quoteattr(f"0 0 {v['origin_z']}")
    axis = quoteattr(f"0 0 {v['axis_z']}")
    l2 = ('<inertial><origin xyz="0.25 0 0"/><mass value="1"/><inertia ixx="0.001" iyy="0.02" izz="0.02" '
          'ixy="0" ixz="0" iyz="0"/></inertial>')
    return ('<robot name="fuzz"><link name="base"/>'
            f'<link name="l1"><inertial><origin xyz={com}/><mass value={a["mass"]}/>'
            f'<inertia ixx={a["ixx"]} iyy={a["iyy"]} izz={a["izz"]} ixy={a["ixy"]} ixz="0" iyz="0"/></inertial></link>'
            f'<link name="l2">{l2}</link>'
            '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
            f'<origin xyz={origin}/><axis xyz={axis}/>'
            f'<limit lower={a["lower"]} upper={a["upper"]} effort={a["effort"]} velocity={a["velocity"]}/></joint>'
            '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/>'
            '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="2"/></joint></robot>')


def _load_urdf(strict: bool = False, **values: Any) -> Any:
    """Write the arm of :func:`_urdf_arm` to a temporary file, load it (Pinocchio) and read it (yourdfpy for
    the Lagrangian, Newton–Euler): its M(q), g(q) by all three must be finite."""
    with tempfile.TemporaryDirectory(prefix="acs_fuzz_") as tmp:
        path = Path(tmp) / "arm.urdf"
        path.write_text(_urdf_arm(**values))
        robot = acs.load(path, strict=strict)
        q = np.array([0.3, -0.4])
        return (dyn.mass_matrix(robot, q), dyn.gravity(robot, q), Lagrangian(path).mass_matrix(q),
                NewtonEuler(path).gravity(q))


def _stability_boundary(boundary: float = 5.0):
    """A model stable below ``boundary`` (one continuous pole at p − boundary): what ``build`` returns."""
    return lambda p: SimpleNamespace(discrete=None, poles=np.array([complex(p - boundary)]))


LIN_RRR = lin.linearize(sim.Plant(RRR), joint.PDGravity(RRR, 4000.0, 400.0), q=Q3,  # settles in 3.9 s
                        reference=Reference(Q3, np.zeros(3), np.zeros(3)), dt=2e-3)


def _reim(f: Callable[..., Any]) -> Callable[..., Any]:
    """Poles (complex by nature) as (re, im) columns, so that a NaN is caught and complexity is not."""
    def run(**kw: Any) -> Any:
        out = f(**kw)
        return [np.column_stack([np.real(x), np.imag(x)]) for x in (out if isinstance(out, tuple) else (out,))]

    return run


BASE_RRR = ident.base_parameters(RRR, samples=12, rng=np.random.default_rng(1))
TRAJ_RRR = traj.quintic(Q3, Q3 + 0.2, 1.0)
DATA_RRR = ident.generate_data(RRR, TRAJ_RRR, samples=30, duration=1.0)
REG_RRR = adaptive.ArmRegressor(RRR)
THETA_RRR = REG_RRR.parameters()
JOINT_LINE = traj.cubic(Q6, Q6 + 0.1, 1.0)

TARGETS: list[Target] = [
    # ----------------------------------------------------------------- robot
    Target("load", acs.load, {"name_or_path": "rrr"}, {"name_or_path": ("robot", "URDF")}),
    Target("load/strict", acs.load, {"name_or_path": "rrr", "ee_frame": "link2", "strict": True},
           {"ee_frame": ("frame",), "name_or_path": ("robot", "URDF")}),
    Target("load/lock", acs.load, {"name_or_path": str(acs.robot.example_robot_data_dir() /
                                                    "panda_description/urdf/panda.urdf"),
                                   "lock": {"panda_finger_joint1": 0.01, "panda_finger_joint2": 0.01}},
           {"name_or_path": ("robot", "URDF")}),
    Target("load/urdf", _load_urdf, {"strict": False, **_URDF_ARGS},
           {k: _URDF_NAMES for k in _URDF_ARGS}),
    Target("Lagrangian/path", lambda path: Lagrangian(path).gravity(Q3), {"path": str(RRR.urdf_path)},
           {"path": ("URDF", "Robot")}),
    Target("NewtonEuler/path", lambda path: NewtonEuler(path).gravity(Q3), {"path": str(RRR.urdf_path)},
           {"path": ("URDF", "Robot")}),
    Target("check_xml_shape", lambda data: check_xml_shape(data, "arm.urdf"), {"data": RRR.urdf_path.read_bytes()},
           {"data": ("arm.urdf", "data")}),
    Target("Robot.check_q", lambda q: RRR.check_q(q), {"q": Q3}),
    Target("Robot.pose", lambda name: RRR.pose(name), {"name": "home"}, {"name": ("pose",)}),
    Target("Robot.within_limits", lambda q, tol: RRR.within_limits(q, tol=tol), {"q": Q3, "tol": 1e-6}),
    Target("Robot.warn_limits", lambda q, name: RRR.warn_limits(q, name), {"q": Q3 * 10, "name": "q"},
           {"q": ("q",)}),
    Target("Robot.random_q", lambda margin: RRR.random_q(np.random.default_rng(0), margin), {"margin": 0.1}),
    Target("configuration_list", lambda values: acs.robot.configuration_list(RRR, values), {"values": list(Q3)},
           {"values": ("q",)}),  # the CLI's --q
    # ----------------------------------------------------------------- kinematics
    Target("fk", kin.fk, {"robot": fixed(RRR), "q": Q3, "frame": "link2"}),
    Target("fk/frame index", kin.fk, {"robot": fixed(RRR), "q": Q3, "frame": 2}),
    Target("dh_frames", kin.dh_frames, {"robot": fixed(RRR), "q": Q3}),
    Target("jacobian", kin.jacobian, {"robot": fixed(IRB), "q": Q6, "frame": None}),
    Target("jdot_v", kin.jdot_v, {"robot": fixed(IRB), "q": Q6, "v": V6}),
    Target("zyz_from_rotation", kin.zyz_from_rotation, {"R": T_IRB[:3, :3], "previous": np.zeros(3)},
           {"previous": ("previous",)}),
    Target("rotation_from_zyz", kin.rotation_from_zyz, {"phi": np.array([0.1, 0.5, -0.3])}),
    Target("rotation_from_euler", kin.rotation_from_euler, {"angles": np.array([0.1, 0.5, -0.3]), "axes": "xyz"}),
    Target("pose_from_position_euler", kin.pose_from_position_euler, {"x": X6, "axes": "zyz"}),
    Target("zyz_rate_matrix", kin.zyz_rate_matrix, {"phi": np.array([0.1, 0.5, -0.3])}),
    Target("zyz_rate_matrix_dot", kin.zyz_rate_matrix_dot,
           {"phi": np.array([0.1, 0.5, -0.3]), "phi_dot": np.array([0.2, 0.1, 0.0])}),
    Target("pose_vector", kin.pose_vector, {"robot": fixed(IRB), "q": Q6, "previous": X6}),
    Target("inverse_rate_matrix", kin.inverse_rate_matrix,
           {"phi": np.array([0.1, 1e-5, -0.3]), "damping": 1e-3, "tol": 1e-3}),
    Target("analytical_jacobian", kin.analytical_jacobian,
           {"robot": fixed(IRB), "q": Q6, "damping": 1e-3, "strict": False}),
    Target("analytical_jdot_v", kin.analytical_jdot_v, {"robot": fixed(IRB), "q": Q6, "v": V6}),
    Target("manipulability", kin.manipulability, {"robot": fixed(IRB), "q": Q6, "rows": slice(0, 3)}),
    # ----------------------------------------------------------------- inverse kinematics
    Target("ik/rrr", ikm.ik, {"robot": fixed(RRR), "target": P3, "q_ref": Q3, "tol": 1e-9, "all_turns": False,
                              "method": "auto"}),
    Target("ik/irb1600", ikm.ik, {"robot": fixed(IRB), "target": T_IRB, "q_ref": Q6, "all_turns": True}),
    Target("ik_numeric", ikm.ik_numeric,
           {"robot": fixed(RRR), "target": P3, "q0": Q3 + 0.2, "tol": 1e-10, "max_iter": 30, "damping": 1e-3,
            "restarts": 1, "rng": 0, "position_only": True}),
    Target("ik_numeric/pose", ikm.ik_numeric,
           {"robot": fixed(IRB), "target": T_IRB, "q0": Q6 + 0.05, "max_iter": 30, "restarts": 0, "frame": None}),
    # ----------------------------------------------------------------- dynamics
    Target("mass_matrix", dyn.mass_matrix, {"robot": fixed(IRB), "q": Q6}),
    Target("coriolis_matrix", dyn.coriolis_matrix, {"robot": fixed(RRR), "q": Q3, "v": V3}),
    Target("gravity", dyn.gravity, {"robot": fixed(RRR), "q": Q3}),
    Target("nonlinear_effects", dyn.nonlinear_effects, {"robot": fixed(IRB), "q": Q6, "v": V6}),
    Target("inverse_dynamics", dyn.inverse_dynamics, {"robot": fixed(RRR), "q": Q3, "v": V3, "a": V3}),
    Target("forward_dynamics", dyn.forward_dynamics, {"robot": fixed(RRR), "q": Q3, "v": V3, "tau": V3 * 10}),
    Target("kinetic_energy", dyn.kinetic_energy, {"robot": fixed(RRR), "q": Q3, "v": V3}),
    Target("potential_energy", dyn.potential_energy, {"robot": fixed(RRR), "q": Q3}),
    Target("mass_matrix_derivatives", dyn.mass_matrix_derivatives, {"robot": fixed(RRR), "q": Q3}),
    Target("christoffel", dyn.christoffel, {"robot": fixed(RRR), "q": Q3}),
    Target("operational_space", dyn.operational_space,
           {"robot": fixed(IRB), "q": Q6, "v": V6, "kind": "analytical", "rows": slice(0, 6), "damping": 1e-6,
            "frame": None}),
    Target("operational_space/rows", dyn.operational_space,
           {"robot": fixed(RRR), "q": Q3, "v": V3, "kind": "geometric", "rows": [0, 1, 2]}),
    Target("apparent_inertia", dyn.apparent_inertia, {"robot": fixed(IRB), "q": Q6, "rows": [0, 1, 2], "floor": 1e-3}),
    # ----------------------------------------------------------------- trajectories
    Target("constant", _sample(traj.constant), {"q": Q3}),
    Target("step", _sample(traj.step), {"q0": Q3, "q1": Q3 + 1, "t_step": 0.2}),
    Target("cubic", _sample(traj.cubic), {"q0": Q3, "qf": Q3 + 1, "T": 1.0, "t0": 0.0, "v_max": np.full(3, 5.0)}),
    Target("cubic/robot", _sample(traj.cubic), {"q0": Q3, "qf": Q3 + 0.1, "T": 1.0, "robot": fixed(RRR),
                                                 "t": np.array([0.0, 0.5])}),
    Target("quintic_coefficients", traj.quintic_coefficients,
           {"q0": Q3, "qf": Q3 + 1, "T": 1.0, "v0": 0.0, "vf": 0.1, "a0": 0.0, "af": np.zeros(3)}),
    Target("quintic", _sample(traj.quintic), {"q0": Q3, "qf": Q3 + 1, "T": 1.0, "t0": 0.1, "v0": 0.0, "vf": V3,
                                               "v_max": 9.0}),
    Target("trapezoidal", _sample(traj.trapezoidal), {"q0": Q3, "qf": Q3 + 1, "T": 1.0, "blend": 0.25, "t0": 0.0}),
    Target("sinusoid", _sample(traj.sinusoid), {"amplitude": 0.1, "omega": np.full(3, 2.0), "offset": Q3,
                                                 "phase": 0.0, "n": 3}),
    Target("square_wave_acceleration", _sample(traj.square_wave_acceleration),
           {"amplitude": np.full(3, 1.0), "period": 2.0, "q0": Q3, "v0": None, "t0": 0.0, "n": 3}),
    Target("pose_setpoint", _sample(traj.pose_setpoint), {"x": X6, "force": np.zeros(6)}),
    Target("pose_setpoint/4x4", _sample(traj.pose_setpoint), {"x": T_IRB}),
    Target("line", _sample(traj.line), {"x0": P3, "x1": P3 + 0.1, "T": 1.0, "t0": 0.0, "force": np.zeros(3)}),
    Target("trajectory.sample", traj.sample, {"traj": fixed(TRAJ_RRR), "t": np.array([0.0, 0.5, 1.5])}),
    # ----------------------------------------------------------------- joint control
    Target("check_gain", joint.check_gain, {"value": np.full(3, 2.0), "n": 3, "name": fixed("kp"),
                                            "positive": True}, {"value": ("kp",), "n": ("kp", "n")}),
    Target("critically_damped_gains", joint.critically_damped_gains, {"wn": 10.0, "zeta": 1.0}),
    Target("decoupled_pd_gains", joint.decoupled_pd_gains,
           {"robot": fixed(RRR), "q_d": Q3, "wn": 4.0, "armature": np.full(3, 0.01)}, {"q_d": ("q",)}),
    Target("PD", _controller_step(joint.PD, RRR, Q3, V3, _joint_ref),
           {"kp": 100.0, "kd": np.full(3, 20.0), "ref_q": Q3 + 0.1, "ref_v": np.zeros(3), "ref_a": np.zeros(3)},
           {"ref_q": ("Reference.q", "ref.q"), "ref_v": ("Reference.v", "ref.v"), "ref_a": ("Reference.a", "ref.a")}),
    Target("PDGravity", _controller_step(joint.PDGravity, RRR, Q3, V3, _joint_ref),
           {"kp": 100.0, "kd": 20.0, "at": "q_d", "gravity_scale": 0.9, "ref_q": Q3 + 0.1},
           {"ref_q": ("Reference.q", "ref.q")}),
    Target("PDGravity/at q*", _controller_step(joint.PDGravity, RRR, Q3, V3, _joint_ref),
           {"kp": 100.0, "kd": 20.0, "at": Q3}),
    Target("IndependentJoint", _controller_step(joint.IndependentJoint, IRB, Q6, V6,
                                                lambda: Reference(Q6 + 0.1, np.zeros(6), np.zeros(6))),
           {"wn": 30.0, "zeta": 1.0, "rotor_inertia": np.full(6, 1e-4), "gear_ratio": np.full(6, 50.0),
            "motor_constant": np.full(6, 1.0), "viscous": np.zeros(6), "inertia_at": "q"}),
    Target("InverseDynamics", _controller_step(joint.InverseDynamics, RRR, Q3, V3, _joint_ref),
           {"kp": 100.0, "kd": 20.0, "mass_matrix_scale": 0.5, "coriolis_scale": 1.0, "gravity_scale": 0.95,
            "armature": np.full(3, 0.01), "viscous": np.full(3, 0.1), "ref_q": Q3 + 0.1, "ref_a": np.zeros(3)},
           {"ref_q": ("Reference.q", "ref.q"), "ref_a": ("Reference.a", "ref.a")}),
    Target("NoisyReference", lambda **kw: joint.NoisyReference(_joint_ref(), **kw)(0.3),
           {"sigma": 0.01, "n": 3, "seed": 1, "period": 0.01}, {"n": ("sigma", "n")}),
    Target("perturbed_robot", lambda **kw: dyn.mass_matrix(joint.perturbed_robot(RRR, **kw), Q3),
           {"mass_scale": np.full(3, 1.1), "gravity_scale": 0.95, "name": "rrr~"}),
    Target("pd_steady_state_error", joint.pd_steady_state_error,
           {"robot": fixed(RRR), "kp": 500.0, "q_d": Q3, "residual_gravity": 1.0}),
    Target("inverse_dynamics_gravity_offset", joint.inverse_dynamics_gravity_offset,
           {"robot": fixed(RRR), "kp": 100.0, "q_d": Q3, "gravity_scale": 0.95, "mass_matrix_scale": 1.0,
            "exact": True, "armature": np.zeros(3)}),
    Target("solve_steady_state", joint.solve_steady_state,
           {"residual": fixed(lambda e: e - 0.1), "e0": np.zeros(3), "tol": 1e-12, "max_iter": 20}),
    Target("second_order_error", joint.second_order_error,
           {"t": np.linspace(0, 1, 5), "e0": np.full(3, 0.1), "de0": np.zeros(3), "kp": 100.0, "kd": 20.0}),
    # ----------------------------------------------------------------- task control
    Target("task_rows", task.task_rows, {"robot": fixed(IRB), "task": [0, 1, 2, 5]}),
    Target("wrap_angle", kin.wrap_angle, {"a": np.array([4.0, -4.0, 0.5])}),
    Target("target_on_rows", task.target_on_rows, {"x_d": X6, "rows": (0, 1, 2), "name": fixed("x_d")}),
    Target("pose_error", task.pose_error, {"x_d": X6, "x": X6 + 0.1, "rows": (0, 1, 2, 3, 4, 5)}),
    Target("gain_matrix", task.gain_matrix, {"k": np.full(3, 5.0), "m": 3, "name": fixed("kp")},
           {"k": ("kp",), "m": ("kp", "m")}),
    Target("reference_rows", lambda **kw: task.reference_rows(_pose_ref(**kw), (0, 1, 2)),
           {"x": X6, "xd": np.zeros(6), "xdd": np.zeros(6)},
           {"x": ("PoseReference.x",), "xd": ("PoseReference.xd",), "xdd": ("PoseReference.xdd",)}),
    Target("TaskKinematics", lambda q, v, **kw: task.TaskKinematics(IRB, (0, 1, 2, 3, 4, 5), **kw)(q, v),
           {"q": Q6, "v": V6, "zyz_damping": 1e-2, "frame": None}),
    Target("solve_task", task.solve_task,
           {"J_A": kin.analytical_jacobian(IRB, Q6), "rhs": np.ones(6), "damping": 1e-2}),
    Target("solve_task_matrix", task.solve_task_matrix, {"J_A": kin.jacobian(RRR, Q3)[:3]}),
    Target("OperationalSpacePD", _controller_step(task.OperationalSpacePD, IRB, Q6, V6, _pose_ref),
           {"kp": 100.0, "kd": np.full(6, 20.0), "gravity_compensation": True, "task": "pose",
            "ref_x": X6 + 0.01, "ref_xd": np.zeros(6)},
           {"ref_x": ("PoseReference.x",), "ref_xd": ("PoseReference.xd",)}),
    Target("OperationalSpaceInverseDynamics",
           _controller_step(task.OperationalSpaceInverseDynamics, IRB, Q6, V6, _pose_ref),
           {"kp": 100.0, "kd": 20.0, "task": None, "armature": np.zeros(6), "joint_damping": np.zeros(6),
            "ref_xdd": np.zeros(6)},
           {"ref_xdd": ("PoseReference.xdd",)}),
    Target("NonlinearDecoupling", _controller_step(task.NonlinearDecoupling, IRB, Q6, V6, _pose_ref),
           {"kp": np.full(6, 100.0), "kd": 20.0, "task": "pose", "frame": None}),
    Target("task_inverse_dynamics_torque", task.task_inverse_dynamics_torque,
           {"robot": fixed(IRB), "q": Q6, "v": V6, "a_x": np.ones(6), "rows": (0, 1, 2, 3, 4, 5)}),
    Target("decoupling_torque", task.decoupling_torque,
           {"robot": fixed(IRB), "q": Q6, "v": V6, "a_x": np.ones(6), "rows": None}),
    Target("pd_equilibrium_without_gravity", task.pd_equilibrium_without_gravity,
           {"robot": fixed(RRR), "x_d": P3, "kp": 2000.0, "q0": Q3, "task": "position", "tol": 1e-10}),
    Target("task_ik", ikm.task_ik, {"robot": fixed(RRR), "x_d": P3 + 0.01, "q0": Q3, "task": "position",
                                      "tol": 1e-10, "max_iter": 50}),
    Target("JointPathPoseReference", lambda t, **kw: task.JointPathPoseReference(IRB, JOINT_LINE, **kw)(t),
           {"t": 0.3, "frame": None}),
    # ----------------------------------------------------------------- interaction control
    Target("compliance_equilibrium", interaction.compliance_equilibrium,
           {"kp": np.full(3, 100.0), "ke": np.diag([0.0, 0.0, 1e4]), "x_d": P3, "x_r": P3 - 0.01}),
    Target("task_wrench", lambda h, rows: interaction.task_wrench(
        h, task.TaskKinematics(IRB, (0, 1, 2, 3, 4, 5))(Q6, V6), rows),
           {"h": np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]), "rows": (0, 1, 2, 3, 4, 5)}, {"h": ("wrench",)}),
    Target("ComplianceControl", _controller_step(interaction.ComplianceControl, RRR, Q3, V3, _pose_ref3),
           {"kp": 500.0, "kd": 50.0, "task": "position", "ref_x": P3 + 0.01},
           {"ref_x": ("PoseReference.x",)}),
    Target("ImpedanceControl", _controller_step(interaction.ImpedanceControl, RRR, Q3, V3, _pose_ref3),
           {"md": 1.0, "kd": 50.0, "kp": 500.0, "task": "position"}),
    Target("ParallelForcePosition", _controller_step(interaction.ParallelForcePosition, RRR, Q3, V3, _pose_ref3),
           {"md": 1.0, "kd": 50.0, "kp": 500.0, "kf": 0.5, "ki": 2.0, "force_rows": [2],
            "ref_force": np.array([0.0, 0.0, 5.0])},
           {"ref_force": ("PoseReference.force", "force")}),
    Target("ForceControlInnerPosition",
           _controller_step(interaction.ForceControlInnerPosition, RRR, Q3, V3, _pose_ref3),
           {"md": 1.0, "kd": 50.0, "kp": 500.0, "kf": 0.5, "ki": 2.0, "force_rows": None}),
    # ----------------------------------------------------------------- adaptive control
    Target("ArmRegressor", lambda q, v, v_r, a_r: REG_RRR(q, v, v_r, a_r),
           {"q": Q3, "v": V3, "v_r": V3, "a_r": V3}),
    Target("ArmRegressor.rnea_regressor", lambda q, v, a: REG_RRR.rnea_regressor(q, v, a), {"q": Q3, "v": V3, "a": V3}),
    Target("Link1Regressor", lambda **kw: adaptive.Link1Regressor()(**kw),
           {"q": np.array([0.3]), "v": np.array([0.1]), "v_r": np.array([0.2]), "a_r": np.array([0.5])}),
    Target("SlotineLi", _controller_step(lambda robot, **kw: adaptive.SlotineLi(REG_RRR, **kw), RRR, Q3, V3,
                                         _joint_ref),
           {"theta0": THETA_RRR, "kd": 50.0, "lam": 5.0, "gamma": 0.1, "ref_q": Q3 + 0.1},
           {"ref_q": ("Reference.q", "ref.q")}),
    Target("excitation", adaptive.excitation,
           {"regressor": fixed(REG_RRR), "reference": fixed(TRAJ_RRR), "t0": 0.0, "period": 1.0, "samples": 20,
            "kd": 50.0, "lam": 5.0, "gamma": 0.1}),
    # ----------------------------------------------------------------- environment
    Target("PlanarSurface", _surface, {"stiffness": 1e4, "rest": 0.0, "damping": 10.0, "side": "below"}),
    Target("PlanarSurface.equilibrium", lambda kp, z_d: env.PlanarSurface(1e4).equilibrium(kp, z_d),
           {"kp": 100.0, "z_d": -0.01}),
    Target("effective_mass", dyn.effective_mass,
           {"robot": fixed(RRR), "q": Q3, "direction": np.array([0.0, 0.0, 1.0]), "armature": np.full(3, 0.01)},
           allow_inf=True),
    Target("contact_frequency", env.contact_frequency, {"stiffness": 1e4, "mass": 2.0, "damping": 5.0}),
    Target("safe_step", env.safe_step, {"stiffness": 1e4, "mass": 2.0, "damping": 5.0, "method": "euler"},
           allow_inf=True),  # mass = inf (from effective_mass) gives no step limit
    Target("choose_substeps", env.choose_substeps, {"dt": 1e-3, "h_safe": 1e-4}),
    Target("plan_contact_steps", env.plan_contact_steps,
           {"robot": fixed(RRR), "q": Q3, "surface": fixed(env.PlanarSurface(1e4)), "dt": 1e-3, "method": "rk4",
            "min_substeps": 2}),
    Target("check_integration_step", env.check_integration_step,
           {"robot": fixed(RRR), "q": Q3, "environment": fixed(env.PlanarSurface(1e4)), "dt": 1e-3, "substeps": 4,
            "method": "rk4"}),
    Target("check_step", env.check_step, {"h": 1e-4, "surface": fixed(env.PlanarSurface(1e4)), "mass": 2.0,
                                          "method": "rk4"}),
    # ----------------------------------------------------------------- simulation
    Target("MotorModel", lambda **kw: sim.MotorModel(**kw).reflected_inertia,
           {"rotor_inertia": np.full(3, 1e-4), "gear_ratio": np.full(3, 50.0), "damping": np.zeros(3),
            # coulomb_smoothing is not fuzzed: MotorModel.__post_init__ (acs/sim.py, h3) compares it raw
            "coulomb": np.zeros(3), "coulomb_smoothing": fixed(1e-3)}),
    Target("Plant", lambda **kw: sim.Plant(RRR, **kw).acceleration(0.0, Q3, V3, np.zeros(3)),
           {"joint_friction": True, "wrench_frame": None}, {"wrench_frame": ("frame",)}),
    Target("simulate", _simulate,
           {"q0": Q3, "v0": V3, "reference": fixed(_joint_ref()), "t_final": 0.02, "dt": 1e-3, "substeps": 2,
            "method": "rk4", "v_max": 1e3, "name": "fuzz"}),
    Target("simulate/contact", _simulate,
           {"environment": fixed(env.PlanarSurface(1e4, rest=float(P3[2]) - 0.001)), "q0": Q3,
            "reference": fixed(_joint_ref()), "t_final": 0.01, "dt": 1e-3, "substeps": 1, "method": "euler"}),
    # ----------------------------------------------------------------- identification
    Target("parameters_from_links", ident.parameters_from_links,
           {"robot": fixed(RRR), "masses": np.full(3, 2.0), "coms": np.zeros((3, 3)),
            "inertias": np.tile(np.eye(3) * 0.1, (3, 1, 1))}),
    Target("regressor", ident.regressor, {"robot": fixed(RRR), "q": Q3, "v": V3, "a": V3}),
    Target("stacked_regressor", ident.stacked_regressor,
           {"robot": fixed(RRR), "Q": np.tile(Q3, (4, 1)), "V": np.tile(V3, (4, 1)), "A": np.tile(V3, (4, 1))}),
    Target("base_parameters", ident.base_parameters, {"robot": fixed(RRR), "samples": 12, "tol": 1e-9}),
    Target("BaseParameters.project", lambda pi: BASE_RRR.project(pi),
           {"pi": ident.dynamic_parameters(RRR)}),
    Target("BaseParameters.reduce", lambda W: BASE_RRR.reduce(W), {"W": ident.stacked_regressor(
        RRR, np.tile(Q3, (2, 1)), np.tile(V3, (2, 1)), np.tile(V3, (2, 1)))}),
    Target("BaseParameters.combination", lambda j, digits: BASE_RRR.combination(j, digits=digits),
           {"j": 0, "digits": 4}),
    Target("exciting_trajectory", _sample(lambda **kw: ident.exciting_trajectory(RRR, **kw)),
           {"harmonics": 3, "period": 5.0, "fraction": 0.5, "center": Q3}),
    Target("generate_data", ident.generate_data,
           {"robot": fixed(RRR), "trajectory": fixed(TRAJ_RRR), "samples": 20, "duration": 1.0, "noise_std": 0.1,
            "source": "inverse_dynamics", "dt": 1e-3}),
    Target("IdentificationData.subset", lambda count: DATA_RRR.subset(count), {"count": 10}),
    Target("estimate", lambda **kw: ident.estimate(RRR, DATA_RRR, BASE_RRR), {}),
    Target("relative_error", ident.relative_error, {"beta_hat": np.ones(4), "beta_true": np.full(4, 2.0)}),
    Target("error_vs_samples", ident.error_vs_samples,
           {"robot": fixed(RRR), "base": fixed(BASE_RRR), "trajectory": fixed(TRAJ_RRR), "counts": [20, 30],
            "duration": 1.0, "noise_std": 0.1, "repeats": 1, "seed": 3}),
    # ----------------------------------------------------------------- linear analysis
    Target("stability_boundary", lin.stability_boundary,
           {"build": fixed(_stability_boundary()), "lo": 1.0, "hi": 10.0, "tol": 1e-4, "discrete": True},
           {"lo": ("stability_boundary", "lo"), "hi": ("stability_boundary", "hi")}),  # "stable at both ends"
    Target("settling_time", lin.settling_time, {"lin": fixed(LIN_RRR), "band": 0.02, "t_max": 8.0,
                                                "outputs": fixed("auto")},
           allow_inf=True),  # documented: inf when the loop has not settled by t_max
    Target("match_poles", _reim(lin.match_poles),
           {"a": np.array([-1.0, -2.0, -3.0]), "b": np.array([-3.1, -0.9, -2.2])}, {"a": ("match_poles",),
                                                                                  "b": ("match_poles",)}),
    Target("discrete_to_continuous", _reim(lin.discrete_to_continuous), {"z": np.array([0.9, 0.5, -0.2]), "dt": 1e-3}),
    # ----------------------------------------------------------------- symbolic (cheap entry points only)
    Target("symbolic_arm", lambda name: type(acs.symbolic.symbolic_arm(name)).__name__, {"name": "rrr"},
           {"name": ("DH arm",)}),
]


# ------------------------------------------------------------------------------ batch, loops and sweeps

Q3B = np.array([Q3, Q3 + 0.2])  # two rollouts
V3B = np.array([V3, -V3])
LOOP_RRR = scenarios.hw6_loops(RRR, quick=True)["pd_gravity"].with_timing(t_final=0.02)
HW6 = sweep.get_spec("hw6")


def _batch_summary(res: Any) -> Any:
    """What a :class:`~acs.batch.BatchResult` asserts: each rollout ``ok`` with finite final state, metrics and
    logs, or declared diverged (then its own rows may hold NaN). The settling time's documented ``inf`` ("outside
    the band at the end") is kept out of the check; a NaN there is not."""
    ok = np.asarray(res.status) == "ok"
    out: dict[str, Any] = {"final_q": res.final_q[ok], "final_v": res.final_v[ok]}
    for k, val in res.metrics.items():
        val = np.asarray(val)[ok]
        out[k] = np.where(np.isposinf(val), -1.0, val) if k == "settling_time" else val
    for k in batch._LOGS:
        log = getattr(res, k)
        if log is not None:
            out[k] = np.concatenate([log[b, : res.length[b]] for b in np.flatnonzero(ok)] or [np.zeros((0, 3))])
    return out


def _simulate_batch(*, kp: Any = 200.0, kd: Any = 30.0, **kw: Any) -> Any:
    controller = cbatch.BatchPDGravity(RRR, kp, kd)  # (B, n) gains give B
    return _batch_summary(batch.simulate_batch(sim.Plant(RRR), controller, **kw))


def _run_sweep(**kw: Any) -> Any:
    """A tiny in-process sweep. A valid ``t_final`` above 0.05 s runs as 0.05 s: its cost grows with it (180 s
    of hw6 is minutes of honest work, not a hang), and it takes the same checks as any valid value."""
    t = kw.get("t_final")
    if isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) and 0.05 < t <= 1e4:
        kw["t_final"] = 0.05
    return _sweep_summary(sweep.run_sweep(workers=0, plots=False, **kw))


def _sweep_summary(out: Any) -> Any:
    """A sweep's rows: every sample ``ok`` with finite numbers, or its status naming its failure (its
    metric columns NaN by design: ``fail_time`` is NaN for an ``ok`` sample, the metrics for a failed one)."""
    rows = out.rows if hasattr(out, "rows") else out
    keep = []
    for r in rows:
        if r.get("status", "ok") != "ok":
            continue
        keep.append({k: (-1.0 if k == "settling_time" and v == math.inf else v) for k, v in r.items()
                     if k != "fail_time" and not isinstance(v, str)})
    return keep


def _csv_file(text: Any) -> Any:
    """``read_table`` of a file holding ``text`` (str or bytes as written); the row count and the columns."""
    with tempfile.TemporaryDirectory(prefix="acs_fuzz_") as tmp:
        path = Path(tmp) / "samples.csv"
        if isinstance(text, bytes):
            path.write_bytes(text)
        elif isinstance(text, str):
            path.write_text(text)
        else:
            return sweep.read_table(text)  # not file content: read_table's own argument, as given
        rows = sweep.read_table(path)
    return len(rows), sorted({k for r in rows for k in r})


_CSV = "sample,wn,status,e_J1\n0,4.0,ok,0.001\n1,8.0,diverged,nan\n"

_GRIDS = ["wn", "wn=", "wn=1:2", "wn=1:2:3:4", "wn=a:b:3", "wn=1:2:0", "wn=1:2:-5", "wn=1:2:1e9", "wn=nan",
          "wn=inf", "wn=-1", "wn=0", "wn=1e300", "wn=2e6", "wn=1,,2", "wn=1:2:2.5", "law=pd_g", "law=nope",
          "law=", "zeta=0:1:100001", "nonsense=1", "=1", "wn=１", "wn=1_0", "wn=0x10", " wn = 4 ", "wn=4\n",
          "wn=4=5", "wn=4;rm", "wn=" + "9" * 400, "wn=1:1e308:3"]

#: a finite ωn or ζ too large for the gains they make (Kp = ωn² J, Kd = 2 ζ ωn J) is refused by that gain's name
_GAINS = {"wn": ("kp",), "zeta": ("kd",)}

BATCH_TARGETS: list[Target] = [
    # ----------------------------------------------------------------- acs.batch
    Target("simulate_batch", _simulate_batch,
           {"q0": Q3B, "v0": V3B, "reference": fixed(_joint_ref()), "t_final": 0.02, "dt": 1e-3, "substeps": 2,
            "method": "rk4", "threads": 1, "v_max": 1e3, "log": True, "log_pose": True, "settle_from": 0.005,
            "settle_band": 0.02, "name": "fuzz", "block": 1, "kp": np.full((2, 3), 200.0), "kd": np.full((2, 3), 30.0)},
           {"kp": ("kp",), "kd": ("kd",)}),
    Target("simulate_batch/shared row, no logs", _simulate_batch,
           {"q0": Q3, "v0": V3, "reference": fixed(_joint_ref()), "t_final": 0.01, "dt": 2e-3, "method": "euler",
            "log": False, "block": None, "settle_from": 0.0}),
    # ----------------------------------------------------------------- acs.loop
    Target("loop.simulate", lambda **kw: acs.loop.simulate(LOOP_RRR, log_pose=False, **kw),
           {"wn": 4.0, "zeta": 1.0, "name": "fuzz"}, _GAINS),
    Target("loop.simulate_batch", lambda **kw: _batch_summary(acs.loop.simulate_batch(LOOP_RRR, **kw)),
           {"params": {"wn": np.array([2.0, 4.0])}, "threads": 1, "log": True, "settle_from": 0.0,
            "settle_band": 0.02, "block": 1}, {"params": ("wn", "params")}),
    Target("loop.simulate_batch/wn", lambda wn, zeta: _batch_summary(acs.loop.simulate_batch(
        LOOP_RRR, {"wn": wn, "zeta": zeta}, log=False)), {"wn": np.array([2.0, 4.0]), "zeta": 1.0},
           {"wn": ("params", "kp"), "zeta": ("params", "kd")}),
    Target("Loop.with_timing", lambda **kw: acs.loop.simulate(LOOP_RRR.with_timing(**kw), log_pose=False),
           {"t_final": 0.01, "dt": 2e-3, "substeps": 1, "method": "rk4", "v_max": 1e3}),
    Target("loop.linearize", _reim(lambda **kw: acs.loop.linearize(LOOP_RRR, **kw).poles), {"wn": 4.0, "zeta": 1.0},
           _GAINS),
    # ----------------------------------------------------------------- acs.sweep
    Target("sweep.parse_grid", lambda text: sweep.parse_grid(text, HW6), {"text": "wn=1:20:4"},
           {"text": ("--grid", "of hw6", "of law")}, extra={"text": _GRIDS}),
    Target("sweep.parse_percent", sweep.parse_percent, {"text": "10%"}, {"text": ("--mass-error",)},
           extra={"text": ["%", "10%%", "100%", "-1%", "nan%", "inf", "1e400%", " 5 % ", "0x1%", "½%", "99.9999%"]}),
    Target("sweep.sample_table", lambda **kw: sweep.sample_table(HW6, RRR, **kw),
           {"grids": ["wn=2:8:3", "zeta=0.7,1.0"], "samples": None, "mass_error": None, "seed": 0},
           {"grids": ("--grid", "of hw6", "of law", "samples"), "samples": ("--samples",),
            "mass_error": ("--mass-error",), "seed": ("--seed",)},
           extra={"grids": [[g] for g in _GRIDS] + [["wn=1:2:1000", "zeta=0:1:1001"], ["wn=2", "wn=3"], "wn=2"],
                  "mass_error": [1.0, -0.1, math.nan, "10%"], "samples": [0, 10**7, 2.0]}),
    Target("sweep.sample_table/mass error", lambda **kw: sweep.sample_table(sweep.get_spec("hw7"), RRR, **kw),
           {"grids": [], "samples": 3, "mass_error": 0.1, "seed": 7},
           {"grids": ("--grid",), "samples": ("--samples",), "mass_error": ("--mass-error",), "seed": ("--seed",)},
           extra={"seed": [-1, 2**64, 2**64 - 1, 1.5, "7"], "mass_error": ["10%", "100%", "x%"]}),
    Target("sweep.run_sweep", _run_sweep,
           {"name": "hw6", "robot_name": "rrr", "grids": ["wn=2,6"], "samples": None, "mass_error": None, "seed": 0,
            "chunk_size": 1, "threads": 1, "quick": True, "t_final": 0.02, "q": None},
           {"name": ("sweepable experiment",), "robot_name": ("--robot", "robot"), "grids": ("--grid",),
            "samples": ("--samples",), "mass_error": ("--mass-error",), "seed": ("--seed",),
            "chunk_size": ("chunk",), "threads": ("--threads", "threads"), "t_final": ("--t-final", "t_final"),
            "q": ("--q", "q")},
           extra={"t_final": [1e-9, 1e9, 0.0015, 1e-3], "q": [[0.1, 0.2], [math.nan, 0.0, 0.0], [100.0, 0.0, 0.0]],
                  "threads": [0, 10**5, 300], "chunk_size": [0, 2**62]}),
    Target("sweep.read_table", _csv_file, {"text": _CSV}, {"text": ("samples.csv", "text", "table")},
           extra={"text": [b"\xff\xfe\x00garbage", "sample,wn\n0\n", "sample,wn\n0,1,2,3\n", "", "\n\n",
                           "a" * 100_000, "\x00\x00", 'a,b\n"unclosed,1\n', "sample\n" + "1\n" * 1000,
                           "/nonexistent/samples.csv", Path("/nonexistent/samples.csv"), Path("/")]}),
]
TARGETS += BATCH_TARGETS


@pytest.mark.parametrize("target", TARGETS, ids=[t.name for t in TARGETS])
def test_valid_arguments_give_finite_results(target: Target) -> None:
    """The valid arguments themselves must pass (otherwise the fuzzing below tests nothing)."""
    check(target, None, None)


@pytest.mark.parametrize("target", [t for t in TARGETS if t.fuzzable()], ids=[t.name for t in TARGETS if t.fuzzable()])
@FUZZ
@given(data=st.data())
def test_hostile_argument_gives_acs_error_or_finite_result(target: Target, data: st.DataObject) -> None:
    corrupt = data.draw(st.sampled_from(target.fuzzable()), label="argument")
    strategy = hostile(target.args[corrupt])
    if corrupt in target.extra:
        strategy = st.one_of(st.sampled_from(target.extra[corrupt]), strategy)
    bad = data.draw(strategy, label="value")
    check(target, corrupt, bad)


# ------------------------------------------------------------------------------ what the fuzzing found in acs.linear


class _Bisections:
    """``build`` for stability_boundary that counts its calls and stops a runaway bisection (the test stays
    bounded: ``tol=0`` used to bisect forever, 58 435 linearizations in 60 s)."""

    def __init__(self, limit: int = 2000) -> None:
        self.calls, self.limit, self.model = 0, limit, _stability_boundary()

    def __call__(self, p: float) -> Any:
        self.calls += 1
        if self.calls > self.limit:
            raise RuntimeError(f"bisection still running after {self.limit} calls")
        return self.model(p)


@pytest.mark.parametrize("tol", [0.0, 1e-300, -1e-4, math.nan, math.inf, 1.0, "1e-4", None])
def test_stability_boundary_refuses_a_tolerance_it_cannot_reach(tol) -> None:
    build = _Bisections()
    with pytest.raises(InputValueError, match="^tol: "):
        lin.stability_boundary(build, 1.0, 10.0, tol=tol)
    assert build.calls == 0  # refused before any linearization


def test_stability_boundary_bisects_to_its_tolerance() -> None:
    """One pole at p − 5: is_stable counts Re λ < −1e-9 as decaying, so the model changes at p* = 5 − 1e-9;
    found to the relative tol (and the rounding of 5), in log2(9 / (5 tol)) + 2 builds."""
    for tol in (1e-4, 1e-12, 1e-15):
        build = _Bisections()
        p = lin.stability_boundary(build, 1.0, 10.0, tol=tol)
        assert abs(p - (5.0 - 1e-9)) <= tol * 5.0 + 2e-15
        assert build.calls <= math.ceil(math.log2(9.0 / (5.0 * tol))) + 3


@pytest.mark.parametrize("arg", ["lo", "hi"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, "1", None])
def test_stability_boundary_refuses_non_finite_ends(arg, bad) -> None:
    kw = {"lo": 1.0, "hi": 10.0, arg: bad}
    with pytest.raises(InputValueError, match=f"^{arg}: must be a finite number"):
        lin.stability_boundary(_Bisections(), **kw)


@pytest.mark.parametrize("arg, bad", [("t_max", math.nan), ("t_max", 0.0), ("t_max", -1.0), ("t_max", math.inf),
                                      ("band", math.nan), ("band", 0.0), ("t_max", "5")])
def test_settling_time_refuses_bad_horizons(arg, bad) -> None:
    with pytest.raises(InputValueError, match=f"^{arg}: must be a finite number > 0"):
        lin.settling_time(LIN_RRR, **{arg: bad})


def test_match_poles_and_discrete_to_continuous_refuse_what_has_no_answer() -> None:
    with pytest.raises(InputValueError, match="^a: expected a 1-D array of finite poles"):
        lin.match_poles([math.nan], [1.0])
    with pytest.raises(InputValueError, match="^b: expected a 1-D array of finite poles"):
        lin.match_poles([1.0], [complex(1.0, math.inf)])
    with pytest.raises(InputValueError, match="^a: expected a 1-D array"):
        lin.match_poles(1.0, 1.0)
    with pytest.raises(InputValueError, match="^z: every pole must be finite and nonzero"):
        lin.discrete_to_continuous([0.0], 1e-3)
    with pytest.raises(InputValueError, match="^z: every pole must be finite and nonzero"):
        lin.discrete_to_continuous([0.5, math.nan], 1e-3)
    # and what they are for: s = ln z / dt, exp(s dt) = z; the assignment pairs nearest poles
    z = np.array([0.9, 0.5 + 0.3j, -0.2])
    np.testing.assert_allclose(np.exp(lin.discrete_to_continuous(z, 1e-3) * 1e-3), z, rtol=1e-14)
    a, b = lin.match_poles([-1.0, -2.0, -3.0], [-3.1, -0.9, -2.2])
    np.testing.assert_array_equal(a, [-1.0, -2.0, -3.0])
    np.testing.assert_array_equal(b, [-0.9, -2.2, -3.1])


# ------------------------------------------------------------------ what the fuzzing found in batch, loop, sweep


def _table_file(tmp_path: Path, content: str | bytes) -> Path:
    path = tmp_path / "samples.csv"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    return path


@pytest.mark.parametrize("call, match", [
    (lambda tmp: sweep.parse_grid(math.nan, HW6), "^--grid: expected a text"),
    (lambda tmp: sweep.sample_table(HW6, RRR, grids="wn=2"), "^--grid: expected a list"),
    (lambda tmp: sweep.sample_table(HW6, RRR, grids=None), "^--grid: expected a list"),
    (lambda tmp: sweep.sample_table(sweep.get_spec("hw7"), RRR, samples=3, mass_error=-math.inf),
     r"^--mass-error: expected a fraction in \[0, 1\)"),
    (lambda tmp: sweep.read_table(1.5), "^read_table: expected the path"),
    (lambda tmp: sweep.read_table(tmp / "missing.csv"), "missing.csv: cannot read the table"),
    (lambda tmp: sweep.read_table(_table_file(tmp, b"\xff\xfe\x00garbage")), r"samples.csv: not a sweep table"),
    (lambda tmp: sweep.read_table(_table_file(tmp, "sample,wn\n0\n")), "line 2 has 1 fields, the header 2"),
    (lambda tmp: sweep.read_table(_table_file(tmp, "sample,wn\n0,1,2\n")), "line 2 has 3 fields, the header 2"),
    (lambda tmp: sweep.run_sweep(["hw6"], workers=0), "sweepable experiment"),
    (lambda tmp: sweep.run_sweep("hw6", ["rrr"], workers=0), "^--robot: expected a robot name"),
    (lambda tmp: sweep.run_sweep("hw6", "rrr", t_final="1.0", workers=0), "^--t-final: must be a positive number"),
    (lambda tmp: sweep.run_sweep("hw6", "rrr", q=1e308, workers=0), "^--q: expected a list of joint values"),
    (lambda tmp: acs.loop.simulate_batch(LOOP_RRR, math.nan), "^params: expected a mapping"),
    (lambda tmp: acs.loop.simulate_batch(LOOP_RRR, {"wn": [1.0, [2.0, 3.0]]}), "^params: expected one value"),
    (lambda tmp: acs.loop.simulate_batch(LOOP_RRR, {"wn": [math.nan, 4.0]}), "^wn: must be"),
    (lambda tmp: acs.loop.simulate_batch(LOOP_RRR, {"wn": [2.0, 4.0], "zeta": -1.0}), "^zeta: must be"),
    (lambda tmp: _simulate_batch(q0=Q3B, reference=_joint_ref(), t_final=0.01, dt=1e-3, kd=1 + 1j),
     "^kd: expected real numbers, got complex"),
])
def test_batch_loop_and_sweep_refuse_what_the_fuzzing_found(tmp_path: Path, call, match) -> None:
    """Each was a TypeError, ValueError, OverflowError, UnicodeDecodeError or ComplexWarning (or, for the
    batched law's ωn = NaN, an error naming the derived gain kp): now one InputValueError naming the argument."""
    with pytest.raises(AcsError, match=match):
        call(tmp_path)


def test_batch_overflowing_state_is_declared_diverged_without_a_warning() -> None:
    """ζ = 2⁷⁰ makes Kd ≈ 1e21: the rollouts overflow within a period; the lockstep guard declares them
    diverged instead of numpy's "overflow encountered in dot" escaping."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = acs.loop.simulate_batch(LOOP_RRR, {"wn": np.array([2.0, 4.0]), "zeta": 2.0**70}, log=False)
    assert list(res.status) == ["diverged", "diverged"]
    assert all("simulation diverged" in m for m in res.message)
    assert np.all(np.isfinite(res.final_q)) and np.all(np.isfinite(res.final_v))


def test_loop_batch_takes_an_object_array_of_numbers_as_the_numbers() -> None:
    """``{"wn": np.array([2.0, 4.0], dtype=object)}`` raised AttributeError (a float has no ``.item()``)."""
    as_objects = acs.loop.simulate_batch(LOOP_RRR, {"wn": np.array([2.0, 4.0], dtype=object)}, log=False)
    as_floats = acs.loop.simulate_batch(LOOP_RRR, {"wn": np.array([2.0, 4.0])}, log=False)
    np.testing.assert_array_equal(as_objects.final_q, as_floats.final_q)
    assert list(as_objects.status) == ["ok", "ok"]


def test_zzz_tally() -> None:
    """Print (and optionally write) the tally; in collect mode fail with every failure listed."""
    summary = dict(TALLY)
    summary["examples per target"] = EXAMPLES
    summary["targets"] = len(TARGETS)
    print("\nfuzz tally:", json.dumps(summary))
    if REPORT:
        with open(REPORT, "w") as fh:
            json.dump({"tally": summary, "failures": FAILURES}, fh, indent=1)
    if COLLECT and FAILURES:
        pytest.fail(f"{len(FAILURES)} fuzz failures:\n" + "\n".join(FAILURES[:200]), pytrace=False)


def _excitation_with_kd_zero(_robot):
    return adaptive.excitation(adaptive.Link1Regressor(), traj.sinusoid(0.5, 1.0), t0=0.0, period=1.0, samples=4,
                               kd=0.0, lam=1.0, gamma=1.0)


@pytest.mark.parametrize("call, match", [
    # numpy's overflow in dot (B̂ = 1e-180 B): the offset grows as 1/s_B
    (lambda r: joint.inverse_dynamics_gravity_offset(r, 100.0, np.zeros(3), mass_matrix_scale=1e-180),
     "^mass_matrix_scale: must be at least"),
    # numpy's divide by zero: the s dynamics divide by K_D + F
    (_excitation_with_kd_zero, "^kd: K_D"),
    # Pinocchio's RuntimeError "The 3d inertia should be symmetric / positive"
    (lambda r: ident.parameters_from_links(r, np.ones(3), np.zeros((3, 3)),
                                           np.array([np.eye(3), [[1, 2, 0], [0, 1, 0], [0, 0, 1]], np.eye(3)])),
     r"^inertias\[1\]: an inertia tensor must be symmetric"),
    (lambda r: ident.parameters_from_links(r, np.ones(3), np.zeros((3, 3)),
                                           np.array([np.eye(3), -np.eye(3), np.eye(3)])),
     r"^inertias\[1\]: an inertia tensor must be positive semi-definite"),
    # an error naming q1 for an empty q0, and a message over two lines
    (lambda r: traj.step([], [0.0, 0.0, 0.0]), "^q0: expected at least one joint"),
    (lambda r: joint.critically_damped_gains(np.zeros((2, 2))), r"^wn: must be positive[^\n]*$"),
    # an error naming kp (K_P / M_d overflowing) for a desired mass of 1e-300 kg
    (lambda r: interaction.ForceControlInnerPosition(r, 1e-300, 10.0, 100.0, 1.0, 1.0), "^md: the desired mass"),
])
def test_old_targets_refuse_what_the_long_fuzz_run_found(rrr, call, match) -> None:
    """Found by ``ACS_FUZZ_EXAMPLES=60``: each raised a numpy or Pinocchio exception, or an AcsError naming
    another argument or spread over lines; now one AcsError naming the argument, on one line."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(AcsError, match=match):
            call(rrr)


def test_joint_path_pose_reference_takes_a_time_given_as_a_one_element_array(rrr) -> None:
    """The fuzzer's t = array([1.]): the reference is evaluated at the checked float time (it was a ValueError)."""
    ref = task.JointPathPoseReference(rrr, traj.quintic(rrr.home(), rrr.home() + 0.1, 2.0))
    np.testing.assert_array_equal(ref(np.array([1.0])).x, ref(1.0).x)
