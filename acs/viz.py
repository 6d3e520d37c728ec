"""Watch a run: a [`Result`][acs.sim.Result] (or one configuration) played in meshcat.

Two ways out, both built from one list of meshcat commands (a [`Scene`][acs.viz.Scene]):

* [`write_html`][acs.viz.write_html] / [`animation_html`][acs.viz.animation_html] — a self-contained HTML page
(meshcat's viewer
  script inlined, the scene and its looping animation embedded as msgpack commands) that plays
  offline in any browser with WebGL. It is the page meshcat's ``static_html()`` exports, written
  here without starting meshcat's server (the commands are the same msgpack messages, decoded
  synchronously and in order).
* [`serve`][acs.viz.serve] — meshcat's own server (its websocket bridge) on a free local port; it prints
  nothing and opens no browser by itself: the caller prints `LiveServer.urls` (and the ZMQ
  command sockets, `LiveServer.zmq_urls`) and keeps serving until Ctrl-C
  ([`LiveServer.serve_forever`][acs.viz.LiveServer.serve_forever]). The web server and the ZMQ socket bind one address,
  127.0.0.1 unless told otherwise (meshcat's own bridge listens on every interface).

What a scene shows
------------------
* the arm, from the visual geometry of its URDF, each visual at its joint's frame with the URDF
  visual origin (placed by ``pin.buildGeomFromUrdfString``): cylinders, boxes, spheres, capsules
  for the DH arms; the mesh files for arms drawn with meshes (ur5 and panda from
  example-robot-data's COLLADA files, read by [`read_collada`][acs.viz.read_collada]; STL and OBJ inlined as they
  are). Every triangle is kept and inlined into the page (compact: int16 positions, int8
  normals). Only mesh files [`acs.robot.resolve_mesh`][acs.robot.resolve_mesh] allows are opened (inside the URDF's
  folder or example-robot-data's ``share`` folder); an arm with a refused, unreadable or too
  large mesh is drawn as a skeleton of cylinders between the joint origins (``meshes=False``
  asks for it);
* the reference: a translucent ghost arm for joint-space runs (``Result.ref_kind == "joint"``;
  the skeleton for a mesh arm, so the meshes are inlined once), a target frame marker (a triad
  and a sphere) for task-space runs (``"pose"``);
* for interaction runs (a non-zero ``Result.wrench``): the environment surface, the horizontal
  plane ``z = Result.meta["surface_z"]`` [m] in the world (when the key is absent, the height of
  the end effector at first contact; ``meta["surface_side"] = "above"`` for a ceiling), and the
  contact force as an arrow at the end effector (length ∝ |f|, 0.3 × the arm's reach at the
  run's largest force);
* the end-effector path as a line (and the reference path for task-space runs);
* the camera framed on the volume the arm sweeps.

What the command line shows (``--animate``/``--live``, [`scenes_from_results`][acs.viz.scenes_from_results]): each entry
of an experiment's ``Output.results`` that is an ``acs.sim.Result`` (animated) or a joint
configuration (``Output.results["pose"] = q``, shown still: hw1–hw5 put the configuration they
print there); without either, the arm at ``--q`` or its home pose.

The animation is sampled at ``fps`` frames per second of simulated time (linear interpolation
between the Result's samples), plays in real time and loops. Transforms are stored in single
precision. A 10 s run of the 6-DoF IRB1600 at 25 fps is about 1.3 MB (0.85 MB of it meshcat's
viewer script). A still page of ur5 is 2.6 MB (95 694 triangles), of panda 5.8 MB (134 924
triangles); an animation adds its tracks as for the IRB1600.

meshcat is imported inside the functions that need it, so ``import acs`` never requires it.
"""
from __future__ import annotations

import base64
import copy
import errno
import html
import ipaddress
import math
import os
import re
import socket
import threading
import time
import uuid
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .errors import AcsError, InputValueError
from .io import atomic_write_text
from .kinematics import rotation_from_zyz
from .robot import Robot, _captured_stderr, _parse_urdf, known_robots, load, resolve_mesh
from .robots.dh import segment_frame

#: frames per second of simulated time in the exported animations
DEFAULT_FPS = 25.0
#: first port tried by [`serve`][acs.viz.serve] (meshcat's own default); a port in use → the next free one
DEFAULT_PORT = 7000
#: most points drawn in a path line
MAX_PATH_POINTS = 2000

_ARM_COLOR = 0xD9731A
_GHOST_COLOR = 0x3F8FD9
_GHOST_OPACITY = 0.3
_PATH_COLOR = 0xE0301E
_REF_PATH_COLOR = 0x2060D0
_SURFACE_COLOR = 0x6E8CA8
_FORCE_COLOR = 0x1FA33A


class VizError(AcsError):
    """The viewer cannot do what was asked (meshcat missing, no free port, ...)."""


# ------------------------------------------------------------------------------ geometry


def _meshcat():
    """Import meshcat (quietly: it imports pyzmq's deprecated ``zmq.eventloop.ioloop``) or say how to get it."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.servers.zmqserver  # noqa: F401
    except ImportError as exc:
        raise VizError(f"meshcat is not installed (pip install meshcat): it draws the animations ({exc})") from None
    return meshcat




@dataclass(frozen=True)
class _Part:
    """One visual of the arm: a meshcat geometry rigidly attached to joint ``joint``'s frame."""

    name: str
    joint: int                       # Pinocchio joint index (0 = the world)
    placement: NDArray[np.float64]   # 4x4 pose of the geometry in the joint frame
    geometry: Any                    # meshcat geometry
    color: int
    opacity: float = 1.0


def _rgb_int(rgba: Sequence[float]) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _cylinder_z(length: float, radius: float, radius_top: float | None = None):
    """A meshcat cylinder (or cone) whose axis is z, centred on its origin (meshcat's is y)."""
    mg = _meshcat().geometry

    cylinder: Any = mg.Cylinder  # meshcat has no type information

    class _CylinderZ(cylinder):
        def intrinsic_transform(self):  # noqa: D401 - meshcat hook
            # three.js reads the matrix column-major: this is R_x(+90 deg), y -> z
            return np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, -1.0, 0, 0], [0, 0, 0, 1.0]])

    if radius_top is None:
        return _CylinderZ(length, radius)
    return _CylinderZ(length, radius=radius, radiusTop=radius_top, radiusBottom=radius)


def _primitive(geom: Any):
    """meshcat geometry of a coal/hpp-fcl primitive, or None for a mesh or an unknown shape."""
    mg = _meshcat().geometry

    try:
        import coal as fcl
    except ImportError:  # older Pinocchio
        import hppfcl as fcl
    if isinstance(geom, fcl.Box):
        return mg.Box([float(v) for v in 2.0 * np.asarray(geom.halfSide)])
    if isinstance(geom, fcl.Sphere):
        return mg.Sphere(float(geom.radius))
    if isinstance(geom, fcl.Cylinder):
        return _cylinder_z(2.0 * float(geom.halfLength), float(geom.radius))
    if isinstance(geom, fcl.Capsule):  # drawn as its cylinder (the caps are small)
        return _cylinder_z(2.0 * float(geom.halfLength) + float(geom.radius), float(geom.radius))
    if isinstance(geom, fcl.Cone):
        return _cylinder_z(2.0 * float(geom.halfLength), float(geom.radius), radius_top=0.0)
    return None


def _segment_part(name: str, joint: int, a: NDArray, b: NDArray, radius: float, color: int) -> _Part | None:
    """A cylinder from point ``a`` to ``b`` (joint-frame coordinates)."""
    T, length = segment_frame(a, b)
    if length < 1e-6:
        return None
    return _Part(name, joint, T, _cylinder_z(length, radius), color)


def _skeleton_parts(robot: Robot) -> list[_Part]:
    """Capsule-like skeleton: a cylinder from each joint origin to the next, spheres at the joints."""
    mg = _meshcat().geometry

    model = robot.model
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    reach = max(_reach(robot), 0.2)
    radius = 0.025 * reach
    parts: list[_Part] = [_Part("base", 0, _translation(0, 0, -radius), mg.Box([4 * radius, 4 * radius, 2 * radius]),
                                0x666673)]
    for j in range(1, model.njoints):
        parts.append(_Part(f"joint{j}", j, np.eye(4), mg.Sphere(1.25 * radius), 0x33333F))
        if j + 1 < model.njoints:
            end = np.array(model.jointPlacements[j + 1].translation)
        else:
            ee = model.frames[robot.ee_frame_id]
            end = np.array((data.oMi[j].inverse() * data.oMf[robot.ee_frame_id]).translation) \
                if ee.parentJoint == j else np.zeros(3)
        seg = _segment_part(f"link{j}", j, np.zeros(3), end, radius, _ARM_COLOR)
        if seg is not None:
            parts.append(seg)
    first = np.array(model.jointPlacements[1].translation)
    seg0 = _segment_part("link0", 0, np.zeros(3), first, radius, _ARM_COLOR)
    if seg0 is not None:
        parts.append(seg0)
    return parts


# ------------------------------------------------------------------------------ meshes

