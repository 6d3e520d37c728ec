"""The loaders' bounded cost and one-line errors: what a URDF or a COLLADA mesh may look like before
any parser that costs more than linear time, or recurses, reads it.

- an element's attributes (urdfdom's parser is quadratic in them: 100 000 took 132 s) and the
  nesting depth (ElementTree's copy and serializer and the COLLADA node walk recurse) are capped by
  one expat pass (:func:`acs.model_source.check_xml_shape`), whose refusal names the element, the
  line and the cap; a file exactly at the caps loads as the arm without the padding;
- XML entities are refused: urdfdom leaves them unexpanded and yourdfpy's lxml expands them (or,
  past its amplification limit, logs on stderr and falls back to a lenient parse of another
  document), so the two models of one file would differ; nothing reaches stderr;
- a robot named with a dot (``arm.v2``) linearizes (python-control reserves '.' in system names).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import yourdfpy  # noqa: F401 (imported at collection: its import takes seconds, no test's own time)

import acs
from acs import cli, viz
from acs import linear as lin
from acs.control import joint as jc
from acs.control.base import Reference
from acs.errors import URDFError
from acs.lagrange import Lagrangian
from acs.model_source import MAX_XML_ATTRIBUTES, MAX_XML_DEPTH, check_xml_shape
from acs.robots import URDF_DIR
from acs.sim import Plant
from acs.viz import MeshFileError

RRR_TEXT = (URDF_DIR / "rrr.urdf").read_text()
#: the element the padding goes into: ``<robot>`` (depth 1) > ``<link name="world">`` (depth 2)
WORLD = '<link name="world"/>'


def _rrr_with(tmp_path: Path, inside_world: str = "", *, doctype: str = "", name: str = "arm.urdf",
              world_attrs: str = "") -> Path:
    """The shipped RRR's URDF with ``inside_world`` placed inside its ``world`` link (an element urdfdom
    ignores), ``world_attrs`` on that link and ``doctype`` after the XML declaration."""
    assert WORLD in RRR_TEXT
    text = RRR_TEXT.replace(WORLD, f'<link name="world"{world_attrs}>{inside_world}</link>')
    if doctype:
        text = text.replace('<?xml version="1.0"?>', '<?xml version="1.0"?>\n' + doctype, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def _world_line(path: Path) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if ln.startswith('  <link name="world"'))


def _attrs(n: int) -> str:
    return "".join(f' a{i}="1"' for i in range(n))


def _nest(levels: int) -> str:
    """Elements nested ``levels`` deep below the world link."""
    return "<n>" * levels + "</n>" * levels


def _run_main(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = cli.main(list(argv))
    except SystemExit as exc:
        code = int(exc.code)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


# ------------------------------------------------------------------------------ attributes


def test_an_element_with_20000_attributes_is_refused_before_any_parser(tmp_path, monkeypatch) -> None:
    """urdfdom took 3 s for 20 000 attributes on one element (132 s for 100 000): refused by the pre-scan,
    which names the element, its line and the cap; Pinocchio never sees the file."""
    path = _rrr_with(tmp_path, world_attrs=_attrs(20_000))
    built = []
    monkeypatch.setattr(acs.robot.pin, "buildModelFromXML", lambda *a, **k: built.append(1))
    with pytest.raises(URDFError) as info:
        acs.load(path)
    assert str(info.value) == (f"{path}: element <link> at line {_world_line(path)} has 20001 attributes; acs reads "
                               f"at most {MAX_XML_ATTRIBUTES} on one element")
    assert built == []
    with pytest.raises(URDFError, match="20001 attributes"):  # the Lagrangian's reader (yourdfpy) is guarded too
        Lagrangian(path)


def test_a_urdf_at_the_caps_loads_as_the_arm_without_the_padding(tmp_path, rrr) -> None:
    """An element with exactly MAX_XML_ATTRIBUTES attributes, nesting exactly MAX_XML_DEPTH deep: the
    same model as the shipped RRR (masses, FK, M at a pose); one more of either is refused."""
    levels = MAX_XML_DEPTH - 3  # <robot> and <link name="world"> are levels 1 and 2, <x> the last
    padding = "<n>" * levels + f"<x{_attrs(MAX_XML_ATTRIBUTES)}/>" + "</n>" * levels
    path = _rrr_with(tmp_path, padding, world_attrs=_attrs(MAX_XML_ATTRIBUTES - 1))  # + name="world"
    robot = acs.load(path)
    q = np.array([0.3, -0.7, 1.1])
    np.testing.assert_allclose([i.mass for i in robot.model.inertias], [i.mass for i in rrr.model.inertias],
                               rtol=0, atol=0)
    np.testing.assert_allclose(acs.kinematics.fk(robot, q), acs.kinematics.fk(rrr, q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(acs.dynamics.mass_matrix(robot, q), acs.dynamics.mass_matrix(rrr, q), rtol=0,
                               atol=1e-12)
    with pytest.raises(URDFError, match=f"has {MAX_XML_ATTRIBUTES + 1} attributes; acs reads at most"):
        acs.load(_rrr_with(tmp_path, world_attrs=_attrs(MAX_XML_ATTRIBUTES), name="attrs.urdf"))
    with pytest.raises(URDFError, match=f"element <n> at line \\d+ is nested {MAX_XML_DEPTH + 1} levels deep; "
                                        f"acs reads at most {MAX_XML_DEPTH}"):
        acs.load(_rrr_with(tmp_path, _nest(MAX_XML_DEPTH - 1), name="deep.urdf"))


# ------------------------------------------------------------------------------ nesting


@pytest.mark.parametrize("argv", [("hw1",), ("hw3",), ("linear", "hw6")], ids=["hw1", "hw3", "linear"])
def test_a_urdf_nested_1000_deep_is_one_error_line_in_the_cli(argv, tmp_path, capsys) -> None:
    """7.7 KB nested 1 000 deep was ``internal error: RecursionError`` in hw1, hw3 and ``acs linear``."""
    path = _rrr_with(tmp_path, _nest(1000))
    code, _, err = _run_main(capsys, *argv, "--robot", str(path))
    assert code == 2
    assert err.strip().splitlines() == [f"acs: error: {path}: element <n> at line {_world_line(path)} is nested "
                                        f"{MAX_XML_DEPTH + 1} levels deep; acs reads at most {MAX_XML_DEPTH}"]


_COLLADA = ("<?xml version='1.0'?><COLLADA xmlns='http://www.collada.org/2005/11/COLLADASchema' version='1.4.1'>"
            "<library_visual_scenes><visual_scene id='s'>{nodes}</visual_scene></library_visual_scenes>"
            "<scene><instance_visual_scene url='#s'/></scene></COLLADA>")


def test_a_collada_mesh_nested_50000_deep_is_refused_and_the_arm_drawn_as_a_skeleton(tmp_path) -> None:
    """The node walk recursed to a RecursionError (``hw1 --animate``); now the mesh reader refuses the file
    naming the nesting, and the viewer falls back to the skeleton with a warning, as for other bad meshes."""
    mesh = tmp_path / "deep.dae"
    mesh.write_text(_COLLADA.format(nodes="<node>" * 50_000 + "</node>" * 50_000))
    with pytest.raises(MeshFileError, match=f"{mesh}: element <node> at line 1 is nested {MAX_XML_DEPTH + 1} "
                                            f"levels deep; acs reads at most {MAX_XML_DEPTH}"):
        viz.read_collada(mesh)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="deepmesh"><link name="base"/>
<link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
</inertial><visual><geometry><mesh filename="deep.dae"/></geometry></visual></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="10" velocity="1"/></joint></robot>""")
    robot = acs.load(urdf)
    with pytest.warns(UserWarning, match="drawn as a skeleton: .*deep.dae: element <node>"):
        parts = viz.arm_parts(robot)
    assert not viz.uses_meshes(parts)


