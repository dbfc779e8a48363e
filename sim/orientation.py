"""Torso orientation as (roll, pitch, yaw), rad, z up, x forward, y left.

Convention (used for the robot and for the captured human alike): the orientation ``R``
(columns = forward, left, up axes of the torso in the world) is ``Rz(yaw) Ry(pitch) Rx(roll)``.
Positive pitch leans forward, positive roll leans to the right (rotation about +x).
"""

from __future__ import annotations

import numpy as np

__all__ = ["rpy_from_quat", "rpy_from_matrix", "tilt_from_quat"]


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 3) (roll, pitch, yaw), rad."""
    R = np.asarray(R, dtype=float)
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def rpy_from_quat(q: np.ndarray) -> np.ndarray:
    """(..., 4) MuJoCo quaternions (w, x, y, z) -> (..., 3) (roll, pitch, yaw), rad."""
    return rpy_from_matrix(_quat_to_matrix(q))


def tilt_from_quat(q: np.ndarray) -> np.ndarray:
    """(..., 4) MuJoCo quaternions -> (..., 2) (roll, pitch), rad: :func:`rpy_from_quat` without the yaw and the
    rest of the matrix (the same arithmetic on the third row, cheap enough for every 20 ms cycle of a batch)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    pitch = np.arcsin(np.clip(-(2 * (x * z - w * y)), -1.0, 1.0))
    roll = np.arctan2(2 * (y * z + w * x), 1 - 2 * (x * x + y * y))
    return np.stack([roll, pitch], axis=-1)
