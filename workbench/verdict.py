"""A stored run's automatic verdicts in words, where they are shown (Results, a replay's message, exports).

Pure functions of a :class:`~nao_workbench.optim.store.RunRecord` (no server): the success test's reasons
are said beside its yes/no, the kept ratio reads as what it is (the run's joint error over standing
still's: lower is closer to the capture), a fallen run is said to fall wherever its numbers are shown,
and an export of a run that falls or fails in simulation says so, whatever its label. :func:`kept_items`
lists, from the stored assessment alone, what of the captured motion a replay kept and what it did not, in the
success test's own terms (:func:`optim.success.checks`: every leg joint's range, each lift and planted foot, the lean,
torso error and MPJPE, each flight, a walk). :func:`feasibility_text` says, for a loaded motion, what the robot cannot
do of it before any run (:func:`sim.contacts.motion_feasibility`: flight, a walk, a spin, joint limits).
"""

from __future__ import annotations

import math
from typing import Any

from nao_workbench.optim.store import RunRecord
from nao_workbench.optim.success import SuccessCriteria, checks
from nao_workbench.sim.contacts import motion_feasibility
from nao_workbench.sim.motion import Motion

__all__ = [
    "success_reasons",
    "fall_time",
    "verdict_summary",
    "verdict_line",
    "export_warnings",
    "kept_items",
    "kept_text",
    "feasibility_text",
    "MAX_KEPT_RATIO",
    "MAX_FLIGHTS_LISTED",
]

MAX_KEPT_RATIO = 0.35
"""The success test's bound on the kept ratio (:class:`optim.success.SuccessCriteria`'s ``max_kept_ratio``)."""

MAX_FLIGHTS_LISTED = 3
"""Most flights named one by one in :func:`kept_items`; more are said as a count, the first and the last."""


def _result(rec: RunRecord) -> dict[str, Any]:
    v = ((rec.assessment or {}).get("verdicts") or {}).get("result") or {}
    return v if isinstance(v, dict) else {}


def _bound(rec: RunRecord) -> float:
    crit = (rec.assessment or {}).get("criteria") or {}
    b = crit.get("max_kept_ratio") if isinstance(crit, dict) else None
    return float(b) if isinstance(b, (int, float)) else MAX_KEPT_RATIO


def success_reasons(rec: RunRecord) -> list[str]:
    """Why the success test fails (the store's reasons; empty when it passes or was not run)."""
    return [str(r) for r in (_result(rec).get("reasons") or [])]


def fall_time(rec: RunRecord) -> float | None:
    """s into the motion of the result's first fall frame (None: it does not fall, or the time is not stored)."""
    t = _result(rec).get("fall_time")
    return float(t) if isinstance(t, (int, float)) and math.isfinite(t) else None


def _falls(rec: RunRecord) -> str | None:
    """How the result falls, in words (None: it stays up, or it is not known)."""
    if rec.fallen:
        t = fall_time(rec)
        if t is None:
            return "falls in simulation"
        return "falls in simulation during the settle" if t <= 0 else f"falls in simulation at {t:.2f} s"
    if rec.fallen_extended:
        return "falls in simulation within 2 s after the hold"
    return None


def _kept(rec: RunRecord) -> str:
    """The kept ratio as what it is: joint error over standing still's, lower is closer to the capture."""
    if rec.kept_ratio is None or not math.isfinite(rec.kept_ratio):
        return "error ratio –"
    b = _bound(rec)
    ok = rec.kept_ratio <= b
    text = f"error ratio {rec.kept_ratio:.2f} of standing still's (≤ {b:g} needed, lower is closer to the capture)"
    if rec.fallen:
        return text + ", moot: it falls"
    return text + ("" if ok else ", too far from the capture")


def verdict_summary(rec: RunRecord) -> str:
    """One plain-text line: the success test with its reasons, the fall, the error ratio, a closed loop."""
    if rec.success is None:
        test = "success test not run"
    elif rec.success:
        test = "passes the success test"
    else:
        why = success_reasons(rec)
        test = "fails the success test" + (f": {'; '.join(why)}" if why else "")
    parts = [test, _falls(rec) or ("stays up" if rec.fallen is False else "fall not known"), _kept(rec)]
    if rec.margin_share is not None and not any(r.startswith("passes in") for r in success_reasons(rec)):
        parts.append(
            f"passes in {100 * rec.margin_share:.0f}% of {rec.margin_replays} perturbed replays (≥ 96% needed)"
        )
    if getattr(rec.config, "feedback", "off") != "off":  # a closed-loop result: the angles alone are not the motion
        parts.append("closed loop: plays with its balance feedback (exports carry the law)")
    return " · ".join(parts)


def _number(d: dict[str, Any], key: str, default: float) -> float:
    v = d.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else default


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _flights(spans: list[tuple[float, float]], why: str) -> str:
    """Flights in words: each named up to :data:`MAX_FLIGHTS_LISTED`, more as a count with the first and last."""
    if len(spans) <= MAX_FLIGHTS_LISTED:
        return ", ".join(f"flight {a:.2f}-{b:.2f} s" for a, b in spans) + f" ({why})"
    return f"{len(spans)} flights, {spans[0][0]:.2f}-{spans[0][1]:.2f} s to {spans[-1][0]:.2f}-{spans[-1][1]:.2f} s ({why})"


