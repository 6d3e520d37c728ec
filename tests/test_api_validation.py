"""Issue 9 §10 and §12: the API refuses what the command line refuses, with an AcsError naming the
argument — the probe's reproducers, one by one (tests/test_fuzz.py covers their classes)."""
from __future__ import annotations

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

from acs import dynamics as dyn
from acs import environment as env
from acs import ik as ikm
from acs import kinematics as kin
from acs import sim
from acs import trajectory as traj
from acs.control import joint, task
from acs.control.base import PoseReference, Reference, State
from acs.errors import (
    AcsError,
    DimensionError,
    InputValueError,
    SimulationError,
    as_bool,
    as_finite_scalar,
    as_int,
    as_positive,
    as_vector,
    finite_result,
)

Q3 = np.array([0.3, 0.6, -0.9])
Q6 = np.array([0.1, -0.3, 0.4, 0.2, 0.7, -0.2])


# ------------------------------------------------------------------------------ shared validators


@pytest.mark.parametrize("value", [1 + 2j, np.complex128(1.0), np.array([1.0, 2.0, 3.0], dtype=complex),
                                   [1 + 0j, 0, 0]])
def test_as_vector_refuses_complex_even_with_zero_imaginary_part(value):
    with pytest.raises(InputValueError, match=r"^q: expected real numbers"):
        as_vector(value if np.size(value) == 3 else [value, 0, 0], 3, "q")


def test_validators_name_the_argument_and_refuse_what_float_would_accept():
    for call, pattern in [
        (lambda: as_finite_scalar(True, "dt"), r"^dt: expected a number"),
        (lambda: as_finite_scalar("1.0", "dt"), r"^dt: expected a number"),
        (lambda: as_finite_scalar(math.nan, "dt"), r"^dt: must be finite"),
        (lambda: as_finite_scalar(1e308, "dt"), r"^dt: .* larger than"),
        (lambda: as_positive(-1.0, "damping"), r"^damping: must be > 0"),
        (lambda: as_positive(0.0, "damping"), r"^damping: must be > 0"),
        (lambda: as_int(2.5, "max_iter"), r"^max_iter: expected a whole number"),
        (lambda: as_int(True, "max_iter"), r"^max_iter: expected a whole number"),
        (lambda: as_int(0, "max_iter", minimum=1), r"^max_iter: must be ≥ 1"),
        (lambda: as_bool("no", "warn"), r"^warn: expected True or False"),
        (lambda: as_vector([0.0, 1e200, 0.0], 3, "v"), r"^v: entries \[1\] are larger than 1e\+100"),
    ]:
        with pytest.raises(InputValueError, match=pattern):
            call()
    assert as_positive(0.0, "damping", allow_zero=True) == 0.0
    assert as_int(np.int64(3), "n") == 3 and type(as_int(np.int64(3), "n")) is int
    assert as_finite_scalar(np.float64(2.5), "x") == 2.5


def test_finite_result_names_the_largest_input():
    out = np.array([1.0, math.inf])
    with pytest.raises(InputValueError, match=r"^v: C\(q, v\) is not finite .*\|v\| ≤ 1e\+90"):
        finite_result(out, "C(q, v)", q=np.ones(3), v=np.full(3, 1e90))
    ok = np.ones(2)
    assert finite_result(ok, "x", a=ok) is ok


# ------------------------------------------------------------------------------ §10: the API as strict as the CLI


def test_planar_surface_1e9_with_one_substep_is_refused_not_a_made_up_force(rrr):
    # the probe: PlanarSurface(1e9), substeps=1 -> status ok, 5e5 N, the arm 5.8 m off
    p = kin.fk(rrr, Q3)[:3, 3]
    surface = env.PlanarSurface(1e9, rest=float(p[2]) - 1e-3)
    plant = sim.Plant(rrr, environment=surface)
    ctrl = joint.PDGravity(rrr, 200.0, 30.0)
    m_n = dyn.effective_mass(rrr, Q3, surface.normal)
    omega_h = math.sqrt(1e9 / m_n) * 1e-3
    assert omega_h > env.STABILITY_LIMIT["rk4"]  # the premise: far beyond RK4's stability region
    with pytest.raises(SimulationError, match=r"^substeps: .*stability limit.*use substeps ≥ (\d+)") as info:
        sim.simulate(plant, ctrl, q0=Q3, reference=Reference(Q3, np.zeros(3), np.zeros(3)), t_final=0.01,
                     dt=1e-3, substeps=1)
    # the substeps it names are the ones plan_contact_steps would choose (the CLI's rule)
    needed = int(info.value.args[0].split("use substeps ≥ ")[1].split()[0])
    assert needed == env.choose_substeps(1e-3, env.safe_step(1e9, m_n))


