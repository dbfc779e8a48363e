"""The Nao's 22 hinge joints: NAOqi names and signs, SimSpark names and signs, ranges.

Inside the project every angle uses the NAOqi name, the NAOqi positive direction and
radians. SimSpark (rcssserver3d 0.7) names and signs appear only at the edges
(exporters, readers of SimSpark logs): ``naoqi_angle = sign * simspark_angle``.
Numbers from ``shared/reference/nao-model.md`` §1.3 (SimSpark ranges, converted to
NAOqi signs: an inverted joint's range is negated and swapped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "JointSpec",
    "JOINTS",
    "JOINT_NAMES",
    "NUM_JOINTS",
    "LEG_JOINTS",
    "ARM_JOINTS",
    "HEAD_JOINTS",
    "joint_index",
    "joint_indices",
    "lower_limits",
    "upper_limits",
    "naoqi_to_simspark",
    "simspark_to_naoqi",
    "ClampReport",
    "CLAMP_TOLERANCE",
    "clamp_to_ranges",
]


@dataclass(frozen=True)
class JointSpec:
    """One hinge joint.

    Attributes:
        name: NAOqi name, e.g. ``"LKneePitch"``.
        perceptor: SimSpark hinge perceptor name, e.g. ``"llj4"``.
        effector: SimSpark hinge effector name, e.g. ``"lle4"``.
        sign: ``+1`` or ``-1`` with ``naoqi = sign * simspark``.
        lower: lower limit, rad, NAOqi sign.
        upper: upper limit, rad, NAOqi sign.
    """

    name: str
    perceptor: str
    effector: str
    sign: int
    lower: float
    upper: float


def _spec(name: str, per: str, eff: str, sign: int, sim_lo_deg: float, sim_hi_deg: float) -> JointSpec:
    lo, hi = sorted((sign * sim_lo_deg, sign * sim_hi_deg))
    return JointSpec(name, per, eff, sign, math.radians(lo), math.radians(hi))


# Order: NAOqi's body order without wrists and hands (head, left arm, right arm, left leg, right leg).
JOINTS: tuple[JointSpec, ...] = (
    _spec("HeadYaw", "hj1", "he1", +1, -120, 120),
    _spec("HeadPitch", "hj2", "he2", -1, -45, 45),
    _spec("LShoulderPitch", "laj1", "lae1", -1, -120, 120),
    _spec("LShoulderRoll", "laj2", "lae2", +1, -1, 95),
    _spec("LElbowYaw", "laj3", "lae3", +1, -120, 120),
    _spec("LElbowRoll", "laj4", "lae4", +1, -90, 1),
    _spec("RShoulderPitch", "raj1", "rae1", -1, -120, 120),
    _spec("RShoulderRoll", "raj2", "rae2", +1, -95, 1),
    _spec("RElbowYaw", "raj3", "rae3", +1, -120, 120),
    _spec("RElbowRoll", "raj4", "rae4", +1, -1, 90),
    _spec("LHipYawPitch", "llj1", "lle1", +1, -90, 1),
    _spec("LHipRoll", "llj2", "lle2", +1, -25, 45),
    _spec("LHipPitch", "llj3", "lle3", -1, -25, 100),
    _spec("LKneePitch", "llj4", "lle4", -1, -130, 1),
    _spec("LAnklePitch", "llj5", "lle5", -1, -45, 75),
    _spec("LAnkleRoll", "llj6", "lle6", +1, -45, 25),
    _spec("RHipYawPitch", "rlj1", "rle1", +1, -90, 1),
    _spec("RHipRoll", "rlj2", "rle2", +1, -45, 25),
    _spec("RHipPitch", "rlj3", "rle3", -1, -25, 100),
    _spec("RKneePitch", "rlj4", "rle4", -1, -130, 1),
    _spec("RAnklePitch", "rlj5", "rle5", -1, -45, 75),
    _spec("RAnkleRoll", "rlj6", "rle6", +1, -25, 45),
)

JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
NUM_JOINTS = len(JOINTS)
HEAD_JOINTS: tuple[str, ...] = JOINT_NAMES[0:2]
ARM_JOINTS: tuple[str, ...] = JOINT_NAMES[2:10]
LEG_JOINTS: tuple[str, ...] = JOINT_NAMES[10:22]

_INDEX = {n: i for i, n in enumerate(JOINT_NAMES)}
_SIGN = np.array([j.sign for j in JOINTS], dtype=float)


def joint_index(name: str) -> int:
    """Index of a NAOqi joint name in :data:`JOINT_NAMES`; raises ``KeyError`` listing valid names."""
    try:
        return _INDEX[name]
    except KeyError:
        raise KeyError(f"unknown joint {name!r}; valid joints: {', '.join(JOINT_NAMES)}") from None


def joint_indices(names: "tuple[str, ...] | list[str]") -> np.ndarray:
    """Indices of several joint names, in the order given."""
    return np.array([joint_index(n) for n in names], dtype=int)


def lower_limits() -> np.ndarray:
    """Lower joint limits, rad, shape (22,)."""
    return np.array([j.lower for j in JOINTS])


def upper_limits() -> np.ndarray:
    """Upper joint limits, rad, shape (22,)."""
    return np.array([j.upper for j in JOINTS])


def naoqi_to_simspark(angles: np.ndarray) -> np.ndarray:
    """Convert (..., 22) NAOqi-signed angles to SimSpark signs (same unit)."""
    return np.asarray(angles, dtype=float) * _SIGN


def simspark_to_naoqi(angles: np.ndarray) -> np.ndarray:
    """Convert (..., 22) SimSpark-signed angles to NAOqi signs (same unit)."""
    return np.asarray(angles, dtype=float) * _SIGN


ClampReport = dict[str, dict[str, float]]
"""Per clamped joint: ``max_excursion_rad`` and ``max_excursion_deg`` (largest distance beyond the
range), ``frames`` (how many frames were clamped) and ``share`` (that many as a share of all frames).
Joints that needed no clamping are absent."""

CLAMP_TOLERANCE = 1e-9
"""Excursions below this, rad, are rounding, not clamping."""


def clamp_to_ranges(
    angles: np.ndarray,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    names: tuple[str, ...] = JOINT_NAMES,
) -> tuple[np.ndarray, ClampReport]:
    """Clamp (T, J) angles (rad) to [lower, upper] per joint (default: the simulated Nao's ranges).

    The one clamp of the project: the mapping (simulated ranges) and the exporters (SimSpark or
    the real Nao's ranges) report what they clamped in the same :data:`ClampReport` form.
    """
    a = np.asarray(angles, dtype=float)
    lo = lower_limits() if lower is None else np.asarray(lower, dtype=float)
    hi = upper_limits() if upper is None else np.asarray(upper, dtype=float)
    clamped = np.clip(a, lo, hi)
    excursion = np.abs(a - clamped)
    report: ClampReport = {}
    for k, name in enumerate(names):
        over = excursion[:, k] > CLAMP_TOLERANCE
        if over.any():
            worst = float(excursion[:, k].max())
            report[name] = {
                "max_excursion_rad": worst,
                "max_excursion_deg": math.degrees(worst),
                "frames": int(np.count_nonzero(over)),
                "share": float(over.mean()),
            }
    return clamped, report
