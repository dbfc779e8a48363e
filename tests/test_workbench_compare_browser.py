"""The comparison view in headless Chromium (one server + one page): the first start (a short run of the
default demo shown beside its captured replay), camera presets, run A vs run B on one timeline, and the
skeleton drawn on the robot for a real capture loaded in the page.

Order matters (one page, one app). No test asserts a time (see :mod:`browser_support`).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import CHROMIUM, SLOW, browser_session, choose, fill, screenshot, tab, wait_until  # noqa: E402
from conftest import MOCAP  # noqa: E402

from nao_workbench.optim.jobs import start_stored_run  # noqa: E402
from nao_workbench.sim.motion import SKELETON_JOINTS  # noqa: E402
from nao_workbench.workbench.first_load import FirstLoadRun  # noqa: E402
from nao_workbench.workbench.scene import robot_points  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)

FIRST_BUDGET = 100
"""Evaluations of the first start's run here (serve runs 500); 200 stabilised the leg lift in 10 s on 2 cores."""


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    with browser_session(
        tmp_path_factory.mktemp("store"), captures_dir=MOCAP, first_load=FirstLoadRun(budget=FIRST_BUDGET)
    ) as env:
        yield env


def _colours(path):
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    view = img[:, : int(img.shape[1] * 0.6)]  # the 3-D view, left of the control panel
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    blue = (b > 150) & (b - r > 70) & (g < b - 30)  # the Nao's blue links
    orange = (r > 200) & (g > 90) & (g < 190) & (b < 80)  # the skeleton's bones
    return view, blue, orange


def test_first_load_shows_a_stabilised_demo_beside_its_captured_replay(env):
    page, app = env["page"], env["app"]
    page.get_by_role("button", name="Play").wait_for()
    fl = app.first_load
    assert fl is not None and fl.run_id is not None, app.last_error
    page.get_by_text(f"run {fl.run_id}").first.wait_for()  # the text says a run is being made
    wait_until(fl.done.is_set, what="the first start's run to end and be shown")
    rec = app.store.get_run(fl.run_id)
    assert rec.status == "finished" and rec.evaluations >= FIRST_BUDGET
    assert app.state.shown == "result" and app.state.compare == "captured"
    assert app.player.track.label == f"run {fl.run_id}" and app.scene.compare_track.label == "captured"
    assert app.scene.compare_root.visible
    verdict = "passes the success test" if rec.success else "does not pass the success test"
    page.get_by_text(verdict).first.wait_for()  # what is shown, in words, as the store judged it
    print(
        f"\nfirst start: run {fl.run_id}, {rec.evaluations} evaluations, success {rec.success}, "
        f"result {app.player.track.fate}; captured {app.scene.compare_track.fate}"
    )
    app.player.seek(60)
    path = screenshot(page, "first-load")
    view, blue, orange = _colours(path)
    assert view.std() > 10
    cols = np.flatnonzero(blue.any(axis=0))
    assert blue.sum() > 2000, f"robots too small or missing ({blue.sum()} px)"
    assert cols.max() - cols.min() > 0.25 * view.shape[1], "two robots side by side expected"
    rows = np.flatnonzero(blue.any(axis=1))
    assert rows.max() - rows.min() > 0.3 * view.shape[0], "the robot should fill a good part of the view's height"
    assert orange.sum() > 50


TAB_BAR_JS = """() => {
  const bar = document.querySelector('[role=tablist]');
  let box = bar.parentElement;  // the control panel's scrolling part: what lies below its bottom is hidden
  while (box && !/(auto|scroll)/.test(getComputedStyle(box).overflowY)) box = box.parentElement;
  const b = bar.getBoundingClientRect(), p = box ? box.getBoundingClientRect() : {top: 0, bottom: innerHeight};
  const tabs = [...bar.querySelectorAll('[role=tab]')].map(t => {
    const r = t.getBoundingClientRect(), hit = document.elementFromPoint(r.x + r.width / 2, r.y + r.height / 2);
    return [t.innerText.trim(), !!hit && t.contains(hit)];
  });
  return {top: b.top, bottom: b.bottom, panelTop: p.top, panelBottom: p.bottom, scrolled: box ? box.scrollTop : 0,
          height: innerHeight, tabs};
}"""
"""Where the Motion/Optimize/Results/View tab bar lies, against the window and the control panel's scrolled part,
and whether a click at each tab's centre reaches that tab (nothing covers it)."""


