"""Balance feedback during playback: the torso's deviation from its own nominal replay, fed back to the legs.

Real Nao teams play keyframe motions with a loop closed on the IMU (``../shared/reference/robustness.md``
§3): B-Human's KickEngine adds a gyro PID's output to hip and ankle pitch and roll (the gyro low-passed
0.3 new / 0.7 old), HULKs' stand-up and walk add 0.05-0.12 rad per rad/s to the ankle pitch with a
0.05 rad cap, UPennalizers feed the gyro to ankle, knee and hip with a +-5 deg cap. Here the loop acts
on the *deviation* from the motion's reference: the torso's roll and pitch and its angular velocity
in the result's nominal replay (:class:`FeedbackReference`, recorded once; an agent reads the same
from its IMU). Per 20 ms agent cycle, after the cycle's physics:

    e_tilt = (roll, pitch) - reference                       (rad)
    e_rate <- s (w - w_reference) + (1 - s) e_rate           (w: torso rate in the torso frame, rad/s)
    AnklePitch += clip(k_ap e_rate,y + t_ap e_tilt,pitch),  HipPitch += clip(k_hp ... + t_hp ...)
    AnkleRoll  += clip(k_ar e_rate,x + t_ar e_tilt,roll),   HipRoll  += clip(k_hr ... + t_hr ...)

on both legs, each joint's correction clipped to +-``max_correction`` rad, the sum clipped to the joint
range; the correction enters the next cycle's command and goes through the controller's delay like any
command. In the nominal world the deviation is zero, so the nominal replay *is* the open-loop one: the
law only acts when the world differs. Without a reference the deviation is from upright and still
(a plain gyro and tilt loop). A positive pitch (rate) is the torso tipping forward (about +y, z up), a
positive roll tipping to the right (about +x); in NAOqi signs a larger AnklePitch (toes down) pushes the
body back and a larger roll of both legs moves it to the left over the feet, so gains that oppose a tip
are positive (``tests/test_feedback.py`` checks it in physics). A SimSpark agent reads the rate from its
``GYR`` perceptor, a real Nao from ``InertialSensor/GyroscopeX/Y`` and ``AngleX/Y``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from nao_workbench.sim.joints import NUM_JOINTS, joint_index

__all__ = [
    "FEEDBACK_JOINTS",
    "FEEDBACK_MODES",
    "GAIN_AXES",
    "GAIN_NAMES",
    "BalanceFeedback",
    "FeedbackReference",
    "MAX_GAIN",
    "STARTING_FEEDBACK",
    "feedback_corrections",
]

RATE_GAINS: tuple[str, ...] = ("ankle_pitch", "hip_pitch", "ankle_roll", "hip_roll")
"""The rate gains, rad per rad/s of torso-rate deviation, in :meth:`BalanceFeedback.gains` order."""

TILT_GAINS: tuple[str, ...] = ("tilt_ankle_pitch", "tilt_hip_pitch", "tilt_ankle_roll", "tilt_hip_roll")
"""The tilt gains, rad per rad of torso-tilt deviation, after the rate gains."""

GAIN_NAMES: tuple[str, ...] = RATE_GAINS + TILT_GAINS
"""All 8 gains in the order of :meth:`BalanceFeedback.gains`."""

GAIN_AXES: tuple[int, ...] = (1, 1, 0, 0)
"""The torso axis each joint kind answers (ankle pitch, hip pitch, ankle roll, hip roll): 0 = roll
(about x), 1 = pitch (about y)."""

FEEDBACK_JOINTS: tuple[tuple[str, int], ...] = (
    ("LAnklePitch", 0),
    ("RAnklePitch", 0),
    ("LHipPitch", 1),
    ("RHipPitch", 1),
    ("LAnkleRoll", 2),
    ("RAnkleRoll", 2),
    ("LHipRoll", 3),
    ("RHipRoll", 3),
)
"""(joint, joint kind: index into :data:`RATE_GAINS` / :data:`TILT_GAINS`) of every corrected joint."""

MAX_GAIN = 2.0
"""Largest accepted |gain| (rad per rad/s or rad per rad); the HULKs' largest rate gain is 0.12."""


