"""The automatic success test: the robot stays up *and* still performs the captured motion.

The paper judged its results by eye ("stable and close enough to the original motion"; "a kick
motion should not be stabilized by removing the actual kick"). This module judges a result the way
a person would, against the trivial baselines replayed on the same motion:

* ``stand_still``: the legs (and head) at the stand pose 0 for the whole motion, the arms as captured;
* ``hold_frame0``: every joint at the captured frame 0 for the whole motion;
* ``fit``: the unoptimised least-squares basis fit (the optimiser's start).

A replay **succeeds** when all of :class:`SuccessCriteria` hold (:func:`checks` writes each as a :class:`Check`, the
one rule set that :func:`judge`, the stored verdict and the web app's kept list, :func:`workbench.verdict.kept_items`,
all read):

1. it does not fall during settle, motion, the paper's hold *and* ``extra_hold`` (2 s) more of
   holding the last frame (replayed, never scored: a motion that falls just after the scored hold
   would fall on a real robot too);
2. ``kept_ratio`` = its joint error / the stand-still joint error (same motion, same joints, over
   motion + hold) is at most ``max_kept_ratio``;
3. the motion follows the capture, on either leg and the trunk:

   a. every captured leg joint (hip yaw-pitch, roll, pitch, knee; the sole-parallel ankles are the mapping's, a
      skeleton has no foot orientation) that moves more than 20 deg in the capture keeps ``min_range_ratio`` of its
      range;
   b. each lifted phase of a foot in the capture's contact schedule (:mod:`sim.contacts`, world frame) lifts: the
      replay's sole (lowest corner, world frame, from its qpos) reaches ``min_lift_ratio`` of the height our Nao posed as
      captured lifts it (:func:`sim.metrics.reference_world_qpos`: the robot-scale capture, standing on its support
      foot, its torso at the mapped pelvis orientation, :func:`capture_pelvis`) when that is :data:`LIFT_JUDGED`
      (5 cm) or more;
   c. planted feet stay planted: over each planted phase (trimmed 0.2 s where it borders a lift) the sole rises at
      most ``max_unplanned_lift`` and slides at most ``max_slide`` beyond what the captured pose itself does;
   d. a captured peak torso lean of 10 deg or more keeps ``min_lean_ratio`` of it, whether or not a leg moves;
   e. torso error at most ``max_torso_error`` and MPJPE at most ``max_mpjpe_mm``;
   f. a captured flight phase (both feet off the floor, the body in free fall) is reproduced (at least half of it with
      neither sole loaded; a Nao cannot jump, so a jump is said, "flight 1.88-2.26 s not reproduced", never passed),
      and the capture does not walk (two steps or more and 0.5 m of travel: a replay from a standing start stays in
      place);
4. **a margin**: replayed in ``margin_replays`` (50) perturbed worlds, the same fixed, seeded set for
   every result and baseline (the real-robot sizes of :class:`sim.perturb.PerturbationConfig`:
   friction, link masses, calibration offsets, motor delay, a push, encoder noise; drawn from
   ``margin_seed``, never the seeds a run optimises in), at least ``min_margin_share`` (96 %, 48 of
   50) of the replays pass 1-3 too: evidence that the motion stands 9 times in 10 (a run's baselines are
   replayed there only when they pass 1-3 unperturbed: :func:`assess`'s ``margin_when_passing``). One exact replay
   that stands is not a motion a robot can rely on: the kick that passed 1-3 stood in 5 % of
   perturbed replays (``docs/results/robust.md``).

How the thresholds were chosen. ``max_kept_ratio`` 0.35 is the acceptance bound (it rejects hold-frame-0, 0.42-1.07;
``docs/success-thresholds.md``). The capture-following thresholds (issue 21 part 3) were measured with
``bench/verdict_thresholds.py`` on nine segments *outside* the catalogue (CMU 10_05 kick, 05_14 retiré, Bandai side kick
5.6-7.6 s, 13_29 left knee raise, squat and windmill, the Macarena, the NiTE Kinect knee lift, the iClone squat and
scoop), each replayed led by the profile's 80 ms on the Nao welded to the captured pelvis's world path
(:func:`sim.welded.capture_welded_engine`: balance is no issue, the torso leans and moves as captured), beside its
degraded versions (:func:`degraded_targets`); ``tests/test_success.py`` checks the catalogue with them:

* ranges (``min_range_ratio`` 0.65, kept from before): the welded captures keep 0.70-0.99 of every captured leg
  joint's range (the NiTE capture 0.70; the CMU kick, a walk, 0.47); the same at half amplitude 0.27-0.62;
* lifts (``min_lift_ratio`` 0.5, the issue's): the welded captures reach 0.88-0.97 of the captured lift, frozen or one
  leg removed -0.01-0.43;
* unplanned lift (``max_unplanned_lift`` 20 mm): the welded captures' planted soles rise at most 8 mm beyond the
  captured pose's (the squat), the time-reversed motions 35-138 mm, the one-leg squat 36 mm;
* slide (``max_slide`` 60 mm): the welded captures' planted soles slide 5-46 mm beyond the captured pose's (the
  squat-and-scoop 59 mm, the noisy NiTE capture 79 mm), frozen and reversed versions 46-315 mm;
* lean (``min_lean_ratio`` 0.5): the welded captures keep 0.66-1.41 of the captured peak lean (the squat 0.28: its
  chest leans, its pelvis far less), the upright weld 0.00-0.13;
* torso error (``max_torso_error`` 0.35 rad^2) and MPJPE (``max_mpjpe_mm`` 150 mm): the welded captures reach
  0.009-0.30 rad^2 and 31-128 mm (the robot's one torso follows the pelvis, the torso target is the chest's: the
  windmill's and the squat-and-scoop's bends split them most), so the bounds only catch gross departures (the
  windmill and squat-and-scoop with the lean removed: 0.49 and 0.72 rad^2, the reversed windmill 156 mm).

On the catalogue the welded capture passes on all four motions and every degraded version fails on a motion
criterion. On the arabesque the robot-scale capture lifts the left sole only 3 cm (LHipPitch asks 27 deg beyond its
range, :func:`sim.contacts.feasibility_notes` says so), so its lift is not judged; its hip ranges carry it.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from nao_workbench.sim.feedback import BalanceFeedback
from nao_workbench.sim.joints import HEAD_JOINTS, LEG_JOINTS, joint_indices
from nao_workbench.sim.metrics import (
    LEAN_MIN,
    MotionMetrics,
    ReferenceFeatures,
    motion_metrics,
    reference_features,
    scored_window,
)
from nao_workbench.sim.model import AGENT_CYCLE
from nao_workbench.sim.motion import Motion
from nao_workbench.sim.perturb import PerturbationConfig, Perturbations, PerturbedReplayEngine, sample_perturbations
from nao_workbench.sim.rollout import FeedbackRows, ReplayEngine

__all__ = [
    "BASELINES",
    "LIFT_JUDGED",
    "Check",
    "SuccessCriteria",
    "Verdict",
    "Assessment",
    "baseline_targets",
    "assess",
    "judge",
    "checks",
    "capture_pelvis",
    "DEGRADATIONS",
    "degraded_targets",
    "verdict_rows",
    "margin_perturbations",
    "perturbed_engine",
]

BASELINES = ("stand_still", "hold_frame0", "fit")
"""The trivial baselines every result is compared with (see the module docstring)."""

LIFT_JUDGED = 0.05
"""A lifted phase is judged when our Nao posed as captured lifts that sole at least this above the floor, m (robot
scale: every lifted phase of the contact schedule is >= 10 cm in the capture's own scale, :data:`sim.contacts.LIFT_ON`,
so the bound means something only on the robot; the catalogue's arabesque lifts its left sole 3 cm there, see
:func:`assess`)."""


@dataclass(frozen=True)
class SuccessCriteria:
    """Thresholds of the success test (see the module docstring for the evidence)."""

    extra_hold: float = 2.0
    """Holding time after the paper's hold that is replayed, not scored, and must not fall, s."""
    max_kept_ratio: float = 0.35
    """Largest joint error / stand-still joint error."""
    min_range_ratio: float = 0.65
    """Smallest kept share of the captured range of every captured leg joint moving > 20 deg (welded captures outside the
    catalogue 0.70-0.99, half amplitude 0.27-0.62; ``bench/verdict_thresholds.py``)."""
    min_lift_ratio: float = 0.5
    """Smallest share of a lifted phase's captured sole height (world frame, robot scale) the replay reaches (the issue's
    bound; welded captures 0.88-0.97, one leg removed or frozen -0.01-0.43)."""
    max_unplanned_lift: float = 0.02
    """Largest rise of a planted sole above what the captured pose asks of it (world frame), m (welded captures at most
    8 mm, time-reversed 35-138 mm)."""
    max_slide: float = 0.06
    """Largest slide of a planted sole beyond what the captured pose asks of it, m (welded captures 5-46 mm, the
    squat-and-scoop 59 mm; frozen and reversed 46-315 mm)."""
    min_lean_ratio: float = 0.5
    """Smallest kept share of the captured peak lean (captures leaning >= 10 deg, with or without a moving leg; the
    issue's bound; welded captures 0.66-1.41, the torso held upright 0.00-0.13)."""
    max_torso_error: float = 0.35
    """Largest torso error over motion and hold, rad^2 (welded captures 0.009-0.30: the robot's one torso cannot be both
    the pelvis the legs are mapped in and the chest the target is; the squat-and-scoop and windmill without their lean
    0.72 and 0.49)."""
    max_mpjpe_mm: float = 150.0
    """Largest root-relative MPJPE over motion and hold, mm (welded captures 31-128, the reversed windmill 156)."""
    margin_replays: int = 50
    """Perturbed replays of the margin test (0: no margin test, the one-replay verdict)."""
    min_margin_share: float = 0.96
    """Smallest share of the perturbed replays that must pass criteria 1-3 (48 of 50): the line a person
    draws is "stands 9 times in 10", and 50 replays only estimate that share (+-4 %): a motion that
    truly passes 90 % shows 48 of 50 in 11 % of draws, one that passes 97 % in 81 %, so a success
    here passes 90 % of other worlds too (``bench/robust.py`` checks each in 100 more)."""
    margin_seed: int = 20261219
    """Seed of the margin test's perturbations (fixed: every result meets the same worlds)."""

    def __post_init__(self) -> None:
        if not (0 <= self.extra_hold <= 10 and math.isfinite(self.extra_hold)):
            raise ValueError(f"extra_hold must be within 0..10 s, got {self.extra_hold}")
        if (
            isinstance(self.margin_replays, bool)
            or not isinstance(self.margin_replays, int)
            or not 0 <= self.margin_replays <= 1000
        ):
            raise ValueError(f"margin_replays must be an integer within 0..1000, got {self.margin_replays!r}")
        if not 0 <= self.min_margin_share <= 1:
            raise ValueError(f"min_margin_share must be within 0..1, got {self.min_margin_share}")
        for name in (
            "max_kept_ratio",
            "min_range_ratio",
            "min_lift_ratio",
            "max_unplanned_lift",
            "max_slide",
            "min_lean_ratio",
            "max_torso_error",
            "max_mpjpe_mm",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class Check:
    """One item of the success test (:func:`checks`): what it judges, the replay's figure, the bound, kept or not.

    Attributes:
        key: stable id, e.g. ``"range:RHipPitch"``, ``"lift:right:0.64"``, ``"planted:left:0.00"``, ``"lean"``.
        kind: ``"stability"`` (falls, the kept ratio) or ``"motion"`` (what of the captured motion is kept).
        label: what is judged, in words (``"RHipPitch range"``, ``"right foot lift 0.64-1.66 s"``).
        value: the replay's figure (a share for ratios, m or mm or rad^2 as ``unit`` says).
        bound: the threshold it is held to.
        kept: it holds.
        reason: why the success test fails on it (empty when kept).
        shown: the figure as shown in the kept list (``"97 %"``, ``"12 mm"``).
    """

    key: str
    kind: str
    label: str
    value: float
    bound: float
    kept: bool
    reason: str = ""
    shown: str = ""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def _num(d: dict[str, Any], key: str, default: float = 0.0) -> float:
    v = d.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else default


def checks(verdict: dict[str, Any], ref: dict[str, Any], criteria: dict[str, Any]) -> tuple[Check, ...]:
    """Every item of the success test for one replay, from plain data: ``verdict`` as :meth:`Verdict.as_dict` writes it
    (at least ``fallen``, ``fallen_extended``, ``kept_ratio``, ``torso_error``, ``mpjpe_mm``, ``features``), ``ref`` as
    :meth:`sim.metrics.ReferenceFeatures.as_dict`, ``criteria`` as :meth:`SuccessCriteria.as_dict` (missing keys: the
    defaults). The rules live here once: :func:`judge` (the reasons of a failure), the stored ``checks`` of a verdict and
    the web app's kept list (:func:`workbench.verdict.kept_items`) all read them. An item whose figures a stored
    assessment lacks (written before it existed) is left out."""
    crit = {**SuccessCriteria().as_dict(), **(criteria or {})}
    f = verdict.get("features") or {}
    out: list[Check] = []
    if verdict.get("fallen"):
        out.append(Check("falls", "stability", "stands", 1.0, 0.0, False, "falls during the motion or hold"))
    elif verdict.get("fallen_extended"):
        out.append(
            Check(
                "falls", "stability", "stands", 1.0, 0.0, False, f"falls within {crit['extra_hold']:g} s after the hold"
            )
        )
    else:
        out.append(Check("falls", "stability", "stands", 0.0, 0.0, True))
    kept = _num(verdict, "kept_ratio", math.inf)
    bound = float(crit["max_kept_ratio"])
    out.append(
        Check(
            "kept_ratio",
            "stability",
            "kept ratio",
            kept,
            bound,
            kept <= bound,
            "" if kept <= bound else f"kept ratio {kept:.2f} > {bound:g}",
            f"{kept:.2f}",
        )
    )

    def ratio(key: str, label: str, value: float, bound: float, why: str) -> None:
        ok = value >= bound
        out.append(Check(key, "motion", label, value, bound, ok, "" if ok else f"{why} (< {_pct(bound)})", _pct(value)))

    # 1. every captured leg joint that moves > 20 deg keeps its range, on either leg (the ankles are the mapping's, not
    # the capture's: a skeleton has no foot orientation, the sole-parallel ankles follow the floor)
    for j, r in (f.get("range_ratio") or {}).items():
        if isinstance(r, (int, float)) and "Ankle" not in j:
            ratio(
                f"range:{j}",
                f"{j} range",
                float(r),
                float(crit["min_range_ratio"]),
                f"{j} keeps {_pct(r)} of its captured range",
            )
    # 2 and 3. the feet, phase by phase of the capture's contact schedule (world frame, robot scale)
    heights, slides = list(f.get("foot_height") or []), list(f.get("foot_slide") or [])
    for i, p in enumerate(ref.get("feet") or []):
        if i >= len(heights) or not isinstance(p, dict):
            break
        foot, span = str(p.get("foot")), f"{_num(p, 'start'):.2f}-{_num(p, 'end'):.2f} s"
        h_ref, h = _num(p, "height"), float(heights[i])
        if p.get("lifted"):
            if h_ref >= LIFT_JUDGED:
                r = h / h_ref
                ratio(
                    f"lift:{foot}:{_num(p, 'start'):.2f}",
                    f"{foot} foot lift {span}",
                    r,
                    float(crit["min_lift_ratio"]),
                    f"the {foot} foot lifts {_pct(r)} of the captured {100 * h_ref:.0f} cm at {span}",
                )
            continue
        rise = h - max(h_ref, 0.0)
        slide = (float(slides[i]) if i < len(slides) else 0.0) - _num(p, "slide")
        for what, value, bound, why in (
            ("planted", rise, float(crit["max_unplanned_lift"]), f"the planted {foot} foot rises {1000 * rise:.0f} mm"),
            ("slide", slide, float(crit["max_slide"]), f"the planted {foot} foot slides {1000 * slide:.0f} mm"),
        ):
            ok = value <= bound
            out.append(
                Check(
                    f"{what}:{foot}:{_num(p, 'start'):.2f}",
                    "motion",
                    f"{foot} foot {'planted' if what == 'planted' else 'slide'} {span}",
                    value,
                    bound,
                    ok,
                    "" if ok else f"{why} at {span} (> {1000 * bound:.0f} mm)",
                    f"{1000 * max(value, 0.0):.0f} mm",
                )
            )
    # 4. a lean of 10 deg or more keeps half, whether or not a leg moves
    if _num(ref, "lean_peak") >= LEAN_MIN and "lean_ratio" in f:
        lr = _num(f, "lean_ratio")
        ratio("lean", "lean", lr, float(crit["min_lean_ratio"]), f"torso leans {_pct(lr)} of the captured lean")
    # 5. torso error and MPJPE
    for key, label, value, bound, shown in (
        (
            "torso_error",
            "torso error",
            _num(verdict, "torso_error", math.nan),
            float(crit["max_torso_error"]),
            "{:.3f} rad²",
        ),
        ("mpjpe", "MPJPE", _num(verdict, "mpjpe_mm", math.nan), float(crit["max_mpjpe_mm"]), "{:.0f} mm"),
    ):
        if math.isnan(value):
            continue
        ok = value <= bound
        why = "" if ok else f"{label} {shown.format(value)} > {shown.format(bound)}"
        out.append(Check(key, "motion", label, value, bound, ok, why, shown.format(value)))
    # what the robot cannot do is said, never hidden: such a result is no plain success
    flights = [(float(p[0]), float(p[1])) for p in ref.get("flight") or []]
    airborne = list(f.get("airborne") or [])
    for k, (a, b) in enumerate(flights):
        up = float(airborne[k]) if k < len(airborne) and isinstance(airborne[k], (int, float)) else 0.0
        out.append(
            Check(
                f"flight:{a:.2f}",
                "motion",
                f"flight {a:.2f}-{b:.2f} s",
                up,
                0.5,
                up >= 0.5,
                ""
                if up >= 0.5
                else f"flight {a:.2f}-{b:.2f} s (motion time) not reproduced: the feet stayed on the floor"
                f" ({100 * up:.0f}% of it unloaded)",
                _pct(up),
            )
        )
    if ref.get("walks"):
        c = ref.get("contacts") or {}
        out.append(
            Check(
                "walk",
                "motion",
                "the walk",
                _num(c, "travel"),
                0.0,
                False,
                f"the capture travels {_num(c, 'travel'):.2f} m in {c.get('steps', 0)} steps: not reproduced"
                " from a standing start",
            )
        )
    return tuple(out)


@dataclass(frozen=True)
class Verdict:
    """One replay judged: its metrics over motion + hold, the extended fall check, the kept ratio."""

    metrics: MotionMetrics
    fallen_extended: bool
    fall_time_extended: float | None
    kept_ratio: float
    success: bool
    reasons: tuple[str, ...]
    margin_share: float | None = None
    """Share of the margin test's perturbed replays that pass criteria 1-3 (None: not run)."""
    standing_share: float | None = None
    """Share of them that stand through motion, hold and the extra hold (None: not run)."""
    margin_replays: int = 0
    checks: tuple[Check, ...] = ()
    """Every item of the success test (:func:`checks`), kept or not (the margin test's included when run)."""

    def as_dict(self) -> dict[str, Any]:
        return {
            "checks": [c.as_dict() for c in self.checks],
            "success": self.success,
            "fallen": self.metrics.fallen,
            "fallen_extended": self.fallen_extended,
            "fall_time_extended": self.fall_time_extended,
            "kept_ratio": self.kept_ratio,
            "margin_share": self.margin_share,
            "standing_share": self.standing_share,
            "margin_replays": self.margin_replays,
            "reasons": list(self.reasons),
            **{k: v for k, v in self.metrics.as_dict().items() if k != "fallen"},
        }


@dataclass(frozen=True)
class Assessment:
    """Verdicts of named replays of one motion, the baselines among them, and the motion's features."""

    reference: ReferenceFeatures
    verdicts: dict[str, Verdict]
    criteria: SuccessCriteria = field(default_factory=SuccessCriteria)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON data (non-finite numbers become None)."""
        return _clean(
            {
                "reference": self.reference.as_dict(),
                "criteria": self.criteria.as_dict(),
                "verdicts": {k: v.as_dict() for k, v in self.verdicts.items()},
            }
        )


def _clean(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    return v


def baseline_targets(motion: Motion, fit: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """(T, 22) targets of the baselines: stand-still, hold-frame-0 and (given) the least-squares fit."""
    a = np.asarray(motion.angles, dtype=float)
    stand = a.copy()
    stand[:, joint_indices(LEG_JOINTS + HEAD_JOINTS)] = 0.0
    out = {"stand_still": stand, "hold_frame0": np.repeat(a[:1], a.shape[0], axis=0)}
    if fit is not None:
        out["fit"] = np.asarray(fit, dtype=float)
    return out


DEGRADATIONS = ("half", "one_leg", "no_lift", "no_lean", "frozen", "reversed")
"""The degraded versions of a capture every success criterion must reject together (:func:`degraded_targets`)."""


def degraded_targets(motion: Motion, targets: np.ndarray | None = None) -> dict[str, tuple[np.ndarray, bool]]:
    """Degraded versions of ``targets`` ((T, 22), default the captured angles; e.g. the led capture) of ``motion``:
    name -> (targets, upright), ``upright`` meaning the replay's torso is to be held upright (the lean removed; on
    :func:`sim.welded.capture_welded_engine` with ``upright=True``). Names (:data:`DEGRADATIONS`): ``half`` (every joint
    at half its deviation from frame 0), ``one_leg`` (the leg that moves more held at frame 0), ``no_lift`` (each lifted
    foot's leg held at the lift's first frame over the lift, blended in and out over 0.2 s; absent when the capture lifts
    no foot), ``no_lean`` (the targets as given, the torso upright), ``frozen`` (frame 0 held), ``reversed`` (time
    reversed)."""
    a = np.asarray(motion.angles if targets is None else targets, dtype=float)
    T = a.shape[0]
    out: dict[str, tuple[np.ndarray, bool]] = {"half": (a[:1] + 0.5 * (a - a[:1]), False)}
    legs = {side: joint_indices([j for j in LEG_JOINTS if j[0] == side]) for side in "LR"}
    span = {side: float(np.ptp(a[:, idx], axis=0).sum()) for side, idx in legs.items()}
    one = a.copy()
    idx = legs[max(span, key=lambda k: span[k])]
    one[:, idx] = a[0, idx]
    out["one_leg"] = (one, False)
    if motion.skeleton is not None:
        from nao_workbench.sim.contacts import contact_schedule

        sched = contact_schedule(motion.skeleton, motion.fps)
        ramp = max(1, int(round(0.2 * motion.fps)))
        flat = a.copy()
        lifted = False
        for side in "LR":
            for p in sched.lifts["left" if side == "L" else "right"]:
                lifted = True
                s0, s1 = int(round(p.start * motion.fps)), int(round(p.end * motion.fps))
                t = np.arange(T)
                w = np.clip(np.minimum((t - (s0 - ramp)) / ramp, ((s1 + ramp) - t) / ramp), 0.0, 1.0)
                hold = a[max(s0 - ramp, 0), legs[side]]
                flat[:, legs[side]] = (1 - w[:, None]) * flat[:, legs[side]] + w[:, None] * hold
        if lifted:
            out["no_lift"] = (flat, False)
    out["no_lean"] = (a.copy(), True)
    out["frozen"] = (np.repeat(a[:1], T, axis=0), False)
    out["reversed"] = (a[::-1].copy(), False)
    return out


def capture_pelvis(motion: Motion) -> np.ndarray | None:
    """(T, 2) roll and pitch of the robot torso whose lower-body frame is the capture's (the frame the leg angles are
    mapped in, :func:`mapping.frames.torso_orientation` ``"lower"``), rad; None without a source skeleton or when its
    frame is undefined. The captured pose stands in the world with this orientation
    (:func:`sim.metrics.reference_world_qpos`): the torso target is the *upper* body's, and a dancer's arched back
    (the arabesque: pelvis and chest 43 deg apart in roll) puts the legs of a robot posed with it into the floor."""
    if motion.skeleton is None:
        return None
    from nao_workbench.mapping.frames import torso_orientation

    robot_name = str(((motion.meta or {}).get("mapping") or {}).get("robot") or "simspark")
    try:
        rpy = torso_orientation(motion.skeleton, "lower", origin=motion.source or "<skeleton>", robot=robot_name)
    except Exception:  # a degenerate skeleton (hips on one point): the torso target stands in
        return None
    return rpy[:, :2] if np.isfinite(rpy[:, :2]).all() else None


def judge(
    metrics: MotionMetrics, fallen_extended: bool, kept_ratio: float, ref: ReferenceFeatures, criteria: SuccessCriteria
) -> tuple[str, ...]:
    """Why a replay fails the success test (empty when it succeeds): the reasons of :func:`checks` not kept."""
    return tuple(c.reason for c in _checks(metrics, fallen_extended, kept_ratio, ref, criteria) if not c.kept)


def _checks(
    metrics: MotionMetrics, fallen_extended: bool, kept_ratio: float, ref: ReferenceFeatures, criteria: SuccessCriteria
) -> tuple[Check, ...]:
    v = {**metrics.as_dict(), "fallen_extended": fallen_extended, "kept_ratio": kept_ratio}
    return checks(v, ref.as_dict(), criteria.as_dict())


def assess(
    motion: Motion,
    candidates: dict[str, np.ndarray],
    *,
    engine: ReplayEngine | None = None,
    fit: np.ndarray | None = None,
    joints: tuple[str, ...] = LEG_JOINTS,
    criteria: SuccessCriteria | None = None,
    margin_for: tuple[str, ...] | None = None,
    margin_when_passing: tuple[str, ...] = (),
    feedback: BalanceFeedback | None = None,
) -> Assessment:
    """Replay the named (T, 22) target traces and the baselines in one batch and judge each.

    Every replay runs for settle + motion + hold + ``criteria.extra_hold`` (the last frame held);
    the metrics cover motion + hold, the fall check all of it. The kept ratio divides by the
    stand-still replay's joint error (at least 1e-6 rad^2). The margin test (criterion 4) replays
    every named trace (``margin_for``: only these; a trace left out is judged without it, its
    ``margin_share`` None) in the ``criteria.margin_replays`` perturbed worlds; those of ``margin_when_passing``
    only when they pass criteria 1-3 in the nominal world (one that fails there fails either way: a run's
    baselines, 3 x 50 replays saved when they fail as they should). ``feedback``: the balance
    loop (:mod:`sim.feedback`) every trace plays with in the perturbed worlds, around its own nominal replay
    (inert there: the nominal replay is the open-loop one), the baselines too (a law that keeps the
    stand-still or the capture up is no result of the search).
    """
    crit = criteria or SuccessCriteria()
    eng = engine or ReplayEngine()
    named = {**candidates, **{k: v for k, v in baseline_targets(motion, fit).items() if k not in candidates}}
    T = motion.num_frames
    extra = int(round(crit.extra_hold / AGENT_CYCLE))
    names = list(named)
    targets = np.stack(
        [
            np.concatenate([np.asarray(named[n], float), np.repeat(np.asarray(named[n], float)[-1:], extra, axis=0)])
            for n in names
        ]
    )
    full = eng.replay(targets)
    scored = scored_window(full, T + eng.config.hold_cycles)
    ref = reference_features(motion, eng.model, capture_pelvis(motion))
    metrics = motion_metrics(scored, motion, joints=joints, reference=ref, model=eng.model)
    stand_joint = max(metrics[names.index("stand_still")].joint_error, 1e-6)
    nominal = [
        _checks(metrics[i], bool(full.fallen[i]), metrics[i].joint_error / stand_joint, ref, crit)
        for i in range(len(names))
    ]
    tested = [
        i
        for i, n in enumerate(names)
        if (margin_for is None or n in margin_for) and (n not in margin_when_passing or all(c.kept for c in nominal[i]))
    ]
    margin = None
    if crit.margin_replays and tested:
        references = None
        if feedback is not None:
            assert full.torso_tilt is not None and full.torso_rate is not None
            references = (full.torso_tilt[tested], full.torso_rate[tested])
        shares = _margin(motion, targets[tested], eng, crit, ref, joints, stand_joint, feedback, references)
        margin = {i: (float(shares[0][k]), float(shares[1][k])) for k, i in enumerate(tested)}
    verdicts = {}
    for i, n in enumerate(names):
        m = metrics[i]
        fe = bool(full.fallen[i])
        kept = m.joint_error / stand_joint
        items = nominal[i]
        share = standing = None
        if margin is not None and i in margin:
            share, standing = margin[i]
            ok = share >= crit.min_margin_share
            why = (
                f"passes in {100 * share:.0f}% of {crit.margin_replays} perturbed replays"
                f" (< {100 * crit.min_margin_share:.0f}%; stands in {100 * standing:.0f}%)"
            )
            items += (Check("margin", "stability", "margin", share, crit.min_margin_share, ok, "" if ok else why),)
        reasons = tuple(c.reason for c in items if not c.kept)
        ft = float(full.fall_time[i]) if fe and np.isfinite(full.fall_time[i]) else None
        verdicts[n] = Verdict(
            metrics=m,
            fallen_extended=fe,
            fall_time_extended=ft,
            kept_ratio=float(kept),
            success=not reasons,
            reasons=reasons,
            margin_share=share,
            standing_share=standing,
            margin_replays=crit.margin_replays if share is not None else 0,
            checks=items,
        )
    return Assessment(reference=ref, verdicts=verdicts, criteria=crit)


def margin_perturbations(criteria: SuccessCriteria, num_frames: int, nbody: int) -> Perturbations:
    """The margin test's perturbation sets: ``margin_replays`` worlds drawn from ``margin_seed`` (same for every result)."""
    rng = np.random.default_rng(criteria.margin_seed)
    return sample_perturbations(PerturbationConfig(), criteria.margin_replays, num_frames, nbody, rng)