def test_a_collada_scene_at_the_depth_cap_is_read(tmp_path) -> None:
    """A triangle under nodes nested to the cap is read, and translated by every node on the way down."""
    tri = ("<library_geometries><geometry id='g'><mesh><source id='p'><float_array id='pa' count='9'>"
           "0 0 0 1 0 0 0 1 0</float_array><technique_common><accessor source='#pa' count='3' stride='3'>"
           "<param name='X' type='float'/><param name='Y' type='float'/><param name='Z' type='float'/>"
           "</accessor></technique_common></source><vertices id='v'><input semantic='POSITION' source='#p'/>"
           "</vertices><triangles count='1'><input semantic='VERTEX' source='#v' offset='0'/><p>0 1 2</p>"
           "</triangles></mesh></geometry></library_geometries>")
    levels = MAX_XML_DEPTH - 4  # COLLADA > library_visual_scenes > visual_scene > node ... > instance_geometry
    nodes = "<node><translate>0 0 0.01</translate>" * (levels - 1) + "<node><instance_geometry url='#g'/>" \
        + "</node>" * levels
    mesh = tmp_path / "ok.dae"
    mesh.write_text(_COLLADA.format(nodes=nodes).replace("<library_visual_scenes>", tri + "<library_visual_scenes>"))
    (v, _, faces, _), = viz.read_collada(mesh)
    assert faces.shape == (1, 3)
    np.testing.assert_allclose(np.sort(v[:, 2]), np.full(3, 0.01 * (levels - 1)), rtol=0, atol=1e-6)  # float32


