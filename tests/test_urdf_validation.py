"""Crafted URDFs (issue 9 §2, §3, §4, §9, §13): each is refused at load time with one clear error naming the
link or joint — before Pinocchio builds anything, and with none of urdfdom's own lines on stderr — or loads
and behaves as stated (continuous joints, mesh files that acs must not open).

Independent checks: a mesh file outside the allowed folders is watched with inotify (the kernel reports any
open of it, by Python or by Pinocchio's C++); a continuous joint's dynamics are compared with the same arm
declared revolute; the refusals are checked on the message and on stderr at the file-descriptor level.
"""
from __future__ import annotations

import ctypes
import os
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

import acs
from acs import robot as robot_mod
from acs.dynamics import gravity, mass_matrix
from acs.errors import AcsError, InputValueError, PhysicalConsistencyWarning, URDFError

INERTIAL = ('<inertial><origin xyz="0.25 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="0" iyz="0"/></inertial>')
GOOD = dict(mass="1", ixx="0.001", iyy="0.02", izz="0.02", ixy="0")
LIMIT = '<limit lower="-3" upper="3" effort="100" velocity="2"/>'


def arm(n: int = 2, *, name: str = "probe", inertial: str | None = None, link1: str = "", joint_type: str = "revolute",
        limit: str = LIMIT, joint1: str = "", joint2: str = "", origin: str = "0 0 0", axis: str = "0 0 1",
        head: str = "") -> str:
    """A planar chain of ``n`` revolute joints (z axes, 0.5 m links); the keywords alter link l1 / joints j1, j2."""
    links = ['<link name="base"/>']
    joints = []
    for i in range(1, n + 1):
        inert = (inertial if inertial is not None else INERTIAL.format(**GOOD)) if i == 1 else INERTIAL.format(**GOOD)
        links.append(f'<link name="l{i}">{inert}{link1 if i == 1 else ""}</link>')
        parent = "base" if i == 1 else f"l{i - 1}"
        jt, lim, org, ax = (joint_type, limit, origin, axis) if i == 1 else ("revolute", LIMIT, "0.5 0 0", "0 0 1")
        extra = joint1 if i == 1 else joint2 if i == 2 else ""
        joints.append(f'<joint name="j{i}" type="{jt}"><parent link="{parent}"/><child link="l{i}"/>'
                      f'<origin xyz="{org}"/><axis xyz="{ax}"/>{lim}{extra}</joint>')
    return f'<?xml version="1.0"?>{head}<robot name="{name}">' + "".join(links + joints) + "</robot>"


def inertial(**kw: str) -> str:
    return INERTIAL.format(**{**GOOD, **kw})


def fixed_chain(n_fixed: int) -> str:
    body = ['<link name="base"/>', f'<link name="l1">{inertial()}</link>',
            '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
            f'{LIMIT}</joint>']
    for i in range(n_fixed):
        body.append(f'<link name="f{i}"/>')
        body.append(f'<joint name="fj{i}" type="fixed"><parent link="{"l1" if i == 0 else f"f{i - 1}"}"/>'
                    f'<child link="f{i}"/></joint>')
    return '<?xml version="1.0"?><robot name="fixed">' + "".join(body) + "</robot>"


