"""What the success test judges of the capture, on the timeline: which foot is lifted when, flight, the lean.

Pure functions of a :class:`~nao_workbench.sim.motion.Motion` (no server). :func:`capture_phases` reads the
capture's contact schedule (:func:`sim.contacts.contact_schedule`: per foot planted or lifted, flight,
travel) and its torso lean (the angle of the captured torso's up axis from vertical, as
:class:`sim.metrics.ReferenceFeatures` measures ``lean_peak``); :func:`phases_text` says them in words
("R lifted 1.66–3.64 s"); :func:`strip_html` draws them as a strip of rows under the timeline's slider, on
the slider's time axis, with the hold and the first fall marked as on the slider. Times are s from the
first motion frame, the timeline's clock (a segment's own start is 0, as on the slider).

A capture with many phases (CMU 01_01's ten jumps) stays legible: the strip draws every phase (a bar
each), the words list at most :data:`MAX_LISTED` spans per row and abbreviate the rest to a count, the
first and the last.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np

from nao_workbench.sim.contacts import contact_schedule
from nao_workbench.sim.metrics import LEAN_MIN
from nao_workbench.sim.motion import Motion

__all__ = [
    "MAX_LISTED",
    "MAX_LEAN_POINTS",
    "FOOT_NAMES",
    "STRIP_COLOURS",
    "CapturePhases",
    "capture_phases",
    "spans_text",
    "phases_text",
    "strip_html",
]

MAX_LISTED = 3
"""Most spans listed in words per row; more are said as a count, the first and the last."""

MAX_LEAN_POINTS = 400
"""Most points of the lean's outline (a long capture is thinned; the peak is marked on its own)."""

FOOT_NAMES = {"left": "L", "right": "R"}
"""The feet as the joint names abbreviate them (``LHipPitch``)."""

STRIP_COLOURS = {
    "planted": "#dee2e6",
    "lifted": "#1c7ed6",
    "flight": "#f08c00",
    "lean": "#7048e8",
    "hold": "#868e96",
    "fall": "#e03131",
}
"""The strip's colours (lifted as the joint error's blue, hold and fall as on the error plot)."""

Span = tuple[float, float]


@dataclass(frozen=True)
class CapturePhases:
    """The capture's contact schedule and lean on the timeline's clock (s from the first motion frame).

    Attributes:
        duration: the motion's duration, s (its last frame; the hold follows).
        lifts: per foot (``"left"``, ``"right"``), its lifted (start, end) spans, s; planted otherwise. Empty
            without a source skeleton (no schedule).
        flight: spans with both feet off the floor and the body in free fall, s.
        travel: the hip centre's net horizontal travel, m; steps: feet set down elsewhere.
        walks: the capture walks (:attr:`sim.contacts.ContactSchedule.walks`).
        lean: the captured torso's lean per motion frame, rad (None: no captured torso).
        fps: frame rate, Hz.
    """

    duration: float
    lifts: dict[str, tuple[Span, ...]]
    flight: tuple[Span, ...]
    travel: float
    steps: int
    walks: bool
    lean: np.ndarray | None
    fps: float

    @property
    def has_schedule(self) -> bool:
        """A contact schedule was computed (the motion has its source skeleton)."""
        return bool(self.lifts)

    @property
    def lean_peak(self) -> tuple[float, float] | None:
        """(peak lean, rad; its time, s), or None without a captured torso."""
        if self.lean is None or not len(self.lean):
            return None
        i = int(np.argmax(self.lean))
        return float(self.lean[i]), i / self.fps


def capture_phases(motion: Motion) -> CapturePhases:
    """The contact schedule (:func:`sim.contacts.contact_schedule`) and lean of ``motion``'s capture."""
    lean = None
    if motion.torso is not None:
        t = np.asarray(motion.torso, dtype=float)
        lean = np.arccos(np.clip(np.cos(t[:, 0]) * np.cos(t[:, 1]), -1.0, 1.0))
    if motion.skeleton is None:
        return CapturePhases(motion.duration, {}, (), 0.0, 0, False, lean, float(motion.fps))
    s = contact_schedule(motion.skeleton, motion.fps)
    return CapturePhases(
        duration=motion.duration,
        lifts={side: tuple((p.start, p.end) for p in phases) for side, phases in s.lifts.items()},
        flight=tuple((p.start, p.end) for p in s.flight),
        travel=s.travel,
        steps=s.steps,
        walks=s.walks,
        lean=lean,
        fps=s.fps,
    )


def _span(a: float, b: float) -> str:
    return f"{a:.2f}–{b:.2f}"


def spans_text(spans: tuple[Span, ...] | list[Span], limit: int = MAX_LISTED) -> str:
    """Spans in words, s: ``"1.66–3.64 s"``, ``"0.42–0.80, 1.30–1.72 s"``; more than ``limit`` as
    ``"10×: 1.86–2.26 … 21.90–22.32 s"`` (the count, the first and the last)."""
    if not spans:
        return ""
    if len(spans) <= limit:
        return ", ".join(_span(a, b) for a, b in spans) + " s"
    return f"{len(spans)}×: {_span(*spans[0])} … {_span(*spans[-1])} s"


