"""The meshcat pages in a real browser: headless Chromium, driven over the DevTools protocol.

On an exported page (file://) and on a live server's page (http://127.0.0.1), screenshots
of the viewport check that

* the arm is drawn: the picture differs from the one of the same scene without the arm,
  along the arm's links projected with the page's camera (``acs.viz.camera_offset``,
  meshcat's 75° field of view, forward kinematics of the pose) — and hardly anywhere else;
* a mesh arm (ur5, from its COLLADA files) is drawn the same way along its links, and with its
  meshes: the skeleton's orange is absent from its picture and present on the skeleton page;
* the animation advances: the page's animation clock moves, and two screenshots 1 s apart
  differ, where the arm sweeps during the run.

One browser serves all the tests (a module fixture). Needs Chromium (Debian package
``chromium``); skipped with the reason when it is absent. Software rendering (SwiftShader)
draws lines that cross behind the camera badly, so the checks look at the arm's solids, not
at the grid. ``ACS_BROWSER_SHOTS=<folder>`` keeps the screenshots to look at.
"""
from __future__ import annotations

import asyncio
import base64
import io
import json
import os
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import acs
from acs import viz
from acs.control.base import Reference
from acs.control.joint import InverseDynamics
from acs.kinematics import fk
from acs.sim import Plant, simulate

PIL = pytest.importorskip("PIL.Image", reason="Pillow reads the screenshots")


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


CHROMIUM = _chromium()
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium); "
                                                          "the real-browser test needs it")]
WIDTH, HEIGHT = 640, 480
FLAGS = ["--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--mute-audio", "--remote-debugging-port=0"]
Q_POSE = np.array([0.3, -0.4, 0.5, 0.2, 0.6, 0.0])


class Browser:
    """One headless Chromium driven over the DevTools protocol (websocket client: tornado, a meshcat dependency)."""

    def __init__(self, tmp: Path) -> None:
        from tornado.websocket import websocket_connect

        profile = tmp / "profile"
        self.proc = subprocess.Popen([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not (port_file.is_file() and len(port_file.read_text().split()) >= 2):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.proc.kill()
                raise RuntimeError(f"Chromium did not start (exit code {self.proc.poll()})")
            time.sleep(0.05)
        port = int(port_file.read_text().split()[0])
        targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10).read())
        page = next(t for t in targets if t.get("type") == "page")
        self.loop = asyncio.new_event_loop()

        async def connect():
            return await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=256 * 2**20)

        self.ws = self.loop.run_until_complete(connect())
        self.next_id = 0
        self.call("Emulation.setDeviceMetricsOverride", width=WIDTH, height=HEIGHT, deviceScaleFactor=1, mobile=False)

    def call(self, method: str, timeout: float = 30.0, **params):
        """Send one DevTools command and return its result (events in between are skipped)."""
        self.next_id += 1
        my_id = self.next_id
        async def exchange():
            await self.ws.write_message(json.dumps({"id": my_id, "method": method, "params": params}))
            while True:
                msg = await asyncio.wait_for(self.ws.read_message(), timeout)
                assert msg is not None, "the DevTools connection closed"
                data = json.loads(msg)
                if data.get("id") == my_id:
                    return data

        data = self.loop.run_until_complete(exchange())
        assert "error" not in data, f"{method}: {data['error']}"
        return data["result"]

    def evaluate(self, expression: str):
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def open(self, url: str, ready: str, timeout: float = 30.0, settle: float = 0.5) -> None:
        """Navigate to ``url``, wait until the JS expression ``ready`` is true, then ``settle`` seconds."""
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + timeout
        while not self.evaluate(f"(function(){{try{{return !!({ready});}}catch(e){{return false;}}}})()"):
            assert time.monotonic() < deadline, f"{url}: not ready ({ready}) after {timeout:.0f} s"
            time.sleep(0.1)
        time.sleep(settle)

    def screenshot(self, name: str) -> np.ndarray:
        """RGB screenshot (H, W, 3) of the viewport."""
        png = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        keep = os.environ.get("ACS_BROWSER_SHOTS")
        if keep:
            Path(keep).mkdir(parents=True, exist_ok=True)
            (Path(keep) / f"{name}.png").write_bytes(png)
        img = np.asarray(PIL.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
        assert img.shape == (HEIGHT, WIDTH, 3)
        return img

    def close(self) -> None:
        try:
            self.ws.close()
            self.loop.close()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    b = Browser(tmp_path_factory.mktemp("chromium"))
    yield b
    b.close()


#: an exported page has run all its commands
PAGE_READY = "document.body.getAttribute('data-acs-commands') !== null"


def live_ready(scene: viz.Scene) -> str:
    """meshcat's live page has received the scene (one message per command, at least)."""
    return f"viewer.num_messages_received >= {len(scene.commands)}"


def animation_time(browser: Browser) -> float:
    """The animation clock of the page [s] (three.js AnimationMixer)."""
    return float(browser.evaluate("viewer.animator.mixer ? viewer.animator.mixer.time : -1"))


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 40) -> np.ndarray:
    """Pixels where any channel differs by more than ``threshold`` (of 255)."""
    return np.abs(a - b).max(axis=2) > threshold


