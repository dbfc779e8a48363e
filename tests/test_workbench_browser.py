"""The web app in headless Chromium (Debian ``chromium`` driven by Playwright), one server + browser per module.

Order matters (one page, one app): load and play a demo, screenshot, bad input, a short CMA-ES
run with a scrub during it and Stop, export download, label, label after a restart.

No test asserts a time (see :mod:`browser_support`); latencies are printed (``-s``).
"""

from __future__ import annotations

import time
import zipfile

import numpy as np
import pytest
import viser

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import (  # noqa: E402
    ARTIFACTS,
    CHROMIUM,
    STATE_S,
    browser_session,
    choose,
    field,
    fill,
    screenshot,
    tab,
    wait_until,
)

from nao_workbench.export import read_dense_csv  # noqa: E402
from nao_workbench.workbench.app import build_app  # noqa: E402
from nao_workbench.workbench.panels.results import label_doubts  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    with browser_session(tmp_path_factory.mktemp("store")) as env:
        yield env


def test_page_loads(env):
    page = env["page"]
    page.get_by_role("button", name="Play", exact=True).wait_for()
    page.get_by_text("loaded").first.wait_for()
    assert page.get_by_role("tab", name="Optimize").count() == 1
    # warm-up interaction (the first click after load is slow on software WebGL): play, then pause
    page.get_by_role("button", name="Play", exact=True).click()
    page.get_by_role("button", name="Pause", exact=True).click()
    page.get_by_role("button", name="Play", exact=True).wait_for()
    wait_until(lambda: not env["app"].player.playing, what="the warm-up's pause")
    env["app"].player.seek(0)  # back at the start, as loaded


def test_pick_demo_and_play_moves_the_robot(env):
    page, app = env["page"], env["app"]
    tab(page, "Motion")
    choose(page, "Capture", "demo:kick")
    fill(page, "Segment end (s)", "1.0", app.motion.end)
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: (
            app.state.motion is not None and app.state.motion.name == "demo:kick" and app.state.motion.num_frames == 51
        ),
        what="the kick to load",
    )
    page.get_by_text("demo:kick").first.wait_for()
    f0, p0 = app.player.frame_index, app.scene.torso_position()
    page.get_by_role("button", name="Play", exact=True).click()
    wait_until(lambda: app.player.frame_index > f0 + 10, what="the player to advance")
    assert not np.allclose(app.scene.torso_position(), p0)
    page.get_by_role("button", name="Pause", exact=True).click()  # the same button, now saying Pause
    wait_until(lambda: not app.player.playing, what="pause")


def test_screenshot_shows_robot_and_skeleton(env):
    from PIL import Image

    page, app = env["page"], env["app"]
    app.player.seek(5)
    page.get_by_role("slider").wait_for()  # the page is up; the screenshot waits for a drawn frame
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / "workbench.png"
    page.screenshot(path=str(path))
    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    view = img[:, : int(img.shape[1] * 0.6)]  # the 3-D view, left of the control panel
    assert view.std() > 10, "the view is uniform"
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    robot_blue = (b > 150) & (b - r > 70) & (g < b - 30)  # the Nao's blue links (0.2, 0.45, 0.85)
    skeleton_orange = (r > 200) & (g > 90) & (g < 190) & (b < 80)  # bones (255, 140, 0)
    assert robot_blue.sum() > 200, f"robot colour not found ({robot_blue.sum()} px)"
    assert skeleton_orange.sum() > 50, f"skeleton colour not found ({skeleton_orange.sum()} px)"


def test_bad_input_shows_a_message(env):
    page, app = env["page"], env["app"]
    tab(page, "Motion")
    fill(page, "Segment start (s)", "2.0", app.motion.start)
    page.get_by_role("button", name="Load motion").click()
    page.get_by_text("empty segment").first.wait_for()
    page.locator("input[type=file]").set_input_files(
        files=[
            {
                "name": "not-a-capture.bvh",
                "mimeType": "application/octet-stream",
                "buffer": b"hello, I am not motion capture\n",
            }
        ]
    )
    page.get_by_text("not a capture").first.wait_for()
    page.locator("input[type=file]").set_input_files(
        files=[{"name": "huge.csv", "mimeType": "text/csv", "buffer": b"0" * 150_000}]
    )
    page.get_by_text("limited to").first.wait_for()
    fill(page, "Segment start (s)", "0", app.motion.start)
    assert app.state.motion.name == "demo:kick"  # still serving


