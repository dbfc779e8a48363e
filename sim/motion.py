"""`Motion`: the canonical motion type, and its project file format (``.npz`` + JSON header).

A motion is a trace of the 22 NAOqi joint angles (rad) at a fixed frame rate (50 Hz for
everything that is simulated), optionally with the captured human torso orientation
(roll, pitch; rad) per frame and the source skeleton (frames x 15 OpenNI joints x 3, m,
z up) resampled to the same frames, plus metadata.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from nao_workbench.sim.errors import MotionError
from nao_workbench.sim.feedback import BalanceFeedback
from nao_workbench.sim.files.atomic import atomic_write_bytes
from nao_workbench.sim.files.limits import (
    MAX_ABS_ANGLE_RAD,
    MAX_ABS_POSITION_M,
    MAX_HEADER_BYTES,
    MAX_INPUT_BYTES,
    MAX_MOTION_FRAMES,
    check_frame_rate,
    check_frames,
    read_bounded,
)
from nao_workbench.sim.joints import JOINT_NAMES, NUM_JOINTS, lower_limits, upper_limits

__all__ = ["Motion", "SKELETON_JOINTS", "MOTION_FILE_VERSION", "CONTROL_FPS"]

CONTROL_FPS = 50.0
"""Agent cycle rate of SimSpark (Hz); every simulated motion is at this rate."""

MOTION_FILE_VERSION = 1
"""Version of the ``.npz`` motion file; bumped on any incompatible change."""

SKELETON_JOINTS: tuple[str, ...] = (
    "head",
    "neck",
    "torso",
    "l_shoulder",
    "l_elbow",
    "l_hand",
    "r_shoulder",
    "r_elbow",
    "r_hand",
    "l_hip",
    "l_knee",
    "l_foot",
    "r_hip",
    "r_knee",
    "r_foot",
)
"""The 15 OpenNI/NiTE joints in the order used by every skeleton array of the project."""

_FORMAT_TAG = "nao-motion-workbench/motion"


@dataclass(frozen=True, eq=False)
class Motion:
    """A joint-angle motion.

    Attributes:
        angles: (T, 22) joint angles, rad, NAOqi names (:data:`sim.joints.JOINT_NAMES`) and signs.
        fps: frame rate, Hz (50 for simulated motions).
        name: short human-readable name.
        source: where it came from (capture path, run id, ...).
        torso: (T, 2) captured human torso (roll, pitch), rad, or None.
        skeleton: (T, 15, 3) source skeleton, m, z up, joints in :data:`SKELETON_JOINTS` order, or None.
        meta: JSON-serialisable metadata (segment, mapping options, clamping report, ...).
    """

    angles: np.ndarray
    fps: float = CONTROL_FPS
    name: str = "motion"
    source: str = ""
    torso: np.ndarray | None = None
    skeleton: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        try:
            a = np.array(self.angles, dtype=float, copy=True)
        except (TypeError, ValueError) as e:
            raise MotionError(f"motion {self.name!r}: angles are not numbers: {str(e)[:200]}") from None
        if a.ndim != 2 or a.shape[1] != NUM_JOINTS:
            raise MotionError(f"motion {self.name!r}: angles must have shape (frames, {NUM_JOINTS}), got {a.shape}")
        if a.shape[0] < 1:
            raise MotionError(f"motion {self.name!r}: angles has no frames")
        if not np.all(np.isfinite(a)):
            bad = sorted({JOINT_NAMES[j] for j in np.argwhere(~np.isfinite(a))[:, 1]})
            raise MotionError(f"motion {self.name!r}: angles contain NaN or inf in joints {', '.join(bad)}")
        if (
            isinstance(self.fps, bool)
            or not isinstance(self.fps, (int, float, np.number))
            or not (np.isfinite(self.fps) and self.fps > 0)
        ):
            raise MotionError(f"motion {self.name!r}: fps must be a positive number, got {self.fps}")
        a.setflags(write=False)
        object.__setattr__(self, "angles", a)
        object.__setattr__(self, "fps", float(self.fps))
        if self.torso is not None:
            try:
                t = np.array(self.torso, dtype=float, copy=True)
            except (TypeError, ValueError) as e:
                raise MotionError(f"motion {self.name!r}: torso values are not numbers: {str(e)[:200]}") from None
            if t.shape != (a.shape[0], 2):
                raise MotionError(f"motion {self.name!r}: torso must have shape ({a.shape[0]}, 2), got {t.shape}")
            if not np.all(np.isfinite(t)):
                raise MotionError(f"motion {self.name!r}: torso orientation contains NaN or inf")
            t.setflags(write=False)
            object.__setattr__(self, "torso", t)
        if self.skeleton is not None:
            try:
                s = np.array(self.skeleton, dtype=float, copy=True)
            except (TypeError, ValueError) as e:
                raise MotionError(f"motion {self.name!r}: skeleton values are not numbers: {str(e)[:200]}") from None
            if s.shape != (a.shape[0], len(SKELETON_JOINTS), 3):
                raise MotionError(
                    f"motion {self.name!r}: skeleton must have shape ({a.shape[0]}, {len(SKELETON_JOINTS)}, 3), got {s.shape}"
                )
            s.setflags(write=False)
            object.__setattr__(self, "skeleton", s)
        try:
            json.dumps(self.meta)
        except (TypeError, ValueError) as e:
            raise MotionError(f"motion {self.name!r}: meta is not JSON-serialisable: {e}") from None

    # ------------------------------------------------------------------ views
    @property
    def num_frames(self) -> int:
        """Number of frames T."""
        return int(self.angles.shape[0])

    @property
    def duration(self) -> float:
        """Duration, s: (T - 1) / fps."""
        return (self.num_frames - 1) / self.fps

    @property
    def times(self) -> np.ndarray:
        """(T,) frame times, s, starting at 0."""
        return np.arange(self.num_frames) / self.fps

    @property
    def feedback(self) -> BalanceFeedback | None:
        """The balance feedback this motion plays with (a stabilised result's ``meta["feedback"]``,
        :mod:`sim.feedback`; its reference is the motion's nominal replay, kept for agents in
        ``meta["feedback_reference"]``), or None: open loop."""
        try:
            return BalanceFeedback.from_dict(self.meta.get("feedback"))
        except (TypeError, ValueError) as e:
            raise MotionError(f"motion {self.name!r}: meta 'feedback' is invalid: {e}") from None

    def joint(self, name: str) -> np.ndarray:
        """(T,) trace of one joint, rad."""
        from nao_workbench.sim.joints import joint_index

        return self.angles[:, joint_index(name)]

    def with_angles(self, angles: np.ndarray, **changes: Any) -> "Motion":
        """A copy with new angles (same frame count), other fields kept unless changed."""
        return replace(self, angles=angles, **changes)

    def segment(self, start: float | None = None, end: float | None = None) -> "Motion":
        """The frames with ``start <= t <= end`` (s from the first frame; None: the motion's own end),
        with torso and skeleton sliced alike and the segment recorded in ``meta["segment"]``."""
        t = self.times
        lo = 0.0 if start is None else float(start)
        hi = float(t[-1]) if end is None else float(end)
        keep = np.flatnonzero((t >= lo - 1e-9) & (t <= hi + 1e-9))
        if keep.size < 2:
            raise MotionError(
                f"motion {self.name!r}: the segment {lo:g}..{hi:g} s holds fewer than 2 frames (motion is {self.duration:.2f} s)"
            )
        sl = slice(int(keep[0]), int(keep[-1]) + 1)
        return replace(
            self,
            angles=self.angles[sl],
            torso=None if self.torso is None else self.torso[sl],
            skeleton=None if self.skeleton is None else self.skeleton[sl],
            meta={**self.meta, "segment": {"start": lo, "end": hi}},
        )

    def out_of_range(self) -> dict[str, float]:
        """Per joint, the largest excursion beyond its range, rad (only joints that exceed)."""
        lo, hi = lower_limits(), upper_limits()
        over = np.maximum(self.angles - hi, lo - self.angles).max(axis=0)
        return {JOINT_NAMES[j]: float(over[j]) for j in range(NUM_JOINTS) if over[j] > 1e-12}

    # ------------------------------------------------------------------ files
    def to_bytes(self) -> bytes:
        """Serialise to the project ``.npz`` format."""
        header = {
            "format": _FORMAT_TAG,
            "version": MOTION_FILE_VERSION,
            "name": self.name,
            "source": self.source,
            "fps": self.fps,
            "joints": list(JOINT_NAMES),
            "skeleton_joints": list(SKELETON_JOINTS),
            "units": {"angles": "rad", "torso": "rad (roll, pitch)", "skeleton": "m, z up"},
            "meta": self.meta,
        }
        arrays: dict[str, np.ndarray] = {
            "header": np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
            "angles": self.angles,
        }
        if self.torso is not None:
            arrays["torso"] = self.torso
        if self.skeleton is not None:
            arrays["skeleton"] = self.skeleton
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # numpy stubs match **kwds to allow_pickle: bool
        return buf.getvalue()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the motion atomically to ``path`` (``.npz``); returns the path."""
        path = Path(path)
        atomic_write_bytes(path, self.to_bytes())
        return path

    @classmethod
    def from_bytes(cls, data: bytes, *, origin: str = "<bytes>") -> "Motion":
        """Parse the project ``.npz`` format; ``origin`` names the file in errors.

        Sizes are checked before anything is allocated (:mod:`sim.files.limits`); a malformed archive,
        header or array is a :class:`MotionError` naming ``origin`` and the field.
        """
        from nao_workbench.sim.files.bounded_npz import load_npz

        if not data.startswith(b"PK"):
            raise MotionError(f"{origin}: not a motion file (not an .npz archive)")
        arrays = load_npz(data, origin=origin, error=MotionError)
        if "header" not in arrays or "angles" not in arrays:
            raise MotionError(f"{origin}: not a motion file (missing 'header' or 'angles')")
        raw = arrays["header"]
        if raw.dtype != np.uint8 or raw.ndim != 1 or raw.size > MAX_HEADER_BYTES:
            raise MotionError(f"{origin}: motion header must be JSON text of at most {MAX_HEADER_BYTES} bytes")
        try:
            header = json.loads(raw.tobytes().decode())
        except (ValueError, UnicodeDecodeError, RecursionError) as e:
            raise MotionError(f"{origin}: motion header is not valid JSON: {str(e)[:200]}") from None
        if not isinstance(header, dict):
            raise MotionError(f"{origin}: motion header must be a JSON object, got {type(header).__name__}")
        if header.get("format") != _FORMAT_TAG:
            raise MotionError(f"{origin}: not a motion file (format tag {repr(header.get('format'))[:60]})")
        version = header.get("version")
        if version != MOTION_FILE_VERSION or isinstance(version, bool):
            raise MotionError(
                f"{origin}: motion file version {repr(version)[:20]} is not supported (this build reads {MOTION_FILE_VERSION})"
            )
        joints = header.get("joints")
        if joints != list(JOINT_NAMES):
            raise MotionError(f"{origin}: joint list in the header differs from the 22 NAOqi joints of this build")
        fps = header.get("fps", CONTROL_FPS)
        if isinstance(fps, bool) or not isinstance(fps, (int, float)):
            raise MotionError(f"{origin}: header field 'fps' must be a number of Hz, got {repr(fps)[:40]}")
        check_frame_rate(fps, what=f"{origin}: header field 'fps'", error=MotionError)
        for key in ("name", "source"):
            if not isinstance(header.get(key, ""), str):
                raise MotionError(f"{origin}: header field {key!r} must be text, got {type(header[key]).__name__}")
        meta = header.get("meta", {})
        if not isinstance(meta, dict):
            raise MotionError(f"{origin}: header field 'meta' must be a JSON object, got {type(meta).__name__}")
        for key in ("angles", "torso", "skeleton"):
            a = arrays.get(key)
            if a is not None and a.dtype.kind not in "biuf":
                raise MotionError(f"{origin}: array {key!r} must hold numbers, got dtype {a.dtype}")
            bound = MAX_ABS_POSITION_M if key == "skeleton" else MAX_ABS_ANGLE_RAD
            if a is not None and a.size and not np.all(np.abs(a.astype(float)) <= bound):
                unit = "m" if key == "skeleton" else "rad"
                raise MotionError(f"{origin}: array {key!r} holds NaN, infinite or values beyond +-{bound:g} {unit}")
        check_frames(
            arrays["angles"].shape[0] if arrays["angles"].ndim else 0,
            what=f"{origin}: array 'angles'",
            error=MotionError,
            limit=MAX_MOTION_FRAMES,
        )
        try:
            return cls(
                angles=arrays["angles"],
                fps=fps,
                name=header.get("name", "motion"),
                source=header.get("source", ""),
                torso=arrays.get("torso"),
                skeleton=arrays.get("skeleton"),
                meta=meta,
            )
        except MotionError as e:
            raise MotionError(f"{origin}: {e}") from None

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Motion":
        """Read a project motion file; errors name the file."""
        path = Path(path)
        data = read_bounded(path, limit=MAX_INPUT_BYTES, error=MotionError)
        return cls.from_bytes(data, origin=str(path))