def project(scene: viz.Scene, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (u, v) of world points in the page's camera (pinhole, z up)."""
    cam = viz.camera_offset(scene.radius)
    f = -cam / np.linalg.norm(cam)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    X = np.asarray(points, float) - scene.center - cam
    depth = X @ f
    t = np.tan(np.radians(viz.CAMERA_FOV / 2))
    px = ((X @ r) / (depth * t * WIDTH / HEIGHT) + 1) / 2 * WIDTH
    py = (1 - (X @ u) / (depth * t)) / 2 * HEIGHT
    return np.column_stack([px, py])


def skeleton(robot: acs.Robot, q: np.ndarray) -> np.ndarray:
    """World positions of the joint origins and the end effector (the arm's polyline)."""
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    pts = [np.array(data.oMi[j].translation) for j in range(1, robot.model.njoints)]
    return np.array(pts + [fk(robot, q)[:3, 3]])


def link_samples(pix: np.ndarray, per_link: int = 12, min_len: float = 25.0) -> np.ndarray:
    """Points along each projected link at least ``min_len`` px long (ends excluded)."""
    out = []
    for a, b in zip(pix[:-1], pix[1:]):
        if np.linalg.norm(b - a) >= min_len:
            s = np.linspace(0.15, 0.85, per_link)[:, None]
            out.append(a + s * (b - a))
    assert out, "no link long enough on screen"
    return np.vstack(out)


def near_polyline(pix: np.ndarray, radius: float) -> np.ndarray:
    """Mask of pixels within about ``radius`` px of the polyline ``pix`` (drawn with Pillow)."""
    from PIL import ImageDraw

    img = PIL.new("1", (WIDTH, HEIGHT), 0)
    draw = ImageDraw.Draw(img)
    pts = [tuple(map(float, p)) for p in pix]
    draw.line(pts, fill=1, width=max(1, int(round(2 * radius))))
    for u, v in pts:
        draw.ellipse([u - radius, v - radius, u + radius, v + radius], fill=1)
    return np.asarray(img, dtype=bool)


def _hit_fraction(mask: np.ndarray, pts: np.ndarray) -> float:
    ui = np.clip(pts[:, 0].round().astype(int), 0, WIDTH - 1)
    vi = np.clip(pts[:, 1].round().astype(int), 0, HEIGHT - 1)
    return float(mask[vi, ui].mean())


def without_arm(scene: viz.Scene) -> viz.Scene:
    """The same scene (camera, shift, caption) with nothing drawn: the empty scene."""
    keep = [c for c in scene.commands
            if type(c).__name__ in ("SetTransform", "SetProperty") and not c.path.lower().startswith("/meshcat/")]
    return viz.Scene(scene.title, keep, scene.n_frames, scene.duration, scene.fps, scene.center, scene.radius,
                     dict(scene.info))


def _sinusoid_run():
    robot = acs.load("irb1600")
    q0 = Q_POSE
    amp = np.array([0.9, 0.3, 0.4, 0.0, 0.5, 0.0])

    def ref(t: float) -> Reference:
        w = 2 * np.pi * 0.25
        return Reference(q0 + amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t))

    res = simulate(Plant(robot), InverseDynamics(robot, kp=100.0, kd=20.0), q0=q0, reference=ref,
                   t_final=4.0, dt=0.01, name="irb1600 sinusoid")
    assert res.status == "ok", res.message
    return robot, res