def _scrub_latency(page, app, frame):
    """Seconds from committing a new time in the page to the server displaying that frame (printed, not asserted)."""
    slider = page.get_by_role(
        "slider"
    )  # the Time slider (the only one with the slider role: the segment's is the Motion tab's own)
    box = slider.locator("xpath=ancestor::div[.//input[@inputmode='decimal']][1]").locator("input[inputmode=decimal]")
    shown: list[float] = []
    listener = lambda i: shown.append(time.perf_counter()) if i == frame else None  # noqa: E731
    app.player.on_frame(listener)
    try:
        t0 = time.perf_counter()
        box.fill(f"{frame / 50:.2f}")  # s at 50 Hz
        wait_until(lambda: bool(shown), step=0.002, what=f"the server to show scrubbed frame {frame}")
    finally:
        app.player._listeners.remove(listener)
    assert app.player.frame_index == frame
    return shown[0] - t0


def test_short_cmaes_run_streams_scrub_stays_responsive_and_stop(env):
    page, app = env["page"], env["app"]
    o = app.optimize
    budget = 1_000_000  # far more than the test lets it run: the run ends by Stop, or the test fails
    tab(page, "Optimize")
    fill(page, "Population", 8, o.popsize)
    fill(page, "Parameters per trace N", 4, o.num_params)
    fill(page, "Budget (evaluations)", budget, o.budget)
    field(page, "Full budget").check()  # else the run would end at its first success, which the demo reaches
    wait_until(
        lambda: o.popsize.value == 8 and o.num_params.value == 4 and o.budget.value == budget and o.full_budget.value,
        what="settings",
    )
    assert app.state.settings.config().stop_at_success is False
    _scrub_latency(page, app, 7)  # warm-up interaction
    other = env["ctx"].new_page()  # a second tab, closed mid-run
    other.goto(env["url"])
    other.get_by_role("button", name="Play", exact=True).wait_for()
    page.get_by_role("button", name="Start").click()
    try:
        wait_until(lambda: o.running, what="the run to start")
        wait_until(lambda: o.curve_updates >= 3, what="3 curve updates")
        n = o.curve_updates
        other.close()  # closing a tab mid-run changes nothing
        wait_until(lambda: o.curve_updates > n, what="the run to go on after a tab closed")
        assert o.running
        page.get_by_text("generation").first.wait_for()
        # issue 23, 12: Start is disabled while a run optimises (a second one was refused only after a click)
        wait_until(lambda: page.get_by_role("button", name="Start").is_disabled(), what="Start disabled during the run")
        assert o.running
        gen0 = o.curve_updates
        lat = [_scrub_latency(page, app, f) for f in (12, 30, 20, 41, 5)]
        assert o.running, "the scrubs must happen while the run optimises"
        # the scrubs do not stall the search: a generation ends after they began, and the run is still going
        wait_until(lambda: o.curve_updates > gen0, what="a generation to end after the scrubs began")
        assert o.running
        print(
            f"\nscrub latency while optimising (page commit -> server shows the frame): "
            f"{', '.join(f'{x:.3f}' for x in lat)} s; median {sorted(lat)[2]:.3f} s"
        )
        t0 = time.perf_counter()
        page.get_by_role("button", name="Stop").click()
        assert o.wait(STATE_S), "Stop did not end the run"
    finally:  # a failure above must not leave the run optimising under the next tests
        if o.running and o.active is not None:
            o.active.run.stop()
            o.wait(STATE_S)
    print(f"Stop click -> run ended: {time.perf_counter() - t0:.2f} s")
    page.get_by_text("stopped").first.wait_for()
    assert "running" not in o.status.content  # no "running gen N" after Stop (issue 23, 12)
    wait_until(lambda: page.get_by_role("button", name="Start").is_enabled(), what="Start enabled once the run ended")
    rec = app.store.list_runs()[0]
    assert rec.status == "stopped" and 0 < rec.evaluations < budget