#: largest mesh file the viewer reads [bytes]; a larger one draws the arm as its skeleton
MAX_MESH_BYTES = 32_000_000
#: most mesh bytes one arm's visuals may read in all [bytes]
MAX_ARM_MESH_BYTES = 64_000_000
#: colour of a mesh that carries none (STL, OBJ) and whose URDF visual names none
_MESH_DEFAULT_RGBA = (0.75, 0.75, 0.78, 1.0)
#: radius of the sphere that stands for visual ``k`` (``_PLACEHOLDER + k``) while Pinocchio places the visuals
_PLACEHOLDER = 1.0e6


class MeshFileError(VizError):
    """A mesh file the viewer cannot read (not COLLADA/STL/OBJ, malformed, too large)."""


class _BufferMesh:
    """Triangles as a three.js ``BufferGeometry``, compact: normalized int16 positions, int8 normals.

    The arrays travel as msgpack binary blobs inside the page: 9 bytes a vertex, plus 6 or 12
    bytes a triangle when indexed (a flat-shaded mesh, one vertex per corner, goes unindexed).
    Positions are stored relative to the mesh's bounding box (``centre + half · s / 32767``, the
    object's matrix restores metres): a step of ``half / 32767`` (6 µm for a 0.2 m link); a
    normal is rounded to 1/127. Every triangle of the mesh file is kept (no decimation).
    """

    def __init__(self, vertices: NDArray, normals: NDArray, faces: NDArray) -> None:
        self.uuid = str(uuid.uuid1())
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.normals = np.ascontiguousarray(normals, dtype=np.float32)
        self.faces = np.ascontiguousarray(faces, dtype=np.uint32)
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.center = (lo + hi) / 2
        self.half = float(max(np.max(hi - lo) / 2, 1e-9))

    @property
    def n_triangles(self) -> int:
        return int(self.faces.shape[0])

    def quantized(self) -> NDArray[np.int16]:
        """The vertices as stored in the page (int16, ``(v - center) / half · 32767``)."""
        return np.clip(np.round((self.vertices - self.center) / self.half * 32767.0), -32767, 32767).astype(np.int16)

    def intrinsic_transform(self) -> NDArray:  # meshcat hook: the object's matrix, flattened column-major
        M = np.diag([self.half, self.half, self.half, 1.0])
        M[:3, 3] = self.center
        return M.T

    def lower_in_object(self, object_data: dict) -> str:  # meshcat hook (ReferenceSceneElement)
        object_data.setdefault("geometries", []).append(self.lower(object_data))
        return self.uuid

    def lower(self, object_data: Any = None) -> dict:  # noqa: ARG002 (the hook's signature)
        import umsgpack

        def attr(a: NDArray, typename: str, code: int, normalized: bool = False) -> dict:
            return {"itemSize": int(a.shape[1]) if a.ndim == 2 else 1, "type": typename,
                    "array": umsgpack.Ext(code, np.ascontiguousarray(a).tobytes()), "normalized": normalized}

        V, F = self.vertices.shape[0], self.faces.shape[0]
        idx_bytes = 2 if V < 65536 else 4
        indexed = V * 9 + 3 * F * idx_bytes < 3 * F * 9
        pos, nrm = self.quantized(), self.normals
        if not indexed:
            pos, nrm = pos[self.faces.reshape(-1)], nrm[self.faces.reshape(-1)]
        n8 = np.clip(np.round(nrm * 127.0), -127, 127).astype(np.int8)
        data: dict[str, Any] = {"attributes": {"position": attr(pos, "Int16Array", 0x13, True),
                                               "normal": attr(n8, "Int8Array", 0x11, True)},
                                # in the stored (unit-box) coordinates: three.js culls with it
                                "boundingSphere": {"center": [0.0, 0.0, 0.0], "radius": math.sqrt(3.0)}}
        if indexed:
            flat = self.faces.reshape(-1)
            data["index"] = attr(flat.astype(np.uint16), "Uint16Array", 0x14) if idx_bytes == 2 else \
                attr(flat, "Uint32Array", 0x16)
        return {"uuid": self.uuid, "type": "BufferGeometry", "data": data}


_COLLADA_NS = "{http://www.collada.org/2005/11/COLLADASchema}"


def _floats(text: str | None) -> NDArray[np.float64]:
    return np.array((text or "").split(), dtype=float)


def _dae_transform(node: Any) -> NDArray[np.float64]:
    """The pose of a COLLADA ``<node>`` in its parent (its transform elements, in order)."""
    ns = _COLLADA_NS
    T = np.eye(4)
    for el in node:
        tag = el.tag[len(ns):] if el.tag.startswith(ns) else el.tag
        v = _floats(el.text)
        if tag == "matrix" and v.size == 16:
            T = T @ v.reshape(4, 4)
        elif tag == "translate" and v.size == 3:
            T = T @ _translation(*v)
        elif tag == "rotate" and v.size == 4:
            axis = v[:3] / (np.linalg.norm(v[:3]) or 1.0)
            R = np.eye(4)
            R[:3, :3] = pin.AngleAxis(math.radians(v[3]), axis).matrix()
            T = T @ R
        elif tag == "scale" and v.size == 3:
            T = T @ np.diag([*v, 1.0])
    return T


def _dae_colors(root: Any) -> dict[str, tuple[float, float, float, float]]:
    """Diffuse colour of each COLLADA material id (effects with a texture: none)."""
    ns = _COLLADA_NS
    effects: dict[str, tuple[float, float, float, float]] = {}
    for eff in root.iter(f"{ns}effect"):
        col = eff.find(f".//{ns}diffuse/{ns}color")
        if col is not None:
            v = _floats(col.text)
            if v.size >= 3:
                effects[eff.get("id", "")] = (float(v[0]), float(v[1]), float(v[2]), float(v[3]) if v.size > 3 else 1.0)
    out = {}
    for mat in root.iter(f"{ns}material"):
        inst = mat.find(f"{ns}instance_effect")
        if inst is not None and inst.get("url", "").lstrip("#") in effects:
            out[mat.get("id", "")] = effects[inst.get("url", "").lstrip("#")]
    return out


def _dae_triangles(mesh: Any, path: Path) -> list[tuple[str, NDArray, NDArray | None]]:
    """``(material symbol, positions (3k, 3), normals (3k, 3) or None)`` of each primitive of a COLLADA ``<mesh>``."""
    ns = _COLLADA_NS
    sources: dict[str, NDArray] = {}
    for src in mesh.findall(f"{ns}source"):
        arr = src.find(f"{ns}float_array")
        acc = src.find(f"{ns}technique_common/{ns}accessor")
        if arr is None:
            continue
        stride = int(acc.get("stride", "3")) if acc is not None else 3
        vals = _floats(arr.text)
        if stride < 3 or vals.size % stride:
            raise MeshFileError(f"{path}: source {src.get('id')!r}: {vals.size} numbers, not a multiple of {stride}")
        sources[src.get("id", "")] = vals.reshape(-1, stride)[:, :3]
    vertex_inputs: dict[str, dict[str, str]] = {}
    for vert in mesh.findall(f"{ns}vertices"):
        vertex_inputs[vert.get("id", "")] = {i.get("semantic", ""): i.get("source", "").lstrip("#")
                                             for i in vert.findall(f"{ns}input")}
    out = []
    for prim in list(mesh.findall(f"{ns}triangles")) + list(mesh.findall(f"{ns}polylist")):
        inputs = prim.findall(f"{ns}input")
        if not inputs:
            continue
        n_off = max(int(i.get("offset", "0")) for i in inputs) + 1
        p = np.array((prim.findtext(f"{ns}p") or "").split(), dtype=np.int64)
        if p.size % n_off:
            raise MeshFileError(f"{path}: a <{prim.tag[len(ns):]}> holds {p.size} indices, not a multiple of {n_off}")
        idx = p.reshape(-1, n_off)
        if prim.tag == f"{ns}polylist":  # fan-triangulate each polygon
            counts = np.array((prim.findtext(f"{ns}vcount") or "").split(), dtype=np.int64)
            if counts.sum() != idx.shape[0] or np.any(counts < 3):
                raise MeshFileError(f"{path}: a <polylist>'s vcount does not match its indices")
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
            tri = [np.column_stack([np.full(c - 2, s), s + np.arange(1, c - 1), s + np.arange(2, c)])
                   for s, c in zip(starts, counts)]
            idx = idx[np.concatenate(tri).reshape(-1)]
        pos = nrm = None
        for inp in inputs:
            sem, off, src = inp.get("semantic"), int(inp.get("offset", "0")), inp.get("source", "").lstrip("#")
            if sem == "VERTEX":
                vin = vertex_inputs.get(src, {})
                if vin.get("POSITION") in sources:
                    pos = sources[vin["POSITION"]][idx[:, off]]
                if vin.get("NORMAL") in sources:
                    nrm = sources[vin["NORMAL"]][idx[:, off]]
            elif sem == "NORMAL" and src in sources:
                nrm = sources[src][idx[:, off]]
        if pos is None:
            raise MeshFileError(f"{path}: a primitive has no positions")
        if pos.shape[0] % 3:
            raise MeshFileError(f"{path}: a <triangles> holds {pos.shape[0]} corners, not a multiple of 3")
        out.append((prim.get("material", ""), pos, nrm))
    return out


