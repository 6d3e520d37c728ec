"""acs.viz: the meshcat pages and the live server.

The animated joint poses in a page are compared with forward kinematics of the run's ``q``
at the page's frame times (an independent path: ``acs.kinematics.fk`` on the URDF's frames);
the size bound of the issue (a 10 s run under 5 MB) is measured on the 6-DoF IRB1600.
"""
from __future__ import annotations

import dataclasses
import socket
import time
import urllib.request

import numpy as np
import pytest

import acs
from acs import viz
from acs.control.base import Reference
from acs.control.joint import PDGravity
from acs.dynamics import mass_matrix
from acs.errors import InputValueError
from acs.kinematics import fk
from acs.sim import Plant, simulate


def _run(name: str, t_final: float, dt: float = 0.01):
    robot = acs.load(name)
    q0 = robot.neutral() if "home" not in robot.named_poses else robot.pose("home")
    q_d = q0 + 0.4
    m = np.diag(mass_matrix(robot, q0))  # gains for a 4 rad/s, critically damped loop per joint
    ctrl = PDGravity(robot, kp=16.0 * m, kd=8.0 * m)
    res = simulate(Plant(robot), ctrl, q0=q0, reference=Reference(q_d, np.zeros(robot.nv), np.zeros(robot.nv)),
                   t_final=t_final, dt=dt, name=f"pd {name}")
    assert res.status == "ok", res.message
    return robot, res


def _animation(cmds: list[dict]) -> dict:
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1
    return anims[0]


def _track(anim: dict, path: str, prop: str) -> tuple[np.ndarray, np.ndarray]:
    for a in anim["animations"]:
        if a["path"] == path:
            for tr in a["clip"]["tracks"]:
                if tr["name"] == "." + prop:
                    keys = tr["keys"]
                    return np.array([k["time"] for k in keys]), np.array([k["value"] for k in keys])
    raise AssertionError(f"no {prop} track for {path}")


@pytest.mark.parametrize("name", ["rrr", "irb1600"])
def test_page_animates_the_run_with_fk_poses(name: str) -> None:
    robot, res = _run(name, t_final=1.0)
    page = viz.animation_html(res, fps=25)
    cmds = viz.page_commands(page)
    anim = _animation(cmds)
    assert anim["options"]["repetitions"] >= 1e6 and anim["options"]["play"] is True  # loops
    assert anim["options"]["clampWhenFinished"] is False
    n_frames = 26  # 1 s at 25 fps, both ends included
    ts = np.arange(n_frames) / 25.0
    # the last joint's frame = the body frame of link{n}_motion in the shipped URDFs
    child = robot.model.names[robot.model.njoints - 1].replace("joint", "link") + "_motion"
    frames, pos = _track(anim, f"/meshcat/robot/j{robot.model.njoints - 1}", "position")
    np.testing.assert_array_equal(frames, np.arange(n_frames))
    q_at = np.column_stack([np.interp(ts, res.t, res.q[:, i]) for i in range(robot.nq)])
    expect = np.array([fk(robot, q, child)[:3, 3] for q in q_at])
    np.testing.assert_allclose(pos, expect, atol=2e-6 * max(1.0, np.abs(expect).max()))  # float32 storage
    _, quat = _track(anim, f"/meshcat/robot/j{robot.model.njoints - 1}", "quaternion")
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-6)
    # a joint-space run draws the ghost of q_ref: its last joint at fk(q_ref)
    _, gpos = _track(anim, f"/meshcat/reference/j{robot.model.njoints - 1}", "position")
    qr_at = np.column_stack([np.interp(ts, res.t, res.q_ref[:, i]) for i in range(robot.nq)])
    np.testing.assert_allclose(gpos, [fk(robot, q, child)[:3, 3] for q in qr_at], atol=1e-5)
    # every visual of the URDF is drawn, on the arm and on the ghost; the ee path is a line
    objects = [c["path"] for c in cmds if c["type"] == "set_object"]
    n_visuals = len(viz.arm_parts(robot))
    assert sum(p.startswith("/meshcat/robot/") for p in objects) == n_visuals
    assert sum(p.startswith("/meshcat/reference/") for p in objects) == n_visuals
    assert "/meshcat/paths/ee" in objects
    assert "MeshCat.Viewer" in page and "<script src=" not in page  # self-contained


