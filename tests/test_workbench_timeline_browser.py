"""The timeline, segment handles, run browser, labelling and exports in headless Chromium (issue 14).

One server + one Chromium for the module; the tests run in order on one page: keys step the timeline,
the segment handles set the loaded segment (and typed nonsense is refused by name), a real short run
on a real capture (the Bandai kick, which falls), the run browser, a success label on that fallen run
asks first (Cancel keeps the old label), the CSV download is a zip with its sidecar and no server
path, and the page's command line repeats the run. No test asserts a time (see :mod:`browser_support`).
"""

from __future__ import annotations

import io
import json
import os
import shlex
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import ARTIFACTS as ARTIFACTS_DIR  # noqa: E402
from browser_support import CHROMIUM, STATE_S, browser_session, choose, field, fill, screenshot, tab, wait_until  # noqa: E402
from conftest import MOCAP  # noqa: E402

from nao_workbench.workbench.panels.motion import end_text  # noqa: E402
from nao_workbench.workbench.panels.results import label_doubts  # noqa: E402
from nao_workbench.workbench.panels.timeline import PLOT_FOLDER  # noqa: E402
from nao_workbench.workbench.viser_private import widget_uuid  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)

KICK = "captures: bandai-namco/dataset-1_kick_normal_001.bvh"
"""A real capture (Bandai Namco kick, CC BY-NC-ND, read from ../shared/mocap) whose short run falls."""


@pytest.fixture(scope="module")
def env(tmp_path_factory, mocap_dir):
    with browser_session(tmp_path_factory.mktemp("store"), captures_dir=mocap_dir, viewport=(1280, 860)) as env:
        env["page"].get_by_role("button", name="Play").wait_for()
        wait_until(lambda: env["app"].player.track is not None, what="the first demo to load")
        yield env


def _row(page, label):
    """The GUI row a viser label names."""
    return page.locator(f"label:text-is('{label}')").first.locator("xpath=ancestor::p/../..")


def _drag(page, thumb, x, value, grip=0.0):
    """Drag ``thumb`` to page x ``x`` until the server's ``value()`` changes (a drag on a busy page may
    press and move before the slider listens for moves; a person would drag again: so do we). ``grip``:
    px from the thumb's centre to press at (the track beside it picks the nearest thumb; the panel's
    scroll bar covers a thumb at the right end)."""
    before = value()
    for attempt in range(3):
        box = thumb.bounding_box()
        y = box["y"] + box["height"] / 2
        page.mouse.move(box["x"] + box["width"] / 2 + grip, y)
        page.mouse.down()
        page.wait_for_timeout(300)  # the slider registers its move listener after the press re-renders it
        page.mouse.move(x, y, steps=10)
        page.wait_for_timeout(300)
        page.mouse.up()
        try:
            wait_until(lambda: value() != before, timeout=10 if attempt < 2 else STATE_S, what="the dragged handle")
            return
        except AssertionError:
            if attempt == 2:
                raise


def test_keys_play_pause_and_step_the_timeline(env):
    page, app = env["page"], env["app"]
    p = app.player
    page.get_by_text("first fall frame").first.wait_for()  # the phases line: the default demo falls
    app.player.seek(20)
    page.locator("body").click(position={"x": 5, "y": 5})  # the focus on the page, not in a field
    page.keyboard.press("ArrowRight")
    wait_until(lambda: p.frame_index == 21, what="→ to step one frame on")
    page.keyboard.press("Shift+ArrowRight")
    wait_until(lambda: p.frame_index == 31, what="Shift+→ to step ten frames on")
    page.keyboard.press("ArrowLeft")
    wait_until(lambda: p.frame_index == 30, what="← to step one frame back")
    wait_until(lambda: abs(app.timeline.time.value - 0.6) < 1e-9, what="the time slider to show 0.60 s")
    page.keyboard.press("Space")
    wait_until(lambda: p.playing, what="Space to play")
    wait_until(lambda: p.frame_index > 31 or p.frame_index < 30, what="the player to move")
    page.keyboard.press("Space")
    wait_until(lambda: not p.playing, what="Space to pause")
    p.seek(int(round(app.timeline.phases.fall * 50)) + 5)  # just after the first fall frame, for the screenshot
    folder = page.get_by_text(PLOT_FOLDER, exact=True)  # the error plot's folder, closed on the first load
    folder.click()
    page.locator(".uplot-container").filter(has_text="error per frame").first.wait_for()
    screenshot(page, "timeline")
    folder.click()  # closed again: the tabs stay where the later tests find them