def _indexed(pos: NDArray, nrm: NDArray | None) -> tuple[NDArray, NDArray, NDArray]:
    """Corner list → (vertices, normals, faces), one vertex per distinct (position, normal) pair.

    Without normals (or with zero ones) each triangle gets its face normal (flat shading).
    """
    if nrm is None:
        tri = pos.reshape(-1, 3, 3)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        nrm = np.repeat(n, 3, axis=0)
    length = np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm = np.where(length > 0, nrm / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])
    key = np.hstack([pos, nrm]).astype(np.float32)
    uniq, inverse = np.unique(key, axis=0, return_inverse=True)
    return uniq[:, :3], uniq[:, 3:], inverse.reshape(-1, 3)


def read_collada(path: str | os.PathLike[str]) -> list[tuple[NDArray, NDArray, NDArray, tuple[float, ...]]]:
    """The triangles of a COLLADA (``.dae``) file, one group per colour, in the file's frame [m].

    Reads what robot descriptions use: the visual scene's nodes (``matrix``, ``translate``,
    ``rotate``, ``scale``; nested), ``<triangles>`` and ``<polylist>`` with positions and
    normals, each material's diffuse colour, ``<unit meter>``, ``<up_axis>`` (Y_UP is turned to
    ROS's Z_UP). Every triangle is kept. Returns ``(vertices (N, 3), normals (N, 3), faces (M, 3),
    rgba)`` per colour.

    Raises
    ------
    MeshFileError
        Not a COLLADA file, malformed, or no triangles.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_MESH_BYTES + 1)
    except OSError as exc:
        raise MeshFileError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    if len(raw) > MAX_MESH_BYTES:
        raise MeshFileError(f"{path}: larger than the {MAX_MESH_BYTES / 1e6:.0f} MB the viewer reads from one mesh "
                            "file")
    if b"<!ENTITY" in raw or b"<!DOCTYPE" in raw:  # COLLADA needs neither; entities can point at other files
        raise MeshFileError(f"{path}: a COLLADA file with a DOCTYPE or ENTITY declaration is not read")
    from .model_source import check_xml_shape

    check_xml_shape(raw, path, MeshFileError, max_elements=None)  # nesting (the node walk recurses), attributes
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise MeshFileError(f"{path}: not a readable COLLADA file ({exc})") from None
    ns = _COLLADA_NS
    if root.tag != f"{ns}COLLADA":
        raise MeshFileError(f"{path}: not a COLLADA 1.4 file (root element {root.tag!r})")
    unit = root.find(f"{ns}asset/{ns}unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    up = (root.findtext(f"{ns}asset/{ns}up_axis") or "Z_UP").strip()
    top = np.diag([scale, scale, scale, 1.0])
    if up == "Y_UP":
        top = top @ np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    elif up == "X_UP":
        top = top @ np.array([[0, -1.0, 0, 0], [1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
    colors = _dae_colors(root)
    geometries = {g.get("id", ""): g.find(f"{ns}mesh") for g in root.iter(f"{ns}geometry")}
    cache: dict[str, list] = {}
    groups: dict[tuple[float, ...], list[tuple[NDArray, NDArray | None]]] = {}

    def add(gid: str, T: NDArray, binding: dict[str, str]) -> None:
        mesh = geometries.get(gid)
        if mesh is None:
            return
        if gid not in cache:
            cache[gid] = _dae_triangles(mesh, path)
        R, p = T[:3, :3], T[:3, 3]
        N = np.linalg.inv(R).T  # normals transform with the inverse transpose
        for symbol, pos, nrm in cache[gid]:
            rgba = colors.get(binding.get(symbol, symbol), _MESH_DEFAULT_RGBA)
            groups.setdefault(tuple(rgba), []).append((pos @ R.T + p, None if nrm is None else nrm @ N.T))

    def walk(node: Any, T: NDArray) -> None:
        T = T @ _dae_transform(node)
        for inst in node.findall(f"{ns}instance_geometry"):
            binding = {im.get("symbol", ""): im.get("target", "").lstrip("#")
                       for im in inst.iter(f"{ns}instance_material")}
            add(inst.get("url", "").lstrip("#"), T, binding)
        for child in node.findall(f"{ns}node"):
            walk(child, T)

    scenes = {s.get("id", ""): s for s in root.iter(f"{ns}visual_scene")}
    chosen = root.find(f"{ns}scene/{ns}instance_visual_scene")
    scene = scenes.get(chosen.get("url", "").lstrip("#")) if chosen is not None else None
    scene = scene if scene is not None else next(iter(scenes.values()), None)
    if scene is not None:
        for node in scene.findall(f"{ns}node"):
            walk(node, top)
    else:  # no scene: every geometry once, in the file's frame
        for gid in geometries:
            add(gid, top, {})
    out = []
    for rgba, chunks in groups.items():
        pos = np.vstack([c[0] for c in chunks])
        if all(c[1] is not None for c in chunks):
            nrm: NDArray | None = np.vstack([c[1] for c in chunks if c[1] is not None])
        else:
            nrm = None
        v, n, faces = _indexed(pos, nrm)
        out.append((v, n, faces, rgba))
    if not out:
        raise MeshFileError(f"{path}: no triangles")
    return out


#: COLLADA files kept parsed (by path, modification time and size): a few arms' worth
_MESH_CACHE_FILES = 32
_MESH_CACHE: dict[tuple[str, int, int], list] = {}


def _mesh_geometries(path: Path, rgba: Sequence[float]) -> list[tuple[Any, int, float]]:
    """meshcat geometries ``(geometry, colour, opacity)`` of one mesh file (COLLADA, STL or OBJ).

    A COLLADA file keeps its own colours; STL and OBJ take the URDF visual's ``rgba``. The
    geometries carry the file's contents (inlined into the page).
    """
    mg = _meshcat().geometry
    st = path.stat()
    if st.st_size > MAX_MESH_BYTES:
        raise MeshFileError(f"{path}: {st.st_size / 1e6:.1f} MB, larger than the {MAX_MESH_BYTES / 1e6:.0f} MB "
                            "the viewer reads from one mesh file")
    suffix = path.suffix.lower()
    color, opacity = _rgb_int(rgba), float(rgba[3])
    if suffix == ".dae":
        key = (str(path), st.st_mtime_ns, st.st_size)
        if key not in _MESH_CACHE:
            while len(_MESH_CACHE) >= _MESH_CACHE_FILES:  # forget the oldest
                _MESH_CACHE.pop(next(iter(_MESH_CACHE)))
            _MESH_CACHE[key] = read_collada(path)
        return [(_BufferMesh(v, n, f), _rgb_int(c), float(c[3])) for v, n, f, c in _MESH_CACHE[key]]
    if suffix == ".stl":
        return [(mg.StlMeshGeometry.from_file(str(path)), color, opacity)]
    if suffix == ".obj":
        try:
            return [(mg.ObjMeshGeometry.from_file(str(path)), color, opacity)]
        except UnicodeDecodeError:
            raise MeshFileError(f"{path}: not a text OBJ file") from None
    raise MeshFileError(f"{path}: the viewer reads COLLADA (.dae), STL and OBJ meshes, not {suffix or 'this file'}")


def _mesh_parts(robot: Robot, root: Any) -> list[_Part] | None:
    """The URDF's visuals with their meshes, placed by Pinocchio; None if a mesh cannot be used.

    Every ``<mesh>`` is first resolved with [`acs.robot.resolve_mesh`][acs.robot.resolve_mesh] (inside the URDF's
    folder or a package folder, see [`acs.robot.load`][acs.robot.load]); if any is refused, None (the caller
    draws the skeleton; ``load`` has warned about the URI) and no mesh file is opened. The
    visuals are placed by ``pin.buildGeomFromUrdfString`` on a copy of the URDF whose meshes
    are replaced by placeholder spheres, so Pinocchio opens no file either.
    """
    urdf_dir = Path(robot.urdf_path).resolve().parent
    root = copy.deepcopy(root)
    visuals: dict[int, tuple[Path, NDArray, tuple[float, float, float, float]]] = {}
    total = 0
    named_colors = {m.get("name"): m for m in root.findall("material")}  # top-level materials
    k = 0
    for link in root.iter("link"):
        for c in link.findall("collision"):
            link.remove(c)
        for vis in link.findall("visual"):
            geom = vis.find("geometry")
            mesh = geom.find("mesh") if geom is not None else None
            if mesh is None:
                continue
            path = resolve_mesh(mesh.get("filename", ""), urdf_dir, robot.package_dirs)
            if path is None or not path.is_file():
                return None
            total += path.stat().st_size
            scale = _floats(mesh.get("scale")) if mesh.get("scale") else np.ones(3)
            if scale.size != 3 or not np.all(np.isfinite(scale)) or np.any(scale == 0):
                return None
            rgba = _MESH_DEFAULT_RGBA
            mat = vis.find("material")
            if mat is not None and mat.find("color") is None and mat.get("name") in named_colors:
                mat = named_colors[mat.get("name")]
            if mat is not None and mat.find("color") is not None:
                v = _floats(mat.find("color").get("rgba"))
                if v.size == 4 and np.all(np.isfinite(v)):
                    rgba = (float(v[0]), float(v[1]), float(v[2]), float(v[3]))
            visuals[k] = (path, scale, rgba)
            geom.remove(mesh)
            ET.SubElement(geom, "sphere", radius=repr(_PLACEHOLDER + k))
            k += 1
    if total > MAX_ARM_MESH_BYTES:
        warnings.warn(f"{robot.name}: its mesh files hold {total / 1e6:.0f} MB, more than the "
                      f"{MAX_ARM_MESH_BYTES / 1e6:.0f} MB the viewer reads for one arm: drawn as a skeleton",
                      stacklevel=3)
        return None
    try:
        with _captured_stderr():
            gmodel = pin.buildGeomFromUrdfString(robot.model, ET.tostring(root, encoding="unicode"),
                                                 pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs))
    except (RuntimeError, ValueError):
        return None
    parts: list[_Part] = []
    for obj in gmodel.geometryObjects:
        radius = float(getattr(obj.geometry, "radius", 0.0))
        placement = np.array(obj.placement.homogeneous)
        if radius >= _PLACEHOLDER and int(round(radius - _PLACEHOLDER)) in visuals:
            path, scale, rgba = visuals[int(round(radius - _PLACEHOLDER))]
            try:
                geoms = _mesh_geometries(path, rgba)
            except (MeshFileError, OSError) as exc:
                warnings.warn(f"{robot.name}: drawn as a skeleton: {exc}", stacklevel=3)
                return None
            placed = placement @ np.diag([*scale, 1.0])
            for m, (g, color, opacity) in enumerate(geoms):
                parts.append(_Part(f"{obj.name}_{m}" if len(geoms) > 1 else obj.name, int(obj.parentJoint), placed,
                                   g, color, opacity))
            continue
        geom = _primitive(obj.geometry)
        if geom is None:
            return None
        parts.append(_Part(obj.name, int(obj.parentJoint), placement, geom, _rgb_int(obj.meshColor),
                           float(obj.meshColor[3])))
    return parts


def arm_parts(robot: Robot, *, meshes: bool = True) -> list[_Part]:
    """The visuals of ``robot``: the URDF's primitives and meshes, or a skeleton.

    The URDF is read through acs's checked loader (`acs.robot._parse_urdf`: size cap,
    validation) and handed to Pinocchio as text, which only places the visuals (meshes replaced
    by placeholders: Pinocchio opens no file). Mesh files (COLLADA, STL, OBJ) are read by acs
    itself, each resolved with [`acs.robot.resolve_mesh`][acs.robot.resolve_mesh] first: only files inside the URDF's
    folder or example-robot-data's ``share`` folder. If any mesh is refused (``load`` warned
    about it), unreadable or too large, or ``meshes=False``, the arm is drawn as a skeleton of
    cylinders between the joint origins and spheres at the joints, and no mesh file is opened
    for a refused URI.
    """
    try:
        root = _parse_urdf(Path(robot.urdf_path), tuple(robot.locked))
    except AcsError:
        return _skeleton_parts(robot)
    if any(True for v in root.iter("visual") for _ in v.iter("mesh")):
        if not meshes:
            return _skeleton_parts(robot)
        return _mesh_parts(robot, root) or _skeleton_parts(robot)
    for col in root.iter("link"):  # only the visuals are drawn: drop collisions (and their meshes)
        for c in col.findall("collision"):
            col.remove(c)
    try:
        with _captured_stderr():
            gmodel = pin.buildGeomFromUrdfString(robot.model, ET.tostring(root, encoding="unicode"),
                                                 pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs))
    except (RuntimeError, ValueError):
        return _skeleton_parts(robot)
    parts: list[_Part] = []
    for obj in gmodel.geometryObjects:
        geom = _primitive(obj.geometry)
        if geom is None:  # an unknown shape: draw the skeleton instead
            return _skeleton_parts(robot)
        parts.append(_Part(obj.name, int(obj.parentJoint), np.array(obj.placement.homogeneous), geom,
                           _rgb_int(obj.meshColor), float(obj.meshColor[3])))
    return parts or _skeleton_parts(robot)


def uses_meshes(parts: Sequence[_Part]) -> bool:
    """True if ``parts`` (from [`arm_parts`][acs.viz.arm_parts]) draw a mesh file."""
    return any(isinstance(p.geometry, _BufferMesh) or type(p.geometry).__name__ == "MeshGeometry" for p in parts)


def _translation(x: float, y: float, z: float) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _reach(robot: Robot) -> float:
    """Sum of the joint offsets and the ee offset [m]: a length scale of the arm."""
    model = robot.model
    total = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(1, model.njoints))
    total += float(np.linalg.norm(model.frames[robot.ee_frame_id].placement.translation))
    # prismatic joints extend the arm up to their upper limit
    for j, kind in enumerate(robot.joint_types):
        if kind == "prismatic" and np.isfinite(robot.upper[j]) and robot.upper[j] < 1e3:
            total += abs(float(robot.upper[j]))
    return total


# ------------------------------------------------------------------------------ kinematics


def _joint_poses(robot: Robot, qs: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """World poses of every joint frame ``(F, njoints, 4, 4)`` and of the ee ``(F, 4, 4)``."""
    model = robot.model
    data = model.createData()
    F = qs.shape[0]
    joints = np.empty((F, model.njoints, 4, 4))
    ee = np.empty((F, 4, 4))
    for k in range(F):
        pin.forwardKinematics(model, data, qs[k])
        for j in range(model.njoints):
            joints[k, j] = data.oMi[j].homogeneous
        ee[k] = pin.updateFramePlacement(model, data, robot.ee_frame_id).homogeneous
    return joints, ee


def _quaternion_xyzw(R: NDArray[np.float64]) -> list[float]:
    quat = pin.Quaternion(np.asarray(R, float))
    quat.normalize()
    return [float(quat.x), float(quat.y), float(quat.z), float(quat.w)]


def _rotation_y_to(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation taking the y axis onto the unit vector ``d``."""
    y = d / np.linalg.norm(d)
    helper = np.array([0, 0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0, 0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def _resample(t: NDArray, y: NDArray, ts: NDArray) -> NDArray:
    """Columns of ``y`` (N, m) sampled at ``ts`` by linear interpolation."""
    return np.column_stack([np.interp(ts, t, y[:, i]) for i in range(y.shape[1])]) if y.shape[1] else \
        np.zeros((ts.size, 0))


def _decimate_points(p: NDArray, most: int = MAX_PATH_POINTS) -> NDArray:
    if p.shape[0] <= most:
        return p
    idx = np.unique(np.linspace(0, p.shape[0] - 1, most).round().astype(int))
    return p[idx]


# ------------------------------------------------------------------------------ the scene


@dataclass
class Scene:
    """Meshcat commands that draw (and animate) one run; rendered by [`animation_html`][acs.viz.animation_html] or
    [`serve`][acs.viz.serve].

    Attributes
    ----------
    title : str
    commands : list
        meshcat command objects (``SetObject``, ``SetTransform``, ``SetProperty``,
        ``SetAnimation``) in the order they must be applied.
    n_frames : int
        Animation frames (1 for a still configuration).
    duration : float
        Simulated time the animation spans [s].
    fps : float
    center, radius :
        The sphere the camera is framed on (world, [m]).
    """

    title: str
    commands: list = field(default_factory=list)
    n_frames: int = 1
    duration: float = 0.0
    fps: float = DEFAULT_FPS
    center: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    radius: float = 1.0
    info: dict[str, Any] = field(default_factory=dict)


class _Builder:
    """Collects meshcat commands and the per-node animation tracks."""

    def __init__(self) -> None:
        _meshcat()
        from meshcat.path import Path as MPath

        self._MPath = MPath
        self.commands: list = []
        self.clips: dict[tuple[str, ...], dict[str, tuple[str, list]]] = {}

    def path(self, name: str):
        """meshcat path of ``name``: relative names go under ``/meshcat``, ``/...`` is absolute."""
        parts = tuple(p for p in name.split("/") if p)
        return self._MPath(parts if name.startswith("/") else ("meshcat", *parts))

    def set_object(self, path: str, obj: Any, material: Any = None) -> None:
        from meshcat.commands import SetObject

        self.commands.append(SetObject(obj, material, self.path(path)))

    def set_transform(self, path: str, T: NDArray) -> None:
        from meshcat.commands import SetTransform

        self.commands.append(SetTransform(np.asarray(T, float), self.path(path)))

    def set_property(self, path: str, key: str, value: Any) -> None:
        from meshcat.commands import SetProperty

        self.commands.append(SetProperty(key, value, self.path(path)))

    def track(self, path: str, prop: str, jstype: str, values: list) -> None:
        self.clips.setdefault(tuple(self.path(path).entries), {})[prop] = (jstype, values)

    def animate_poses(self, path: str, T: NDArray) -> None:
        """Position and quaternion tracks of node ``path`` from poses ``T`` (F, 4, 4)."""
        self.track(path, "position", "vector3", [[float(v) for v in Tk[:3, 3]] for Tk in T])
        self.track(path, "quaternion", "quaternion", [_quaternion_xyzw(Tk[:3, :3]) for Tk in T])
        self.set_transform(path, T[0])

    def finish(self, fps: float, n_frames: int) -> None:
        """Append the ``SetAnimation`` (looping forever) if anything moves."""
        if n_frames < 2 or not self.clips:
            return
        from meshcat.animation import Animation, AnimationClip, AnimationTrack
        from meshcat.commands import SetAnimation

        anim = Animation(default_framerate=fps)
        frames = list(range(n_frames))
        for entries, tracks in self.clips.items():
            clip = AnimationClip(fps=fps)
            for prop, (jstype, values) in tracks.items():
                clip.tracks[prop] = AnimationTrack(prop, jstype, frames=list(frames), values=values)
            anim.clips[self._MPath(entries)] = clip
        cmd = SetAnimation(anim, play=True, repetitions=1)
        self.commands.append(_LoopingAnimation(cmd))


class _LoopingAnimation:
    """A ``SetAnimation`` whose options ask three.js to repeat forever and not to clamp."""

    def __init__(self, cmd: Any) -> None:
        self.cmd = cmd

    def lower(self) -> dict:
        data = self.cmd.lower()
        data["options"] = {"play": True, "repetitions": 1e9, "clampWhenFinished": False}
        return data


def _add_arm(b: _Builder, prefix: str, parts: list[_Part], joint_T: NDArray, *, opacity: float | None = None,
             color: int | None = None) -> None:
    mg = _meshcat().geometry

    animated = joint_T.shape[0] > 1
    for j in range(joint_T.shape[1]):
        node = f"{prefix}/j{j}"
        if j == 0:
            b.set_transform(node, joint_T[0, 0])
        elif animated:
            b.animate_poses(node, joint_T[:, j])
        else:
            b.set_transform(node, joint_T[0, j])
    for i, part in enumerate(parts):
        op = part.opacity if opacity is None else opacity
        mat = mg.MeshPhongMaterial(color=part.color if color is None else color, opacity=op,
                                   transparent=op < 1.0, depthWrite=op >= 1.0)
        node = f"{prefix}/j{part.joint}/{i:02d}_{part.name}"
        b.set_object(node, part.geometry, mat)
        b.set_transform(node, part.placement)


#: field of view of meshcat's default camera, vertical [deg]
CAMERA_FOV = 75.0


def camera_offset(radius: float) -> NDArray[np.float64]:
    """Where the camera sits relative to the framed sphere's centre [m, world axes]; it looks at the centre, z up."""
    direction = np.array([1.0, -1.35, 0.75])
    direction /= np.linalg.norm(direction)
    return direction * radius / math.sin(math.radians(CAMERA_FOV / 2)) * 1.4


def _frame_camera(b: _Builder, center: NDArray, radius: float) -> None:
    """Frame the camera on the sphere (``center``, ``radius``) [m, world].

    meshcat's orbit controls look at the world origin, so the scene (``/meshcat``, the grid and
    the axes) is shifted by ``-center`` and the camera put on a diagonal at a distance that
    shows the whole sphere.
    """
    shift = _translation(*(-np.asarray(center, float)))
    for node in ("/meshcat", "/Grid", "/Axes"):
        b.set_transform(node, shift)
    offset = camera_offset(radius)
    # the camera lives in meshcat's y-up "rotated" node: world (x, y, z) -> rotated (x, z, -y)
    b.set_property("/Cameras/default/rotated/<object>", "position",
                   [float(offset[0]), float(offset[2]), float(-offset[1])])
    b.set_property("/Cameras/default/rotated/<object>", "far", float(max(100.0, 20 * radius)))


def _line(points: NDArray, color: int, width: float = 2.0):
    mg = _meshcat().geometry

    pts = np.asarray(points, dtype=np.float32).T
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=color, linewidth=width))


