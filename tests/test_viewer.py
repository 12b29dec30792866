"""Looking at motions: the film strip (PNG), the self-contained HTML replay and the live viser
viewer, each opened the way a person would: the PNG with Pillow, the pages in headless
Chromium (Debian's ``chromium``; Playwright drives it for the live viewer)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms

from conftest import REPO
from test_cli import run

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
#: Chromium flags: headless, offline, no first-run or background traffic, a fresh profile each time.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def need_chromium() -> str:
    """The Chromium binary; a visible skip where it is missing locally, a failure on CI
    (``.ci/run`` installs it, so CI must never skip)."""
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed, but .ci/run installs it (apt-get install -y chromium)")
        pytest.skip("chromium is not installed (apt-get install -y chromium): browser tests skipped")
    return CHROMIUM


def reach_motion(scene: ms.Scene, n: int = 31, duration: float = 2.0) -> ms.Trajectory:
    """A reach towards the scene's target: standing -> the right arm's IK posture (aimed at
    the target when out of reach), with one skill."""
    h = scene.load_humanoid()
    q0 = scene.start(h)
    chest = h.frame_pose("chest", q0)
    target = np.linalg.inv(chest) @ np.r_[scene.task.target, 1.0]
    r = h.ik("right_arm", target[:3], seed_q=q0, aim=True)
    assert r.q_full is not None
    times = np.linspace(0.0, duration, n)
    two = ms.Trajectory(h, [0.0, duration], [q0, r.q_full])
    skills = [{"skill": "reach", "start_time": 0.0, "duration": duration, "mode_before": "ssff", "mode_after": "ssff"}]
    return ms.Trajectory(h, times, two.at(times), skills=skills)


@pytest.fixture(scope="module")
def table_scene_path() -> Path:
    return REPO / "examples" / "table_reach.toml"


@pytest.fixture(scope="module")
def table_scene(table_scene_path) -> ms.Scene:
    return ms.Scene.load(table_scene_path)


@pytest.fixture(scope="module")
def reach_csv(table_scene, tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("motion") / "reach.csv"
    reach_motion(table_scene).to_csv(p)
    return p


def image(path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB")).astype(int)


def body_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of pixels of the body's orange (shaded: any brightness), nothing else in the views
    has that hue."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 90) & (r - b > 70) & (g > 0.35 * r) & (g < 0.8 * r)


def assert_shows_a_body(img: np.ndarray, min_pixels: int = 400) -> None:
    colours = len(np.unique(img.reshape(-1, 3), axis=0))
    assert colours > 50, f"a near-blank image: {colours} colours"
    n = int(body_pixels(img).sum())
    assert n >= min_pixels, f"only {n} body-coloured pixels"


# --- film strip --------------------------------------------------------------------------


def test_render_scene_png(table_scene_path, tmp_path):
    out = tmp_path / "scene.png"
    p = run("render", table_scene_path, "--out", out, "--panel-size", "300x400")
    assert p.returncode == 0, p.stderr
    assert f"wrote {out} (300x400 px)" in p.stdout
    img = image(out)
    assert img.shape == (400, 300, 3)  # one panel: the start posture
    assert_shows_a_body(img)


def test_render_trajectory_film_strip(reach_csv, table_scene_path, tmp_path):
    out = tmp_path / "strip.png"
    p = run("render", reach_csv, "--scene", table_scene_path, "--out", out, "--frames", "3", "--json")
    assert p.returncode == 0, p.stderr
    img = image(out)
    assert img.shape == (480, 3 * 360, 3)
    panels = [img[:, i * 360 : (i + 1) * 360] for i in range(3)]
    for panel in panels:
        assert_shows_a_body(panel)
    # the arm moves between the first and the last posture
    assert (body_pixels(panels[0]) != body_pixels(panels[2])).sum() > 200


def test_film_strip_keys_on_skills(table_scene):
    from multiskill.viewer._data import key_times

    tr = reach_motion(table_scene)
    two = ms.Trajectory(
        tr.humanoid,
        tr.times,
        tr.Q,
        skills=[{"skill": "a", "start_time": 0.0, "duration": 0.5}, {"skill": "b", "start_time": 0.5, "duration": 1.5}],
    )
    assert np.allclose(key_times(two), [0.0, 0.5, 2.0])
    assert np.allclose(key_times(tr, frames=3), [0.0, 1.0, 2.0])
    fig = ms.viewer.film_strip(two.humanoid, table_scene, two)
    assert len(fig.axes) == 3 and "b" in fig.axes[1].get_title()


def test_render_errors(reach_csv, tmp_path):
    p = run("render", reach_csv, "--out", tmp_path / "x.png")
    assert p.returncode == 2 and "--model" in p.stderr and "Traceback" not in p.stderr
    p = run("render", reach_csv, "--model", "human")
    assert p.returncode == 2 and "nothing to render" in p.stderr


# --- self-contained HTML -----------------------------------------------------------------


def chromium_screenshot(url: str, out: Path, profile: Path, size=(1000, 700)) -> np.ndarray:
    exe = need_chromium()
    cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}", "--virtual-time-budget=5000", f"--screenshot={out}", url]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert out.exists(), p.stderr[-2000:]
    return image(out)


def assert_self_contained(text: str) -> None:
    """Nothing to fetch: no external scripts, styles, images or links."""
    assert not re.search(r"""(src|href)\s*=\s*["'](?!#)""", text)
    assert "http://" not in text and "https://" not in text and "@import" not in text