@dataclass(frozen=True)
class BalanceFeedback:
    """Gains, filter and cap of the balance feedback (see the module docstring).

    Attributes:
        ankle_pitch, hip_pitch: rad of AnklePitch / HipPitch per rad/s of torso pitch-rate deviation.
        ankle_roll, hip_roll: rad of AnkleRoll / HipRoll per rad/s of torso roll-rate deviation.
        tilt_ankle_pitch, tilt_hip_pitch, tilt_ankle_roll, tilt_hip_roll: the same joints per rad of
            torso pitch / roll deviation.
        smoothing: weight of the newest rate reading in the low-pass, 0-1 (B-Human 0.3, HULKs 0.4).
        max_correction: cap of each joint's correction, rad (HULKs' walk: 0.05).
    """

    ankle_pitch: float = 0.0
    hip_pitch: float = 0.0
    ankle_roll: float = 0.0
    hip_roll: float = 0.0
    tilt_ankle_pitch: float = 0.0
    tilt_hip_pitch: float = 0.0
    tilt_ankle_roll: float = 0.0
    tilt_hip_roll: float = 0.0
    smoothing: float = 0.3
    max_correction: float = 0.05

    def __post_init__(self) -> None:
        for name in GAIN_NAMES:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and abs(v) <= MAX_GAIN):
                raise ValueError(f"balance feedback {name} must be within +-{MAX_GAIN}, got {v!r}")
        if not (0.0 < self.smoothing <= 1.0):
            raise ValueError(f"balance feedback smoothing must be within (0, 1], got {self.smoothing!r}")
        if not (0.0 < self.max_correction <= 0.5):
            raise ValueError(
                f"balance feedback max_correction must be within (0, 0.5] rad, got {self.max_correction!r}"
            )

    def gains(self) -> np.ndarray:
        """(8,) the gains in :data:`GAIN_NAMES` order."""
        return np.array([getattr(self, n) for n in GAIN_NAMES], dtype=float)

    def with_gains(self, gains: "np.ndarray | list[float] | tuple[float, ...]") -> "BalanceFeedback":
        """This filter and cap with the 8 ``gains`` (:data:`GAIN_NAMES` order)."""
        g = [float(x) for x in np.asarray(gains, dtype=float).ravel()]
        if len(g) != len(GAIN_NAMES):
            raise ValueError(f"balance feedback needs {len(GAIN_NAMES)} gains ({', '.join(GAIN_NAMES)}), got {len(g)}")
        return BalanceFeedback(
            **dict(zip(GAIN_NAMES, g, strict=True)), smoothing=self.smoothing, max_correction=self.max_correction
        )

    @property
    def active(self) -> bool:
        """Whether any gain is non-zero."""
        return bool(np.any(self.gains() != 0.0))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: "dict[str, Any] | None") -> "BalanceFeedback | None":
        """The feedback stored by :meth:`to_dict` (None for None); unknown keys are an error naming the valid ones."""
        if d is None:
            return None
        valid = set(GAIN_NAMES) | {"smoothing", "max_correction"}
        unknown = sorted(set(d) - valid)
        if unknown:
            raise ValueError(f"balance feedback has unknown keys {unknown}; valid keys: {', '.join(sorted(valid))}")
        return cls(**{k: float(v) for k, v in d.items()})

    def describe(self) -> str:
        """One line for summaries and sidecars."""
        rate = ", ".join(f"{n} {getattr(self, n):+.3f}" for n in RATE_GAINS)
        tilt = ", ".join(f"{n[5:]} {getattr(self, n):+.3f}" for n in TILT_GAINS)
        return (
            f"balance feedback (rate: {rate} rad per rad/s; tilt: {tilt} rad per rad; low-pass {self.smoothing:g},"
            f" cap {self.max_correction:g} rad)"
        )


@dataclass(frozen=True, eq=False)
class FeedbackReference:
    """What the torso does in a motion's nominal replay, per recorded 20 ms frame (motion + hold + any extra).

    Attributes:
        tilt: (F, 2) torso roll and pitch, rad.
        rate: (F, 3) torso angular velocity in the torso frame, rad/s.
    """

    tilt: np.ndarray
    rate: np.ndarray

    def __post_init__(self) -> None:
        t, r = np.asarray(self.tilt, float), np.asarray(self.rate, float)
        if t.ndim != 2 or t.shape[1] != 2 or r.shape != (t.shape[0], 3) or t.shape[0] < 1:
            raise ValueError(f"a feedback reference needs (F, 2) tilt and (F, 3) rate, got {t.shape} and {r.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(r))):
            raise ValueError("a feedback reference must be finite")
        object.__setattr__(self, "tilt", t)
        object.__setattr__(self, "rate", r)

    @property
    def num_frames(self) -> int:
        return int(self.tilt.shape[0])

    def to_dict(self) -> dict[str, list[list[float]]]:
        """JSON form (full precision: JSON floats read back bit for bit)."""
        return {"tilt": self.tilt.tolist(), "rate": self.rate.tolist()}

    @classmethod
    def from_dict(cls, d: "dict[str, Any] | None") -> "FeedbackReference | None":
        if d is None:
            return None
        try:
            return cls(np.asarray(d["tilt"], dtype=float), np.asarray(d["rate"], dtype=float))
        except (KeyError, TypeError) as e:
            raise ValueError(f"a feedback reference needs 'tilt' and 'rate' arrays: {e}") from None


_KIND_TO_JOINT = np.zeros((len(RATE_GAINS), NUM_JOINTS))
for _joint, _kind in FEEDBACK_JOINTS:
    _KIND_TO_JOINT[_kind, joint_index(_joint)] = 1.0


def feedback_corrections(gains: np.ndarray, tilt_error: np.ndarray, rate_error: np.ndarray, cap: float) -> np.ndarray:
    """(B, 22) joint corrections, rad, of (B, 8) ``gains`` for (B, 2) tilt and (B, 3) rate deviations."""
    axes = list(GAIN_AXES)
    # GAIN_AXES index (roll, pitch) for the tilt, and (x, y) of the rate: the same numbers
    per_kind = gains[:, :4] * rate_error[:, axes] + gains[:, 4:] * tilt_error[:, axes]
    return np.clip(per_kind, -cap, cap) @ _KIND_TO_JOINT


STARTING_FEEDBACK = BalanceFeedback(ankle_pitch=0.05, ankle_roll=0.05, tilt_ankle_pitch=0.3, tilt_ankle_roll=0.3)
"""The law a run with feedback starts from: HULKs' walk gain on the ankle pitch (0.05 rad per rad/s, cap
0.05 rad), the same on the ankle roll, 0.3 rad per rad of tilt deviation on both ankles (a 2 deg lean
answered with 0.6 deg), the hips open (B-Human adds to both; the ankles alone move the centre of pressure
under a standing foot), B-Human's low-pass (0.3 new)."""

FEEDBACK_MODES: tuple[str, ...] = ("off", "fixed", "tuned")
"""How a run uses feedback: ``off`` (open loop), ``fixed`` (:data:`STARTING_FEEDBACK`), ``tuned`` (its 8 gains
searched beside the traces, from :data:`STARTING_FEEDBACK`)."""