def robot_by_name(name: str) -> Robot:
    """A shipped arm or an arm of example-robot-data by its registry name.

    The viewer draws the [`Robot`][acs.robot.Robot] it is given; this fallback (a Result that names its
    robot) loads only the names [`acs.robot.known_robots`][acs.robot.known_robots] lists — never a path, and never
    the name a URDF gives itself (``<robot name="/etc/passwd">``, a custom arm called ``rrr``).
    """
    if name not in known_robots():
        raise InputValueError(f"the run names robot {name!r}, which is not a shipped arm "
                              f"({', '.join(known_robots())}): pass the Robot (robot=...)")
    return load(name)


def _result_robot(result: Any, robot: Robot | str | None) -> Robot:
    if isinstance(robot, Robot):
        return robot
    name = robot or getattr(result, "robot_name", "") or (getattr(result, "meta", {}) or {}).get("robot")
    if not name:
        raise InputValueError("the Result names no robot: pass robot=")
    return robot_by_name(str(name))


def _check_result(result: Any, robot: Robot) -> None:
    for attr in ("t", "q"):
        if not hasattr(result, attr):
            raise InputValueError(f"not a Result: no attribute {attr!r}")
    t = np.asarray(result.t, float)
    q = np.asarray(result.q, float)
    if t.ndim != 1 or t.size < 1 or q.shape != (t.size, robot.nq):
        raise InputValueError(f"Result.q: expected shape ({t.size}, {robot.nq}), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise InputValueError("Result.q holds NaN or inf")


def result_scene(result: Any, robot: Robot | str | None = None, *, fps: float = DEFAULT_FPS,
                 title: str | None = None, ghost: bool = True, meshes: bool = True) -> Scene:
    """The meshcat scene of a simulation run.

    Parameters
    ----------
    result : acs.sim.Result
        The run (``t`` [s], ``q``; ``q_ref``, ``x``, ``x_ref``, ``x_ref_mask``, ``wrench``,
        ``ref_kind``, ``meta`` are used when present).
    robot : Robot or str, optional
        The arm (default: the shipped arm ``result.robot_name`` names, see [`robot_by_name`][acs.viz.robot_by_name]).
    fps : float
        Animation frames per second of simulated time (the page plays in real time).
    title : str, optional
        Shown in the page's corner (default: the run's name).
    ghost : bool
        Draw the reference (ghost arm or target marker).
    meshes : bool
        Draw the URDF's mesh files (ur5, panda, ...); False: the skeleton, a page of a few kB
        besides meshcat's script (see [`arm_parts`][acs.viz.arm_parts]).
    """
    mg = _meshcat().geometry

    robot = _result_robot(result, robot)
    _check_result(result, robot)
    if not (fps > 0 and math.isfinite(fps)):
        raise InputValueError(f"fps must be positive, got {fps}")
    t = np.asarray(result.t, float)
    q = np.asarray(result.q, float)
    meta = dict(getattr(result, "meta", {}) or {})
    duration = float(t[-1] - t[0])
    n_frames = max(1, int(math.floor(duration * fps + 1e-9)) + 1)
    ts = t[0] + np.arange(n_frames) / fps
    qs = _resample(t, q, ts)

    b = _Builder()
    parts = arm_parts(robot, meshes=meshes)
    joint_T, ee_T = _joint_poses(robot, qs)
    _add_arm(b, "robot", parts, joint_T)

    ref_kind = getattr(result, "ref_kind", "joint")
    points = [joint_T[:, :, :3, 3].reshape(-1, 3), ee_T[:, :3, 3]]
    info: dict[str, Any] = {"ref_kind": ref_kind, "ghost": False, "target": False, "surface": False, "force": False}

    # reference
    q_ref = getattr(result, "q_ref", None)
    if ghost and ref_kind == "joint" and q_ref is not None and np.all(np.isfinite(q_ref)) and \
            np.asarray(q_ref).shape == q.shape:
        qr = _resample(t, np.asarray(q_ref, float), ts)
        ghost_T, _ = _joint_poses(robot, qr)
        # a mesh arm's ghost is its skeleton: the meshes once per page are enough megabytes
        ghost_parts = _skeleton_parts(robot) if uses_meshes(parts) else parts
        _add_arm(b, "reference", ghost_parts, ghost_T, opacity=_GHOST_OPACITY, color=_GHOST_COLOR)
        info["ghost"] = True
    x_ref = getattr(result, "x_ref", None)
    reach = max(_reach(robot), 0.1)
    if ghost and ref_kind == "pose" and x_ref is not None and np.asarray(x_ref).shape == (t.size, 6):
        xr = _resample(t, np.asarray(x_ref, float), ts)
        T_ref = np.repeat(np.eye(4)[None], n_frames, axis=0)
        for k in range(n_frames):
            T_ref[k, :3, :3] = rotation_from_zyz(xr[k, 3:])
            T_ref[k, :3, 3] = xr[k, :3]
        b.set_object("target/triad", mg.triad(0.15 * reach))
        b.set_object("target/ball", mg.Sphere(0.025 * reach),
                     mg.MeshPhongMaterial(color=_GHOST_COLOR, opacity=0.6, transparent=True))
        if n_frames > 1:
            b.animate_poses("target", T_ref)
        else:
            b.set_transform("target", T_ref[0])
        xr_full = np.asarray(x_ref, float)[:, :3]
        b.set_object("paths/reference", _line(_decimate_points(xr_full), _REF_PATH_COLOR))
        points.append(xr[:, :3])
        info["target"] = True

    # end-effector path (from the logged pose when there is one, else from q)
    x = getattr(result, "x", None)
    if x is not None and np.asarray(x).shape == (t.size, 6) and np.all(np.isfinite(x)):
        path, path_t = np.asarray(x, float)[:, :3], t
    else:
        path, path_t = ee_T[:, :3, 3], ts
    if path.shape[0] > 1:
        b.set_object("paths/ee", _line(_decimate_points(path), _PATH_COLOR))

    # interaction: surface and contact force
    wrench = getattr(result, "wrench", None)
    if wrench is not None and np.asarray(wrench).shape == (t.size, 6):
        w = np.nan_to_num(np.asarray(wrench, float))
        fmag = np.linalg.norm(w[:, :3], axis=1)
        if fmag.max() > 1e-9:
            t_contact = t[int(np.argmax(fmag > 1e-9))]
            z_contact = float(np.interp(t_contact, path_t, path[:, 2]))
            surface_z = float(meta.get("surface_z", z_contact))
            span = np.ptp(path[:, :2], axis=0).max() if path.shape[0] > 1 else 0.0
            width = max(0.8 * reach, 1.5 * span + 0.2 * reach)
            thick = 0.01 * reach
            cxy = path[:, :2].mean(axis=0)
            b.set_object("environment/surface", mg.Box([width, width, thick]),
                         mg.MeshPhongMaterial(color=_SURFACE_COLOR, opacity=0.45, transparent=True))
            side = -1.0 if meta.get("surface_side", "below") == "below" else 1.0
            b.set_transform("environment/surface", _translation(cxy[0], cxy[1], surface_z + side * thick / 2))
            info["surface"] = True
            info["surface_z"] = surface_z
            # force arrow: a unit arrow along the node's y axis, scaled by |f| * scale
            ws = _resample(t, w[:, :3], ts)
            scale = 0.3 * reach / fmag.max()
            shaft = _cylinder_y(0.8, 0.012 * reach)
            head = _cylinder_y(0.2, 0.03 * reach, radius_top=0.0)
            mat = mg.MeshPhongMaterial(color=_FORCE_COLOR)
            b.set_object("force/shaft", shaft, mat)
            b.set_transform("force/shaft", _translation(0, 0.4, 0))
            b.set_object("force/head", head, mat)
            b.set_transform("force/head", _translation(0, 0.9, 0))
            T_f = np.repeat(np.eye(4)[None], n_frames, axis=0)
            scales = []
            last_dir = np.array([0, 0, 1.0])
            for k in range(n_frames):
                f = ws[k]
                n = float(np.linalg.norm(f))
                if n > 1e-9 * fmag.max():
                    last_dir = f / n
                T_f[k, :3, :3] = _rotation_y_to(last_dir)
                T_f[k, :3, 3] = ee_T[k, :3, 3]
                scales.append([1.0, max(n * scale, 1e-4), 1.0])
            if n_frames > 1:
                b.animate_poses("force", T_f)
                b.track("force", "scale", "vector3", scales)
            else:
                b.set_transform("force", T_f[0])
            b.set_property("force", "scale", scales[0])
            info["force"] = True
            info["force_max"] = float(fmag.max())

    pts = np.vstack(points)
    center, radius = _bounding_sphere(pts, reach)
    _frame_camera(b, center, radius)
    b.finish(fps, n_frames)
    name = title or meta.get("name") or getattr(result, "name", "") or robot.name
    status = getattr(result, "status", "ok")
    info.update(status=status, message=getattr(result, "message", ""))
    return Scene(str(name), b.commands, n_frames, (n_frames - 1) / fps, fps, center, radius, info)


def _cylinder_y(length: float, radius: float, radius_top: float | None = None):
    mg = _meshcat().geometry

    if radius_top is None:
        return mg.Cylinder(length, radius)
    return mg.Cylinder(length, radius=radius, radiusTop=radius_top, radiusBottom=radius)


def _bounding_sphere(points: NDArray, reach: float) -> tuple[NDArray, float]:
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = (lo + hi) / 2
    radius = float(np.linalg.norm(points - center, axis=1).max())
    return center, max(radius, 0.1 * reach, 0.05)


def pose_scene(robot: Robot | str, q: ArrayLike, *, title: str | None = None, meshes: bool = True) -> Scene:
    """The meshcat scene of ``robot`` standing still at configuration ``q`` [rad, m] (``meshes``: as
    [`result_scene`][acs.viz.result_scene])."""
    robot = robot if isinstance(robot, Robot) else robot_by_name(robot)
    q = robot.check_q(q)
    b = _Builder()
    joint_T, ee_T = _joint_poses(robot, q[None, :])
    _add_arm(b, "robot", arm_parts(robot, meshes=meshes), joint_T)
    mg = _meshcat().geometry

    reach = max(_reach(robot), 0.1)
    b.set_object("ee_frame", mg.triad(0.12 * reach))
    b.set_transform("ee_frame", ee_T[0])
    pts = np.vstack([joint_T[0, :, :3, 3], ee_T[:, :3, 3], np.zeros((1, 3))])
    center, radius = _bounding_sphere(pts, reach)
    _frame_camera(b, center, radius)
    qs = ", ".join(f"{v:.4g}" for v in q)
    return Scene(title or f"{robot.name} at q = [{qs}]", b.commands, 1, 0.0, DEFAULT_FPS, center, radius,
                 {"ref_kind": "pose-still"})


# ------------------------------------------------------------------------------ static HTML


def _meshcat_js_path() -> Path:
    meshcat = _meshcat()
    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise VizError(f"meshcat's viewer script is missing: {path}")
    return path


def meshcat_js() -> str:
    """meshcat's viewer script (three.js included), the one file a page needs."""
    return _meshcat_js_path().read_text(encoding="utf-8")


def _pack(cmd: Any) -> bytes:
    import umsgpack

    return umsgpack.packb(cmd.lower(), force_float_precision="single")


#: the page around a scene; jinja2 escapes every value (title, status, legend) unless marked safe
_PAGE_TEMPLATE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>acs · {{ title }}</title>
<style>
body { margin: 0; overflow: hidden; font-family: sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#acs-caption { position: absolute; left: 8px; top: 6px; color: #222; background: rgba(255,255,255,0.75);
  padding: 4px 8px; border-radius: 4px; font-size: 13px; pointer-events: none; }
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="acs-caption"><b>{{ title }}</b><br>{{ subtitle }}<br>
{%- for color, text in legend %}{% if not loop.first %} · {% endif -%}
<span style="color:{{ color }}">■</span> {{ text }}{% endfor %}</div>
{{ script_tag }}
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  var commands = [
{{ commands }}
  ];
  function bytes(b64) {
    var s = atob(b64), a = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a;
  }
  for (var i = 0; i < commands.length; i++) viewer.handle_command_bytearray(bytes(commands[i]));
  if (viewer.gui) viewer.gui.close();
  document.body.setAttribute("data-acs-commands", String(commands.length));
})();
</script>
</body>
</html>
"""


def _page(scene: Scene, script_tag: str) -> str:
    """The self-contained page of ``scene``: a jinja2 template with autoescape (the viewer script and the
    base64 command list are the only values passed as markup; both are made here, not from user text)."""
    import jinja2
    from markupsafe import Markup

    cmds = ",\n".join(f'"{base64.b64encode(_pack(c)).decode("ascii")}"' for c in scene.commands)
    status = scene.info.get("status", "ok")
    subtitle = f"{scene.duration:.2f} s at {scene.fps:g} fps, looping" if scene.n_frames > 1 else "still"
    if status not in ("ok", None):
        subtitle += f" — run {status}: {scene.info.get('message', '')}"
    legend = []
    if scene.info.get("ghost"):
        legend.append(("#3f8fd9", "reference (ghost)"))
    if scene.info.get("target"):
        legend.append(("#2060d0", "target frame and path"))
    if scene.n_frames > 1:
        legend.append(("#e0301e", "end-effector path"))
    if scene.info.get("force"):
        legend.append(("#1fa33a", f"contact force (max {scene.info['force_max']:.3g} N)"))
    if scene.info.get("surface"):
        legend.append(("#6e8ca8", f"surface z = {scene.info['surface_z']:.4g} m"))
    env = jinja2.Environment(autoescape=True, keep_trailing_newline=True)
    return env.from_string(_PAGE_TEMPLATE).render(
        title=scene.title, subtitle=subtitle, legend=legend, script_tag=Markup(script_tag), commands=Markup(cmds))


def page_commands(page: str) -> list[dict]:
    """The meshcat commands embedded in a page written by [`animation_html`][acs.viz.animation_html], decoded.

    For inspection and tests: each is the msgpack message meshcat's viewer receives
    (``{"type": "set_object", "path": ..., ...}``).
    """
    import umsgpack

    m = re.search(r"var commands = \[\n(.*?)\n  \];", page, re.S)
    if m is None:
        raise InputValueError("not an acs animation page: no embedded meshcat commands")
    blobs = re.findall(r'"([A-Za-z0-9+/=]+)"', m.group(1))
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def animation_html(scene_or_result: Any, robot: Robot | str | None = None, *, fps: float = DEFAULT_FPS,
                   title: str | None = None, script_src: str | None = None) -> str:
    """A self-contained HTML page that plays a run (or shows a [`Scene`][acs.viz.Scene]) offline, looping.

    Parameters
    ----------
    scene_or_result : Scene or acs.sim.Result
    robot, fps, title :
        As [`result_scene`][acs.viz.result_scene] (ignored for a Scene).
    script_src : str, optional
        Reference meshcat's viewer script at this URL instead of inlining it (the report shares
        one copy among its pages; the page is then not self-contained).
    """
    scene = scene_or_result if isinstance(scene_or_result, Scene) else \
        result_scene(scene_or_result, robot, fps=fps, title=title)
    if script_src is None:
        tag = f"<script>\n{meshcat_js()}\n</script>"
    else:
        tag = f'<script src="{html.escape(script_src)}"></script>'
    return _page(scene, tag)


def write_html(scene_or_result: Any, path: str | Path, robot: Robot | str | None = None, *,
               fps: float = DEFAULT_FPS, title: str | None = None, script_src: str | None = None) -> Path:
    """Write [`animation_html`][acs.viz.animation_html] to ``path`` (folders created); returns the path."""
    text = animation_html(scene_or_result, robot, fps=fps, title=title, script_src=script_src)
    return atomic_write_text(path, text)


def scene_for(item: Any, robot: Robot | str | None = None, *, title: str | None = None,
              fps: float = DEFAULT_FPS) -> Scene | None:
    """A scene for one entry of ``Output.results``: a Result (animated) or a configuration ``q``.

    The convention of the experiments: ``Output.results[name]`` is an ``acs.sim.Result``, or
    a joint configuration (a sequence of ``nq`` numbers, e.g. ``results["pose"] = q`` in
    hw1/hw3) shown still. Anything else gives ``None``.
    """
    if isinstance(item, Scene):
        return item
    if hasattr(item, "t") and hasattr(item, "q"):
        return result_scene(item, robot, fps=fps, title=title)
    try:
        q = np.asarray(item, dtype=float)
    except (TypeError, ValueError):
        return None
    if q.ndim == 1 and robot is not None:
        rob = robot if isinstance(robot, Robot) else robot_by_name(robot)
        if q.size == rob.nq:
            qs = ", ".join(f"{v:.4g}" for v in q)
            return pose_scene(rob, q, title=f"{title} at q = [{qs}]" if title else None)
    return None


# ------------------------------------------------------------------------------ live server


#: the address the live server binds by default: the loopback interface only
DEFAULT_HOST = "127.0.0.1"


def check_host(host: str) -> str:
    """``host`` as the IP address the live server binds (``localhost`` → 127.0.0.1; an IPv4 address
    written as IPv6, ``::ffff:127.0.0.1``, → its IPv4 form), or a clear error."""
    text = str(host).strip()
    if text == "localhost":
        return DEFAULT_HOST
    try:
        addr = ipaddress.ip_address(text.strip("[]"))
    except ValueError:
        raise InputValueError(f"--host: expected an IP address (127.0.0.1, ::1, 0.0.0.0, ...), got {host!r}") from None
    if isinstance(addr, ipaddress.IPv6Address) and addr.ipv4_mapped is not None:
        return str(addr.ipv4_mapped)  # what the kernel listens on for it; an AF_INET socket binds it
    return str(addr)


def _bind_error(exc: OSError) -> str:
    """Why a server cannot listen on an address (other than its port being in use)."""
    if exc.errno == errno.EADDRNOTAVAIL:
        return "not an address of this machine"
    return (exc.strerror or str(exc)).lower()


def check_live_host(host: str) -> str:
    """[`check_host`][acs.viz.check_host], and a server can listen on the address here (it is one of this machine's):
    refused before a run rather than after it."""
    host = check_host(host)
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, 0))
        except OSError as exc:
            raise InputValueError(f"--host {host}: cannot listen on it: {_bind_error(exc)}") from None
    return host


def is_loopback(host: str) -> bool:
    """True if ``host`` is a loopback address (only this machine can connect)."""
    return ipaddress.ip_address(check_host(host)).is_loopback


def _url_host(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def port_is_free(port: int, host: str = DEFAULT_HOST) -> bool:
    """True if a TCP server can listen on ``host:port`` now.

    Probed as a server binds (tornado sets ``SO_REUSEADDR``): a port held only by connections in
    TIME_WAIT, left by an earlier server, is free; a port another socket listens on is not.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        if os.name != "nt":  # on Windows SO_REUSEADDR would let two servers share a port
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as exc:
            if exc.errno in (errno.EADDRINUSE, errno.EACCES):  # taken, or a privileged port
                return False
            raise VizError(f"cannot listen on {host}: {_bind_error(exc)}") from None
    return True


def free_port(preferred: int | None = DEFAULT_PORT, host: str = DEFAULT_HOST, attempts: int = 50) -> int:
    """``preferred`` if free, else the next free port above it, else one the OS picks."""
    if preferred is not None:
        if not 0 < int(preferred) < 65536:
            raise InputValueError(f"port must be in 1..65535, got {preferred}")
        for p in range(int(preferred), min(int(preferred) + attempts, 65536)):
            if port_is_free(p, host):
                return p
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, 0))
        except OSError as exc:
            raise VizError(f"no free local port on {host}: {_bind_error(exc)}") from None
        return int(s.getsockname()[1])