PLAY_ICON = "svg.icon-tabler-player-play"
PAUSE_ICON = "svg.icon-tabler-player-pause"


def test_one_play_pause_button_says_what_a_click_does(env):
    """Issue 23, 12: one button, not Play and Pause both always shown: "Play" with the play icon while paused,
    "Pause" with the pause icon while playing; a click does what it says, and Space turns the same button."""
    page, app = env["page"], env["app"]
    p = app.player
    p.pause()
    button = page.locator(f"[id='{widget_uuid(app.timeline.play_pause)}']")  # the one button, whatever it says

    def says(label: str, icon: str) -> bool:
        return button.inner_text().strip() == label and button.locator(icon).count() == 1

    wait_until(lambda: says("Play", PLAY_ICON), what="the button to say Play while paused")
    assert page.get_by_role("button", name="Pause", exact=True).count() == 0, "a Pause button beside Play"
    button.click()
    wait_until(lambda: p.playing, what="a click on Play to play")
    wait_until(lambda: says("Pause", PAUSE_ICON), what="the button to say Pause while playing")
    assert page.get_by_role("button", name="Play", exact=True).count() == 0, "a Play button beside Pause"
    button.click()
    wait_until(lambda: not p.playing, what="a click on Pause to pause")
    wait_until(lambda: says("Play", PLAY_ICON), what="the button to say Play again")
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press("Space")
    wait_until(lambda: p.playing and says("Pause", PAUSE_ICON), what="Space to play, and the button to follow")
    page.keyboard.press("Space")
    wait_until(lambda: not p.playing and says("Play", PLAY_ICON), what="Space to pause, and the button to follow")


FRAMES_JS = "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(r, 150))))"
"""Resolves after the page has drawn two frames (viser's camera moves by held keys once per drawn frame)."""


def _hold(page, key, until, what):
    """Press ``key`` and keep it down until the server sees ``until()`` and the page has drawn frames with it held."""
    page.keyboard.down(key)
    try:
        wait_until(until, what=what)
        page.evaluate(FRAMES_JS)
    finally:
        page.keyboard.up(key)


def test_timeline_and_label_keys_leave_the_camera_alone(env):
    """Issue 23, 1: viser's camera also moves on the arrows and W/A/S/D/Q/E; the timeline's arrows and the S
    label key must only step the timeline and label (the camera pose the page reports stays where it was)."""
    page, app = env["page"], env["app"]
    p = app.player
    cam = list(env["server"].get_clients().values())[0].camera
    p.pause()
    p.seek(20)
    page.locator("body").click(position={"x": 5, "y": 5})
    page.evaluate(FRAMES_JS)
    pos, look = np.array(cam.position), np.array(cam.look_at)
    _hold(page, "ArrowRight", lambda: p.frame_index == 21, "→ to step one frame on")
    _hold(page, "ArrowRight", lambda: p.frame_index == 22, "→ to step again")
    _hold(page, "ArrowLeft", lambda: p.frame_index == 21, "← to step back")
    app.state.last_error = ""
    _hold(page, "s", lambda: "Label success" in app.last_error, "S to try labelling (no run yet: an error)")
    page.evaluate(FRAMES_JS)
    _hold(page, "ArrowRight", lambda: p.frame_index == 22, "a last step: every camera report sent before has arrived")
    np.testing.assert_allclose(cam.position, pos, atol=1e-6, err_msg="a timeline or label key moved the camera")
    np.testing.assert_allclose(cam.look_at, look, atol=1e-6)