def test_exported_page_draws_the_arm_where_it_is(tmp_path: Path, browser: Browser) -> None:
    robot = acs.load("irb1600")
    scene = viz.pose_scene(robot, Q_POSE, title="irb1600 test pose")
    browser.open(viz.write_html(scene, tmp_path / "arm.html").as_uri(), PAGE_READY)
    arm = browser.screenshot("pose_arm")
    browser.open(viz.write_html(without_arm(scene), tmp_path / "empty.html").as_uri(), PAGE_READY)
    empty = browser.screenshot("pose_empty")
    diff = changed(arm, empty)
    pix = project(scene, np.vstack([np.zeros(3), skeleton(robot, Q_POSE)]))
    assert _hit_fraction(diff, link_samples(pix)) >= 0.9  # the links are drawn where FK puts them
    assert diff.sum() > 0.02 * diff.size  # a real picture, not a few pixels
    region = near_polyline(pix, radius=0.12 * HEIGHT)
    assert diff[region].sum() >= 0.9 * diff.sum()  # and nothing much elsewhere


def _swept(scene: viz.Scene, robot: acs.Robot, res) -> np.ndarray:
    """Pixels near the arm at some sample of the run."""
    swept = np.zeros((HEIGHT, WIDTH), bool)
    for k in range(0, res.t.size, 10):
        swept |= near_polyline(project(scene, np.vstack([np.zeros(3), skeleton(robot, res.q[k])])), 0.06 * HEIGHT)
    return swept


def _check_animation(browser: Browser, empty: np.ndarray, swept: np.ndarray, tag: str) -> None:
    t_early = animation_time(browser)
    early = browser.screenshot(f"{tag}_early")
    time.sleep(1.0)
    late = browser.screenshot(f"{tag}_late")
    t_late = animation_time(browser)
    assert t_early >= 0.0 and t_late > t_early + 0.5  # the animation's clock runs
    moved = changed(early, late)
    assert moved.sum() > 0.005 * moved.size  # and the picture changes with it
    assert moved[swept].sum() >= 0.9 * moved.sum()  # where the arm sweeps during the run
    for shot in (early, late):  # both pictures show the arm
        d = changed(shot, empty)
        assert d.sum() > 0.01 * d.size and d[swept].sum() >= 0.9 * d.sum()


def test_exported_animation_advances(tmp_path: Path, browser: Browser) -> None:
    robot, res = _sinusoid_run()
    scene = viz.result_scene(res)
    browser.open(viz.write_html(without_arm(scene), tmp_path / "empty.html").as_uri(), PAGE_READY)
    empty = browser.screenshot("run_empty")
    browser.open(viz.write_html(scene, tmp_path / "run.html").as_uri(), PAGE_READY)
    _check_animation(browser, empty, _swept(scene, robot, res), "run")


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_live_server_page_draws_and_animates(browser: Browser) -> None:
    robot, res = _sinusoid_run()
    scene = viz.result_scene(res)
    empty_scene = without_arm(scene)
    with viz.serve({"arm": scene, "empty": empty_scene}, port=None) as server:
        arm_url, empty_url = server.urls["arm"], server.urls["empty"]
        assert arm_url.startswith("http://127.0.0.1:") and arm_url != empty_url
        browser.open(empty_url, live_ready(empty_scene))
        empty = browser.screenshot("live_empty")
        browser.open(arm_url, live_ready(scene))
        _check_animation(browser, empty, _swept(scene, robot, res), "live")


