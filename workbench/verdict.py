"""A stored run's automatic verdicts in words, where they are shown (Results, a replay's message, exports).

Pure functions of a :class:`~nao_workbench.optim.store.RunRecord` (no server): the success test's reasons
are said beside its yes/no, the kept ratio reads as what it is (the run's joint error over standing
still's: lower is closer to the capture), a fallen run is said to fall wherever its numbers are shown,
and an export of a run that falls or fails in simulation says so, whatever its label. :func:`kept_items`
lists, from the stored assessment alone, what of the captured motion a replay kept and what it did not, in the
success test's own terms (the moving leg's ranges, the swing lift, the lean, each flight, a walk).
"""

from __future__ import annotations

import math
from typing import Any

from nao_workbench.optim.store import RunRecord
from nao_workbench.optim.success import LEAN_MOTION, SWING_CRITERION_MIN, SuccessCriteria

__all__ = [
    "success_reasons",
    "fall_time",
    "verdict_summary",
    "verdict_line",
    "export_warnings",
    "kept_items",
    "kept_text",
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
    """One plain-text line: the success test with its reasons, the fall, the error ratio."""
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


def kept_items(assessment: dict[str, Any] | None, name: str = "result") -> tuple[list[str], list[str]]:
    """(what replay ``name`` kept of the captured motion, what it did not), in words, from a stored assessment
    (:meth:`optim.success.Assessment.as_dict`, e.g. ``RunRecord.assessment``).

    The items are what the success test judges (:func:`optim.success.judge`), each against its threshold:
    the moving leg's hip pitch, hip roll and knee ranges that move in the capture (``"RHipPitch range 97 %"``),
    the swing lift (when the capture lifts 8 cm or more), the lean (a motion without a moving leg that leans
    15 deg or more), every captured flight (kept when at least half of it has neither sole loaded) and a walk
    (never kept from a standing start). Times are s from the first motion frame (the timeline's). Both lists
    are empty without an assessment or without the verdict ``name``.
    """
    a = assessment or {}
    ref = a.get("reference") or {}
    v = (a.get("verdicts") or {}).get(name) or {}
    f = v.get("features") if isinstance(v, dict) else None
    if not isinstance(ref, dict) or not isinstance(f, dict):
        return [], []
    crit = {**SuccessCriteria().as_dict(), **(a.get("criteria") or {})}
    kept: list[str] = []
    lost: list[str] = []

    def judged(text: str, ratio: float, bound: float) -> None:
        (kept if ratio >= bound else lost).append(
            f"{text} {_pct(ratio)}" + ("" if ratio >= bound else f" (< {_pct(bound)})")
        )

    leg = ref.get("moving_leg")
    if leg in ("left", "right"):
        prefix = "L" if leg == "left" else "R"
        ratios = f.get("range_ratio") or {}
        for j in ("HipPitch", "HipRoll", "KneePitch"):
            r = ratios.get(prefix + j)
            if isinstance(r, (int, float)):
                judged(f"{prefix + j} range", float(r), float(crit["min_range_ratio"]))
        if _number(ref, "swing_peak", 0.0) >= SWING_CRITERION_MIN:
            judged("swing lift", _number(f, "swing_ratio", 0.0), float(crit["min_swing_ratio"]))
    elif _number(ref, "lean_peak", 0.0) >= LEAN_MOTION:
        judged("lean", _number(f, "lean_ratio", 0.0), float(crit["min_lean_ratio"]))
    flights = [(float(p[0]), float(p[1])) for p in ref.get("flight") or []]
    airborne = list(f.get("airborne") or [])
    up = [isinstance(x, (int, float)) and x >= 0.5 for x in airborne] + [False] * (len(flights) - len(airborne))
    done = [s for s, ok in zip(flights, up) if ok]
    missed = [s for s, ok in zip(flights, up) if not ok]
    if done:
        kept.append(_flights(done, "feet off the floor"))
    if missed:
        lost.append(_flights(missed, "feet stayed on the floor"))
    if ref.get("walks"):
        c = ref.get("contacts") or {}
        lost.append(
            f"the walk ({_number(c, 'travel', 0.0):.2f} m in {c.get('steps', 0)} steps; a replay stays in place)"
        )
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
