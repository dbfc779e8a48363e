"""The contact schedule of a captured skeleton: which foot is planted or lifted when, flight, and travel.

From the capture's own skeleton in the world frame (m, z up; :attr:`sim.motion.Motion.skeleton`),
not from the robot's angles:

* the floor: the 5th percentile, over the motion, of the lower ankle's height (a foot joint sits one
  ankle height above the ground; the percentile ignores tracking pops below it);
* per foot and frame, *lifted* when its ankle rises :data:`LIFT_ON` above the floor level and
  *planted* again below :data:`LIFT_OFF` (hysteresis), on heights median-filtered over 5 frames
  (0.1 s at 50 Hz: Kinect's single-frame jitter of several cm does not flip a foot); phases shorter
  than :data:`MIN_PHASE` are dropped. The on level is above the 6-9 cm an ankle rises when the heel
  lifts (toe-off, a relevé on both feet), so standing on the toes is not a lift;
* *flight*: both feet lifted at once for at least :data:`MIN_PHASE`, and the body in free fall over
  the phase: the hip centre's mean vertical acceleration below -:data:`FLIGHT_MIN_DECEL` (a relevé or
  a squat with both feet "up" by tracking error has none). CMU 01_01's ten jumps (flight 0.34-0.43 s,
  feet 0.24-0.36 m up) read as ten flights;
* *travel* and *steps*: the hip centre's net horizontal travel from the first 0.25 s to the last, m,
  and how often a foot is set down more than :data:`STEP_MIN` from where it stood before. Two steps
  or more and a travel beyond :data:`MAX_TRAVEL` are a walk (the Bandai walk: 11 steps, 7.8 m; the
  CMU arabesque ends with one step, 0.7 m; the kick of the catalogue 1 step, 0.3 m): a replay from a
  standing start stays where it is;
* *turn*: the range of the hips' heading (the left-to-right hip line about the vertical, unwrapped), rad, and the span
  over which it changes. Beyond :data:`MAX_TURN` the capture spins on its feet (the Bandai kick turns 364 deg in 1 s on
  its left foot), which a Nao cannot: its torso turns over a planted foot only by its HipYawPitch.

:func:`contact_schedule` returns a :class:`ContactSchedule`; :func:`feasibility` turns it into what
the robot cannot do, in words, with the longest segment that it can; :func:`joint_limit_excursions` adds the joint limits
the robot lacks (captured hip and knee angles beyond its ranges by more than :data:`JOINT_LIMIT_NOTE`, with their frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.ndimage import median_filter

from nao_workbench.sim.motion import Motion

__all__ = [
    "LIFT_ON", "LIFT_OFF", "MIN_PHASE", "FLIGHT_MIN_DECEL", "MAX_TRAVEL", "STEP_MIN", "MAX_TURN", "TURN_SPAN",
    "JOINT_LIMIT_NOTE", "LIMIT_JOINTS",
    "Phase", "ContactSchedule", "contact_schedule", "joint_limit_excursions", "feasibility", "FEASIBILITY_KINDS",
    "Feasibility",
    "motion_feasibility", "feasibility_notes",
]  # fmt: skip

LIFT_ON = 0.10
"""m above the floor level at which an ankle counts as lifted."""
LIFT_OFF = 0.06
"""m above the floor level below which a lifted ankle is planted again."""
MIN_PHASE = 0.1
"""Shortest lifted or flight phase, s."""
FLIGHT_MIN_DECEL = 4.0
"""m/s^2: a flight's hip centre falls with at least this mean downward acceleration (free fall: 9.81)."""
MAX_TRAVEL = 0.5
"""m: net travel of the hip centre beyond which a capture with two or more steps is a walk."""
STEP_MIN = 0.15
"""m: a foot set down this far from where it stood before has stepped."""
MAX_TURN = math.pi
"""rad: a capture whose hips' heading ranges over more than this (180 deg) spins on its feet. Measured on the segments
of ``bench/verdict_thresholds.py`` (catalogue and outside it): 5-57 deg for kicks, lifts, squats and the Macarena, 102 and
108 deg for the windmill and the side lean (the trunk twists over both planted feet), against 364 and 372 deg for the
two Bandai kicks and 419 deg for the NiTE Kinect knee lifts (whose tracked hips turn more than once). A Nao's torso turns
over a planted foot only by its HipYawPitch: about 57 deg one way and 33 the other (its -65.6..42.4 deg on a 45 deg
axis, the pitch and roll it adds taken up by the other leg joints)."""
TURN_SPAN = math.radians(30.0)
"""rad: the turn's span runs from the first frame whose heading is this far from the first one to the last frame this
far from the last one."""

_L_FOOT, _R_FOOT, _L_HIP, _R_HIP = 11, 14, 9, 12  # indexes in SKELETON_JOINTS