def test_contact_step_between_accuracy_and_stability_limits_warns_and_runs(rrr):
    p = kin.fk(rrr, Q3)[:3, 3]
    m_n = dyn.effective_mass(rrr, Q3, (0.0, 0.0, 1.0))
    k = m_n * (1.0 / 1e-3) ** 2  # ω_c h = 1 at h = 1 ms: stable for RK4, above the 0.2 accuracy fraction
    surface = env.PlanarSurface(k, rest=float(p[2]) - 1e-4)
    plant = sim.Plant(rrr, environment=surface)
    with pytest.warns(UserWarning, match=r"integration step 0.001 s is too large for contact stiffness"):
        res = sim.simulate(plant, joint.PDGravity(rrr, 200.0, 30.0), q0=Q3,
                           reference=Reference(Q3, np.zeros(3), np.zeros(3)), t_final=0.01, dt=1e-3, substeps=1)
    assert res.status == "ok"
    choice = env.plan_contact_steps(rrr, Q3, surface, 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the planned substeps: no warning at all
        env.check_integration_step(rrr, Q3, surface, 1e-3, choice.substeps)


@pytest.mark.parametrize("v_max, pattern", [(math.nan, "must be finite"), (-1.0, "must be > 0"), (0.0, "must be > 0"),
                                            ("1e3", "expected a number")])
def test_simulate_v_max_is_validated(rrr, v_max, pattern):
    # v_max = nan switched the divergence guard off; -1 acted as 1 (v_max² in the guard)
    with pytest.raises(InputValueError, match=rf"^v_max: {pattern}"):
        sim.simulate(sim.Plant(rrr), joint.PD(rrr, 10.0, 1.0), q0=Q3, reference=Reference(Q3, Q3 * 0, Q3 * 0),
                     t_final=0.01, dt=1e-3, v_max=v_max)


@pytest.mark.parametrize("damping", [-1.0, 0.0, math.nan, math.inf, "x", 1 + 0j])
def test_operational_space_damping_is_validated(irb1600, damping):
    # damping = -1 gave a negative-definite Λ at a singular pose, nan a non-finite one
    with pytest.raises(InputValueError, match=r"^damping: "):
        dyn.operational_space(irb1600, np.zeros(6), damping=damping)


def test_operational_space_at_a_singular_pose_stays_positive_definite(irb1600):
    os_ = dyn.operational_space(irb1600, np.zeros(6), damping=1e-6)
    assert os_.singular
    assert np.all(np.isfinite(os_.Lambda)) and np.min(np.linalg.eigvalsh(os_.Lambda)) > 0


@pytest.mark.parametrize("rows", [[7], [-1], slice(0, 0), slice(5, 2), [0, 0], [], "xyz", [1.5], slice(0, 6, 0)])
def test_operational_space_rows_are_validated(irb1600, rows):
    # rows=[7] raised IndexError, rows=slice(0, 0) LinAlgError
    with pytest.raises(InputValueError, match=r"^rows: "):
        dyn.operational_space(irb1600, Q6, rows=rows)


def test_operational_space_rows_list_equals_slice(irb1600):
    a = dyn.operational_space(irb1600, Q6, np.full(6, 0.1), rows=[0, 1, 2])
    b = dyn.operational_space(irb1600, Q6, np.full(6, 0.1), rows=slice(0, 3))
    np.testing.assert_allclose(a.Lambda, b.Lambda, rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.mu, b.mu, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("R", [np.full((3, 3), math.nan), np.eye(2), np.eye(4), np.eye(3) * 2, "x",
                               np.eye(3, dtype=complex)])
def test_zyz_from_rotation_refuses_non_rotations(R):
    # zyz_from_rotation(NaN) returned numbers; np.eye(2) raised IndexError
    with pytest.raises(AcsError, match=r"^R: "):
        kin.zyz_from_rotation(R)


def test_zyz_from_rotation_round_trip_still_holds():
    phi = np.array([0.3, 1.1, -0.7])
    np.testing.assert_allclose(kin.zyz_from_rotation(kin.rotation_from_zyz(phi)), phi, rtol=0, atol=1e-12)


def test_cli_hw3_with_a_huge_velocity_is_one_error_line_exit_2(tmp_path):
    # `acs hw3 --v 1e308 …` printed NaN tables with exit 0
    proc = subprocess.run([sys.executable, "-m", "acs", "hw3", "--robot", "rrr", "--v", "1e308", "1", "1",
                           "--out", str(tmp_path / "hw3")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert proc.stderr.strip().splitlines()[-1].startswith("acs: error: --v: ")
    assert "nan" not in proc.stdout.lower()


# ------------------------------------------------------------------------------ §12: the probe's non-acs exceptions


@pytest.mark.parametrize("frame", [2.5, [1], True, None.__class__])
def test_fk_frame_of_a_wrong_type_is_an_acs_error(rrr, frame):
    # kin.fk(r, q, 2.5) raised Boost.Python.ArgumentError
    with pytest.raises(InputValueError, match=r"^frame: "):
        kin.fk(rrr, Q3, frame)


@pytest.mark.parametrize("target", ["x", [1 + 1j, 0, 0], [[1.0, 2.0], [3.0]], None])
def test_ik_target_of_a_wrong_type_is_an_acs_error(rrr, target):
    # ik.ik(r, "x") raised ValueError
    with pytest.raises(InputValueError, match=r"^target: "):
        ikm.ik(rrr, target)


@pytest.mark.parametrize("kw, name", [({"damping": 1e300}, "damping"), ({"max_iter": 2.5}, "max_iter"),
                                      ({"max_iter": 2**63}, "max_iter"), ({"restarts": -1}, "restarts"),
                                      ({"tol": math.nan}, "tol"), ({"rng": "seed"}, "rng"),
                                      ({"position_only": "yes"}, "position_only")])
def test_ik_numeric_options_are_validated(rrr, kw, name):
    # damping=1e300 raised OverflowError, max_iter=2.5 TypeError (and 2**63 would loop for ever)
    with pytest.raises(InputValueError, match=rf"^{name}: "):
        ikm.ik_numeric(rrr, kin.fk(rrr, Q3)[:3, 3], **kw)


def test_operational_space_pd_with_a_huge_gain_is_an_acs_error(irb1600):
    # OperationalSpacePD(r, 1e308, 1) raised LinAlgError
    with pytest.raises(InputValueError, match=r"^kp: "):
        task.OperationalSpacePD(irb1600, 1e308, 1.0)


@pytest.mark.parametrize("field, value", [("v", np.zeros(2)), ("v", np.zeros((3, 1, 2))), ("a", "x"),
                                          ("q", [math.nan, 0, 0]), ("v", np.zeros(3, dtype=complex))])
def test_reference_checks_its_vectors(field, value):
    kw = {"q": np.zeros(3), "v": np.zeros(3), "a": np.zeros(3), field: value}
    with pytest.raises(AcsError, match=rf"^Reference\.{field}: "):
        Reference(**kw)


def test_controller_refuses_a_reference_of_the_wrong_length(rrr):
    # a wrong-shape Reference raised numpy's broadcast ValueError inside the controller
    ref = Reference(np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(DimensionError, match=r"^Reference\.q/v/a: PD on 3 joints"):
        joint.PD(rrr, 10.0, 1.0)(0.0, State(Q3, np.zeros(3)), ref)


def test_pose_reference_checks_its_vectors_and_the_force():
    with pytest.raises(DimensionError, match=r"^PoseReference\.xd: expected 6 entries"):
        PoseReference(np.zeros(6), np.zeros(3), np.zeros(6))
    with pytest.raises(InputValueError, match=r"^PoseReference\.force: "):
        PoseReference(np.zeros(3), np.zeros(3), np.zeros(3), force=[math.inf, 0, 0])
    r = PoseReference([0.1, 0.2, 0.3], [0, 0, 0], [0, 0, 0])  # lists become float arrays
    assert r.x.dtype == np.float64 and r.x.shape == (3,)


def test_trajectory_references_are_unchecked_but_finite_by_construction():
    # the generators validate once at construction and build their references unchecked (hot path)
    q = traj.quintic(np.zeros(3), np.ones(3), 1.0)
    ref = q(0.5)
    assert isinstance(ref, Reference) and np.all(np.isfinite(ref.q))
    with pytest.raises(InputValueError, match=r"^t: "):
        q(math.nan)
    with pytest.raises(InputValueError, match=r"^(T|q0|qf|af): the quintic is not finite"):
        traj.quintic_coefficients(np.zeros(3), np.ones(3), 1e-200)
    np.testing.assert_allclose(traj.quintic_coefficients([0.0], [1.0], 2.0)[0],
                               [0, 0, 0, 10 / 8, -15 / 16, 6 / 32], rtol=1e-14, atol=1e-15)


def test_parallel_force_position_accepts_a_three_entry_force(rrr):
    # pose_setpoint documents force (3,) or (6,); the force loop required 6 entries
    from acs.control import interaction

    ctrl = interaction.ParallelForcePosition(rrr, 1.0, 50.0, 500.0, 0.5, 2.0, force_rows=[2])
    x = kin.fk(rrr, Q3)[:3, 3]
    f3 = ctrl(0.0, State(Q3, np.zeros(3), np.zeros(6)), PoseReference(x, np.zeros(3), np.zeros(3), [0, 0, 5.0]))
    ctrl.reset()
    f6 = ctrl(0.0, State(Q3, np.zeros(3), np.zeros(6)),
              PoseReference(x, np.zeros(3), np.zeros(3), [0, 0, 5.0, 0, 0, 0]))
    np.testing.assert_array_equal(f3, f6)