OUTSIDE_NOTES_JS = """(t) => {
  const c = document.body.cloneNode(true);
  c.querySelectorAll('[class*="Notification"], canvas, script').forEach(e => e.remove());
  return c.textContent.replace(/\\s+/g, ' ').includes(t);
}"""
"""True if the page shows text ``t`` outside the notification pop-ups (the panels, the message line)."""


def _shows(page, text):
    return page.evaluate(OUTSIDE_NOTES_JS, text)


def _options(page, label):
    """The options the page lists for dropdown ``label`` (opened, read, closed)."""
    page.get_by_role("combobox", name=label).click()
    page.get_by_role("option").first.wait_for()
    opts = [o.text_content() for o in page.get_by_role("option").all()]
    page.keyboard.press("Escape")
    return opts


def test_a_later_action_clears_a_stale_error(env):
    """Issue 23, 2: the S key's error (the test before: no run yet) leaves the message line once a later action
    (Show: initial fit) succeeds."""
    page, app = env["page"], env["app"]
    wait_until(lambda: _shows(page, "no run selected"), what="the error in the message line")
    choose(page, "Show", "initial fit")
    wait_until(lambda: app.state.shown == "initial fit", what="the initial fit")
    wait_until(lambda: not _shows(page, "no run selected"), what="the stale error to leave the message line")
    choose(page, "Show", "captured")
    wait_until(lambda: app.state.shown == "captured", what="the captured replay")


def test_segment_end_shows_the_clip_end(env):
    """Issue 23, 12: "Segment end (s)" says where the segment ends: the clip's end for the whole clip (it was
    empty), for the first demo, another demo and a capture; a typed end moves the handles, the clip's end typed
    back is the whole clip (no end in what loads), and a whole clip's end follows the next clip."""
    page, app = env["page"], env["app"]
    m = app.motion
    tab(page, "Motion")
    end = field(page, "Segment end (s)")
    first = m.clip
    assert first is not None and first > 1
    wait_until(lambda: end.input_value() == end_text(first), what=f"the first demo's end {end_text(first)}")
    choose(page, "Capture", "demo:kick")
    wait_until(lambda: end.input_value() == "4.00", what="the kick demo's end, 4.00")
    fill(page, "Segment end (s)", "2", m.end)
    wait_until(lambda: tuple(m.segment.value) == (0.0, 2.0), what="the typed end to move the end handle")
    page.get_by_text("segment 0.00–2.00 s").first.wait_for()
    choose(page, "Capture", KICK)
    wait_until(lambda: m.clip is not None and m.clip > 3, what="the capture's length")
    assert end.input_value() == "2", "a typed end stays when the capture changes"
    fill(page, "Segment end (s)", end_text(m.clip), m.end)
    wait_until(lambda: m.segment.value[1] == m.clip, what="the clip's end typed: the end handle at the end")
    assert m.spec().end is None, "the clip's end is the whole clip"
    page.get_by_text(f"segment 0.00–{m.clip:.2f} s").first.wait_for()
    choose(page, "Capture", "demo:kick")
    wait_until(lambda: end.input_value() == "4.00", what="the whole clip's end to follow the next clip")
    assert m.spec().end is None


