"""Which leg joints the search leaves as captured: the method follows the capture's contact schedule.

``ours`` commands a swinging leg's hip pitch, hip roll and knee as captured (``keep_moving_leg``), so the search
balances the robot with the other traces and cannot give the kick or the lift up. Which leg swings, and when, comes
from the capture's contact schedule in the world frame (:func:`sim.contacts.contact_schedule`):

* a foot **swings** when it has a lifted phase at least :data:`SWING_LIFT` up (human scale, above the capture's floor):
  lifts, kicks, a retiré, an arabesque (37-125 cm in ``examples/catalogue.toml``), not the 10-15 cm of a step, a
  shuffle, a jumping jack or a tracker's jitter;
* **one** swinging foot: that leg's three joints are not searched at all (commanded as captured over the whole motion;
  the method as measured in ``docs/results/ablation.md``);
* **both** feet swing, in turn (alternating knee raises) or at once (a jump): each leg's three joints are searched
  while its foot is down and commanded as captured while it is up: the search correction is faded out over
  :data:`SWING_RAMP` before each of the foot's lifted phases and back in after it (a per-frame weight, :attr:`SwingLegs.weights`),
  so each leg is corrected while it is the stance leg and double support is searched on both;
* **no** swinging foot (a squat, a lean, the arms only): every leg joint is searched.

A motion without a source skeleton (a project motion file) has no schedule: the leg whose ankle rises the most above the
other in the torso frame (:attr:`sim.metrics.ReferenceFeatures.moving_leg`) is kept, as before the schedule existed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from nao_workbench.sim.contacts import contact_schedule
from nao_workbench.sim.joints import JOINT_NAMES
from nao_workbench.sim.metrics import reference_features
from nao_workbench.sim.motion import Motion

__all__ = ["SWING_LIFT", "SWING_RAMP", "KEPT_JOINTS", "SwingLegs", "swing_legs"]

SWING_LIFT = 0.20
"""m: a foot swings when one of its lifted phases peaks this far above the capture's floor (human scale)."""
SWING_RAMP = 0.1
"""s: the search correction of a swinging leg fades out over this long before its lifted phase and back in after it."""
KEPT_JOINTS = ("HipPitch", "HipRoll", "KneePitch")
"""The joints of a swinging leg commanded as captured (with the ``L`` / ``R`` prefix)."""


@dataclass(frozen=True, eq=False)
class SwingLegs:
    """What the search leaves as captured (see the module docstring).

    Attributes:
        legs: the swinging legs (``"left"``, ``"right"``), in that order.
        kept: joints not searched at all (commanded as captured over the whole motion).
        weights: (T, 22) per frame and joint, the share of the search's correction that is commanded (1: searched,
            0: as captured); None when no joint is phased.
        phased: joints searched only while their foot is down (their weight column goes to 0 while it is up).
        reason: the decision in words, for the run's summary.
    """

    legs: tuple[str, ...]
    kept: tuple[str, ...]
    weights: np.ndarray | None = field(default=None, repr=False)
    phased: tuple[str, ...] = ()
    reason: str = ""


def _prefix(leg: str) -> str:
    return "L" if leg == "left" else "R"


def _phase_weight(n: int, fps: float, phases: list[tuple[float, float]]) -> np.ndarray:
    """(n,) 1 while the foot is down, 0 over each (start, end) s lifted phase, cosine ramps of :data:`SWING_RAMP` outside."""
    t = np.arange(n) / fps
    w = np.ones(n)
    for a, b in phases:
        gap = np.maximum(np.maximum(a - t, t - b), 0.0)  # s outside the phase (0 inside)
        ramp = np.where(gap >= SWING_RAMP, 1.0, 0.5 - 0.5 * np.cos(np.pi * np.minimum(gap / SWING_RAMP, 1.0)))
        w = np.minimum(w, ramp)
    return w


def swing_legs(motion: Motion, model: mujoco.MjModel | None = None) -> SwingLegs:
    """The swinging legs of ``motion`` and what the search leaves of them as captured (see the module docstring);
    ``model``: the robot model the torso-frame fallback measures with (default: the Nao's)."""
    if motion.skeleton is None:
        leg = reference_features(motion, model).moving_leg
        if leg is None:
            return SwingLegs((), (), reason="no moving leg (no ankle rises above the other in the torso frame)")
        kept = tuple(_prefix(leg) + j for j in KEPT_JOINTS)
        return SwingLegs(
            (leg,), kept, reason=f"the {leg} leg moves (torso frame, no capture skeleton): kept as captured"
        )
    schedule = contact_schedule(motion.skeleton, motion.fps)
    lifts = {
        leg: [(p.start, p.end) for p in schedule.lifts.get(leg, ()) if p.peak >= SWING_LIFT]
        for leg in ("left", "right")
    }
    legs = tuple(leg for leg in ("left", "right") if lifts[leg])
    if not legs:
        return SwingLegs((), (), reason=f"no foot lifts {100 * SWING_LIFT:.0f} cm: every leg joint searched")
    if len(legs) == 1:
        leg = legs[0]
        kept = tuple(_prefix(leg) + j for j in KEPT_JOINTS)
        return SwingLegs(
            legs, kept, reason=f"the {leg} foot swings: its hip pitch, hip roll and knee as captured, not searched"
        )
    w = np.ones((motion.num_frames, len(JOINT_NAMES)))
    phased: list[str] = []
    for leg in legs:
        col = _phase_weight(motion.num_frames, motion.fps, lifts[leg])
        for j in KEPT_JOINTS:
            name = _prefix(leg) + j
            w[:, JOINT_NAMES.index(name)] = col
            phased.append(name)
    spans = "; ".join(f"{leg} " + ", ".join(f"{a:.2f}-{b:.2f} s" for a, b in lifts[leg]) for leg in legs)
    return SwingLegs(
        legs,
        (),
        w,
        tuple(phased),
        reason=f"both feet swing ({spans}): each leg's hip pitch, hip roll and knee as captured while its foot is up,"
        " searched while it stands",
    )