def test_ten_second_irb1600_page_is_below_5_mb(tmp_path) -> None:
    robot, res = _run("irb1600", t_final=10.0, dt=0.01)
    path = viz.write_html(res, tmp_path / "irb.html")
    size = path.stat().st_size
    script = len(viz.meshcat_js().encode())
    assert size < 5e6, f"{size / 1e6:.2f} MB"
    assert size > script  # the viewer inlined
    cmds = viz.page_commands(path.read_text())
    _, pos = _track(_animation(cmds), "/meshcat/robot/j6", "position")
    assert pos.shape == (251, 3)  # 10 s at 25 fps
    # the shared-script variant (used by the report) holds only the scene
    shared = viz.animation_html(res, script_src="meshcat.min.js")
    assert len(shared.encode()) < size - script + 10_000


def test_pose_run_draws_target_and_interaction_draws_surface_and_force() -> None:
    robot, res = _run("rrr", t_final=0.5, dt=0.01)
    n = res.t.size
    x_ref = res.x.copy()
    x_ref[:, 2] += 0.1
    wrench = np.zeros((n, 6))
    wrench[n // 2:, 2] = 80.0  # the surface pushes up once touched
    pose_res = dataclasses.replace(res, ref_kind="pose", x_ref=x_ref, wrench=wrench,
                                   meta={**res.meta, "surface_z": 1.25})
    scene = viz.result_scene(pose_res)
    assert scene.info["target"] and not scene.info["ghost"]
    assert scene.info["surface"] and scene.info["force"]
    assert scene.info["surface_z"] == 1.25 and scene.info["force_max"] == pytest.approx(80.0)
    page = viz.animation_html(scene)
    cmds = viz.page_commands(page)
    surf = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/environment/surface"]
    assert len(surf) == 1
    box = [c for c in cmds if c["type"] == "set_object" and c["path"] == "/meshcat/environment/surface"][0]
    top = surf[0]["matrix"][14] + 0.5 * box["object"]["geometries"][0]["depth"]
    assert top == pytest.approx(1.25, abs=1e-6)  # the box's top face is the surface
    anim = _animation(cmds)
    frames, scale = _track(anim, "/meshcat/force", "scale")
    ts = frames / 25.0
    f_at = np.interp(ts, res.t, wrench[:, 2])
    reach = viz._reach(robot)
    np.testing.assert_allclose(scale[:, 1], np.maximum(f_at * 0.3 * reach / 80.0, 1e-4), rtol=1e-6)
    _, tpos = _track(anim, "/meshcat/target", "position")
    np.testing.assert_allclose(tpos, np.column_stack([np.interp(ts, res.t, x_ref[:, i]) for i in range(3)]),
                               atol=1e-5)
    # without meta["surface_z"], the surface is put at the ee height at first contact
    no_meta = dataclasses.replace(pose_res, meta={})
    z_contact = np.interp(res.t[n // 2], res.t, res.x[:, 2])
    assert viz.result_scene(no_meta).info["surface_z"] == pytest.approx(z_contact, abs=1e-12)


def test_pose_scene_is_still_and_places_the_ee_triad() -> None:
    robot = acs.load("irb1600")
    q = np.array([0.2, -0.3, 0.4, 0.1, 0.5, -0.2])
    page = viz.animation_html(viz.pose_scene(robot, q))
    cmds = viz.page_commands(page)
    assert not [c for c in cmds if c["type"] == "set_animation"]
    ee = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/ee_frame"][0]
    T = np.array(ee["matrix"]).reshape(4, 4).T  # meshcat sends column-major
    np.testing.assert_allclose(T, fk(robot, q), atol=1e-6)
    # scene_for: the Output.results convention (a Result animates, a q vector stands still)
    assert viz.scene_for(q, robot).n_frames == 1
    assert viz.scene_for("not a q", robot) is None


def _example_arm(name: str):
    try:
        return acs.load(name)
    except acs.errors.URDFError as exc:
        pytest.skip(f"example-robot-data not installed: {exc}")


#: page sizes measured for the still pose pages (ur5 2.61 MB, panda 5.75 MB; meshcat's script 0.85 MB)
MESH_PAGE_MB = {"ur5": 3.0, "panda": 6.5}


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_mesh_arm_is_drawn_from_its_urdf_meshes(name: str) -> None:
    """Every visual mesh is drawn with all its triangles, where Pinocchio (coal/assimp reading the same
    files, an independent reader) puts it: same bounding box in the mesh frame, same placement."""
    import re

    import pinocchio as pin

    robot = _example_arm(name)
    parts = viz.arm_parts(robot)
    assert viz.uses_meshes(parts)
    gmodel = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL,
                                   package_dirs=robot.package_dirs)
    assert gmodel.ngeoms >= robot.nq
    root = acs.robot._parse_urdf(robot.urdf_path, tuple(robot.locked))
    n_dae = sum(sum(int(c) for c in re.findall(r'<triangles[^>]*count="(\d+)"',
                                                acs.robot.resolve_mesh(u, robot.urdf_path.parent,
                                                                       robot.package_dirs).read_text()))
                for v in root.iter("visual") for u in [m.get("filename") for m in v.iter("mesh")])
    assert sum(p.geometry.n_triangles for p in parts) == n_dae  # every triangle of the files, no decimation
    for obj in gmodel.geometryObjects:
        mine = [p for p in parts if p.name == obj.name or p.name.startswith(obj.name + "_")]
        assert mine, obj.name
        assert all(p.joint == obj.parentJoint for p in mine)
        for p in mine:
            np.testing.assert_allclose(p.placement, obj.placement.homogeneous, atol=1e-12)
        verts = np.vstack([p.geometry.vertices for p in mine])
        bvh = obj.geometry
        theirs = np.asarray(bvh.vertices())
        np.testing.assert_allclose(verts.min(axis=0), theirs.min(axis=0), atol=1e-6)
        np.testing.assert_allclose(verts.max(axis=0), theirs.max(axis=0), atol=1e-6)
        n_mine = sum(p.geometry.n_triangles for p in mine)
        assert bvh.num_tris <= n_mine <= bvh.num_tris + 10  # assimp drops a few degenerate triangles
    # the normals point out of the faces they shade (three.js lights them with these)
    for p in parts:
        g = p.geometry
        tri = g.vertices[g.faces]
        fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        big = np.linalg.norm(fn, axis=1) > 1e-10
        unit = fn[big] / np.linalg.norm(fn[big], axis=1, keepdims=True)
        dots = np.einsum("ij,ikj->ik", unit, g.normals[g.faces[big]])
        assert np.median(dots) > 0.5
    # the page: the meshes inlined (no URL, no file name), its size reported in the module docstring
    q = robot.pose("home") if "home" in robot.named_poses else robot.neutral()
    page = viz.animation_html(viz.pose_scene(robot, q))
    assert len(page.encode()) < MESH_PAGE_MB[name] * 1e6, f"{len(page.encode()) / 1e6:.2f} MB"
    assert ".dae" not in page and "package://" not in page
    cmds = viz.page_commands(page)
    meshes = [c for c in cmds if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")
              and c["object"]["geometries"][0]["type"] == "BufferGeometry"]
    assert len(meshes) == len(parts)
    n_corners = 0
    for c in meshes:
        data = c["object"]["geometries"][0]["data"]
        pos = np.frombuffer(data["attributes"]["position"]["array"].data, dtype=np.int16).reshape(-1, 3)
        nrm = np.frombuffer(data["attributes"]["normal"]["array"].data, dtype=np.int8)
        assert pos.size == nrm.size and data["attributes"]["normal"]["normalized"] is True
        assert data["attributes"]["position"]["normalized"] is True  # three.js reads s / 32767
        # the object's matrix (column-major) takes the stored unit box back to the mesh's metres
        M = np.array(c["object"]["object"]["matrix"]).reshape(4, 4).T
        metres = (pos / 32767.0) @ M[:3, :3].T + M[:3, 3]
        part = parts[int(c["path"].rsplit("/", 1)[1][:2])]
        verts = part.geometry.vertices
        if "index" not in data:
            verts = verts[part.geometry.faces.reshape(-1)]
        step = M[0, 0] / 32767.0
        assert step < 1e-5  # 10 µm: far below a pixel
        np.testing.assert_allclose(metres, verts, atol=0.51 * step + 1e-9)
        n_corners += data["index"]["array"].data.__len__() // (2 if data["index"]["type"] == "Uint16Array" else 4) \
            if "index" in data else pos.size // 3
    assert n_corners == 3 * n_dae
    # each mesh node sits at its joint's frame with the URDF visual origin: world pose = oMi · placement
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    transforms = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    for i, p in enumerate(parts):
        node = f"/meshcat/robot/j{p.joint}"
        world = transforms[node] @ transforms[f"{node}/{i:02d}_{p.name}"]
        np.testing.assert_allclose(world, data.oMi[p.joint].homogeneous @ p.placement, atol=1e-6)


def test_mesh_arm_run_animates_fk_and_its_ghost_is_a_skeleton() -> None:
    robot = _example_arm("ur5")
    q0 = robot.pose("home")
    t = np.linspace(0.0, 1.0, 101)
    q = q0 + 0.5 * np.sin(2 * np.pi * t)[:, None] * np.array([1.0, 0.5, -0.5, 0.3, 0.8, 0.2])
    from types import SimpleNamespace

    res = SimpleNamespace(t=t, q=q, q_ref=q0 + 0 * q, name="ur5 wave", robot_name="ur5")  # a Result's fields
    cmds = viz.page_commands(viz.animation_html(res, robot, fps=25))
    anim = _animation(cmds)
    ts = np.arange(26) / 25.0
    q_at = np.column_stack([np.interp(ts, t, q[:, i]) for i in range(robot.nq)])
    for j in range(1, robot.model.njoints):
        child = robot.model.names[j]  # the joint's own frame
        _, pos = _track(anim, f"/meshcat/robot/j{j}", "position")
        expect = np.array([fk(robot, qk, child)[:3, 3] for qk in q_at])
        np.testing.assert_allclose(pos, expect, atol=2e-6)
    objects = [c for c in cmds if c["type"] == "set_object"]
    robot_meshes = [c for c in objects if c["path"].startswith("/meshcat/robot/")]
    ghost = [c for c in objects if c["path"].startswith("/meshcat/reference/")]
    assert all(c["object"]["geometries"][0]["type"] == "BufferGeometry" for c in robot_meshes)
    assert ghost and not any(c["object"]["geometries"][0]["type"] == "BufferGeometry" for c in ghost)
    assert len(ghost) == len(viz.arm_parts(robot, meshes=False))


def test_stl_mesh_inside_the_urdf_folder_is_drawn_and_inlined(tmp_path) -> None:
    """A plain URDF with an STL mesh beside it: the file's bytes are in the page, placed with the visual origin
    and scale."""
    import struct

    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    stl = b"acs test".ljust(80, b" ") + struct.pack("<I", 1) + struct.pack("<3f", 0, 0, 1) + tri.tobytes() + b"\0\0"
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tri.stl").write_bytes(stl)
    urdf = tmp_path / "arm.urdf"
    inertial = ('<inertial><mass value="1"/><origin xyz="0 0 0"/>'
                '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>')
    urdf.write_text(f"""<robot name="stlarm"><link name="base"/>
<link name="l1">{inertial}<visual><origin xyz="0.1 0.2 0.3" rpy="0 0 0.5"/>
<geometry><mesh filename="meshes/tri.stl" scale="2 2 2"/></geometry>
<material name="red"><color rgba="1 0 0 1"/></material></visual></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="10" velocity="1"/></joint></robot>""")
    robot = acs.load(urdf)
    parts = viz.arm_parts(robot)
    (part,) = parts
    assert type(part.geometry).__name__ == "MeshGeometry" and part.color == 0xFF0000
    T = np.eye(4)
    T[:3, :3] = np.array([[np.cos(0.5), -np.sin(0.5), 0], [np.sin(0.5), np.cos(0.5), 0], [0, 0, 1]]) * 2.0
    T[:3, 3] = [0.1, 0.2, 0.3]
    np.testing.assert_allclose(part.placement, T, atol=1e-12)
    cmds = viz.page_commands(viz.animation_html(viz.pose_scene(robot, [0.4])))
    (obj,) = [c for c in cmds if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")]
    assert obj["object"]["geometries"][0]["format"] == "stl"
    assert bytes(obj["object"]["geometries"][0]["data"].data) == stl


def test_bad_input_is_refused() -> None:
    robot, res = _run("rrr", t_final=0.1)
    with pytest.raises(InputValueError, match="Result.q: expected shape"):
        viz.result_scene(dataclasses.replace(res, q=res.q[:, :2]), robot)
    with pytest.raises(InputValueError, match="fps must be positive"):
        viz.result_scene(res, robot, fps=0)
    with pytest.raises(InputValueError, match="NaN"):
        bad = res.q.copy()
        bad[3, 1] = np.nan
        viz.result_scene(dataclasses.replace(res, q=bad), robot)
    with pytest.raises(InputValueError, match="port must be"):
        viz.free_port(70000)
    with pytest.raises(InputValueError, match="no embedded meshcat commands"):
        viz.page_commands("<html></html>")


def test_live_server_skips_a_busy_port_and_serves() -> None:
    robot, res = _run("rrr", t_final=0.2)
    blocker = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    blocker.bind(("127.0.0.1", 0))
    blocker.listen(1)
    busy = blocker.getsockname()[1]
    try:
        with viz.serve(res, port=busy) as server:
            (url,) = server.urls.values()
            (port,) = server.ports.values()
            assert port != busy and url == f"http://127.0.0.1:{port}/static/"
            assert any(str(busy) in note for note in server.notes)
            index = urllib.request.urlopen(url, timeout=5).read().decode()
            assert "main.min.js" in index
            script = urllib.request.urlopen(url + "main.min.js", timeout=5).read()
            assert len(script) == len(viz.meshcat_js().encode())
        with pytest.raises(OSError):
            urllib.request.urlopen(url, timeout=2)
    finally:
        blocker.close()


def test_cli_animate_writes_a_page_per_result_and_a_pose_page(tmp_path) -> None:
    from acs import cli

    q = [0.1, -0.2, 0.3, 0.0, 0.4, 0.0]
    assert cli.main(["hw1", "--robot", "irb1600", "--q", *map(str, q), "--no-plots", "--animate",
                     "--out", str(tmp_path / "hw1")]) == 0
    cmds = viz.page_commands((tmp_path / "hw1" / "pose.html").read_text())
    ee = [c for c in cmds if c["type"] == "set_transform" and c["path"] == "/meshcat/ee_frame"][0]
    np.testing.assert_allclose(np.array(ee["matrix"]).reshape(4, 4).T, fk(acs.load("irb1600"), q), atol=1e-6)
    assert cli.main(["seed001_os_pd", "--quick", "--no-plots", "--animate", "--out", str(tmp_path / "s1")]) == 0
    out = experiments_output("seed001_os_pd", tmp_path / "s1b")
    pages = sorted(p.stem for p in (tmp_path / "s1").glob("*.html"))
    assert pages == sorted(viz._safe_name(k) for k in out.results) and pages


def experiments_output(name: str, out_dir):
    from acs import experiments

    return experiments.get(name).run(None, experiments.Options(out_dir=out_dir, quick=True, plots=False))


@pytest.mark.slow  # ~2 s of CPU time
def test_cli_live_serves_until_ctrl_c(tmp_path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "acs", "seed001_os_pd", "--quick", "--no-plots", "--live",
                             "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)
    try:
        urls, deadline = [], time.monotonic() + 60
        for line in proc.stdout:
            if line.startswith("live: "):
                urls.append(line.rsplit(" ", 1)[1].strip())
            if line.startswith("serving until Ctrl-C") or time.monotonic() > deadline:
                break
        assert urls, proc.stderr.read() if proc.poll() is not None else "no URL printed"
        for url in urls:
            assert "main.min.js" in urllib.request.urlopen(url, timeout=5).read().decode()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_page_names_stay_distinct(tmp_path) -> None:
    robot = acs.load("rrr")
    sc = viz.pose_scene(robot, [0.0, 0.5, -0.5])
    paths = viz.write_pages({"ke ≫ kp": sc, "ke ≪ kp": sc, "a b": sc, "a_b": sc}, tmp_path)
    assert [p.name for p in paths] == ["ke_gg_kp.html", "ke_ll_kp.html", "a_b.html", "a_b_2.html"]
    assert all(p.is_file() for p in paths)


# ------------------------------------------------------------------------------ issue 9 §1: the live server's sockets


def _listening_sockets(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket process ``pid`` listens on, read from /proc/net/tcp{,6}."""
    import ipaddress
    import os

    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            cols = line.split()
            local, state, inode = cols[1], cols[3], cols[9]
            if state != "0A" or inode not in inodes:  # 0A = LISTEN
                continue
            addr_hex, port_hex = local.split(":")
            raw = bytes.fromhex(addr_hex)
            # the kernel prints each 32-bit word in host (little-endian) order
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            found.add((str(ipaddress.ip_address(raw)), int(port_hex, 16)))
    return found


def _ws_frame(opcode: int, payload: bytes) -> bytes:
    """A masked websocket frame (a client must mask), payload < 126 bytes."""
    import os

    mask = os.urandom(4)
    return bytes([0x80 | opcode, 0x80 | len(payload)]) + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def _send_junk_to_websocket(port: int) -> str:
    """Open meshcat's websocket on 127.0.0.1:port, send junk frames and junk bytes; returns the handshake status."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")
        status = s.recv(4096).split(b"\r\n", 1)[0].decode()
        s.sendall(_ws_frame(0x1, b"not json {"))                 # text, not JSON (meshcat: traceback)
        s.sendall(_ws_frame(0x1, b'{"data": "no comma"}'))       # JSON meshcat's send_image chokes on
        s.sendall(_ws_frame(0x2, bytes(range(0, 250, 3))))       # binary junk
        s.sendall(_ws_frame(0x1, b"\xff\xfe\xfd"))               # invalid UTF-8 in a text frame
        s.sendall(bytes(range(256)))                             # not even a frame
    for _ in range(5):  # clients that leave while the server is still sending the scene
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:  # junk instead of an HTTP request
        s.sendall(b"\x00\x01junk\r\n\r\n" * 10)
        try:
            s.recv(100)
        except OSError:
            pass
    return status


def test_cli_live_binds_loopback_only_prints_every_port_and_ignores_junk(tmp_path) -> None:
    """`acs ... --live`: every listening socket is on 127.0.0.1 (read from /proc/net/tcp and tcp6), every one
    is printed (web and ZMQ), junk on the websocket prints no traceback, and Ctrl-C closes them all."""
    import os
    import signal
    import subprocess
    import sys
    import time

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "acs", "hw1", "--no-plots", "--live", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        web, zmq_urls, deadline = [], [], time.monotonic() + 60
        for line in proc.stdout:
            if line.startswith("live: "):
                web.append(line.rsplit(" ", 1)[1].strip())
            if line.startswith("zmq: "):
                zmq_urls.append(line.split(": ", 2)[2].split()[0])
            if line.startswith("serving until Ctrl-C") or time.monotonic() > deadline:
                break
        assert web and len(zmq_urls) == len(web), proc.stderr.read() if proc.poll() is not None else "no URL"
        printed = {int(u.rsplit(":", 1)[1].split("/")[0]) for u in web} | {int(u.rsplit(":", 1)[1]) for u in zmq_urls}
        assert all(u.startswith("http://127.0.0.1:") for u in web) and all(u.startswith("tcp://127.0.0.1:")
                                                                            for u in zmq_urls)
        sockets = _listening_sockets(proc.pid)
        assert {addr for addr, _ in sockets} == {"127.0.0.1"}, sockets  # no 0.0.0.0, no [::]
        assert {port for _, port in sockets} == printed, (sockets, printed)  # every port opened is printed
        web_port = int(web[0].rsplit(":", 1)[1].split("/")[0])
        assert _send_junk_to_websocket(web_port) == "HTTP/1.1 101 Switching Protocols"
        time.sleep(0.5)
        assert "main.min.js" in urllib.request.urlopen(web[0], timeout=5).read().decode()  # still serving
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
        err = proc.stderr.read()
        assert "Traceback" not in err and "Exception" not in err and "opened:" not in err, err
        with pytest.raises(OSError):
            socket.create_connection(("127.0.0.1", web_port), timeout=2).close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_host_flag_is_checked_and_a_non_loopback_host_is_warned_about(monkeypatch) -> None:
    """``host`` is the one address both sockets bind. (The tests never open a server to the network: a
    second loopback address, 127.0.0.2, stands in for a non-loopback one.)"""
    import os

    assert viz.check_host("localhost") == "127.0.0.1" and viz.check_host("::1") == "::1"
    assert viz.is_loopback("127.0.0.1") and viz.is_loopback("::1") and not viz.is_loopback("0.0.0.0")
    assert not viz.is_loopback("192.168.1.10")
    with pytest.raises(InputValueError, match="--host: expected an IP address"):
        viz.check_host("example.com; rm -rf /")
    scene = viz.pose_scene(acs.load("rrr"), [0.0, 0.5, -0.5])
    monkeypatch.setattr(viz, "is_loopback", lambda host: host == "127.0.0.1")
    with pytest.warns(UserWarning, match="listens on 127.0.0.2, not only on this machine's loopback"):
        server = viz.serve(scene, host="127.0.0.2", port=None)
    with server:
        (port,) = server.ports.values()
        zmq_port = int(server.zmq_urls[scene.title].rsplit(":", 1)[1])
        assert server.urls[scene.title] == f"http://127.0.0.2:{port}/static/"
        assert {("127.0.0.2", port), ("127.0.0.2", zmq_port)} <= _listening_sockets(os.getpid())


def test_a_port_left_in_time_wait_is_free() -> None:
    """An earlier server's connections in TIME_WAIT do not make the port look busy (the probe sets
    SO_REUSEADDR, as tornado does when it listens): no "port 7000 is in use" note."""
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    port = server.getsockname()[1]
    client = socket.create_connection(("127.0.0.1", port))
    conn, _ = server.accept()
    conn.close()  # the server side closes first: its end goes to TIME_WAIT
    time.sleep(0.05)
    client.close()
    server.close()
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as plain:  # the old probe: bind without SO_REUSEADDR
        try:
            plain.bind(("127.0.0.1", port))
            old_probe_free = True
        except OSError:
            old_probe_free = False
    assert not old_probe_free, "the kernel did not keep the TIME_WAIT entry; the test cannot show the fix"
    assert viz.port_is_free(port)
    scene = viz.pose_scene(acs.load("rrr"), [0.0, 0.5, -0.5])
    with viz.serve(scene, port=port) as live:
        assert list(live.ports.values()) == [port] and live.notes == []


def _printed_q(text: str, marker: str) -> np.ndarray:
    """The configuration ``(a, b, …)`` printed after ``marker`` in an experiment's text."""
    import re

    m = re.search(re.escape(marker) + r"\(([^)]*)\)", text)
    assert m, f"no {marker!r} in the output"
    return np.array([float(v) for v in m.group(1).split(",")])


@pytest.mark.parametrize("hw, marker", [("hw1", "\nq = "), ("hw3", "at q = ")])
def test_hw_pages_show_the_configuration_they_print(hw: str, marker: str, tmp_path, capsys) -> None:
    """``acs hw1/hw3 --robot rrr --animate``: the page's arm stands at the q of the text above it
    (every joint node's transform = FK at the printed q), not at the home pose."""
    from acs import cli

    assert cli.main([hw, "--robot", "rrr", "--no-plots", "--animate", "--out", str(tmp_path)]) == 0
    printed = _printed_q(capsys.readouterr().out, marker)
    np.testing.assert_allclose(printed, [0.5236, 1.0472, 2.0944], atol=1e-4)  # seed 000's configuration
    robot = acs.load("rrr")
    assert not np.allclose(printed, robot.pose("home"), atol=1e-2)
    cmds = viz.page_commands((tmp_path / "pose.html").read_text())
    transforms = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds if c["type"] == "set_transform"}
    q = printed  # printed with 4 decimals: FK agrees to the rounding
    for j in range(1, robot.model.njoints):
        np.testing.assert_allclose(transforms[f"/meshcat/robot/j{j}"], fk(robot, q, robot.model.names[j]), atol=5e-4)
    np.testing.assert_allclose(transforms["/meshcat/ee_frame"], fk(robot, q), atol=5e-4)


@pytest.mark.parametrize("hw", ["hw1", "hw2", "hw3", "hw4", "hw5"])
def test_hw1_to_hw5_put_their_configuration_into_results(hw: str, tmp_path) -> None:
    from acs import experiments

    q = [0.3, 0.1, 1.1]  # inside the RPR's limits (q2 in [-0.25, 0.25] m)
    out = experiments.get(hw).run("rpr", experiments.Options(q=q, quick=True, plots=False, out_dir=tmp_path))
    np.testing.assert_array_equal(out.results["pose"], q)
    scenes = viz.scenes_from_results(out.results, "rpr")
    assert list(scenes) == ["pose"] and scenes["pose"].n_frames == 1


_BAD_MESHES = {
    "x.ply": b"ply\nformat ascii 1.0\nend_header\n",
    "broken.dae": b"<COLLADA xmlns='http://www.collada.org/2005/11/COLLADASchema'><library_geometries>",
    "empty.dae": b"<COLLADA xmlns='http://www.collada.org/2005/11/COLLADASchema' version='1.4.1'/>",
    "entity.dae": b"<?xml version='1.0'?><!DOCTYPE c [<!ENTITY e SYSTEM 'file:///etc/hostname'>]>"
                  b"<COLLADA xmlns='http://www.collada.org/2005/11/COLLADASchema'>&e;</COLLADA>",
}


@pytest.mark.parametrize("name", sorted(_BAD_MESHES))
def test_unreadable_mesh_is_warned_about_and_drawn_as_skeleton(name: str, tmp_path) -> None:
    (tmp_path / name).write_bytes(_BAD_MESHES[name])
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(f"""<robot name="bad"><link name="base"/>
<link name="l1"><inertial><mass value="1"/>
<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
<visual><geometry><mesh filename="{name}"/></geometry></visual></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="10" velocity="1"/></joint></robot>""")
    robot = acs.load(urdf)
    with pytest.warns(UserWarning, match=f"drawn as a skeleton: .*{name}"):
        parts = viz.arm_parts(robot)
    assert not viz.uses_meshes(parts)
    assert {type(p.geometry).__name__ for p in parts} <= {"Box", "Sphere", "_CylinderZ"}