@dataclass(frozen=True)
class Phase:
    """A lifted or flight phase: start and end from the motion start (s), the peak height above the floor level (m)."""

    start: float
    end: float
    peak: float

    def as_dict(self) -> dict[str, float]:
        return {"start": self.start, "end": self.end, "peak": self.peak}


@dataclass(frozen=True, eq=False)
class ContactSchedule:
    """Per foot and frame planted or lifted, flight phases and travel (see the module docstring).

    Attributes:
        fps: frame rate, Hz.
        floor: the floor level in the skeleton's frame (the low ankle height), m.
        lifted: (T, 2) left / right ankle lifted.
        lifts: per foot (``"left"``, ``"right"``), its lifted phases.
        flight: the phases with both feet off the floor and the body in free fall.
        travel: the hip centre's net horizontal travel (its mean over the last 0.25 s from that over the first), m.
        steps: times a foot was set down more than :data:`STEP_MIN` from where it stood before.
    """

    fps: float
    floor: float
    lifted: np.ndarray
    lifts: dict[str, tuple[Phase, ...]]
    flight: tuple[Phase, ...]
    travel: float
    steps: int
    turn: float = 0.0
    """Range of the hips' heading over the capture, rad (:data:`MAX_TURN`)."""
    turn_span: tuple[float, float] | None = None
    """(start, end) s of the turn: where the heading leaves its first value by :data:`TURN_SPAN` to where it last
    differs that much from its final one (None: it never does)."""

    @property
    def walks(self) -> bool:
        """The capture walks: two or more steps and a net travel beyond :data:`MAX_TRAVEL`."""
        return self.steps >= 2 and self.travel > MAX_TRAVEL

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON data (the per-frame flags as 0/1 lists)."""
        return {
            "fps": self.fps,
            "floor": self.floor,
            "lifted": self.lifted.astype(int).tolist(),
            "lifts": {k: [p.as_dict() for p in v] for k, v in self.lifts.items()},
            "flight": [p.as_dict() for p in self.flight],
            "travel": self.travel,
            "steps": self.steps,
            "turn": self.turn,
            "turn_span": None if self.turn_span is None else list(self.turn_span),
        }

    @property
    def spins(self) -> bool:
        """The capture turns on its feet by more than :data:`MAX_TURN`."""
        return self.turn > MAX_TURN


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last + 1) of each run of True in a 1-D mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True))


def _hysteresis(height: np.ndarray, on: float, off: float) -> np.ndarray:
    out = np.zeros(height.shape, dtype=bool)
    state = False
    for i, h in enumerate(height):
        state = h > on if not state else h > off
        out[i] = state
    return out


def contact_schedule(skeleton: np.ndarray, fps: float) -> ContactSchedule:
    """The contact schedule of a (T, 15, 3) skeleton (m, z up, :data:`sim.motion.SKELETON_JOINTS` order) at ``fps`` Hz."""
    s = np.asarray(skeleton, dtype=float)
    T = s.shape[0]
    feet = s[:, [_L_FOOT, _R_FOOT], 2]
    size = min(5, T if T % 2 else T - 1) or 1
    smooth = median_filter(feet, size=(size, 1), mode="nearest")
    floor = float(np.percentile(smooth.min(axis=1), 5))
    above = smooth - floor
    min_frames = max(1, int(round(MIN_PHASE * fps)))
    lifted = np.stack([_hysteresis(above[:, k], LIFT_ON, LIFT_OFF) for k in range(2)], axis=1)
    for k in range(2):  # drop blips
        for a, b in _runs(lifted[:, k]):
            if b - a < min_frames:
                lifted[a:b, k] = False
    lifts = {
        side: tuple(Phase(a / fps, (b - 1) / fps, float(above[a:b, k].max())) for a, b in _runs(lifted[:, k]))
        for k, side in enumerate(("left", "right"))
    }
    hips = s[:, [_L_HIP, _R_HIP]].mean(axis=1)
    flight = []
    for a, b in _runs(np.asarray(lifted.all(axis=1))):
        if b - a < min_frames:
            continue
        lo, hi = max(a - 1, 0), min(b, T - 1)
        if hi - lo < 2:
            continue
        z = hips[:, 2]
        v0 = (z[lo + 1] - z[lo]) * fps
        v1 = (z[hi] - z[hi - 1]) * fps
        decel = -(v1 - v0) / ((hi - lo - 1) / fps)
        if decel >= FLIGHT_MIN_DECEL:
            flight.append(Phase(a / fps, (b - 1) / fps, float(above[a:b].min(axis=1).max())))
    n = max(1, min(T, int(round(0.25 * fps))))
    travel = float(np.linalg.norm(hips[-n:, :2].mean(axis=0) - hips[:n, :2].mean(axis=0))) if T else 0.0
    steps = 0
    for k, joint in enumerate((_L_FOOT, _R_FOOT)):  # a foot set down again away from where it stood
        spots = [s[a:b, joint, :2].mean(axis=0) for a, b in _runs(~lifted[:, k])]
        steps += sum(float(np.linalg.norm(q - p)) > STEP_MIN for p, q in zip(spots, spots[1:]))
    turn, turn_span = _turn(s, fps)
    return ContactSchedule(float(fps), floor, lifted, lifts, tuple(flight), travel, steps, turn, turn_span)


def _turn(s: np.ndarray, fps: float) -> tuple[float, tuple[float, float] | None]:
    """(range of the hips' heading, rad; its span, s) of a (T, 15, 3) skeleton. Frames whose hip line is within 2 cm of
    vertical in the floor plane carry no heading: the last one is held."""
    line = s[:, _R_HIP, :2] - s[:, _L_HIP, :2]
    ok = np.linalg.norm(line, axis=1) > 0.02
    if ok.sum() < 2:
        return 0.0, None
    raw = np.arctan2(line[:, 1], line[:, 0])
    idx = np.maximum.accumulate(np.where(ok, np.arange(len(raw)), 0))
    first = int(np.argmax(ok))
    idx[:first] = first
    h = np.unwrap(raw[idx])
    turn = float(h.max() - h.min())
    away = np.flatnonzero(np.abs(h - h[0]) > TURN_SPAN)
    back = np.flatnonzero(np.abs(h - h[-1]) > TURN_SPAN)
    if not away.size or not back.size:
        return turn, None
    return turn, (float(away[0]) / fps, float(max(back[-1], away[0])) / fps)


JOINT_LIMIT_NOTE = 0.2618  # 15 deg
"""rad: a captured leg angle beyond the robot's range by more than this is a joint limit the robot lacks. Measured on
the mapped captures of ``../shared/mocap`` (sole-parallel): standing, side, squat, retiré and Macarena segments clamp
their hips and knees by 1-12 deg (the mapping's reach, not the motion's point); the catalogue arabesque asks 26.6 deg of
hip extension beyond LHipPitch's range, the CMU 10_05 kick 29.5 deg, the iClone squat-and-scoop 34-41 deg of hip flexion."""

LIMIT_JOINTS = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch")
"""The leg joints a capture gives (the ankles are the mapping's: a skeleton has no foot orientation; the arms are
neither optimised nor judged)."""


def joint_limit_excursions(
    motion: Motion, bound: float = JOINT_LIMIT_NOTE
) -> list[tuple[str, float, list[tuple[float, float]]]]:
    """The captured leg joints the mapping clamped by more than ``bound`` (rad) to the robot's range (the mapping's clamp
    report, ``motion.meta["mapping"]["clamp"]``): (joint, largest excursion rad, spans (start, end) s from the motion
    start of the frames held at the limit). [] for a motion without a clamp report."""
    from nao_workbench.sim.joints import joint_index
    from nao_workbench.sim.robots import robot

    mapping = (motion.meta or {}).get("mapping") or {}
    report = mapping.get("clamp") or {}
    if not isinstance(report, dict) or not report:
        return []
    try:
        profile = robot(str(mapping.get("robot") or "simspark"))
    except Exception:
        return []
    lo, hi = profile.lower_limits(), profile.upper_limits()
    a = np.asarray(motion.angles, dtype=float)
    out = []
    for name, r in report.items():
        if not isinstance(r, dict) or not any(name.endswith(j) for j in LIMIT_JOINTS):
            continue
        excursion = float(r.get("max_excursion_rad") or 0.0)
        if excursion <= bound:
            continue
        k = joint_index(name)
        held = (np.abs(a[:, k] - lo[k]) < 1e-6) | (np.abs(a[:, k] - hi[k]) < 1e-6)
        spans = [(i / motion.fps, (j - 1) / motion.fps) for i, j in _runs(held)]
        out.append((name, excursion, spans))
    return out


def feasibility(
    schedule: ContactSchedule,
    duration: float,
    offset: float = 0.0,
    limits: list[tuple[str, float, list[tuple[float, float]]]] | None = None,
) -> tuple[list[str], tuple[float, float] | None]:
    """(what a replay from a standing start cannot do (flight, a spin, joint limits, a walk), in words; the longest
    segment without it, or None when
    the whole motion is feasible or no such segment of at least 0.5 s exists). Times are s from the motion
    start plus ``offset`` (the segment's start in the capture's clock). ``limits``: the captured leg angles beyond the
    robot's ranges (:func:`joint_limit_excursions`), each said with its frames; the segment avoids them too."""
    problems = [
        f"flight {p.start + offset:.2f}-{p.end + offset:.2f} s (both feet {100 * p.peak:.0f} cm up): the Nao"
        " cannot jump; the replay keeps its feet on the floor"
        for p in schedule.flight
    ]
    blocked = [(p.start, p.end) for p in schedule.flight]
    for name, excursion, spans in limits or []:
        shown = ", ".join(f"{a + offset:.2f}-{b + offset:.2f} s" for a, b in spans[:3])
        more = f" and {len(spans) - 3} more" if len(spans) > 3 else ""
        problems.append(
            f"{name} beyond the robot's range by up to {math.degrees(excursion):.0f} deg ({shown}{more}): the joint"
            " stops at its limit there, the pose is not the captured one"
        )
        blocked += spans
    if schedule.spins:
        span = schedule.turn_span or (0.0, duration)
        problems.append(
            f"turns {math.degrees(schedule.turn):.0f} deg about the vertical ({span[0] + offset:.2f}-{span[1] + offset:.2f} s,"
            " the hips' heading): a Nao turns its torso over a planted foot by its HipYawPitch only (about 57 deg one way,"
            " 33 the other); the replay pivots on a foot (the planted foot slides) or does not turn"
        )
        blocked.append(span)
    if schedule.walks:
        problems.append(
            f"travels {schedule.travel:.2f} m in {schedule.steps} steps (a walk or a jump forward): a replay"
            " from a standing start stays in place"
        )
    if not problems:
        return problems, None
    if schedule.walks:
        return problems, None  # a walk: no part of it both travels less and keeps the motion's point
    t, best = 0.0, (0.0, 0.0)
    for a, b in sorted(blocked):
        if a - t > best[1] - best[0]:
            best = (t, a)
        t = max(t, b)
    if duration - t > best[1] - best[0]:
        best = (t, duration)
    return problems, ((best[0] + offset, best[1] + offset) if best[1] - best[0] >= 0.5 else None)


FEASIBILITY_KINDS = ("flight", "limits", "spin", "walk")
"""What a replay from a standing start cannot do: leave the floor, reach a captured angle beyond the robot's range, turn
on its feet beyond :data:`MAX_TURN`, travel in steps (:func:`feasibility`)."""


@dataclass(frozen=True)
class Feasibility:
    """What the robot cannot do of a motion (:func:`motion_feasibility`).

    Attributes:
        problems: each thing it cannot do, in words (times in the capture's clock).
        segment: (start, end) s in the capture's clock of the longest feasible segment (None: all of it is feasible, or
            no such segment of at least 0.5 s exists).
        never_plain: a flight or a walk: the success test fails such a result in its reasons.
        kinds: which of :data:`FEASIBILITY_KINDS` the problems are, in that order, each once.
    """

    problems: tuple[str, ...]
    segment: tuple[float, float] | None
    never_plain: bool
    kinds: tuple[str, ...] = ()


def motion_feasibility(motion: Motion) -> Feasibility:
    """What the robot cannot do of ``motion`` (:func:`feasibility`: flight, a walk, a spin, joint limits it lacks), with
    the longest feasible segment, in the capture's clock (flight, walks and spins need a source skeleton, the joint
    limits the mapping's clamp report)."""
    limits = joint_limit_excursions(motion)
    if motion.skeleton is None and not limits:
        return Feasibility((), None, False)
    offset = float((motion.meta.get("segment") or {}).get("first_frame_s") or 0.0)
    schedule = (
        contact_schedule(motion.skeleton, motion.fps)
        if motion.skeleton is not None
        else ContactSchedule(float(motion.fps), 0.0, np.zeros((motion.num_frames, 2), dtype=bool), {}, (), 0.0, 0)
    )
    problems, segment = feasibility(schedule, motion.duration, offset, limits)
    found = {"flight": bool(schedule.flight), "limits": bool(limits), "spin": schedule.spins, "walk": schedule.walks}
    return Feasibility(
        tuple(problems),
        segment if problems else None,
        bool(schedule.flight or schedule.walks),
        tuple(k for k in FEASIBILITY_KINDS if found[k]),
    )


def feasibility_notes(motion: Motion) -> list[str]:
    """:func:`motion_feasibility` as the command line's notes before a search (the segment as ``--start``/``--end``);
    [] when all of it is feasible."""
    f = motion_feasibility(motion)
    out = [f"note: the robot cannot reproduce this: {p}" for p in f.problems]
    if f.segment is not None:
        out.append(f"note: feasible segment: --start {f.segment[0]:.2f} --end {f.segment[1]:.2f}")
    if f.never_plain:
        out.append("note: the success test says so in its reasons; such a result is never a plain success")
    return out