def _bridge_class() -> type:
    """meshcat's websocket bridge, bound to one address (its own listens on every interface).

    meshcat's ``ZMQWebSocketBridge`` calls ``app.listen(port)`` without an address, so it listens
    on ``0.0.0.0`` and ``[::]``, and it prints every websocket connection and the traceback of
    any message it cannot parse. This subclass sets the bridge up itself: the web server
    (tornado) and the ZMQ command socket bind ``host`` only, the ZMQ port is chosen by the OS
    and reported (`zmq_url`), and the websocket handler prints nothing and drops any
    message from a browser (meshcat's viewer only sends image captures, which acs never asks for).
    """
    import tornado.ioloop
    import tornado.web
    import tornado.websocket
    import zmq
    from meshcat.servers.tree import SceneTree, walk
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
    )
    from zmq.eventloop.zmqstream import ZMQStream

    def _retrieve(fut: Any) -> None:  # a write to a client that left: nothing to report
        if not fut.cancelled():
            fut.exception()

    class _QuietWebSocket(WebSocketHandler):
        def send(self, data: bytes) -> bool:
            """Send one message; False (and forget the client) if it has gone."""
            try:
                fut = self.write_message(data, binary=True)
            except tornado.websocket.WebSocketClosedError:
                self.bridge.websocket_pool.discard(self)
                return False
            fut.add_done_callback(_retrieve)
            return True

        def open(self) -> None:
            self.bridge.websocket_pool.add(self)
            for node in walk(self.bridge.tree):
                for data in (node.object, *node.properties, node.transform, node.animation):
                    if data is not None and not self.send(data):
                        return

        def on_message(self,
                       message: Any) -> None:  # noqa: ARG002 (the hook's signature); junk or not, nothing to do with it
            return None

        def on_close(self) -> None:
            self.bridge.websocket_pool.discard(self)

    class _Bridge(ZMQWebSocketBridge):
        def __init__(self, host: str, port: int) -> None:  # noqa: D107 - replaces meshcat's (no super call)
            self.host = host
            self.websocket_pool: set[Any] = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.tree = SceneTree()
            self.zmq_socket, self.zmq_stream, self.zmq_url = self.setup_zmq(f"tcp://{_url_host(host)}:*")
            try:
                self.http_server = self.app.listen(port, address=host)
            except BaseException:
                self.zmq_stream.close()
                self.zmq_socket.close(linger=0)
                raise
            self.fileserver_port = port
            self.web_url = f"http://{_url_host(host)}:{port}/static/"

        def forward_to_websockets(self, frames: Any) -> None:  # a drawing command from the ZMQ socket
            for ws in list(self.websocket_pool):
                ws.send(frames[2])

        def make_app(self):  # noqa: ANN201 - tornado type
            return tornado.web.Application([
                (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
                (r"/", _QuietWebSocket, {"bridge": self}),
            ])

        def setup_zmq(self, url: str):  # noqa: ANN201
            sock = self.context.socket(zmq.REP)
            if ":" in self.host:
                sock.setsockopt(zmq.IPV6, 1)
            sock.bind(url)
            endpoint = sock.getsockopt(zmq.LAST_ENDPOINT).decode("ascii")  # the port the OS chose
            stream = ZMQStream(sock)
            stream.on_recv(self.handle_zmq)
            return sock, stream, endpoint

        @property
        def zmq_port(self) -> int:
            return int(self.zmq_url.rsplit(":", 1)[1])

        def shutdown(self) -> None:
            self.http_server.stop()
            for ws in list(self.websocket_pool):
                ws.close()
            self.zmq_stream.close()
            self.zmq_socket.close(linger=0)

    return _Bridge


class LiveServer:
    """meshcat's server (its tornado websocket bridge) serving one or more scenes, one port each.

    Built by [`serve`][acs.viz.serve]; runs in a background thread. ``urls`` maps each scene's name to the
    page to open, ``zmq_urls`` to the bridge's ZMQ command socket (meshcat's ``Visualizer(zmq_url=...)``
    can draw into it); both bind ``host`` only (default: 127.0.0.1). ``serve_forever()`` blocks
    until Ctrl-C, ``close()`` stops the server.
    """

    def __init__(self, scenes: Mapping[str, Scene], *, host: str = DEFAULT_HOST, port: int | None = DEFAULT_PORT):
        _meshcat()
        if not scenes:
            raise InputValueError("nothing to serve: no scene")
        self.host = check_host(host)
        self.scenes = dict(scenes)
        self.urls: dict[str, str] = {}
        self.ports: dict[str, int] = {}
        self.zmq_urls: dict[str, str] = {}
        self.notes: list[str] = []
        self._preferred = port
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._loop: Any = None  # a tornado IOLoop once started (tornado is imported lazily)
        self._bridges: list = []
        self._thread = threading.Thread(target=self._run, name="acs-meshcat", daemon=True)

    def start(self, timeout: float = 20.0) -> "LiveServer":
        self._thread.start()
        if not self._ready.wait(timeout):
            raise VizError(f"the meshcat server did not start within {timeout:.0f} s")
        if self._error is not None:
            err = self._error
            raise err if isinstance(err, AcsError) else VizError(f"the meshcat server failed: {err}")
        return self

    def _run(self) -> None:
        import asyncio  # about 0.4 s to import, and only the live server runs an event loop
        import logging

        try:
            asyncio.set_event_loop(asyncio.new_event_loop())
            import tornado.ioloop
            from meshcat.servers.tree import find_node

            # tornado logs a line per refused request (404, malformed HTTP, ...) that, with no logging
            # configured, Python prints on stderr; an application that configures logging still sees them
            for name in ("tornado.access", "tornado.general"):
                logger = logging.getLogger(name)
                if not any(isinstance(h, logging.NullHandler) for h in logger.handlers):
                    logger.addHandler(logging.NullHandler())
            bridge_class = _bridge_class()
            self._loop = tornado.ioloop.IOLoop.current()
            next_port = self._preferred
            for name, scene in self.scenes.items():
                bridge = None
                last: OSError | None = None
                for _ in range(20):
                    port = free_port(next_port, self.host)
                    if next_port is not None and port != next_port and next_port == self._preferred:
                        self.notes.append(f"port {next_port} is in use; serving on {port}")
                    try:
                        bridge = bridge_class(self.host, port)
                        break
                    except OSError as exc:  # taken between the check and the listen: try the next one
                        last = exc
                        next_port = port + 1
                if bridge is None:
                    why = f": {last}" if last is not None else ""
                    raise VizError(f"the meshcat server cannot listen on {self.host} near port {next_port}{why}")
                for cmd in scene.commands:
                    data = _pack(cmd)
                    lowered = cmd.lower()
                    path = [p for p in lowered.get("path", "").split("/") if p]
                    kind = lowered["type"]
                    if kind == "set_animation":
                        find_node(bridge.tree, ["zz_acs_animation"]).animation = data
                    elif kind == "set_object":
                        node = find_node(bridge.tree, path)
                        node.object = data
                        node.properties = []
                    elif kind == "set_transform":
                        find_node(bridge.tree, path).transform = data
                    elif kind == "set_property":
                        find_node(bridge.tree, path).properties.append(data)
                self._bridges.append(bridge)
                self.ports[name] = bridge.fileserver_port
                self.urls[name] = bridge.web_url
                self.zmq_urls[name] = bridge.zmq_url
                next_port = bridge.fileserver_port + 1
        except BaseException as exc:  # reported to the caller of start()
            self._error = exc
            self._shutdown()
            self._ready.set()
            return
        self._ready.set()
        self._loop.start()
        self._shutdown()

    def _shutdown(self) -> None:
        for bridge in self._bridges:
            try:
                bridge.shutdown()
            except Exception:  # noqa: BLE001 - best-effort cleanup at shutdown
                pass
        try:
            if self._loop is not None:
                self._loop.close(all_fds=True)
        except Exception:  # noqa: BLE001
            pass

    def close(self) -> None:
        """Stop serving (idempotent)."""
        if self._loop is not None and self._thread.is_alive():
            self._loop.add_callback(self._loop.stop)
            self._thread.join(timeout=10)

    def serve_forever(self) -> None:
        """Block until Ctrl-C (KeyboardInterrupt), then stop the server."""
        try:
            while self._thread.is_alive():
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def __enter__(self) -> "LiveServer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def serve(scenes: Scene | Mapping[str, Scene] | Any, robot: Robot | str | None = None, *,
          port: int | None = DEFAULT_PORT, host: str = DEFAULT_HOST) -> LiveServer:
    """Start meshcat's server on free local port(s) with ``scenes``; returns the running
    [`LiveServer`][acs.viz.LiveServer].

    ``scenes`` is a Scene, a Result, or a mapping of names to Scenes. ``port`` is the first
    port tried (``None``: one the OS picks); a port in use is skipped. ``host`` is the one
    address the web server and the ZMQ socket bind: the loopback interface by default; any
    other address (``0.0.0.0`` = every interface) lets other machines connect, and is warned
    about (``UserWarning``). No browser is opened.
    """
    host = check_host(host)
    if not is_loopback(host):
        warnings.warn(f"the live server listens on {host}, not only on this machine's loopback: anyone who can "
                      "reach this address can watch the scene and send drawing commands to its ZMQ port",
                      stacklevel=2)
    if isinstance(scenes, Mapping):
        mapping = dict(scenes)
    elif isinstance(scenes, Scene):
        mapping = {scenes.title: scenes}
    else:
        sc = result_scene(scenes, robot)
        mapping = {sc.title: sc}
    return LiveServer(mapping, host=host, port=port).start()