def test_render_html_command(reach_csv, table_scene_path, tmp_path):
    page = tmp_path / "replay.html"
    p = run("render", reach_csv, "--scene", table_scene_path, "--html", page, "--fps", "10")
    assert p.returncode == 0, p.stderr
    assert f"wrote {page}" in p.stdout
    text = page.read_text()
    assert_self_contained(text)
    assert text.count('"times":[') == 1 and len(re.search(r'"times":\[([^\]]*)\]', text).group(1).split(",")) == 21


def test_html_is_self_contained_and_replays(table_scene, tmp_path):
    page = tmp_path / "replay.html"
    tr = reach_motion(table_scene)
    ms.viewer.write_html(page, tr.humanoid, table_scene, tr)
    text = page.read_text()
    assert_self_contained(text)
    assert '"skill":"reach"' in text
    start = chromium_screenshot(page.as_uri() + "#t=0", tmp_path / "start.png", tmp_path / "profile1")
    end = chromium_screenshot(page.as_uri() + "#t=2", tmp_path / "end.png", tmp_path / "profile2")
    assert start.shape == (700, 1000, 3)
    assert_shows_a_body(start[:, :760])
    assert_shows_a_body(end[:, :760])
    # the posture at the end differs from the one at the start
    assert (body_pixels(start) != body_pixels(end)).sum() > 200


# --- the live viewer ---------------------------------------------------------------------


def test_viewer_api_without_a_browser(table_scene):
    tr = reach_motion(table_scene, n=11)
    v = ms.viewer.show(tr.humanoid, table_scene, tr, port=0, block=False)
    try:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+", v.url) and v.port > 0
        v.set_time(1.0)
        assert v.time == pytest.approx(1.0)
        v.set_time(99.0)
        assert v.time == pytest.approx(2.0)  # clamped to the motion
        v.set_time(0.0)
        v.play()
        deadline = time.time() + 10
        while v.time == 0.0 and time.time() < deadline:
            time.sleep(0.05)
        v.pause()
        assert v.time > 0.0  # playback advanced the timeline
        assert "reach" in v._skills_md.content and "▶" in v._skills_md.content
        assert "ssff" in v._status.content
        tree = v.add_tree("rrt", [[0, 0, 1], [0.1, 0, 1], [0.1, 0.1, 1]], [[0, 1], [1, 2]])
        att = v.add_attractors("hand", [[0.5, 0, 1]])
        assert tree is not None and att is not None and not v._show_trees.disabled
        v._show_trees.value = False
        assert tree.visible is False
    finally:
        v.close()


