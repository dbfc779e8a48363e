"""The comparison view in headless Chromium (one server + one page): the first start (a short run of the
default demo shown beside its captured replay), camera presets, run A vs run B on one timeline, and the
skeleton drawn on the robot for a real capture loaded in the page.

Order matters (one page, one app). No test asserts a time (see :mod:`browser_support`).
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import CHROMIUM, browser_session, choose, fill, screenshot, tab, wait_until  # noqa: E402
from conftest import MOCAP  # noqa: E402

from nao_workbench.optim.jobs import start_stored_run  # noqa: E402
from nao_workbench.sim.motion import SKELETON_JOINTS  # noqa: E402
from nao_workbench.workbench.first_load import FirstLoadRun  # noqa: E402
from nao_workbench.workbench.scene import camera_pose, robot_points  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)

FIRST_BUDGET = 200
"""Evaluations of the first start's run here (serve runs 500); 200 stabilised the leg lift in 10 s on 2 cores."""


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    with browser_session(tmp_path_factory.mktemp("store"), captures_dir=MOCAP,
                         first_load=FirstLoadRun(budget=FIRST_BUDGET)) as env:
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
    print(f"\nfirst start: run {fl.run_id}, {rec.evaluations} evaluations, success {rec.success}, "
          f"result {app.player.track.fate}; captured {app.scene.compare_track.fate}")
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


def test_camera_presets_move_the_camera(env):
    page, app, server = env["page"], env["app"], env["server"]
    tab(page, "View")
    clients = list(server.get_clients().values())
    assert len(clients) == 1
    cam = clients[0].camera
    for preset in ("front", "side", "top", "reset"):
        target, width = app.scene.focus()
        want, look = camera_pose(preset, target, width=width)
        page.get_by_role("button", name=preset, exact=True).click()
        wait_until(lambda want=want, look=look: np.allclose(cam.position, want, atol=0.02)
                   and np.allclose(cam.look_at, look, atol=0.02), what=f"the {preset} view")
    app.player.seek(0)
    page.get_by_text("Follow torso").click()
    wait_until(lambda: app.view.follow.value, what="follow torso on")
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

    b = start_stored_run(app.store, app.state.motion, replace(cfg, popsize=8, budget_evals=16, seed=2), engine=app.optimizer_engine)
    b.execute()
    app.state.runs_changed()
    label_b = f"run {b.run_id}"
    wait_until(lambda: label_b in app.view.compare.options, what="run B offered under Compare with")
    tab(page, "View")
    choose(page, "Compare with", label_b)
    wait_until(lambda: app.state.compare == label_b and app.scene.compare_track is not None
               and app.scene.compare_track.label == label_b, what="run B beside run A")
    assert app.player.track.label == f"run {run_a}"
    page.get_by_text(label_b).first.wait_for()  # the text above the panels names what stands beside
    app.player.seek(0)
    pa, pb = app.scene.torso_position(), app.scene.compare_torso_position()
    page.get_by_role("button", name="Play").click()
    wait_until(lambda: app.player.frame_index > 40, what="the player to advance")
    page.get_by_role("button", name="Pause").click()
    wait_until(lambda: not app.player.playing, what="pause")
    f = app.scene.frame_index
    assert app.scene.compare_frame_index == f  # one cursor for both robots
    cmp = app.scene.compare_track
    np.testing.assert_allclose(app.scene.compare_torso_position(),
                               cmp.robot_geom_pos[f, 0] + app.scene.compare_root.position, atol=1e-5)
    assert not np.allclose(app.scene.torso_position(), pa) and not np.allclose(app.scene.compare_torso_position(), pb)


def test_real_capture_skeleton_on_the_robot_in_the_page(env):
    """CMU 13_29 in the page, the initial fit beside it: at each scrubbed frame the skeleton
    the server sent rides on the shown robot (hips and shoulders on the robot's) with the capture's limbs."""
    page, app = env["page"], env["app"]
    tab(page, "Motion")
    choose(page, "Capture", "captures: cmu/CMU_13_29.bvh")
    fill(page, "Segment start (s)", "22.9", app.motion.start)
    fill(page, "Segment end (s)", "24.7", app.motion.end)
    page.get_by_role("button", name="Load motion").click()
    wait_until(lambda: app.state.motion is not None and "13_29" in app.state.motion.name
               and app.player.track is not None and app.player.track.label == "captured", what="the capture to load")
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
    page.get_by_role("button", name="reset", exact=True).click()  # both robots framed
    target, width = app.scene.focus()
    want = camera_pose("reset", target, width=width)[0]
    cam = list(env["server"].get_clients().values())[0].camera
    wait_until(lambda: np.allclose(cam.position, want, atol=0.02), what="the reset view")
    path = screenshot(page, "comparison")
    _view, blue, orange = _colours(path)
    assert blue.sum() > 2000 and orange.sum() > 50