def test_segment_handles_set_the_loaded_segment(env):
    page, app = env["page"], env["app"]
    m = app.motion
    tab(page, "Motion")
    choose(page, "Capture", KICK)
    wait_until(lambda: m.clip is not None and m.clip > 3, what="the capture's length")
    page.get_by_text(f"of a {m.clip:.2f} s clip").first.wait_for()  # the clip's length shown
    thumbs = _row(page, "Segment").locator(".multi-slider-thumb")
    assert thumbs.count() == 2
    track = _row(page, "Segment").locator(".multi-slider-track").first.bounding_box()
    for k, frac in ((1, 0.5), (0, 0.1)):  # the end handle to mid-clip, then the start handle near the start
        _drag(
            page,
            thumbs.nth(k),
            track["x"] + frac * track["width"],
            lambda k=k: m.segment.value[k],
            grip=-10.0 if k == 1 else 0.0,
        )
    wait_until(lambda: m.start.value not in ("0", "") and m.end.value != "", what="the handles to write the fields")
    start, end = float(m.start.value), float(m.end.value)
    assert 0 < start < end < m.clip
    assert abs(start - 0.1 * m.clip) < 0.1 * m.clip and abs(end - 0.5 * m.clip) < 0.1 * m.clip
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: (
            app.state.motion is not None
            and app.state.motion.name.startswith("dataset-1_kick")
            and app.state.spec is not None
            and app.state.spec.start == start
        ),
        what="the segment to load",
    )
    seg = app.state.motion.meta["segment"]
    assert (seg["start"], seg["end"]) == (start, end)
    period = app.state.motion.meta["capture"][
        "source_frame_time_s"
    ]  # the frames cover the segment within one capture frame
    assert abs(seg["first_frame_s"] - start) <= period + 1e-6 and abs(seg["last_frame_s"] - end) <= period + 1e-6
    # typed nonsense is refused with a message naming the field, and nothing loads
    for text, says in (("abc", "'abc' is not a number"), ("-2", "-2 s is before the start")):
        fill(page, "Segment start (s)", text, m.start)
        page.get_by_text(says).first.wait_for()
        assert "Segment start (s)" in app.last_error
    fill(page, "Segment start (s)", "2", m.start)
    fill(page, "Segment end (s)", "1", m.end)
    page.get_by_text("is not after the segment start").first.wait_for()
    fill(page, "Segment end (s)", "999", m.end)
    page.get_by_text("is beyond the clip").first.wait_for()
    loaded = app.state.motion
    page.get_by_role("button", name="Load motion").click()
    page.get_by_text("Load motion: Segment end (s)").first.wait_for()
    assert app.state.motion is loaded
    fill(page, "Segment start (s)", "0", m.start)
    fill(page, "Segment end (s)", "3", m.end)
    wait_until(lambda: tuple(m.segment.value) == (0.0, 3.0), what="typed times to move the handles")


def test_a_short_run_lists_in_the_run_browser(env):
    page, app = env["page"], env["app"]
    o = app.optimize
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: app.state.spec is not None and app.state.spec.end == 3.0 and app.state.spec.start is None,
        what="the first 3 s of the kick",
    )
    assert o.replay_best.disabled or app.state.selected_run is not None
    o.popsize.value, o.num_params.value, o.budget.value = 8, 4, 16
    tab(page, "Optimize")
    page.get_by_role("button", name="Start").click()
    wait_until(lambda: o.running, what="the run to start")
    assert o.wait(STATE_S) and not o.running, "the 16-evaluation run did not end"
    page.get_by_text("finished").first.wait_for()
    rec = app.store.list_runs()[0]
    assert rec.status == "finished" and rec.best_motion is not None
    wait_until(lambda: not o.replay_best.disabled, what="Replay best so far once a best exists")
    tab(page, "Results")
    page.locator("td", has_text="0.00–3.00 s").first.wait_for()  # the motion column holds the segment
    app.results.compare.value = True  # overlay its learning curve
    wait_until(lambda: app.results.curves.visible, what="the overlaid learning curve")
    fill(page, "Filter", "status:finished basis:sigmoid", app.results.filter)
    page.get_by_text("1 runs").first.wait_for()
    fill(page, "Filter", "label:success", app.results.filter)
    page.get_by_text("no run of 1 matches").first.wait_for()
    fill(page, "Filter", "", app.results.filter)
    page.get_by_text("Summary").first.wait_for()
    screenshot(page, "run-browser")


def test_show_offers_result_only_once_there_is_one(env):
    """Issue 23, 9: Show offers "result" only once a result can be shown (it always failed before a replay)."""
    page, app = env["page"], env["app"]
    assert app.display.result_track is None and app.state.shown == "captured"
    wait_until(lambda: "result" not in app.timeline.show.options, what="Show without result")
    opts = _options(page, "Show")
    assert "captured" in opts and "result" not in opts, opts
    tab(page, "Results")
    page.get_by_role("button", name="Replay run").click()
    wait_until(lambda: app.state.shown == "result", what="the run's replay")
    wait_until(lambda: "result" in _options(page, "Show"), what="Show to offer the result")