def test_the_tab_bar_shows_on_the_first_load_at_1600_by_1000(env):
    """Issue 23, 12: a new tab at 1600 x 1000 on the first start's page (its text the longest of the first load:
    the stabilised run, its verdict and reasons, beside the captured replay) shows the tab bar without scrolling:
    inside the window and the control panel, every tab clickable where it is; screenshot ``first-load-1600x1000``."""
    app, server = env["app"], env["server"]
    assert app.first_load is not None and app.first_load.done.is_set(), "the first start shown (the test before)"
    ctx = env["browser"].new_context(viewport={"width": 1600, "height": 1000})
    ctx.set_default_timeout(SLOW)
    try:
        page = ctx.new_page()
        page.goto(env["url"])
        page.get_by_role("button", name="Play", exact=True).wait_for()
        page.get_by_text("optimised at this first start").first.wait_for()
        page.get_by_role("tab", name="View").wait_for()
        bar = page.evaluate(TAB_BAR_JS)
        assert bar["scrolled"] == 0, bar
        assert bar["top"] >= 0 and bar["bottom"] <= min(bar["height"], bar["panelBottom"]), (
            f"the tab bar spans y {bar['top']:.0f}-{bar['bottom']:.0f} px; the panel shows up to "
            f"{bar['panelBottom']:.0f} px, the window {bar['height']} px"
        )
        assert [name for name, _ in bar["tabs"]] == ["Motion", "Optimize", "Results", "View"], bar["tabs"]
        assert all(reached for _, reached in bar["tabs"]), f"a tab is covered: {bar['tabs']}"
        screenshot(page, "first-load-1600x1000")
    finally:
        ctx.close()
        wait_until(lambda: len(server.get_clients()) == 1, what="the second tab to leave the server")


def framed_view(app, client, preset, before=None):
    """Wait until a click on ``preset`` has been handled for ``client``'s tab; what the app sent it, checked against
    the camera maths for the scene's box and the tab's view size at that moment."""
    from nao_workbench.workbench.camera import frame_pose
    from nao_workbench.workbench.panels.view import free_share

    wait_until(
        lambda: (f := app.view.framed.get(client.client_id)) is not None and f is not before and f.preset == preset,
        what=f"the {preset} click to be handled",
    )
    f = app.view.framed[client.client_id]
    lo, hi = app.scene.bounds()  # the frame did not move since
    np.testing.assert_allclose(f.lo, lo, atol=1e-9)
    np.testing.assert_allclose(f.hi, hi, atol=1e-9)
    assert abs(f.aspect - client.camera.aspect) < 0.01 * f.aspect  # the tab's shape (its pixel count may vary)
    assert (f.width, round(f.width / f.aspect)) == app.view.sizes.size(client)  # the page's CSS px, not the canvas's
    want = frame_pose(preset, lo, hi, aspect=f.aspect, free=free_share(f.width))
    np.testing.assert_allclose(f.position, want[0], atol=1e-9)
    np.testing.assert_allclose(f.look_at, want[1], atol=1e-9)
    return f


def wait_still(cam, what):
    """Wait until the page's camera stops moving: two reports 0.3 s apart agree within 0.1 mm."""
    last = [np.array(cam.position)]

    def still():
        time.sleep(0.3)
        now = np.array(cam.position)
        same, last[0] = bool(np.allclose(now, last[0], atol=1e-4)), now
        return same

    wait_until(still, what=what)


