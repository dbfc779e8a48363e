"""Independent forward kinematics of the SimSpark Nao (rcssserver3d 0.7, robot type 0), numpy only.

Built only from the numbers in shared/reference/nao-model.md §1.2 (body offsets) and §1.3
(hinge anchors and axes), in the SimSpark frame: x = robot's right, y = forward, z = up,
origin at the torso centre, torso fixed. Nothing here comes from the project's joint tables
or the MuJoCo model, so it can check both.

Every body is built at its absolute zero-pose position with no rotation, and each hinge's
anchor and axis are given in that pose (§1.1). A positive angle rotates the child right-handedly
about the axis relative to the parent (§1.3, "Sign rule"). So the world position of a point of
body b is a product of exponentials: starting from its zero-pose position, apply
``p <- a_i + Rot(w_i, q_i) (p - a_i)`` for the hinges i of b's chain, from the one next to b
out to the torso (anchor a_i, unit axis w_i, angle q_i).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["BODY_CENTRES", "CHAINS", "HINGES", "simspark_fk", "rotation", "END_BODIES"]

_S = 0.7071  # the axis component as printed in §1.3


def _mirror(p: tuple[float, float, float], side: str) -> np.ndarray:
    """Right-side numbers as printed; the left side mirrors X (LRFactor -1)."""
    x, y, z = p
    return np.array([x if side == "r" else -x, y, z], dtype=float)


def _add(*parts: tuple[float, float, float]) -> tuple[float, float, float]:
    return tuple(float(v) for v in np.sum(np.array(parts, dtype=float), axis=0))  # type: ignore[return-value]


# §1.2 offsets to the parent (right side), summed into absolute zero-pose centres.
_SHOULDER = (0.098, 0.0, 0.075)
_UPPERARM = _add(_SHOULDER, (0.01, 0.02, 0.0))
_ELBOW = _add(_UPPERARM, (-0.01, 0.07, 0.009))
_LOWERARM = _add(_ELBOW, (0.0, 0.05, 0.0))
_HIP = (0.055, -0.01, -0.115)  # hip1 = hip2
_THIGH = _add(_HIP, (0.0, 0.01, -0.04))
_SHANK = _add(_THIGH, (0.0, 0.005, -0.125))
_ANKLE = _add(_SHANK, (0.0, -0.01, -0.055))
_FOOT = _add(_ANKLE, (0.0, 0.03, -0.04))
_NECK = (0.0, 0.0, 0.09)
_HEAD = _add(_NECK, (0.0, 0.0, 0.065))

BODY_CENTRES: dict[str, np.ndarray] = {
    "head": np.array(_HEAD),
    **{f"{s}_lowerarm": _mirror(_LOWERARM, s) for s in "lr"},
    **{f"{s}_foot": _mirror(_FOOT, s) for s in "lr"},
    **{f"{s}_shank": _mirror(_SHANK, s) for s in "lr"},
    **{f"{s}_thigh": _mirror(_THIGH, s) for s in "lr"},
    **{f"{s}_upperarm": _mirror(_UPPERARM, s) for s in "lr"},
}
"""Zero-pose body centres, m, SimSpark frame."""

END_BODIES: tuple[str, ...] = ("head", "l_lowerarm", "r_lowerarm", "l_foot", "r_foot")
"""The bodies :func:`simspark_fk` returns: head, hands (lower-arm centres), feet (foot centres)."""


def _hinges() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """§1.3: perceptor name -> (anchor abs, m; axis), SimSpark frame."""
    h: dict[str, tuple[np.ndarray, np.ndarray]] = {
        "hj1": (np.array([0.0, 0.0, 0.09]), np.array([0.0, 0.0, 1.0])),
        "hj2": (np.array([0.0, 0.0, 0.15]), np.array([1.0, 0.0, 0.0])),
    }
    for s in "lr":
        shoulder, elbow = _mirror((0.098, 0.0, 0.075), s), _mirror((0.098, 0.09, 0.084), s)
        hip = _mirror((0.055, -0.01, -0.115), s)
        h[f"{s}aj1"] = (shoulder, np.array([1.0, 0.0, 0.0]))
        h[f"{s}aj2"] = (shoulder, np.array([0.0, 0.0, 1.0]))
        h[f"{s}aj3"] = (elbow, np.array([0.0, 1.0, 0.0]))
        h[f"{s}aj4"] = (elbow, np.array([0.0, 0.0, 1.0]))
        yaw_pitch = np.array([-_S, 0.0, _S]) if s == "r" else np.array([-_S, 0.0, -_S])
        h[f"{s}lj1"] = (hip, yaw_pitch / np.linalg.norm(yaw_pitch))
        h[f"{s}lj2"] = (hip, np.array([0.0, 1.0, 0.0]))
        h[f"{s}lj3"] = (hip, np.array([1.0, 0.0, 0.0]))
        h[f"{s}lj4"] = (_mirror((0.055, -0.005, -0.235), s), np.array([1.0, 0.0, 0.0]))
        h[f"{s}lj5"] = (_mirror((0.055, -0.005, -0.335), s), np.array([1.0, 0.0, 0.0]))
        h[f"{s}lj6"] = (_mirror((0.055, -0.005, -0.340), s), np.array([0.0, 1.0, 0.0]))
    return h


HINGES: dict[str, tuple[np.ndarray, np.ndarray]] = _hinges()
"""Perceptor name -> (anchor, unit axis) at the zero pose, SimSpark frame."""

CHAINS: dict[str, tuple[str, ...]] = {
    "head": ("hj1", "hj2"),
    **{f"{s}_upperarm": (f"{s}aj1", f"{s}aj2") for s in "lr"},
    **{f"{s}_lowerarm": (f"{s}aj1", f"{s}aj2", f"{s}aj3", f"{s}aj4") for s in "lr"},
    **{f"{s}_thigh": (f"{s}lj1", f"{s}lj2", f"{s}lj3") for s in "lr"},
    **{f"{s}_shank": (f"{s}lj1", f"{s}lj2", f"{s}lj3", f"{s}lj4") for s in "lr"},
    **{f"{s}_foot": tuple(f"{s}lj{i}" for i in range(1, 7)) for s in "lr"},
}
"""Hinges from the torso out to each body (perceptor names)."""


def rotation(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Right-handed rotation matrix about a unit ``axis`` by ``angle_rad`` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


def _perceptor(name: str) -> str:
    """Perceptor name of a perceptor or effector name (``he1`` -> ``hj1``, ``lae1`` -> ``laj1``)."""
    if name in HINGES:
        return name
    per = name[:-2] + "j" + name[-1] if len(name) >= 3 and name[-2] == "e" else name
    if per not in HINGES:
        raise KeyError(f"unknown SimSpark joint {name!r}; valid perceptors: {', '.join(HINGES)}")
    return per


def simspark_fk(pose_deg: Mapping[str, float], bodies: tuple[str, ...] = END_BODIES) -> dict[str, np.ndarray]:
    """World positions (m, SimSpark frame, torso centre at the origin) of body centres for a pose.

    Args:
        pose_deg: SimSpark joint angles in degrees with SimSpark signs, keyed by perceptor
            (``llj3``) or effector (``lle3``) name; missing joints are 0.
        bodies: body names, keys of :data:`CHAINS` (default: head, hands, feet).
    """
    q = {_perceptor(k): float(np.radians(v)) for k, v in pose_deg.items()}
    out: dict[str, np.ndarray] = {}
    for body in bodies:
        p = BODY_CENTRES[body].copy()
        for hinge in reversed(CHAINS[body]):
            anchor, axis = HINGES[hinge]
            p = anchor + rotation(axis, q.get(hinge, 0.0)) @ (p - anchor)
        out[body] = p
    return out