def test_the_verdict_says_why_where_it_is_shown(env):
    """Issue 23, 7: the Results line gives the success test's reasons (not only the confirmation dialog), says
    the run falls, and reads the kept ratio as an error ratio (lower is better), never as "motion kept"."""
    from nao_workbench.workbench.verdict import success_reasons

    page, app = env["page"], env["app"]
    rid = app.results.run.value
    rec = app.store.get_run(rid)
    assert rec.fallen and rec.success is False, "the kick's short run falls (the premise)"
    reasons = success_reasons(rec)
    assert reasons
    tab(page, "Results")
    for r in reasons:
        wait_until(lambda r=r: _shows(page, r), what=f"the reason {r!r} beside the verdict")
    assert _shows(page, "falls in simulation") and _shows(page, "error ratio")
    assert not _shows(page, "motion kept")


def test_a_fallen_run_labelled_success_asks_first(env):
    page, app = env["page"], env["app"]
    r = app.results
    rid = app.store.list_runs()[0].id
    rec = app.store.get_run(rid)
    assert rec.fallen and label_doubts(rec), "the kick's short run should fall (the premise of this test)"
    wait_until(lambda: r.run.value == rid, what="the run to be selected")
    page.get_by_text("label **unlabelled**").or_(page.get_by_text("label unlabelled")).first.wait_for()
    choose(page, "Label", "success")
    wait_until(lambda: r.label.value == "success", what="the label widget")
    page.get_by_role("button", name="Save label").click()
    page.get_by_text("Label this run success?").first.wait_for()
    # issue 23, 12: the dialog's focus is on Cancel, so Enter keeps the old label (it confirmed the risky choice)
    wait_until(
        lambda: page.evaluate("() => document.activeElement && document.activeElement.innerText") == "Cancel",
        what="the dialog to focus Cancel",
    )
    page.keyboard.press("Enter")
    page.get_by_text("keeps its label").first.wait_for()
    assert app.store.get_run(rid).label is None
    wait_until(lambda: r.label.value == "unlabelled", what="the label widget to show the kept label")
    page.locator("body").click(position={"x": 5, "y": 5})
    page.keyboard.press("s")  # the success key asks too; this time confirmed
    page.get_by_role("button", name="Label success anyway").click()
    wait_until(lambda: app.store.get_run(rid).label == "success", what="the confirmed label")
    page.get_by_text(f"Run {rid} labelled").first.wait_for()


def test_export_of_a_fallen_run_labelled_success_warns(env):
    """Issue 23, 6: the fallen run, now labelled success, still warns on export that it falls in simulation (the
    Export box and a notification), in plain words; screenshot ``export-fallen-run``."""
    page, app = env["page"], env["app"]
    rid = app.results.run.value
    rec = app.store.get_run(rid)
    assert rec.label == "success" and rec.fallen
    with page.expect_download() as dl:
        page.get_by_role("button", name="Download export").click()
    assert dl.value.suggested_filename == f"{rid}.csv.zip"
    wait_until(lambda: _shows(page, "falls in simulation"), what="the Export box to say the motion falls")
    note = page.locator("[class*='Notification-root']").filter(has_text="falls in simulation").first
    note.wait_for()
    screenshot(page, "export-fallen-run")