def test_camera_presets_move_the_camera(env):
    """Each preset moves the tab's camera to the pose computed for its view then. The pose is compared with the
    one sent, not recomputed later: viser's adaptive resolution changes the reported pixel width (x0.75-1) when
    the page draws slowly, and the pose depends on it (the control panel's share of the view)."""
    page, app, server = env["page"], env["app"], env["server"]
    tab(page, "View")
    clients = list(server.get_clients().values())
    assert len(clients) == 1
    from nao_workbench.workbench.viser_private import widget_uuid

    label = page.locator(f'label[for="{widget_uuid(app.view.sizes.widget)}"]')
    assert label.count() == 1 and not label.is_visible()  # the page's size report: in the page, hidden
    cam = clients[0].camera
    f, poses = None, {}
    for preset in ("front", "side", "top", "reset"):
        page.get_by_role("button", name=preset, exact=True).click()
        f = framed_view(app, clients[0], preset, f)
        wait_until(
            lambda f=f: (
                np.allclose(cam.position, f.position, atol=0.02) and np.allclose(cam.look_at, f.look_at, atol=0.02)
            ),
            what=f"the {preset} view",
        )
        poses[preset] = f.position
    assert min(np.linalg.norm(poses[a] - poses[b]) for a in poses for b in poses if a < b) > 0.3, poses
    app.player.seek(0)
    page.get_by_text("Follow torso").click()
    wait_until(lambda: app.view.follow.value, what="follow torso on")
    wait_still(cam, "the camera to settle after the reset view")  # the follow moves it from where it is then
    p0, f0 = np.array(cam.position), app.scene.focus()[0]
    app.player.seek(app.player.num_frames - 1)  # the captured replay beside the result falls: the middle moves
    step = app.scene.focus()[0] - f0
    assert np.linalg.norm(step) > 0.01
    wait_until(lambda: np.allclose(cam.position, p0 + step, atol=0.01), what="the camera to follow the torso")
    page.get_by_text("Follow torso").click()
    wait_until(lambda: not app.view.follow.value, what="follow torso off")


def test_run_a_vs_run_b_move_on_one_timeline(env):
    page, app = env["page"], env["app"]
    run_a = app.first_load.run_id
    cfg = app.state.settings.config()
    from dataclasses import replace

    b = start_stored_run(
        app.store, app.state.motion, replace(cfg, popsize=8, budget_evals=16, seed=2), engine=app.optimizer_engine
    )
    b.execute()
    app.state.runs_changed()
    label_b = f"run {b.run_id}"
    wait_until(lambda: label_b in app.view.compare.options, what="run B offered under Compare with")
    tab(page, "View")
    choose(page, "Compare with", label_b)
    wait_until(
        lambda: (
            app.state.compare == label_b
            and app.scene.compare_track is not None
            and app.scene.compare_track.label == label_b
        ),
        what="run B beside run A",
    )
    assert app.player.track.label == f"run {run_a}"
    page.get_by_text(label_b).first.wait_for()  # the text above the panels names what stands beside
    app.player.seek(0)
    pa, pb = app.scene.torso_position(), app.scene.compare_torso_position()
    page.get_by_role("button", name="Play", exact=True).click()
    wait_until(lambda: app.player.frame_index > 40, what="the player to advance")
    page.get_by_role("button", name="Pause", exact=True).click()  # the same button, now saying Pause
    wait_until(lambda: not app.player.playing, what="pause")
    f = app.scene.frame_index
    assert app.scene.compare_frame_index == f  # one cursor for both robots
    cmp = app.scene.compare_track
    np.testing.assert_allclose(
        app.scene.compare_torso_position(), cmp.robot_geom_pos[f, 0] + app.scene.compare_root.position, atol=1e-5
    )
    assert not np.allclose(app.scene.torso_position(), pa) and not np.allclose(app.scene.compare_torso_position(), pb)


def test_the_first_start_note_goes_once_another_run_stands_beside(env):
    """Issue 23, 2: "Shown: run A, optimised at this first start ...; beside it the captured replay" must not stay
    once run B stands beside run A (it no longer describes the page)."""
    page, app = env["page"], env["app"]
    label_b = app.state.compare
    assert label_b is not None and label_b.startswith("run ")
    page.get_by_text(f"beside it {label_b}").first.wait_for()
    wait_until(
        lambda: (
            page.get_by_text("optimised at this first start").count() == 0
            and page.get_by_text("beside it the captured replay").count() == 0
        ),
        what="the first start's note to go",
    )
    assert "first start" not in app.about.markdown.content


NOTES_RIGHT = 16 + 320
"""px: right edge of viser's notifications (top-left, 1 em from the left, 20 em wide)."""
FRAMES_JS = "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(r, 150))))"


