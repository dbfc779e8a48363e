"""The capture's phases on the timeline, without a server (issue 23, "Also"): the demo leg lift's lifted foot and
lean in words and on the strip at the slider's times, many phases abbreviated, a motion without a skeleton."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from nao_workbench.mapping.demo import demo_motion
from nao_workbench.sim.contacts import contact_schedule
from nao_workbench.workbench.capture_phases import (
    MAX_LEAN_POINTS,
    CapturePhases,
    capture_phases,
    phases_text,
    spans_text,
    strip_html,
)


@pytest.fixture(scope="module")
def leg_lift():
    return demo_motion("leg_lift")


def _bars(html_text: str, title_start: str) -> list[tuple[float, float]]:
    """(left %, width %) of the strip's bars whose title starts with ``title_start``."""
    out = []
    for m in re.finditer(r'<div title="([^"]*)" style="[^"]*left:([\d.]+)%;width:max\(([\d.]+)%', html_text):
        if m.group(1).startswith(title_start):
            out.append((float(m.group(2)), float(m.group(3))))
    return out


def test_the_leg_lift_lifts_its_right_foot_and_the_strip_puts_it_at_its_times(leg_lift):
    p = capture_phases(leg_lift)
    s = contact_schedule(leg_lift.skeleton, leg_lift.fps)
    assert p.lifts == {k: tuple((q.start, q.end) for q in v) for k, v in s.lifts.items()}
    ((a, b),) = p.lifts["right"]
    assert not p.lifts["left"] and not p.flight and 1.0 < a < b < leg_lift.duration
    peak, when = p.lean_peak
    t = np.asarray(leg_lift.torso)
    assert peak == pytest.approx(np.arccos(np.cos(t[:, 0]) * np.cos(t[:, 1])).max())  # the verdict's lean_peak
    assert phases_text(p) == [
        "L planted throughout",
        f"R lifted {a:.2f}–{b:.2f} s",
        "no flight",
        f"lean peak {math.degrees(peak):.0f}° at {when:.2f} s",
    ]
    end = leg_lift.duration + 0.5  # the slider's range: motion and hold
    html_text = strip_html(p, end, hold=leg_lift.duration, fall=1.2)
    (bar,) = _bars(html_text, "R lifted")
    assert bar[0] == pytest.approx(100 * a / end, abs=1e-3) and bar[1] == pytest.approx(100 * (b - a) / end, abs=1e-3)
    assert not _bars(html_text, "L lifted") and 'data-row="flight"' not in html_text
    assert html_text.count(f'title="hold from {leg_lift.duration:.2f} s"') == 3  # across the L, R and lean rows
    assert html_text.count('title="first fall frame at 1.20 s"') == 3
    assert f"R lifted {a:.2f}–{b:.2f} s" in html_text
    assert "first fall" not in strip_html(p, end, hold=leg_lift.duration)


def test_many_phases_are_drawn_each_and_said_in_short():
    jumps = tuple((1.0 + 2.0 * k, 1.4 + 2.0 * k) for k in range(10))  # ten jumps, as CMU 01_01's
    lean = np.linspace(0.0, 0.5, 1200)
    p = CapturePhases(24.0, {"left": jumps, "right": jumps}, jumps, 3.1, 21, True, lean, 50.0)
    words = phases_text(p)
    assert words[:4] == [
        "L lifted 10×: 1.00–1.40 … 19.00–19.40 s",
        "R lifted 10×: 1.00–1.40 … 19.00–19.40 s",
        "flight 10×: 1.00–1.40 … 19.00–19.40 s",
        "travels 3.10 m in 21 steps",
    ]
    html_text = strip_html(p, 24.5)
    assert len(_bars(html_text, "flight")) == 10 and len(_bars(html_text, "L lifted")) == 10
    lefts = [x for x, _ in _bars(html_text, "flight")]
    assert all(b - a > 0 for a, b in zip(lefts, lefts[1:]))  # one bar per phase, in order, none on another
    points = re.search(r'<polygon points="([^"]*)"', html_text).group(1).split()
    assert len(points) <= MAX_LEAN_POINTS + 2  # a long capture's lean outline is thinned


def test_spans_text_lists_a_few_and_counts_many():
    assert spans_text(()) == ""
    assert spans_text([(0.42, 1.1)]) == "0.42–1.10 s"
    assert spans_text([(0.4, 0.8), (1.3, 1.72), (2.0, 2.5)]) == "0.40–0.80, 1.30–1.72, 2.00–2.50 s"
    assert spans_text([(0.4, 0.8), (1.3, 1.72), (2.0, 2.5), (3.0, 3.5)]) == "4×: 0.40–0.80 … 3.00–3.50 s"


def test_a_motion_without_skeleton_or_torso_says_so(leg_lift):
    p = capture_phases(replace(leg_lift, skeleton=None))
    assert not p.has_schedule and phases_text(p)[0] == "no contact schedule (the motion has no source skeleton)"
    assert p.lean_peak is not None  # the lean comes from the torso
    bare = capture_phases(replace(leg_lift, skeleton=None, torso=None))
    assert bare.lean_peak is None and phases_text(bare) == [phases_text(p)[0]]
    assert 'data-row="' not in strip_html(bare, 5.5)


def test_cmu_01_01s_ten_jumps_read_in_short(mocap_dir):
    from nao_workbench.mapping.retarget import MappingOptions, map_capture

    m = map_capture(mocap_dir / "cmu/01_01.bvh", options=MappingOptions(sole_parallel=True))
    p = capture_phases(m)
    words = phases_text(p)
    assert len(p.flight) == 10 and words[2].startswith("flight 10×: ") and "travels" in words[3]
    assert len(_bars(strip_html(p, m.duration + 0.5), "flight")) == 10