# (id, URDF text, a substring of the one error line: it names the link or joint and the problem)
REFUSED = [
    # §9 inertias
    ("inertia nan", arm(inertial=inertial(iyy="nan")), "link 'l1': inertia iyy = 'nan' is not finite"),
    ("inertia inf", arm(inertial=inertial(izz="inf")), "link 'l1': inertia izz = 'inf' is not finite"),
    ("inertia text", arm(inertial=inertial(ixx="big")), "link 'l1': inertia ixx = 'big' is not a number"),
    ("inertia empty", arm(inertial='<inertial><mass value="1"/><inertia/></inertial>'),
     "link 'l1': <inertia> lacks ixx, ixy, ixz, iyy, iyz, izz"),
    ("inertia partial", arm(inertial='<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1"/></inertial>'),
     "link 'l1': <inertia> lacks ixy, ixz, iyz, izz"),
    ("inertia absent", arm(inertial='<inertial><mass value="1"/></inertial>'),
     "link 'l1': <inertial> has no <inertia>"),
    ("inertia negative", arm(inertial=inertial(ixx="-0.5")), "link 'l1': the inertia is not positive semi-definite"),
    ("inertia off-diagonal", arm(inertial=inertial(ixx="0.02", ixy="0.05")),
     "link 'l1': the inertia is not positive semi-definite"),
    ("inertia huge", arm(inertial=inertial(ixx="1e300", iyy="1e300", izz="1e300")),
     "link 'l1': the inertia's principal moments 1e+300, 1e+300, 1e+300 kg m² are beyond 1e+06 kg m²"),
    # §13 masses (were "move no mass or inertia")
    ("mass heavy", arm(inertial=inertial(mass="heavy")), "link 'l1': mass = 'heavy' is not a number"),
    ("mass nan", arm(inertial=inertial(mass="nan")), "link 'l1': mass = 'nan' is not finite"),
    ("mass inf", arm(inertial=inertial(mass="inf")), "link 'l1': mass = 'inf' is not finite"),
    ("mass negative", arm(inertial=inertial(mass="-2")), "link 'l1': mass = -2 kg is negative"),
    ("mass 1e300", arm(inertial=inertial(mass="1e300")), "link 'l1': mass = 1e+300 kg is beyond 1e+06 kg"),
    ("mass 1e300 on the last link", arm().replace('<link name="l2"><inertial><origin xyz="0.25 0 0"/><mass value="1"/>',
                                                  '<link name="l2"><inertial><origin xyz="0.25 0 0"/>'
                                                  '<mass value="1e300"/>'),
     "link 'l2': mass = 1e+300 kg is beyond 1e+06 kg"),
    ("inertial origin far", arm(inertial=inertial().replace('xyz="0.25 0 0"', 'xyz="1e200 0 0"')),
     "link 'l1' <inertial>: <origin xyz> = '1e200 0 0' lies beyond 1e+06 m"),
    ("mass no value", arm(inertial='<inertial><mass/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
                                   '</inertial>'), "link 'l1': mass is missing"),
    ("mass absent", arm(inertial='<inertial><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>'),
     "link 'l1': <inertial> has no <mass"),
    ("inertial origin nan", arm(inertial=inertial().replace('xyz="0.25 0 0"', 'xyz="nan 0 0"')),
     "link 'l1' <inertial>: <origin xyz> = 'nan' is not finite"),
    ("all massless", arm(inertial="").replace(inertial(), ""), "move no mass"),
    # §9 limits, mimic
    ("limits reversed", arm(limit='<limit lower="2" upper="-2" effort="100" velocity="2"/>'),
     "joint 'j1': lower limit 2 > upper limit -2"),
    ("prismatic limits reversed", arm(joint_type="prismatic", limit='<limit lower="0.5" upper="0.1" effort="1" '
                                                                    'velocity="1"/>'),
     "joint 'j1': lower limit 0.5 > upper limit 0.1"),
    ("limit nan", arm(limit='<limit lower="nan" upper="2" effort="100" velocity="2"/>'),
     "joint 'j1': <limit lower> = 'nan' is not finite"),
    ("limit velocity negative", arm(limit='<limit lower="-1" upper="1" effort="100" velocity="-2"/>'),
     "joint 'j1': <limit velocity> = -2 is negative"),
    ("limit effort text", arm(limit='<limit lower="-1" upper="1" effort="lots" velocity="2"/>'),
     "joint 'j1': <limit effort> = 'lots' is not a number"),
    ("limit effort missing", arm(limit='<limit lower="-1" upper="1" velocity="2"/>'),
     "joint 'j1': <limit effort> is missing"),
    ("revolute without limit", arm(limit=""), "joint 'j1' is revolute but has no <limit"),
    ("mimic", arm(joint2='<mimic joint="j1" multiplier="2"/>'),
     "joint 'j2' mimics joint 'j1': mimic joints are not supported"),
    # origins and axes
    ("joint origin inf", arm(origin="0 inf 0"), "joint 'j1': <origin xyz> = 'inf' is not finite"),
    ("axis nan", arm(axis="0 0 nan"), "joint 'j1': <axis xyz> = 'nan' is not finite"),
    ("axis zero", arm(axis="0 0 0"), "joint 'j1': the axis is zero"),
    ("axis 1e308", arm(axis="0 0 1e308"), "joint 'j1': <axis xyz> = '0 0 1e308' has a component beyond 1e+06"),
    ("axis two numbers", arm(axis="0 1"), "joint 'j1': <axis xyz> = '0 1': expected 3 numbers"),
    ("planar", arm(joint_type="planar"), "joint 'j1' has type 'planar'"),
    # §3 / §4 sizes
    ("65 joints", arm(65), "65 moving joints; acs handles at most 64"),
    ("1000 joints", arm(1000), "1000 moving joints; acs handles at most 64"),
    ("300 fixed joints", fixed_chain(300), "301 joints and 302 links; acs reads at most 256"),
]