def _panel_left(page) -> float:
    """Page x of the control panel's left edge (the floating panel holding the tabs)."""
    return page.evaluate("""() => {
      let el = document.querySelector('[role=tablist]');
      while (el && el.getBoundingClientRect().width < 300) el = el.parentElement;
      return el.getBoundingClientRect().x;
    }""")


def _project(cam, pts, size):
    """Page (x, y), CSS px, of world points ``pts`` (n, 3) in the view the page reported (its camera and fov), of
    ``size`` (width, height) CSS px."""
    p, la = np.asarray(cam.position, float), np.asarray(cam.look_at, float)
    f = (la - p) / np.linalg.norm(la - p)
    r = np.cross(f, np.asarray(cam.up_direction, float))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    v = np.asarray(pts, float) - p
    z = v @ f
    t = np.tan(cam.fov / 2)
    assert (z > 0).all(), "a robot is behind the camera"
    w, h = size
    return (1 + (v @ r) / (z * t * (w / h))) / 2 * w, (1 - (v @ u) / (z * t)) / 2 * h


def test_both_robots_inside_the_view_for_every_preset(env):
    """Issue 23, 5: run A beside run B at 1600 x 1000, each preset keeps both robots (their links, projected
    from the camera the page reports) inside the part of the view the panel does not cover, the second robot's
    name tag right of the notifications' column, and the two robots apart on the view (not one on the other)."""
    page, app, server = env["page"], env["app"], env["server"]
    client = list(server.get_clients().values())[0]
    cam = client.camera
    page.set_viewport_size({"width": 1600, "height": 1000})
    try:
        wait_until(lambda: app.view.sizes.size(client) == (1600, 1000), what="the page to report its new size")
        assert app.scene.compare_track is not None, "run B beside run A (the test before)"
        tab(page, "View")
        right_edge = _panel_left(page)
        last = np.array(cam.position)
        for preset in ("front", "side", "top", "reset"):
            t0 = cam.update_timestamp
            page.get_by_role("button", name=preset, exact=True).click()
            wait_until(
                lambda t0=t0, last=last: cam.update_timestamp > t0 and not np.allclose(cam.position, last, atol=1e-3),
                what=f"the page to report the {preset} view",
            )
            page.evaluate(FRAMES_JS)
            last = np.array(cam.position)
            sc, f = app.scene, app.scene.frame_index
            a = np.asarray(sc.track.robot_geom_pos[f], float)
            b = np.asarray(sc.compare_track.robot_geom_pos[sc.compare_frame_index], float) + sc.compare_root.position
            size = (1600, 1000)
            (ax, ay), (bx, by) = _project(cam, a, size), _project(cam, b, size)
            tag_x, _ = _project(cam, (np.asarray(sc.compare_root.position) + (0.0, 0.0, 0.68))[None], size)
            for name, x, y in (("run A", ax, ay), ("run B", bx, by)):
                assert x.min() > 0 and x.max() < right_edge, (
                    f"{preset}: {name} spans x {x.min():.0f}-{x.max():.0f} px, "
                    f"the view is free up to {right_edge:.0f} px"
                )
                assert y.min() > 0 and y.max() < 1000, f"{preset}: {name} spans y {y.min():.0f}-{y.max():.0f} px"
            assert tag_x[0] > NOTES_RIGHT, f"{preset}: run B's name tag ({tag_x[0]:.0f} px) under the notifications"
            overlap = min(ax.max(), bx.max()) - max(ax.min(), bx.min())
            assert overlap < 0.2 * min(np.ptp(ax), np.ptp(bx)), f"{preset}: the robots overlap on the view"
            if preset in ("front", "side"):
                screenshot(page, f"comparison-{preset}")
    finally:
        page.set_viewport_size({"width": 1100, "height": 720})
        wait_until(lambda: app.view.sizes.size(client) == (1100, 720), what="the page to report its old size")