def test_export_download_parses_and_warns_when_unlabelled(env, tmp_path):
    page, app = env["page"], env["app"]
    tab(page, "Results")
    rid = app.store.list_runs()[0].id
    wait_until(lambda: app.results.run.value == rid, what="the run to be selected")
    t0 = time.perf_counter()
    with page.expect_download() as dl:
        page.get_by_role("button", name="Download export").click()
    print(f"\nexport click -> download in the page: {time.perf_counter() - t0:.2f} s")
    assert dl.value.suggested_filename == f"{rid}.csv.zip"  # the CSV and its sidecar (issue 14)
    with zipfile.ZipFile(dl.value.path()) as z:
        z.extractall(tmp_path)
    m = read_dense_csv(tmp_path / f"{rid}.csv")
    assert m.num_frames == 51 and m.angles.shape == (51, 22)
    page.get_by_text("unlabelled").first.wait_for()


def test_label_in_the_page_survives_a_restart(env):
    page, app, store = env["page"], env["app"], env["store"]
    tab(page, "Results")
    rid = app.results.run.value
    choose(page, "Label", "success")
    fill(page, "Note", "kicks cleanly")
    wait_until(
        lambda: app.results.label.value == "success" and app.results.note.value == "kicks cleanly", what="label widgets"
    )
    page.get_by_role("button", name="Save label").click()
    if label_doubts(app.store.get_run(rid)):  # the short run falls or fails the success test: the page asks first
        page.get_by_role("button", name="Label success anyway").click()
    wait_until(lambda: app.store.get_run(rid).label == "success", what="the label to be stored")
    second = env["ctx"].new_page()  # another tab sees the same runs and labels
    second.goto(env["url"])
    second.get_by_role("tab", name="Results").click()
    second.get_by_text("kicks cleanly").first.wait_for()
    second.close()
    s2 = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        app2 = build_app(s2, store=store, load_initial=False)
        rec = app2.store.get_run(rid)
        assert rec.label == "success" and rec.note == "kicks cleanly"
        assert app2.results.label.value == "success" and "success" in app2.results.table.content
        app2.close()
    finally:
        s2.stop()


def test_replaying_a_run_after_loading_another_motion_says_it_switches(env):
    """A run on the kick, then another motion loaded: Replay best so far shows the run on *its* motion,
    and the page says the motion changed (issue 14: no silent switch of the scene)."""
    page, app = env["page"], env["app"]
    rid = app.store.list_runs()[0].id
    tab(page, "Motion")
    choose(page, "Capture", "demo:leg_lift")
    fill(page, "Segment end (s)", "0", app.motion.end)
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: app.state.motion is not None and app.state.motion.name == "demo:leg_lift", what="the leg lift to load"
    )
    page.get_by_text("demo:leg_lift").first.wait_for()
    tab(page, "Results")
    wait_until(lambda: app.state.selected_run == rid, what="the kick run to be selected")
    tab(page, "Optimize")
    page.get_by_role("button", name="Replay best so far").click()
    page.get_by_text("that motion is now loaded").first.wait_for()
    wait_until(lambda: app.state.shown == "result" and app.player.track.label == f"run {rid}", what="the run's replay")
    assert app.state.motion.name == "demo:kick"
    assert "demo:kick" in app.motion.info.content  # the Motion panel describes the run's motion


def test_the_motion_tab_names_the_runs_motion_after_a_switch(env):
    """Issue 23, 3: the run's replay (the test before) made the kick current again: the Motion tab's Capture and
    segment say so (they kept the leg lift, and Load motion or Start then worked on another motion than shown)."""
    page, app = env["page"], env["app"]
    assert app.state.motion.name == "demo:kick" and app.state.spec is None  # the run's own motion, from the store
    tab(page, "Motion")
    capture = page.get_by_role("combobox", name="Capture")
    wait_until(lambda: capture.input_value() == "demo:kick", what="Capture to name the run's motion")
    wait_until(lambda: field(page, "Segment end (s)").input_value() == "1.00", what="the run's segment end")
    assert app.motion.spec().source == "demo:kick" and app.motion.spec().end == 1.0
    screenshot(page, "motion-switch")  # the Motion tab naming the run's motion after the switch back