def test_csv_download_is_a_zip_with_its_sidecar_and_no_server_paths(env, tmp_path):
    page, app = env["page"], env["app"]
    rid = app.results.run.value
    choose(page, "Label", "failure")
    page.get_by_role("button", name="Save label").click()  # failure needs no confirmation; export warns
    wait_until(lambda: app.store.get_run(rid).label == "failure", what="the failure label")
    with page.expect_download() as dl:
        page.get_by_role("button", name="Download export").click()
    assert dl.value.suggested_filename == f"{rid}.csv.zip"
    with zipfile.ZipFile(io.BytesIO(Path(dl.value.path()).read_bytes())) as z:
        assert sorted(z.namelist()) == [f"{rid}.csv", f"{rid}.csv.json"]
        texts = {n: z.read(n).decode() for n in z.namelist()}
    side = json.loads(texts[f"{rid}.csv.json"])
    assert side["run"]["run_id"] == rid and side["run"]["source_capture"] == "dataset-1_kick_normal_001.bvh"
    for name, text in texts.items():
        for folder in (str(MOCAP.resolve()), str(env["store"]), str(Path.home())):
            assert folder not in text, f"{name} names the server folder {folder}"

    def strings(v):
        if isinstance(v, dict):
            for x in v.values():
                yield from strings(x)
        elif isinstance(v, list):
            for x in v:
                yield from strings(x)
        elif isinstance(v, str):
            yield v

    assert not [s for s in strings(side) if os.path.isabs(s)]
    page.get_by_text("Warning").first.wait_for()  # a warning, not an error
    assert "labelled **failure**" in app.messages.content and "Error" not in app.messages.content


def test_notifications_show_plain_text_inside_the_window(env):
    """Issue 23, 8: the export warnings' pop-ups (the tests before) show no markdown marks and fit the window: a tab
    keeps its latest warnings only (each stays until closed), so their stack does not run out of it either."""
    page = env["page"]
    notes = page.locator("[class*='Notification-root']").filter(has_text="exported")
    notes.first.wait_for()
    from nao_workbench.workbench.app import STICKY_NOTIFICATIONS

    warnings = page.locator("[class*='Notification-root']").filter(has_text="Warning")
    wait_until(lambda: warnings.count() <= STICKY_NOTIFICATIONS, what="older warnings removed")  # no stack off screen
    height = page.viewport_size["height"]
    for k in range(notes.count()):
        text = notes.nth(k).inner_text()
        assert "**" not in text and "`" not in text, text
        box = _settled_box(notes.nth(k))  # a pop-up slides in from below the window: measure it where it stays
        assert box is not None and box["y"] >= 0 and box["y"] + box["height"] <= height, box


def _settled_box(locator, timeout_s: float = 10.0) -> dict | None:
    """The element's bounding box once two reads 0.3 s apart agree (its enter transition done), or the last read."""
    import time

    box, end = locator.bounding_box(), time.monotonic() + timeout_s
    while time.monotonic() < end:
        time.sleep(0.3)
        again = locator.bounding_box()
        if again == box:
            return box
        box = again
    return box


def test_the_export_box_forgets_its_warning_once_the_run_is_relabelled(env):
    """Issue 23, 2: the Export box's "labelled failure" (the download before) goes once the run is relabelled."""
    page, app = env["page"], env["app"]
    rid = app.results.run.value
    wait_until(lambda: _shows(page, "labelled failure"), what="the Export box's warning")
    choose(page, "Label", "unlabelled")
    wait_until(lambda: app.results.label.value == "unlabelled", what="the label widget")
    page.get_by_role("button", name="Save label").click()
    wait_until(lambda: app.store.get_run(rid).label is None, what="the label to be stored")
    wait_until(lambda: not _shows(page, "labelled failure"), what="the Export box to forget the old label")


def test_the_command_line_of_a_run_repeats_it(env, tmp_path):
    page, app = env["page"], env["app"]
    rid = app.results.run.value
    rec = app.store.get_run(rid)
    cmd = app.results.command.value
    assert cmd.startswith("nao-workbench optimize ") and "--budget 16" in cmd and "--popsize 8" in cmd
    wait_until(lambda: field(page, "CLI command").input_value() == cmd, what="the page to show the command")
    args = shlex.split(cmd)[1:] + ["--store", str(tmp_path / "store"), "--json"]
    out = subprocess.run(
        [sys.executable, "-m", "nao_workbench.workbench.cli", *args],
        capture_output=True,
        text=True,
        timeout=STATE_S,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout)
    assert res["evals"] == rec.evaluations
    assert res["best_error"] == pytest.approx(rec.best_error, rel=1e-9), "the command did not repeat the run"