def test_presets_frame_a_high_dpi_tab_by_its_css_pixels(env):
    """A tab on a screen of device pixel ratio 2 (most laptops' screens) reports its view in canvas pixels (about
    twice its CSS size, times viser's adaptive resolution); the presets frame it by the CSS size its page measures,
    so both robots stand left of its control panel as in a tab of ratio 1."""
    app, server = env["app"], env["server"]
    first = list(server.get_clients().values())[0]
    assert app.scene.compare_track is not None, "run B beside run A (the tests before)"
    ctx = env["browser"].new_context(viewport={"width": 1100, "height": 720}, device_scale_factor=2)
    ctx.set_default_timeout(SLOW)
    try:
        page = ctx.new_page()
        page.goto(env["url"])
        page.get_by_role("button", name="Play", exact=True).wait_for()
        wait_until(lambda: len(server.get_clients()) == 2, what="the second tab")
        client = next(c for c in server.get_clients().values() if c.client_id != first.client_id)
        wait_until(lambda: app.view.sizes.size(client) == (1100, 720), what="the page to report its CSS size")
        wait_until(lambda: client.camera.image_width > 1.4 * 1100, what="the canvas pixels (ratio 2 x 0.75-1)")
        tab(page, "View")
        before = app.view.framed.get(client.client_id)
        page.get_by_role("button", name="front", exact=True).click()
        f = framed_view(app, client, "front", before)
        assert f.width == 1100
        cam = client.camera
        wait_until(lambda: np.allclose(cam.position, f.position, atol=0.02), what="the front view in the tab")
        right_edge = _panel_left(page)
        sc = app.scene
        a = np.asarray(sc.track.robot_geom_pos[sc.frame_index], float)
        b = np.asarray(sc.compare_track.robot_geom_pos[sc.compare_frame_index], float) + sc.compare_root.position
        for name, pts in (("run A", a), ("run B", b)):
            x, _ = _project(cam, pts, (1100, 720))
            assert x.min() > 0 and x.max() < right_edge, (
                f"{name} spans x {x.min():.0f}-{x.max():.0f} CSS px, the view is free up to {right_edge:.0f} px"
            )
    finally:
        ctx.close()
        wait_until(lambda: len(server.get_clients()) == 1, what="the second tab to leave the server")


def test_real_capture_skeleton_on_the_robot_in_the_page(env):
    """CMU 13_29 in the page, the initial fit beside it: at each scrubbed frame the skeleton
    the server sent rides on the shown robot (hips and shoulders on the robot's) with the capture's limbs."""
    page, app = env["page"], env["app"]
    tab(page, "Motion")
    choose(page, "Capture", "captures: cmu/CMU_13_29.bvh")
    fill(page, "Segment start (s)", "22.9", app.motion.start)
    fill(page, "Segment end (s)", "24.7", app.motion.end)
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: (
            app.state.motion is not None
            and "13_29" in app.state.motion.name
            and app.player.track is not None
            and app.player.track.label == "captured"
        ),
        what="the capture to load",
    )
    assert app.state.compare is None  # another motion: the comparison was removed
    tab(page, "View")
    choose(page, "Compare with", "initial fit")
    wait_until(lambda: app.state.compare == "initial fit", what="the initial fit beside it")
    tr = app.player.track
    m = app.workspace.engine.model
    qpos = app.workspace.engine.replay(app.state.motion.angles[None]).qpos[0]
    pts = robot_points(m, qpos)[0]
    for f in (10, 45, 80):
        app.player.seek(f)
        sent = np.asarray(app.scene.joints.points, dtype=float)
        np.testing.assert_allclose(sent, tr.skeleton_points[f], atol=1e-6)
        for j in ("l_hip", "r_hip", "l_shoulder", "r_shoulder"):
            k = SKELETON_JOINTS.index(j)
            assert np.linalg.norm(sent[k] - pts[f, k]) < 1e-3, j
    app.player.seek(50)  # the right knee rising, before the captured replay falls (1.24 s)
    client = list(env["server"].get_clients().values())[0]
    before = app.view.framed.get(client.client_id)
    page.get_by_role("button", name="reset", exact=True).click()  # both robots framed
    want = framed_view(app, client, "reset", before).position
    wait_until(lambda: np.allclose(client.camera.position, want, atol=0.02), what="the reset view")
    path = screenshot(page, "comparison")
    _view, blue, orange = _colours(path)
    assert blue.sum() > 2000 and orange.sum() > 50