def _item(c: dict[str, Any]) -> str:
    """One check of the success test in words, its figure and (when not kept) its bound."""
    key, label, value, bound = str(c.get("key", "")), str(c.get("label", "")), c.get("value"), c.get("bound")
    v = float(value) if isinstance(value, (int, float)) else math.nan
    b = float(bound) if isinstance(bound, (int, float)) else math.nan
    kept = bool(c.get("kept"))
    family = key.split(":")[0]
    if family in ("planted", "slide"):
        return f"{label} {1000 * max(v, 0.0):.0f} mm" + ("" if kept else f" (> {1000 * b:.0f} mm)")
    if family == "torso_error":
        return f"{label} {v:.3f} rad²" + ("" if kept else f" (> {b:g} rad²)")
    if family == "mpjpe":
        return f"{label} {v:.0f} mm" + ("" if kept else f" (> {b:g} mm)")
    return f"{label} {_pct(v)}" + ("" if kept else f" (< {_pct(b)})")


def kept_items(assessment: dict[str, Any] | None, name: str = "result") -> tuple[list[str], list[str]]:
    """(what replay ``name`` kept of the captured motion, what it did not), in words, from a stored assessment
    (:meth:`optim.success.Assessment.as_dict`, e.g. ``RunRecord.assessment``).

    The items are the success test's own (:func:`optim.success.checks`, the rules written once; the stored ``checks``
    of the verdict, or the same rules applied to its stored figures for an assessment stored before them), the motion
    items only: every captured leg joint's range (``"RHipPitch range 97 %"``), each judged lift of a foot, each planted
    phase (its rise and slide, mm), the lean, torso error and MPJPE, every captured flight (kept when at least half of it
    has neither sole loaded; more than :data:`MAX_FLIGHTS_LISTED` are said as a count) and a walk (never kept from a
    standing start). Times are s from the first motion frame (the timeline's). Both lists are empty without an
    assessment or without the verdict ``name``.
    """
    a = assessment or {}
    ref = a.get("reference") or {}
    v = (a.get("verdicts") or {}).get(name) or {}
    if not isinstance(ref, dict) or not isinstance(v, dict) or not isinstance(v.get("features"), dict):
        return [], []
    stored = v.get("checks")
    items = (
        [c for c in stored if isinstance(c, dict)]
        if isinstance(stored, list) and stored
        else [c.as_dict() for c in checks(v, ref, {**SuccessCriteria().as_dict(), **(a.get("criteria") or {})})]
    )
    kept: list[str] = []
    lost: list[str] = []
    flights: dict[bool, list[tuple[float, float]]] = {True: [], False: []}
    walk = ""
    for c in items:
        if c.get("kind") != "motion":
            continue
        key = str(c.get("key", ""))
        if key.startswith("flight:"):
            span = str(c.get("label", "")).removeprefix("flight ").removesuffix(" s").split("-")
            flights[bool(c.get("kept"))].append((float(span[0]), float(span[1])))
        elif key == "walk":
            ctc = ref.get("contacts") or {}
            walk = f"the walk ({_number(ctc, 'travel', 0.0):.2f} m in {ctc.get('steps', 0)} steps; a replay stays in place)"
        else:
            (kept if c.get("kept") else lost).append(_item(c))
    if flights[True]:
        kept.append(_flights(flights[True], "feet off the floor"))
    if flights[False]:
        lost.append(_flights(flights[False], "feet stayed on the floor"))
    if walk:
        lost.append(walk)
    return kept, lost


def kept_text(assessment: dict[str, Any] | None, name: str = "result", *, fallen: bool | None = None) -> str:
    """:func:`kept_items` in one line: ``"kept: RHipPitch range 97 %, swing lift 88 %; not kept: flight
    1.43-1.90 s (feet stayed on the floor)"``; ``fallen``: the replay falls, so what it kept is moot.
    Empty when nothing is judged."""
    kept, lost = kept_items(assessment, name)
    if not kept and not lost:
        return ""
    parts = [f"kept: {', '.join(kept)}"] if kept else []
    parts += [f"not kept: {', '.join(lost)}"] if lost else []
    text = "; ".join(parts)
    return text + ("; moot: it falls" if fallen else "")


def verdict_line(rec: RunRecord) -> str:
    """The Results tab's line (markdown): the person's label beside the automatic verdict, explained, and what of
    the captured motion the result kept and did not (:func:`kept_text`)."""
    line = f"run `{rec.id}` ({rec.status}) — label **{rec.label or 'unlabelled'}**  \nautomatic: {verdict_summary(rec)}"
    kept = kept_text(rec.assessment, fallen=bool(rec.fallen))
    return line + (f"  \nof the captured motion, {kept}" if kept else "")


def export_warnings(rec: RunRecord) -> list[str]:
    """What an export of ``rec`` must say of its verdicts, whatever its label: it falls, or fails the success test."""
    out = []
    falls = _falls(rec)
    if falls is not None:
        out.append(f"this motion already {falls}: expect it to fall on the robot too")
    if rec.success is False:
        why = [r for r in success_reasons(rec) if not r.startswith("falls")]
        out.append("it fails the automatic success test" + (f" ({'; '.join(why)})" if why else ""))
    return out


def feasibility_text(motion: Motion) -> str:
    """Markdown lines on what the robot cannot do of ``motion`` and the longest segment it can
    (:func:`sim.contacts.motion_feasibility`, which the command line's notes before a search say too; here the segment
    as Segment start / end values); "" when it can do all."""
    f = motion_feasibility(motion)
    out = [f"**⚠ the robot cannot reproduce this:** {p}" for p in f.problems]
    if f.segment is not None:
        out.append(f"feasible segment: Segment start {f.segment[0]:.2f} s, Segment end {f.segment[1]:.2f} s")
    if f.never_plain:
        out.append("the success test says so in its reasons; such a result is never a plain success")
    return "  \n".join(out)
