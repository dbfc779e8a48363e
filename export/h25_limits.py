"""Joint ranges of the real NAO H25 V5 (NAOqi names and signs), the target of the NAOqi exports.

From nao-model.md §2.2 (Aldebaran H25 joints page, V5 = V4 = V3.3). HeadPitch uses the simple
range −38.5..29.5° (the real robot narrows it further with a yaw-dependent table).
"""

from __future__ import annotations

import math

import numpy as np

from nao_workbench.sim.joints import JOINT_NAMES

__all__ = ["H25_V5_RANGES_DEG", "h25_lower_limits", "h25_upper_limits"]

H25_V5_RANGES_DEG: dict[str, tuple[float, float]] = {
    "HeadYaw": (-119.5, 119.5),
    "HeadPitch": (-38.5, 29.5),
    "LShoulderPitch": (-119.5, 119.5),
    "LShoulderRoll": (-18.0, 76.0),
    "LElbowYaw": (-119.5, 119.5),
    "LElbowRoll": (-88.5, -2.0),
    "RShoulderPitch": (-119.5, 119.5),
    "RShoulderRoll": (-76.0, 18.0),
    "RElbowYaw": (-119.5, 119.5),
    "RElbowRoll": (2.0, 88.5),
    "LHipYawPitch": (-65.62, 42.44),
    "LHipRoll": (-21.74, 45.29),
    "LHipPitch": (-88.00, 27.73),
    "LKneePitch": (-5.29, 121.04),
    "LAnklePitch": (-68.15, 52.86),
    "LAnkleRoll": (-22.79, 44.06),
    "RHipYawPitch": (-65.62, 42.44),
    "RHipRoll": (-45.29, 21.74),
    "RHipPitch": (-88.00, 27.73),
    "RKneePitch": (-5.29, 121.04),
    "RAnklePitch": (-67.97, 53.40),
    "RAnkleRoll": (-44.06, 22.79),
}
"""(lower, upper) per NAOqi joint, deg."""

assert set(H25_V5_RANGES_DEG) == set(JOINT_NAMES)


def h25_lower_limits() -> np.ndarray:
    """(22,) lower limits of the real H25 V5, rad, in :data:`sim.joints.JOINT_NAMES` order."""
    return np.array([math.radians(H25_V5_RANGES_DEG[n][0]) for n in JOINT_NAMES])


def h25_upper_limits() -> np.ndarray:
    """(22,) upper limits of the real H25 V5, rad, in :data:`sim.joints.JOINT_NAMES` order."""
    return np.array([math.radians(H25_V5_RANGES_DEG[n][1]) for n in JOINT_NAMES])