#: the skeleton's colour (acs.viz._ARM_COLOR), RGB
SKELETON_RGB = np.array([0xD9, 0x73, 0x1A])


def _near_color(img: np.ndarray, rgb: np.ndarray, tol: int = 40) -> np.ndarray:
    return np.abs(img - rgb).max(axis=2) <= tol


@pytest.mark.slow  # > 5 s measured (issue 10)
def test_exported_mesh_arm_page_draws_the_meshes_where_fk_puts_them(tmp_path: Path, browser: Browser) -> None:
    """ur5 from its COLLADA meshes: drawn along its links (FK, projected with the page's camera), like the IRB1600;
    and it is the meshes that are drawn, not the capsule skeleton (the skeleton's orange is absent, the two
    pictures differ)."""
    try:
        robot = acs.load("ur5")
    except acs.errors.URDFError as exc:
        pytest.skip(f"example-robot-data not installed: {exc}")
    scene = viz.pose_scene(robot, Q_POSE, title="ur5 test pose")
    assert viz.uses_meshes(viz.arm_parts(robot))
    browser.open(viz.write_html(scene, tmp_path / "ur5.html").as_uri(), PAGE_READY, timeout=90, settle=1.0)
    arm = browser.screenshot("ur5_mesh")
    browser.open(viz.write_html(without_arm(scene), tmp_path / "ur5_empty.html").as_uri(), PAGE_READY)
    empty = browser.screenshot("ur5_empty")
    skel_scene = viz.pose_scene(robot, Q_POSE, title="ur5 test pose", meshes=False)
    browser.open(viz.write_html(skel_scene, tmp_path / "ur5_skeleton.html").as_uri(), PAGE_READY)
    skel = browser.screenshot("ur5_skeleton")
    diff = changed(arm, empty)
    pix = project(scene, np.vstack([np.zeros(3), skeleton(robot, Q_POSE)]))
    hits = _hit_fraction(diff, link_samples(pix))
    assert hits >= 0.9, f"{hits:.2f} of the points along the links are drawn"
    assert diff.sum() > 0.02 * diff.size
    region = near_polyline(pix, radius=0.12 * HEIGHT)
    assert diff[region].sum() >= 0.9 * diff.sum()
    # meshes, not capsules: the skeleton page is orange along the links, the mesh page is not
    assert _near_color(skel, SKELETON_RGB)[region].sum() > 0.01 * diff.size
    assert _near_color(arm, SKELETON_RGB).sum() < 0.001 * diff.size
    assert changed(arm, skel)[region].sum() > 0.3 * diff.sum()


def test_live_server_draws_the_mesh_arm(browser: Browser) -> None:
    """The same ur5 scene through meshcat's live server (its websocket carries the meshes as messages)."""
    try:
        robot = acs.load("ur5")
    except acs.errors.URDFError as exc:
        pytest.skip(f"example-robot-data not installed: {exc}")
    scene = viz.pose_scene(robot, Q_POSE, title="ur5 test pose")
    empty_scene = without_arm(scene)
    with viz.serve({"arm": scene, "empty": empty_scene}, port=None) as server:
        browser.open(server.urls["empty"], live_ready(empty_scene))
        empty = browser.screenshot("ur5_live_empty")
        browser.open(server.urls["arm"], live_ready(scene), timeout=90, settle=1.0)
        arm = browser.screenshot("ur5_live")
    diff = changed(arm, empty)
    pix = project(scene, np.vstack([np.zeros(3), skeleton(robot, Q_POSE)]))
    assert _hit_fraction(diff, link_samples(pix)) >= 0.9
    assert diff[near_polyline(pix, radius=0.12 * HEIGHT)].sum() >= 0.9 * diff.sum() > 0.02 * diff.size
    assert _near_color(arm, SKELETON_RGB).sum() < 0.001 * diff.size  # the meshes, not the skeleton