def test_summary_and_run_browser_fit_the_panel(env):
    """Issue 23, 10 and 11: at 1600 x 1000 the Summary's columns (success test, not fallen, success by a person
    first) are inside the panel with no horizontal scrolling, and the run browser's text is 12 px, not 9-10;
    screenshot ``results-table``."""
    page = env["page"]
    page.set_viewport_size({"width": 1600, "height": 1000})
    try:
        tab(page, "Results")
        table = page.locator("table").filter(has_text="success test").first
        table.scroll_into_view_if_needed()
        fit = page.evaluate(
            """(t) => {
          const box = t.parentElement.getBoundingClientRect();
          return {scroll: t.parentElement.scrollWidth, width: t.parentElement.clientWidth, right: box.right,
                  heads: [...t.querySelectorAll('th')].map(h => [h.innerText, h.getBoundingClientRect().right])};
        }""",
            table.element_handle(),
        )
        assert fit["scroll"] <= fit["width"] + 1, f"the Summary scrolls: {fit['scroll']} px in {fit['width']} px"
        for text, right in fit["heads"]:
            assert right <= fit["right"] + 1, (
                f"column {text!r} ends at {right:.0f} px, the panel at {fit['right']:.0f} px"
            )
        runs = page.locator("table").filter(has_text="best err").first
        size = runs.evaluate("t => parseFloat(getComputedStyle(t.querySelector('td')).fontSize)")
        assert size >= 12, f"the run browser's font is {size} px"
        runs_fit = runs.evaluate("t => [t.parentElement.scrollWidth, t.parentElement.clientWidth]")
        assert runs_fit[0] <= runs_fit[1] + 1, f"the run browser scrolls: {runs_fit}"
        runs.scroll_into_view_if_needed()
        screenshot(page, "results-table")
    finally:
        page.set_viewport_size({"width": 1280, "height": 860})


UPLOT_JS = """(uuid) => {
  const c = window.__viserTestpoints?.uplots?.[uuid]?.chart;
  if (!c) return null;
  return {labels: c.series.map(s => s.label), splits: (c.axes[1]._splits || []).length,
          legend: c.root.querySelector('.u-legend')?.innerText || '',
          bbox: [c.bbox.left, c.bbox.top, c.bbox.width, c.bbox.height].map(v => v / devicePixelRatio)};
}"""