_PERTURBED_ENGINES: weakref.WeakKeyDictionary[ReplayEngine, PerturbedReplayEngine] = weakref.WeakKeyDictionary()
_PERTURBED_LOCK = threading.Lock()


def perturbed_engine(engine: ReplayEngine) -> PerturbedReplayEngine:
    """``engine`` itself if it replays perturbed worlds, else one on the same robot, protocol, model and threads,
    made once per engine (and dropped with it)."""
    if isinstance(engine, PerturbedReplayEngine):
        return engine
    with _PERTURBED_LOCK:
        found = _PERTURBED_ENGINES.get(engine)
        if found is None:
            found = PerturbedReplayEngine(engine.config, nthread=engine.nthread, model=engine.model, robot=engine.robot)
            _PERTURBED_ENGINES[engine] = found
        return found


def _margin(
    motion: Motion,
    targets: np.ndarray,
    engine: ReplayEngine,
    crit: SuccessCriteria,
    ref: ReferenceFeatures,
    joints: tuple[str, ...],
    stand_joint: float,
    feedback: BalanceFeedback | None = None,
    references: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(share passing criteria 1-3, share standing) of each of the (N, T', 22) extended targets over the
    margin test's perturbed worlds, all N x M replays in one batched call (fallen ones stopped early);
    with ``feedback`` closed around ``references`` ((N, F, 2) tilt, (N, F, 3) rate: the nominal replays')."""
    N, M = targets.shape[0], crit.margin_replays
    eng = perturbed_engine(engine)
    sets = margin_perturbations(crit, motion.num_frames, eng.model.nbody)
    closed = FeedbackRows.of(feedback, N * M)
    if closed is not None and references is not None:
        closed = closed.with_reference(np.repeat(references[0], M, axis=0), np.repeat(references[1], M, axis=0))
    full = eng.replay_perturbed(
        np.repeat(targets, M, axis=0), sets.take(np.tile(np.arange(M), N)), stop_fallen=True, feedback=closed
    )
    fallen = full.fallen.reshape(N, M)
    standing = ~fallen
    passing = np.zeros((N, M), dtype=bool)
    rows = np.flatnonzero(standing.ravel())
    if rows.size:
        scored = scored_window(full.rows(rows), motion.num_frames + eng.config.hold_cycles)
        for r, m in zip(
            rows, motion_metrics(scored, motion, joints=joints, reference=ref, model=eng.model), strict=True
        ):
            passing.flat[r] = not judge(m, False, m.joint_error / stand_joint, ref, crit)
    return passing.mean(axis=1), standing.mean(axis=1)


def verdict_rows(assessment: dict[str, Any] | None) -> list[dict[str, Any]]:
    """Display rows of a stored assessment (``Assessment.as_dict``, e.g. ``RunRecord.assessment``), the
    result first, then the baselines: name, success, falls (motion + hold), falls within the extra
    hold, kept ratio, joint and torso error (rad^2), MPJPE (mm), smallest moving-leg range ratio,
    swing-lift ratio, foot skating (mm/s), deepest floor penetration (mm), and the reasons of a failure.
    For the command line, the report and the web app alike; [] without an assessment."""
    if not assessment:
        return []
    rows = []
    for name, x in assessment["verdicts"].items():
        f = x["features"]
        rows.append(
            {
                "name": name,
                "success": x["success"],
                "fallen": x["fallen"],
                "fallen_extended": x["fallen_extended"],
                "kept_ratio": x["kept_ratio"],
                "joint_error": x["joint_error"],
                "torso_error": x["torso_error"],
                "mpjpe_mm": x["mpjpe_mm"],
                "min_range_ratio": f["min_range_ratio"],
                "swing_ratio": f["swing_ratio"],
                "skate_mm_s": x["skate_mm_s"],
                "penetration_max_mm": x["penetration_max_mm"],
                "reasons": x["reasons"],
                "margin_share": x.get("margin_share"),
                "standing_share": x.get("standing_share"),
                "margin_replays": x.get("margin_replays", 0),
            }
        )
    return rows