def scenes_from_results(results: Mapping[str, Any], robot: Robot | str | None, *, fps: float = DEFAULT_FPS,
                        title_prefix: str = "") -> dict[str, Scene]:
    """Scenes for every entry of ``Output.results`` that can be drawn (see [`scene_for`][acs.viz.scene_for]).

    ``robot`` is the arm of the run (a [`Robot`][acs.robot.Robot], or the registry name of a shipped arm).
    An entry that names another robot (``Result.robot_name``) is drawn with that arm if it is a
    shipped one ([`robot_by_name`][acs.viz.robot_by_name]); otherwise it is skipped with a warning.
    """
    out: dict[str, Scene] = {}
    rob = robot if isinstance(robot, Robot) else (robot_by_name(robot) if robot else None)
    for name, item in results.items():
        r = rob
        r_name = getattr(item, "robot_name", None)
        if r_name and (r is None or r_name != r.name):
            try:
                r = robot_by_name(r_name)
            except InputValueError as exc:
                warnings.warn(f"{name}: not drawn: {exc}", stacklevel=2)
                continue
        sc = scene_for(item, r, title=f"{title_prefix}{name}", fps=fps)
        if sc is not None:
            out[str(name)] = sc
    return out


_SYMBOLS = {"≫": "gg", "≪": "ll", "≥": "ge", "≤": "le", ">": "gt", "<": "lt", "=": "eq", "α": "alpha",
            "θ": "theta", "σ": "sigma", "ω": "omega", "·": "x", "×": "x", "+": "plus", "%": "pct"}