def test_overlaid_learning_curves_are_drawn_as_they_are(env):
    """Issue 23, 4: the short kick run (2 generations) and a run of one generation (50 evaluations, 1.44, fell)
    overlaid: one legend entry per run (no empty "#3" slots), the lone generation a point (not a line diving
    below the axis), a y axis ticked at a few values (not a barcode)."""
    from PIL import Image

    from nao_workbench.optim.run import GenerationReport
    from nao_workbench.workbench.panels.results import OVERLAY_COLOURS

    page, app = env["page"], env["app"]
    st, r = app.store, app.results
    kick = r.run.value
    one = st.create_run(st.load_motion(kick, "source"), st.get_run(kick).config)
    st.add_generation(one, GenerationReport(1, 50, 1.44, 2.1, 2.0, 1.2, 0.24, True, 1.0, 1.0, 1.44))
    app.state.runs_changed()
    tab(page, "Results")
    page.get_by_role("button", name="Clear overlay").click()
    wait_until(lambda: not r.overlay, what="the overlay cleared")
    for rid in (kick, one):
        choose(page, "Run", rid)
        wait_until(lambda rid=rid: app.state.selected_run == rid, what=f"run {rid} selected")
        page.get_by_role("button", name="Overlay learning curve").click()
        wait_until(lambda rid=rid: rid in r.overlay, what=f"run {rid} overlaid")
    uuid = r.curves._impl.uuid
    wait_until(
        lambda: (page.evaluate(UPLOT_JS, uuid) or {}).get("labels") == ["evaluations", kick, one],
        what="the page's plot to hold one series per overlaid run",
    )
    chart = page.evaluate(UPLOT_JS, uuid)
    assert "#" not in chart["legend"], chart["legend"]
    assert chart["splits"] <= 8, f"{chart['splits']} y ticks"
    canvas = page.locator(".uplot-container").filter(has_text="Learning curves").first.locator("canvas").first
    canvas.scroll_into_view_if_needed()
    path = ARTIFACTS_DIR / "learning-curves.png"
    path.parent.mkdir(exist_ok=True)
    left, top, width, height = (int(round(v)) for v in chart["bbox"])
    colour = np.array([int(OVERLAY_COLOURS[1][k : k + 2], 16) for k in (1, 3, 5)])
    seen: list[tuple[np.ndarray, np.ndarray]] = []

    def drawn() -> bool:  # a loaded page may draw the plot late: screenshot until it shows the run (or time out)
        page.evaluate(FRAMES_JS)
        canvas.screenshot(path=str(path))
        img = np.asarray(Image.open(path).convert("RGB")).astype(int)[
            top : top + height + 1, left : left + width + 1
        ]  # the plot area
        seen.append(np.nonzero(np.abs(img - colour).sum(axis=2) < 60))
        # drawn, and settled: the same pixels in two screenshots in a row (a loaded machine caught one frame of the
        # plot mid-update in a full run, with the run's colour spanning 139 x 91 px, and the next passed)
        return len(seen[-1][0]) > 10 and len(seen) >= 2 and all(np.array_equal(a, b) for a, b in zip(*seen[-2:]))

    wait_until(drawn, what="the one-generation run drawn in the plot, in two screenshots alike")
    ys, xs = seen[-1]
    assert np.ptp(ys) < 30 and np.ptp(xs) < 30, f"the one-generation run spans {np.ptp(xs)} x {np.ptp(ys)} px: a line"


def test_clicking_a_run_row_selects_that_run(env):
    """Issue 23, 11: a click on a row of the run browser selects its run, as a pick in the Run dropdown does
    (the server hears the dropdown's own update; the verdict and the Run dropdown follow); the selected row is
    highlighted, every row shows a pointer, the keys still work after the click; screenshot
    ``run-table-selected-row``."""
    page, app = env["page"], env["app"]
    r = app.results
    tab(page, "Results")
    wait_until(lambda: len(r.rows) >= 2, what="two runs in the run browser (the tests before)")
    for rid in [row.id for row in r.rows if row.id != app.state.selected_run][:1] + [app.state.selected_run]:
        row = page.locator(f"table.nao-runs tr[data-run='{rid}']")
        row.click()
        wait_until(lambda rid=rid: app.state.selected_run == rid and r.run.value == rid, what=f"run {rid} selected")
        wait_until(
            lambda rid=rid: page.get_by_role("combobox", name="Run").input_value() == rid,
            what="the Run dropdown in the page to show it",
        )
        wait_until(lambda rid=rid: _shows(page, f"run {rid} ("), what="its verdict line")
        looks = page.evaluate(
            """() => [...document.querySelectorAll('table.nao-runs tr[data-run]')].map(tr => [
              tr.getAttribute('data-run'), getComputedStyle(tr).backgroundColor, getComputedStyle(tr).cursor])"""
        )
        chosen = [bg for run, bg, _cursor in looks if run == rid]
        others = {bg for run, bg, _cursor in looks if run != rid}
        assert chosen and chosen[0] not in others | {"rgba(0, 0, 0, 0)"}, (
            f"the selected row is not highlighted: {looks}"
        )
        assert {cursor for _run, _bg, cursor in looks} == {"pointer"}, looks
        assert page.evaluate("() => document.activeElement?.getAttribute('role')") != "combobox", (
            "the click left the focus in the Run dropdown (the keys would type into it)"
        )
    page.locator("table.nao-runs").scroll_into_view_if_needed()
    screenshot(page, "run-table-selected-row")