@pytest.fixture()
def viewer_process(reach_csv, table_scene_path):
    """``multiskill view`` in a subprocess (a free port by default); yields the URL it prints."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "multiskill", "view", str(reach_csv), "--scene", str(table_scene_path)],  # the default port: a free one
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=REPO,
    )
    url = []
    lines = []

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line)
            m = re.search(r"multiskill viewer: (http://\S+)", line)
            if m:
                url.append(m.group(1))

    threading.Thread(target=read, daemon=True).start()
    deadline = time.time() + 60
    while not url and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    try:
        assert url, "the viewer printed no URL:\n" + "".join(lines)
        yield url[0]
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_viewer_in_headless_chromium(viewer_process, tmp_path):
    """The page loads, the canvas shows the body, the timeline control exists, and moving it
    (keyboard End on its thumb, as a person would) moves the body."""
    exe = need_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        # Playwright gives every launch a fresh temporary profile (it refuses --user-data-dir)
        browser = pw.chromium.launch(executable_path=exe, args=CHROMIUM_FLAGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 750})
            external = []
            page.on("request", lambda r: external.append(r.url) if not re.match(r"(https?|wss?)://(127\.0\.0\.1|localhost)[:/]|data:|blob:", r.url) else None)
            page.goto(viewer_process, timeout=60000)
            page.wait_for_selector("canvas", timeout=60000)
            canvas = page.locator("canvas").first

            def shot(name: str) -> np.ndarray:
                path = tmp_path / name
                canvas.screenshot(path=str(path))
                return image(path)

            # wait for the scene: the body's colour appears on the canvas
            deadline = time.time() + 60
            first = shot("first.png")
            while body_pixels(first).sum() < 400 and time.time() < deadline:
                time.sleep(0.5)
                first = shot("first.png")
            assert_shows_a_body(first)
            # let the view settle (camera placement, late meshes): two equal frames in a row
            deadline = time.time() + 30
            while time.time() < deadline:
                time.sleep(0.5)
                again = shot("first.png")
                if np.array_equal(again, first):
                    break
                first = again
            page.get_by_text("support polygon", exact=False).first.wait_for(timeout=10000)
            assert "ssff" in page.inner_text("body")

            # the timeline: a slider whose maximum is the motion's end (2 s)
            thumb = page.locator('[role="slider"][aria-valuemax="2"]')
            assert thumb.count() == 1, page.locator('[role="slider"]').evaluate_all("els => els.map(e => e.outerHTML)")
            assert float(thumb.get_attribute("aria-valuenow")) == 0.0
            thumb.focus()
            page.keyboard.press("End")
            deadline = time.time() + 30
            moved = shot("moved.png")
            while (body_pixels(moved) != body_pixels(first)).sum() < 200 and time.time() < deadline:
                time.sleep(0.5)
                moved = shot("moved.png")
            assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(2.0)
            assert_shows_a_body(moved)
            assert (body_pixels(moved) != body_pixels(first)).sum() >= 200, "setting the timeline did not move the body"
            assert not external, f"the viewer fetched from outside localhost: {external[:5]}"
        finally:
            browser.close()


def test_viewer_module_loads_its_dependencies_lazily():
    code = "import sys, multiskill; assert 'viser' not in sys.modules and 'matplotlib' not in sys.modules, sorted(m for m in sys.modules if m.startswith(('viser', 'matplotlib')))"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr


def test_missing_viewer_extra_names_it(table_scene, monkeypatch):
    monkeypatch.setitem(sys.modules, "viser", None)  # as if not installed
    h = table_scene.load_humanoid()
    with pytest.raises(ms.MissingPackageError, match=r"multiskill\[viewer\]") as ei:
        ms.viewer.show(h, table_scene, block=False)
    assert ei.value.package == "viser"