def phases_text(p: CapturePhases) -> list[str]:
    """The phases in words, one item per row of the strip: each foot, the flight, the travel, the lean peak."""
    out = []
    if p.has_schedule:
        for side in ("left", "right"):
            spans = p.lifts.get(side, ())
            name = FOOT_NAMES[side]
            out.append(f"{name} lifted {spans_text(spans)}" if spans else f"{name} planted throughout")
        out.append(f"flight {spans_text(p.flight)}" if p.flight else "no flight")
        if p.walks:
            out.append(f"travels {p.travel:.2f} m in {p.steps} steps")
    else:
        out.append("no contact schedule (the motion has no source skeleton)")
    peak = p.lean_peak
    if peak is not None:
        out.append(f"lean peak {math.degrees(peak[0]):.0f}° at {peak[1]:.2f} s")
    return out


def _pct(t: float, end: float) -> float:
    return 100.0 * min(max(t / end, 0.0), 1.0)


def _bar(a: float, b: float, end: float, colour: str, title: str) -> str:
    left, right = _pct(a, end), _pct(b, end)
    return (
        f'<div title="{html.escape(title)}" style="position:absolute;top:0;bottom:0;left:{left:.3f}%;'
        f'width:max({right - left:.3f}%,2px);background:{colour};border-radius:2px"></div>'
    )


def _line(t: float, end: float, colour: str, title: str, *, dashed: bool = False) -> str:
    style = f"border-left:{2 if not dashed else 1}px {'dashed' if dashed else 'solid'} {colour}"
    return (
        f'<div title="{html.escape(title)}" style="position:absolute;top:-2px;bottom:-2px;left:{_pct(t, end):.3f}%;'
        f'{style}"></div>'
    )


def _row(name: str, inner: str, title: str, marks: str) -> str:
    """One row: its name where the slider's label is (viser's label column in a folder of depth 1, the Timeline's),
    its track under the slider's track, the width of the slider's number box left free."""
    return (
        '<div style="display:flex;align-items:center;margin-bottom:3px">'
        '<div style="width:calc(7.25em - 0.6375em);flex-shrink:0;padding-right:var(--mantine-spacing-xs);'
        f'box-sizing:border-box"><span style="font-size:0.75rem;color:#495057">{html.escape(name)}</span></div>'
        f'<div data-row="{html.escape(name)}" title="{html.escape(title)}" style="position:relative;flex-grow:1;'
        "margin-inline:0.25rem;"  # the slider's track sits this far inside its root
        f"height:12px;background:{STRIP_COLOURS['planted'] if name.endswith('foot') else '#f1f3f5'};"
        f'border-radius:2px">{inner}{marks}</div>'
        '<div style="width:calc(3rem + var(--mantine-spacing-xs));flex-shrink:0"></div>'
        "</div>"
    )


def strip_html(p: CapturePhases, end: float, *, hold: float | None = None, fall: float | None = None) -> str:
    """The strip under the timeline's slider (0 to ``end`` s, the slider's range): a row per foot (lifted
    bars on the planted grey), the flight, the lean over time with its peak, the hold's start (dashed) and
    the first fall (red) across every row, and the phases in words below (:func:`phases_text`)."""
    end = max(float(end), 1e-6)
    marks = ""
    if hold is not None and hold < end:
        marks += _line(hold, end, STRIP_COLOURS["hold"], f"hold from {hold:.2f} s", dashed=True)
    if fall is not None:
        marks += _line(fall, end, STRIP_COLOURS["fall"], f"first fall frame at {fall:.2f} s")
    words = phases_text(p)
    rows = []
    if p.has_schedule:
        for side, text in zip(("left", "right"), words[:2], strict=True):
            bars = "".join(
                _bar(a, b, end, STRIP_COLOURS["lifted"], f"{FOOT_NAMES[side]} lifted {_span(a, b)} s")
                for a, b in p.lifts.get(side, ())
            )
            rows.append(_row(f"{FOOT_NAMES[side]} foot", bars, text, marks))
        if p.flight:
            bars = "".join(_bar(a, b, end, STRIP_COLOURS["flight"], f"flight {_span(a, b)} s") for a, b in p.flight)
            rows.append(_row("flight", bars, words[2], marks))
    peak = p.lean_peak
    if p.lean is not None and peak is not None:
        top = max(peak[0], LEAN_MIN)  # a lean too small to keep stays small on the strip
        every = max(1, math.ceil(len(p.lean) / MAX_LEAN_POINTS))
        t = np.arange(len(p.lean))[::every] / p.fps
        pts = " ".join(f"{x:.3f},{top - y:.4f}" for x, y in zip(t, p.lean[::every]))
        svg = (
            f'<svg viewBox="0 0 {end:.4f} {top:.4f}" preserveAspectRatio="none" '
            'style="position:absolute;inset:0;width:100%;height:100%;overflow:visible">'
            f'<polygon points="0,{top:.4f} {pts} {t[-1]:.3f},{top:.4f}" fill="{STRIP_COLOURS["lean"]}" '
            'fill-opacity="0.35" stroke="none"/>'
            "</svg>"
        )
        tick = _line(peak[1], end, STRIP_COLOURS["lean"], words[-1])
        rows.append(_row("lean", svg + tick, words[-1], marks))
    legend = " · ".join(html.escape(w) for w in words)
    return (
        '<div data-strip="capture phases" style="padding:0 var(--mantine-spacing-xs) 0.5em">'
        + "".join(rows)
        + f'<div style="font-size:0.75rem;line-height:1.35;color:#343a40;margin-top:2px">captured: {legend}</div>'
        "</div>"
    )