#: the probe's oversized file: one 11 MB XML comment (a 40 MB one took 12 s in the XML parser)
BIG_COMMENT = "<!--" + "x" * 11_000_000 + "-->"


def _write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _load_quietly(path: Path, capfd) -> tuple[object, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a refusal is the error, not a warning beside it
        try:
            got = acs.load(path)
        except AcsError as exc:
            got = exc
    return got, capfd.readouterr().err


@pytest.mark.parametrize("case, text, needle", REFUSED, ids=[c[0] for c in REFUSED])
def test_crafted_urdf_is_refused_with_one_clear_error(case, text, needle, tmp_path, capfd) -> None:
    path = _write(tmp_path, text)
    got, err = _load_quietly(path, capfd)
    assert isinstance(got, URDFError), f"{case}: loaded ({got!r})"
    assert needle in str(got), str(got)
    assert str(got).startswith(f"{path}: ") and "\n" not in str(got)
    assert err == "", f"urdfdom (or someone) wrote on stderr: {err!r}"


def test_the_size_cap_is_checked_before_parsing_and_named(tmp_path, capfd) -> None:
    path = _write(tmp_path, arm(head=BIG_COMMENT))
    assert path.stat().st_size > robot_mod.MAX_URDF_BYTES == 10_000_000
    got, err = _load_quietly(path, capfd)
    assert isinstance(got, URDFError) and "larger than 10 MB, the most acs reads from a URDF" in str(got)
    assert err == ""
    # just under the cap, the same comment parses (the cap, not the comment, refused it)
    small = _write(tmp_path, arm(head="<!--" + "x" * 1000 + "-->"), "small.urdf")
    assert acs.load(small).nq == 2


def test_joint_count_is_refused_before_pinocchio_builds(tmp_path, monkeypatch) -> None:
    """The 1 000-joint chain of the probe took 24 GB inside Pinocchio: it must never reach it."""
    called = []
    monkeypatch.setattr(robot_mod.pin, "buildModelFromXML", lambda *a, **k: called.append(1))
    with pytest.raises(URDFError, match="at most 64"):
        acs.load(_write(tmp_path, arm(1000)))
    assert called == []
    assert robot_mod.MAX_JOINTS == 64


def test_64_joints_still_load(tmp_path) -> None:
    r = acs.load(_write(tmp_path, arm(64)))
    assert r.nq == r.nv == 64


def test_pinocchio_failure_keeps_urdfdom_text_in_the_error_not_on_stderr(tmp_path, capfd) -> None:
    """A problem only urdfdom sees (a joint whose child link does not exist) is reported in acs's line."""
    text = arm().replace('<child link="l2"/>', '<child link="nosuch"/>')
    got, err = _load_quietly(_write(tmp_path, text), capfd)
    assert isinstance(got, URDFError) and "Pinocchio cannot build a model" in str(got)
    assert "nosuch" in str(got)
    assert err == ""


#: (id, URDF text, what the warning says): inertial data no body has that the dynamics compute with
WARNED = [
    ("inertia triangle", arm(inertial=inertial(ixx="0.01", iyy="0.01", izz="0.05")),
     "link 'l1': the inertia's principal moments 0.01, 0.01, 0.05 kg m² violate the triangle inequality"),
    ("inertia without mass", arm(inertial=inertial(mass="0", ixx="0.01", iyy="0.01", izz="0.01")),
     "link 'l1': an inertia (principal moments 0.01, 0.01, 0.01 kg m²) without mass"),
]


@pytest.mark.parametrize("case, text, needle", WARNED, ids=[c[0] for c in WARNED])
def test_inconsistent_inertia_loads_with_a_warning_and_strict_refuses_it(case, text, needle, tmp_path,
                                                                           capfd) -> None:
    path = _write(tmp_path, text)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = acs.load(path)
    assert len(record) == 1 and str(record[0].message).startswith(f"{path}: {needle}"), [str(w.message) for w in record]
    assert record[0].category is PhysicalConsistencyWarning and issubclass(PhysicalConsistencyWarning, UserWarning)
    assert robot.nq == 2
    # the model keeps the data as written: B_11 at q = 0 = Izz(l1) + Izz(l2) + m2 (0.5 + 0.25)² + m1 0.25²
    m1 = 0.0 if case == "inertia without mass" else 1.0
    izz1 = float(text.split('izz="', 1)[1].split('"', 1)[0])
    np.testing.assert_allclose(mass_matrix(robot, np.zeros(2))[0, 0], izz1 + 0.02 + 0.75**2 + m1 * 0.25**2,
                               rtol=1e-12)
    got = None
    try:
        acs.load(path, strict=True)
    except URDFError as exc:
        got = exc
    err = capfd.readouterr().err
    assert got is not None and needle in str(got) and "strict=True refuses" in str(got) and "\n" not in str(got)
    assert err == ""


def test_strict_loads_consistent_arms_without_warnings() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in ("rrr", "rpr", "irb1600", "link1", "ur5", "panda"):
            assert acs.load(name, strict=True).name == name
    with pytest.raises(InputValueError, match="strict"):
        acs.load("rrr", strict="yes")


def test_boundary_inertias_load(tmp_path) -> None:
    """Point masses (zero inertia), slender rods (I1 + I2 = I3 with I1 = 0) and a rotated inertia are physical."""
    for kw in (dict(ixx="0", iyy="0", izz="0"), dict(ixx="0", iyy="0.02", izz="0.02"),
               dict(ixx="0.015", iyy="0.015", izz="0.02", ixy="0.005")):
        assert acs.load(_write(tmp_path, arm(inertial=inertial(**kw)))).nq == 2


# ------------------------------------------------------------------------------ §13 continuous joints


def test_continuous_joints_are_supported_as_unbounded_revolute(tmp_path) -> None:
    """A continuous joint is one angle q [rad] without limits: the same dynamics as the revolute arm."""
    cont = acs.load(_write(tmp_path, arm(joint_type="continuous", limit='<limit effort="100" velocity="2"/>'),
                           "cont.urdf"))
    wide = acs.load(_write(tmp_path, arm(limit='<limit lower="-1e9" upper="1e9" effort="100" velocity="2"/>'),
                           "rev.urdf"))
    assert cont.nq == cont.nv == 2 and cont.joint_types == ["revolute", "revolute"]
    assert cont.lower[0] == -np.inf and cont.upper[0] == np.inf and cont.lower[1] == -3.0
    assert cont.velocity_limit[0] == 2.0
    q = np.array([7.0, -0.4])  # beyond 2π: no wrapping, no limit warning
    assert cont.warn_limits(q)
    np.testing.assert_allclose(mass_matrix(cont, q), mass_matrix(wide, q), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(gravity(cont, q), gravity(wide, q), rtol=1e-12, atol=1e-15)
    # no <limit> at all is fine for a continuous joint (URDF makes it optional)
    assert acs.load(_write(tmp_path, arm(joint_type="continuous", limit=""), "nolimit.urdf")).nv == 2


def test_empty_robot_name_is_an_error() -> None:
    with pytest.raises(InputValueError, match="robot: the name is empty"):
        acs.load("")


# ------------------------------------------------------------------------------ §2 mesh files


class _OpenWatch:
    """inotify on files: counts every open of them, by any code of this process (Python or C++)."""

    IN_OPEN = 0x20

    def __init__(self, paths: list[Path]) -> None:
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self.libc.inotify_init1(os.O_NONBLOCK)
        if self.fd < 0:
            pytest.skip("inotify is not available")
        self.names = {}
        for p in paths:
            wd = self.libc.inotify_add_watch(self.fd, str(p).encode(), self.IN_OPEN)
            assert wd >= 0
            self.names[wd] = p

    def opened(self) -> list[Path]:
        out = []
        try:
            data = os.read(self.fd, 65536)
        except BlockingIOError:
            return out
        i = 0
        while i < len(data):
            wd, mask, _cookie, length = struct.unpack_from("iIII", data, i)
            if mask & self.IN_OPEN:
                out.append(self.names[wd])
            i += 16 + length
        return out

    def close(self) -> None:
        os.close(self.fd)


def _mesh_visual(uri: str) -> str:
    return f'<visual><geometry><mesh filename="{uri}"/></geometry></visual>'


@pytest.fixture
def mesh_tree(tmp_path):
    """tmp/robot/ (the URDF's folder, with meshes/ok.stl and a symlink out) and tmp/outside/secret.stl."""
    robot_dir = tmp_path / "robot"
    (robot_dir / "meshes").mkdir(parents=True)
    (tmp_path / "outside").mkdir()
    secret = tmp_path / "outside" / "secret.stl"
    secret.write_text("solid secret\nendsolid\n")
    ok = robot_dir / "meshes" / "ok.stl"
    ok.write_text("solid ok\nendsolid\n")
    (robot_dir / "meshes" / "link.stl").symlink_to(secret)
    return robot_dir, secret, ok


OUTSIDE_URIS = [
    "package://../../../../etc/passwd",
    "package://../outside/secret.stl",
    "{secret}",
    "file://{secret}",
    "file:///etc/hostname",
    "/proc/self/environ",
    "../outside/secret.stl",
    "meshes/link.stl",  # a symbolic link in the URDF's folder that points outside
    "http://example.com/arm.stl",
]


@pytest.mark.parametrize("uri", OUTSIDE_URIS)
def test_mesh_outside_the_allowed_folders_is_never_opened(uri, mesh_tree, capfd) -> None:
    robot_dir, secret, ok = mesh_tree
    uri = uri.format(secret=secret)
    path = _write(robot_dir, arm(link1=_mesh_visual(uri)), f"arm_{abs(hash(uri))}.urdf")
    assert robot_mod.resolve_mesh(uri, robot_dir, [str(robot_dir)]) is None
    watch = _OpenWatch([secret, ok])
    try:
        with pytest.warns(UserWarning) as record:
            robot = acs.load(path)
            from acs import viz

            parts = viz.arm_parts(robot)
            page = viz.animation_html(viz.pose_scene(robot, [0.3, -0.2]))
        assert watch.opened() == [], "a mesh file was opened"
    finally:
        watch.close()
    mesh_warnings = [str(w.message) for w in record if "mesh file(s)" in str(w.message)]
    assert len(mesh_warnings) == 1 and repr(uri) in mesh_warnings[0]  # one warning, naming the URI
    assert "not opened" in mesh_warnings[0]
    # the arm is drawn as its skeleton (spheres at the joints, cylinders between them), not from the mesh
    assert {type(p.geometry).__name__ for p in parts} <= {"Box", "Sphere", "_CylinderZ"}
    assert "MeshCat.Viewer" in page
    assert capfd.readouterr().err == ""


def test_mesh_inside_the_urdf_folder_is_allowed_and_not_warned(mesh_tree, capfd) -> None:
    robot_dir, secret, ok = mesh_tree
    assert robot_mod.resolve_mesh("meshes/ok.stl", robot_dir, [str(robot_dir)]) == ok.resolve()
    assert robot_mod.resolve_mesh(f"package://{robot_dir.name}/meshes/ok.stl", robot_dir,
                                  []) is None  # no package folder, no package:// file
    assert robot_mod.resolve_mesh(f"package://{robot_dir.name}/meshes/ok.stl", robot_dir.parent,
                                  [str(robot_dir.parent)]) == ok.resolve()
    path = _write(robot_dir, arm(link1=_mesh_visual("meshes/ok.stl")))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = acs.load(path)
    assert robot.nq == 2


def test_example_robot_data_meshes_resolve_inside_its_share_folder() -> None:
    try:
        robot = acs.load("ur5")
    except URDFError as exc:
        pytest.skip(f"example-robot-data not installed: {exc}")
    root = robot_mod._parse_urdf(robot.urdf_path)
    uris = robot_mod.mesh_uris(root)
    assert uris and all(u.startswith("package://") for u in uris)
    for u in uris:
        p = robot_mod.resolve_mesh(u, robot.urdf_path.parent, robot.package_dirs)
        assert p is not None and p.is_file(), u


def test_robot_named_like_a_file_is_drawn_from_its_own_urdf(tmp_path, monkeypatch) -> None:
    """``<robot name="/etc/passwd">`` and a custom arm named ``rrr``: the viewer uses the Robot it is given,
    never ``load(robot.name)`` (which parsed /etc/passwd, or drew the shipped rrr)."""
    from acs import cli, viz

    loaded = []
    real_load = robot_mod.load

    def spy(name_or_path, **kw):
        loaded.append(str(name_or_path))
        return real_load(name_or_path, **kw)

    monkeypatch.setattr(robot_mod, "load", spy)
    monkeypatch.setattr(viz, "load", spy)
    passwd = _write(tmp_path, arm(name="/etc/passwd"), "passwd.urdf")
    assert cli.main(["hw1", "--robot", str(passwd), "--q", "0.3", "-0.2", "--no-plots", "--animate",
                     "--out", str(tmp_path / "p")]) == 0
    assert "/etc/passwd" not in loaded
    fake = _write(tmp_path, arm(name="rrr"), "fake_rrr.urdf")  # 2 joints; the shipped rrr has 3
    assert cli.main(["hw1", "--robot", str(fake), "--q", "0.3", "-0.2", "--no-plots", "--animate",
                     "--out", str(tmp_path / "f")]) == 0
    assert "rrr" not in loaded
    cmds = viz.page_commands((tmp_path / "f" / "pose.html").read_text())
    ee = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/ee_frame"][0]
    T = np.array(ee["matrix"]).reshape(4, 4).T
    # the custom arm: two 0.5 m links about z (the l2 frame is 0.5 m from j2, the ee at the last link's frame)
    np.testing.assert_allclose(T[:2, 3], [0.5 * np.cos(0.3), 0.5 * np.sin(0.3)], atol=1e-6)
    # and the API: a Result that names a non-shipped robot is not loaded by name
    with pytest.raises(InputValueError, match="not a shipped arm"):
        viz.robot_by_name("/etc/passwd")