def _safe_name(name: str) -> str:
    """A file name for a result name: letters, digits, ``-_.``; a few symbols spelled out."""
    text = str(name).replace(">>", "≫").replace("<<", "≪")
    text = "".join(f"_{_SYMBOLS[c]}_" if c in _SYMBOLS else c for c in text)
    keep = "".join(c if (c.isascii() and c.isalnum()) or c in "-_." else "_" for c in text)
    while "__" in keep:
        keep = keep.replace("__", "_")
    return keep.strip("._") or "run"


def write_pages(scenes: Mapping[str, Scene], out_dir: str | Path, *, script_src: str | None = None,
                prefix: str = "") -> list[Path]:
    """Write one page ``<out_dir>/<prefix><name>.html`` per scene (distinct names); returns the paths."""
    out_dir = Path(out_dir)
    paths: list[Path] = []
    used: set[str] = set()
    for name, sc in scenes.items():
        stem = base = f"{prefix}{_safe_name(name)}"
        k = 2
        while stem.lower() in used:
            stem = f"{base}_{k}"
            k += 1
        used.add(stem.lower())
        paths.append(write_html(sc, out_dir / f"{stem}.html", script_src=script_src))
    return paths


__all__ = ["DEFAULT_FPS", "DEFAULT_HOST", "DEFAULT_PORT", "LiveServer", "MeshFileError", "check_host",
           "check_live_host", "is_loopback",
           "read_collada", "robot_by_name", "Scene", "uses_meshes", "VizError", "animation_html", "arm_parts",
           "free_port", "meshcat_js", "page_commands", "pose_scene", "port_is_free", "result_scene", "scene_for",
           "scenes_from_results", "serve", "write_html", "write_pages"]