# ------------------------------------------------------------------------------ entities, stderr


#: a 7 KB entity expanded 1 000 times: 7 MB for lxml, past its amplification limit
_QUADRATIC = ('<!DOCTYPE robot [<!ENTITY e "' + "x" * 7000 + '">]>', "<a>" + "&e;" * 1000 + "</a>")
_PARAMETER = ("<!DOCTYPE robot [<!ENTITY % p \"<!ENTITY q '1'>\"> %p;]>", "")


@pytest.mark.parametrize("doctype, body, entity", [(*_QUADRATIC, "'e'"), (*_PARAMETER, "'%p'")],
                         ids=["quadratic expansion", "parameter entity"])
def test_entities_are_refused_with_nothing_on_stderr(doctype, body, entity, tmp_path, capfd) -> None:
    """yourdfpy logged lxml's complaint and "Using different parsing approach." on stderr, then read another
    document (the Lagrangian then found no movable joints); acs.load expanded the entity Pinocchio ignores."""
    path = _rrr_with(tmp_path, body, doctype=doctype)
    needle = f"{path}: the file declares the XML entity {entity} (line 2); acs reads no entities"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(URDFError) as by_load:
            acs.load(path)
        with pytest.raises(URDFError) as by_lagrangian:
            Lagrangian(path)
    assert str(by_load.value).startswith(needle) and str(by_lagrangian.value).startswith(needle)
    assert capfd.readouterr().err == ""


def test_yourdfpy_log_lines_go_into_the_error_not_onto_stderr(tmp_path, capfd, monkeypatch) -> None:
    """Whatever yourdfpy logs is kept from stderr; an error it logs (lxml refused the file and it fell back
    to a lenient parse) refuses the file with that text."""
    import logging

    path = _rrr_with(tmp_path)
    real = yourdfpy.URDF.load

    def noisy(*args, **kwargs):
        logging.getLogger("yourdfpy.urdf").warning("a warning of yourdfpy's")
        logging.getLogger("yourdfpy.urdf").error("lxml says no")
        return real(*args, **kwargs)

    monkeypatch.setattr(yourdfpy.URDF, "load", noisy)
    with pytest.raises(URDFError, match=r"yourdfpy cannot read it \(lxml says no\)"):
        Lagrangian(path)
    assert capfd.readouterr().err == ""
    assert logging.getLogger("yourdfpy").propagate  # restored


def test_check_xml_shape_reports_malformed_xml_with_its_line() -> None:
    with pytest.raises(URDFError, match=r"^x\.urdf: malformed XML \(mismatched tag: line 2, column 2\)$"):
        check_xml_shape(b"<robot>\n</link>", "x.urdf")


# ------------------------------------------------------------------------------ names python-control refuses


def test_a_robot_named_with_a_dot_linearizes(tmp_path, rrr) -> None:
    """``<robot name="arm.v2">``: python-control refused the system name 'arm.v2 plant' (a ValueError)."""
    path = tmp_path / "arm.urdf"
    path.write_text(RRR_TEXT.replace('<robot name="rrr">', '<robot name="arm.v2">'))
    robot = acs.load(path)
    assert robot.name == "arm.v2"
    q_d = np.array([0.5, 0.8, -0.6])
    L = lin.linearize(Plant(robot), jc.PDGravity(robot, 400.0, 40.0), q=q_d,
                      reference=Reference(q_d, np.zeros(3), np.zeros(3)), dt=2e-3)
    assert L.plant.name == "arm_v2 plant" and "." not in L.closed.name and "." not in L.discrete.name
    assert lin.open_loop(Plant(robot), q_d).name == "arm_v2 plant"
    # the same loop on the shipped RRR (the same URDF but its name): the same poles
    L0 = lin.linearize(Plant(rrr), jc.PDGravity(rrr, 400.0, 40.0), q=q_d,
                       reference=Reference(q_d, np.zeros(3), np.zeros(3)), dt=2e-3)
    np.testing.assert_allclose(np.sort_complex(L.poles), np.sort_complex(L0.poles), rtol=0, atol=1e-9)
