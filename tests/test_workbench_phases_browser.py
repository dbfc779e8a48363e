"""The capture's phases on the timeline and what a result kept, in headless Chromium (issue 23, "Also").

One server + one page on the default demo (the leg lift: the right foot lifted 1.66-3.64 s, no flight): the
strip under the time slider names and draws the lifted phase where the slider has that time, beside the
hold and fall; a real short run's verdict in Results lists what it kept of the capture and what not, in
words; CMU 01_01's ten jumps stay legible (a bar each, the words in short). Screenshots ``timeline-phases``,
``verdict-kept`` and ``timeline-phases-jumps``. No test asserts a time (see :mod:`browser_support`).
"""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser

playwright_sync = pytest.importorskip("playwright.sync_api")

from browser_support import CHROMIUM, STATE_S, browser_session, choose, screenshot, tab, wait_until  # noqa: E402
from conftest import MOCAP  # noqa: E402

from nao_workbench.workbench.capture_phases import phases_text  # noqa: E402
from nao_workbench.workbench.verdict import kept_items  # noqa: E402

if CHROMIUM is None:
    pytest.skip("Debian chromium not installed (apt-get install -y chromium)", allow_module_level=True)


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    with browser_session(tmp_path_factory.mktemp("store"), captures_dir=MOCAP, viewport=(1600, 1000)) as env:
        env["page"].get_by_role("button", name="Play").wait_for()
        wait_until(lambda: env["app"].player.track is not None, what="the first demo to load")
        yield env


VISIBLE_TEXT_JS = """() => {
  const c = document.body.cloneNode(true);
  c.querySelectorAll('[class*="Notification"], canvas, script').forEach(e => e.remove());
  return c.textContent.replace(/\\s+/g, ' ');
}"""
"""The page's text outside the notification pop-ups (the panels, the message line)."""


def _text(page) -> str:
    return page.evaluate(VISIBLE_TEXT_JS)


GEOMETRY_JS = """() => {
  const slider = document.querySelector('.mantine-Slider-track');
  const row = document.querySelector('[data-strip] [data-row="R foot"]');
  if (!slider || !row) return null;
  const bars = [...row.children].filter(e => e.title && e.title.startsWith('R lifted')).map(e => {
    const b = e.getBoundingClientRect(); return [b.left, b.right, b.top, b.bottom];
  });
  const s = slider.getBoundingClientRect(), r = row.getBoundingClientRect();
  return {slider: [s.left, s.right, s.bottom], row: [r.left, r.right, r.top], bars,
          font: parseFloat(getComputedStyle(row.parentElement.firstElementChild.firstElementChild).fontSize)};
}"""
"""Where the time slider's track, the strip's right-foot row and its lifted bars lie on the page, px."""


def test_the_timeline_shows_the_captured_lifted_phase_beside_hold_and_fall(env):
    page, app = env["page"], env["app"]
    motion = app.state.motion
    assert motion is not None and motion.name == "demo:leg_lift", motion.name
    cp = app.timeline.capture_phases()
    (lift,) = cp.lifts["right"]  # the premise: the demo lifts its right foot once, the left stays planted
    words = phases_text(cp)
    assert f"R lifted {lift[0]:.2f}–{lift[1]:.2f} s" in words and "L planted throughout" in words
    for w in words:
        wait_until(lambda w=w: w in _text(page), what=f"the timeline to say {w!r}")
    wait_until(lambda: page.evaluate(GEOMETRY_JS) is not None, what="the strip under the slider")
    g = page.evaluate(GEOMETRY_JS)
    (left, right, _top, _bottom), end = g["bars"][0], app.timeline.time.max
    s_left, s_right, s_bottom = g["slider"]
    width = s_right - s_left
    # the strip's time axis is the slider's (its ends within 1.5 px), the bar where the slider has the phase's times
    assert abs(g["row"][0] - s_left) < 1.5 and abs(g["row"][1] - s_right) < 1.5, g
    assert abs(left - (s_left + lift[0] / end * width)) < 3, (g, lift, end)
    assert abs(right - (s_left + lift[1] / end * width)) < 3, (g, lift, end)
    assert 0 < g["row"][2] - s_bottom < 120, "the strip is not under the slider"
    assert g["font"] >= 11, f"the strip's row names are {g['font']} px"
    # the hold and the first fall of the shown replay are marked on the strip too, as on the slider
    ph = app.timeline.phases
    hold = page.locator(f"[data-row='R foot'] [title='hold from {ph.motion_end:.2f} s']")
    assert hold.count() == 1
    if ph.fall is not None:
        assert page.locator(f"[data-row='R foot'] [title='first fall frame at {ph.fall:.2f} s']").count() == 1
    app.player.seek(int(round((lift[0] + lift[1]) / 2 * motion.fps)))  # the foot up, for the screenshot
    wait_until(lambda: abs(app.timeline.time.value - app.player.time) < 1e-6, what="the slider at the lift")
    screenshot(page, "timeline-phases")


def test_a_results_verdict_lists_what_was_kept_and_what_not(env):
    page, app = env["page"], env["app"]
    o = app.optimize
    o.popsize.value, o.num_params.value, o.budget.value = 8, 4, 16
    tab(page, "Optimize")
    page.get_by_role("button", name="Start").click()
    wait_until(lambda: o.running, what="the run to start")
    assert o.wait(STATE_S) and not o.running, "the 16-evaluation run did not end"
    rec = app.store.list_runs()[0]
    assert rec.status == "finished" and rec.assessment is not None
    kept, lost = kept_items(rec.assessment)
    assert any(k.startswith("RHipPitch range") for k in kept + lost), (kept, lost)  # the leg lift's hip is judged
    tab(page, "Results")
    wait_until(lambda: app.results.run.value == rec.id, what="the run to be selected")
    for item in kept:
        wait_until(lambda item=item: f"kept: {item}" in _text(page) or f", {item}" in _text(page), what=repr(item))
    for item in lost:
        wait_until(lambda item=item: item in _text(page), what=f"the lost {item!r}")
    assert ("not kept: " in _text(page)) == bool(lost)
    page.get_by_text("of the captured motion").first.scroll_into_view_if_needed()
    screenshot(page, "verdict-kept")


FLIGHT_BARS_JS = """() => [...document.querySelectorAll('[data-strip] [data-row="flight"] > div')]
  .filter(e => e.title.startsWith('flight')).map(e => { const b = e.getBoundingClientRect(); return [b.left, b.right]; })"""


def test_ten_jumps_stay_legible_on_the_timeline(env, mocap_dir):
    """CMU 01_01 (ten jumps, 22.9 s): ten flight bars side by side, none on another, and the words in short."""
    page, app = env["page"], env["app"]
    tab(page, "Motion")
    choose(page, "Capture", "captures: cmu/01_01.bvh")
    page.get_by_role("button", name="Load motion").click()
    wait_until(
        lambda: app.state.motion is not None and app.state.motion.name.startswith("01_01"), what="CMU 01_01 to load"
    )
    cp = app.timeline.capture_phases()
    assert len(cp.flight) == 10, cp.flight
    wait_until(lambda: "flight 10×: " in _text(page), what="the ten flights said in short")
    wait_until(lambda: len(page.evaluate(FLIGHT_BARS_JS)) == 10, what="ten flight bars")
    bars = page.evaluate(FLIGHT_BARS_JS)
    assert all(b[0] >= a[1] - 0.5 and b[1] - b[0] >= 2 for a, b in zip(bars, bars[1:])), bars
    page.locator("[data-strip]").first.scroll_into_view_if_needed()
    screenshot(page, "timeline-phases-jumps")
