"""Operations on captured skeletons: floor, mirroring, trim, dropout filling, smoothing, resampling.

The capture pipeline (:func:`preprocess`, used by :func:`mapping.capture.load_capture`) runs
trim -> fill dropouts -> optional low-pass -> resample to 50 Hz. The readers call
:func:`unmirror` and :func:`place_on_floor` on their raw positions.

Choices, with their reasons:

* **Resampling** uses PCHIP (piecewise cubic Hermite, monotone): between two samples the
  curve stays within their values, so there is no overshoot at Kinect pops or at a kick's
  turning point (a cubic spline rings there), and unlike linear interpolation the result is
  C1, so velocities have no steps for the optimiser's fits. Confidence is interpolated linearly.
  Point sampling 120 -> 50 Hz does not alias human motion, whose content lies below 10 Hz.
* **Smoothing** is a zero-phase Butterworth low-pass (``scipy.signal.sosfiltfilt``, order 2
  run forwards and backwards: effective order 4, -6 dB at the cut-off, no lag). The default
  cut-off, 6 Hz, is the usual one for whole-body human movement data: it removes most of
  the Kinect's frame-to-frame jitter and keeps a kick's swing.
* **Dropouts** (NaN, or confidence 0) up to :data:`MAX_GAP_S` long are filled by linear
  interpolation between the neighbouring measured frames (held at the clip's ends) and
  reported in ``meta["filled_dropouts"]``; their confidence stays 0. Longer gaps, and joints
  with no measured frame, are errors naming the joint and the time span.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.signal import butter, sosfiltfilt

from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.skeleton import MIN_FRAMES, SKELETON_JOINTS, Skeleton
from nao_workbench.sim.motion import CONTROL_FPS

__all__ = [
    "MAX_GAP_S",
    "DEFAULT_SMOOTH_HZ",
    "FLOOR_PERCENTILE",
    "PreprocessConfig",
    "preprocess",
    "trim",
    "fill_dropouts",
    "smooth",
    "resample",
    "place_on_floor",
    "unmirror",
    "knee_bend_score",
]

MAX_GAP_S = 0.2
"""Longest dropout (s) that is filled by interpolation; a longer one is an error."""

DEFAULT_SMOOTH_HZ = 6.0
"""Default low-pass cut-off, Hz (see the module docstring)."""

FLOOR_PERCENTILE = 1.0
"""Percentile of the per-frame lower ankle height that defines z = 0 (robust to single-frame pops)."""

_J = {name: k for k, name in enumerate(SKELETON_JOINTS)}
_FEET = [_J["l_foot"], _J["r_foot"]]
_MIRROR_SCORE = 0.3
"""|knee bend score| below this leaves the mirroring undecided (kept as read)."""


@dataclass(frozen=True)
class PreprocessConfig:
    """What :func:`preprocess` does.

    Attributes:
        start: first time to keep, s in the source clock (:attr:`Skeleton.times`); None: the beginning.
        end: last time to keep, s; None: the end.
        smooth_hz: low-pass cut-off, Hz, or None for no smoothing.
        fps: output frame rate, Hz (50: the simulator's control rate).
        max_gap_s: longest dropout filled by interpolation, s.
    """

    start: float | None = None
    end: float | None = None
    smooth_hz: float | None = None
    fps: float = CONTROL_FPS
    max_gap_s: float = MAX_GAP_S

    def __post_init__(self) -> None:
        for name in ("start", "end", "smooth_hz"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)):
                unit = "Hz" if name == "smooth_hz" else "s"
                raise CaptureError(f"preprocess option {name} must be a number of {unit} or None, got {value!r}")
        if self.start is not None and self.end is not None and not self.start < self.end:
            raise CaptureError(f"preprocess: start ({self.start} s) must be before end ({self.end} s)")
        if self.smooth_hz is not None and self.smooth_hz <= 0:
            raise CaptureError(f"preprocess: smooth_hz must be a positive cut-off in Hz or None, got {self.smooth_hz}")
        if not (isinstance(self.fps, (int, float)) and math.isfinite(self.fps) and self.fps > 0):
            raise CaptureError(f"preprocess: fps must be a positive number of frames per second, got {self.fps!r}")
        if not (isinstance(self.max_gap_s, (int, float)) and self.max_gap_s >= 0):
            raise CaptureError(
                f"preprocess: max_gap_s must be a non-negative number of seconds, got {self.max_gap_s!r}"
            )


def preprocess(skeleton: Skeleton, config: PreprocessConfig = PreprocessConfig()) -> Skeleton:
    """Trim, fill dropouts, optionally smooth, and resample a skeleton (see :class:`PreprocessConfig`)."""
    out = trim(skeleton, config.start, config.end)
    out = fill_dropouts(out, config.max_gap_s)
    if config.smooth_hz is not None:
        out = smooth(out, config.smooth_hz)
    return resample(out, config.fps)


# --------------------------------------------------------------------------------- time axis
def trim(skeleton: Skeleton, start: float | None = None, end: float | None = None) -> Skeleton:
    """The frames with ``start <= time <= end`` (s, source clock; None: no limit on that side)."""
    if start is None and end is None:
        return skeleton
    times = skeleton.times
    eps = 1e-6 / skeleton.fps
    lo = -math.inf if start is None else start - eps
    hi = math.inf if end is None else end + eps
    keep = np.nonzero((times >= lo) & (times <= hi))[0]
    if len(keep) < MIN_FRAMES:
        raise CaptureError(
            f"{skeleton.source}: start={start} s, end={end} s keeps {len(keep)} frame(s) of the clip,"
            f" which spans {times[0]:.3f}-{times[-1]:.3f} s; at least {MIN_FRAMES} are needed"
        )
    sl = slice(int(keep[0]), int(keep[-1]) + 1)
    return skeleton.replaced(
        positions=skeleton.positions[sl],
        confidence=None if skeleton.confidence is None else skeleton.confidence[sl],
        start_time=float(times[sl.start]),
        meta={"trim_s": [start, end]},
    )


def resample(skeleton: Skeleton, fps: float = CONTROL_FPS) -> Skeleton:
    """Resample to ``fps`` with PCHIP (no overshoot; see the module docstring), starting at the first frame.

    The skeleton must have no NaN (fill dropouts first). The new frames cover the clip's
    duration: ``floor(duration * fps) + 1`` frames from ``start_time``.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise CaptureError(f"{skeleton.source}: resampling rate must be a positive number of Hz, got {fps!r}")
    if not np.all(np.isfinite(skeleton.positions)):
        raise CaptureError(f"{skeleton.source}: cannot resample positions with NaN; fill dropouts first")
    if abs(fps - skeleton.fps) < 1e-9 * fps:
        return skeleton.replaced(meta={"resampled": None})
    count = int(math.floor(skeleton.duration * fps + 1e-9)) + 1
    if count < MIN_FRAMES:
        raise CaptureError(
            f"{skeleton.source}: the clip lasts {skeleton.duration:.4f} s, less than two frames at {fps:g} Hz"
        )
    u = np.arange(count) * (skeleton.fps / fps)  # new frame times in old-frame units
    u = np.minimum(u, skeleton.num_frames - 1)
    old = np.arange(skeleton.num_frames, dtype=float)
    flat = skeleton.positions.reshape(skeleton.num_frames, -1)
    positions = PchipInterpolator(old, flat, axis=0)(u).reshape(count, *skeleton.positions.shape[1:])
    confidence = None
    if skeleton.confidence is not None:
        i = np.minimum(np.floor(u).astype(int), skeleton.num_frames - 2)
        w = (u - i)[:, None]
        confidence = np.clip(skeleton.confidence[i] * (1 - w) + skeleton.confidence[i + 1] * w, 0.0, 1.0)
    return skeleton.replaced(
        positions=positions,
        confidence=confidence,
        fps=fps,
        meta={"resampled": {"from_fps": skeleton.fps, "to_fps": fps, "method": "pchip"}},
    )


# ------------------------------------------------------------------------------ measurement
def _missing(skeleton: Skeleton) -> np.ndarray:
    """(T, 15) True where a joint is not measured: NaN/inf position or confidence 0."""
    missing = ~np.all(np.isfinite(skeleton.positions), axis=2)
    if skeleton.confidence is not None:
        missing |= skeleton.confidence <= 0.0
    return missing


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] index ranges of the True runs of a 1-D boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(edges == 1)[0].tolist(), (np.nonzero(edges == -1)[0] - 1).tolist(), strict=True))


def fill_dropouts(skeleton: Skeleton, max_gap_s: float = MAX_GAP_S) -> Skeleton:
    """Fill dropouts of at most ``max_gap_s`` seconds by linear interpolation; report them in ``meta``.

    A dropout is a run of frames where a joint is NaN or has confidence 0. Its length is its
    frame count divided by fps. Runs at the clip's ends hold the nearest measured value.
    Raises :class:`CaptureError` naming the joint for a longer run or a joint never measured.
    """
    missing = _missing(skeleton)
    if not missing.any():
        return skeleton.replaced(meta={"filled_dropouts": {}})
    times = skeleton.times
    src = skeleton.source
    never = [SKELETON_JOINTS[j] for j in range(len(SKELETON_JOINTS)) if missing[:, j].all()]
    if never:
        raise CaptureError(
            f"{src}: joint{'s' if len(never) > 1 else ''} {', '.join(never)} never measured"
            " (all NaN or confidence 0); cannot fill"
        )
    positions = np.array(skeleton.positions)
    report: dict[str, list[list[float]]] = {}
    for j, name in enumerate(SKELETON_JOINTS):
        runs = _runs(missing[:, j])
        if not runs:
            continue
        for first, last in runs:
            length_s = (last - first + 1) / skeleton.fps
            if length_s > max_gap_s + 1e-9:
                raise CaptureError(
                    f"{src}: joint {name} drops out for {last - first + 1} frames ({length_s:.3f} s) from"
                    f" {times[first]:.3f} to {times[last]:.3f} s, longer than the {max_gap_s:g} s that can be"
                    " filled; trim it away with start/end"
                )
        good = ~missing[:, j]
        for axis in range(3):
            positions[~good, j, axis] = np.interp(times[~good], times[good], positions[good, j, axis])
        report[name] = [[round(float(times[a]), 6), round(float(times[b]), 6)] for a, b in runs]
    confidence = skeleton.confidence
    if confidence is None:
        confidence = (~missing).astype(float)
    return skeleton.replaced(positions=positions, confidence=confidence, meta={"filled_dropouts": report})


def smooth(skeleton: Skeleton, cutoff_hz: float = DEFAULT_SMOOTH_HZ, order: int = 2) -> Skeleton:
    """Zero-phase Butterworth low-pass of the positions (``order`` run forwards and backwards), cut-off in Hz."""
    nyquist = 0.5 * skeleton.fps
    if not (math.isfinite(cutoff_hz) and 0 < cutoff_hz < nyquist):
        raise CaptureError(
            f"{skeleton.source}: smoothing cut-off must lie between 0 and the Nyquist frequency"
            f" {nyquist:g} Hz of this {skeleton.fps:g} Hz clip, got {cutoff_hz!r}"
        )
    if not np.all(np.isfinite(skeleton.positions)):
        raise CaptureError(f"{skeleton.source}: cannot smooth positions with NaN; fill dropouts first")
    sos = butter(order, cutoff_hz / nyquist, btype="low", output="sos")
    padlen = min(3 * (2 * len(sos) + 1), skeleton.num_frames - 1)
    positions = sosfiltfilt(sos, skeleton.positions, axis=0, padlen=padlen)
    return skeleton.replaced(
        positions=positions,
        meta={"smoothing": {"filter": "butterworth, zero-phase (sosfiltfilt)", "order": order, "cutoff_hz": cutoff_hz}},
    )


# ------------------------------------------------------------------------- space (readers)
def place_on_floor(positions: np.ndarray, percentile: float = FLOOR_PERCENTILE) -> tuple[np.ndarray, dict]:
    """Shift (T, 15, 3) z-up positions so z = 0 is the lowest ankle level over the clip; x, y kept.

    The level is the ``percentile`` (1 %) of the per-frame lower of the two foot (ankle)
    joints, so a few frames of tracking pops below the floor do not set it. The ground the
    subject stands on lies about one ankle height (5-10 cm) below z = 0. Returns the shifted
    positions and a report whose ``shift_m`` is that level in the input frame (m).
    """
    feet_z = positions[:, _FEET, 2]
    measured = np.isfinite(feet_z).any(axis=1)
    if not measured.any():
        return positions, {"rule": "no foot joint measured: positions kept", "shift_m": 0.0}
    level = float(np.percentile(np.nanmin(feet_z[measured], axis=1), percentile))
    shifted = np.array(positions)
    shifted[..., 2] -= level
    return shifted, {
        "rule": f"z = 0 at the {percentile:g} % percentile over the clip of the lower ankle (foot joint) height",
        "shift_m": level,
    }


def knee_bend_score(positions: np.ndarray) -> float:
    """How the knees bend relative to the forward direction implied by the left/right labels, in [-1, 1].

    Forward is (l_hip - r_hip) x (neck - mid-hip): the facing direction of a true
    (non-mirrored) body. Knees bend forward: the knee lies in front of the hip-ankle line. The
    score is the sum over frames and legs of the knee's offset from that line along forward,
    divided by the sum of the offsets' lengths: near +1 for a true body, near -1 for a
    mirror image (left and right labels swapped relative to the geometry); NaN if unknown.
    """
    p = positions
    along = total = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):  # degenerate or NaN frames drop out below
        up = p[:, _J["neck"]] - 0.5 * (p[:, _J["l_hip"]] + p[:, _J["r_hip"]])
        forward = np.cross(p[:, _J["l_hip"]] - p[:, _J["r_hip"]], up)
        forward /= np.linalg.norm(forward, axis=1, keepdims=True)
        for side in "lr":
            hip, knee, foot = (p[:, _J[f"{side}_{part}"]] for part in ("hip", "knee", "foot"))
            leg = foot - hip
            leg /= np.linalg.norm(leg, axis=1, keepdims=True)
            v = knee - hip
            bend = v - np.sum(v * leg, axis=1, keepdims=True) * leg
            ok = np.all(np.isfinite(bend), axis=1) & np.all(np.isfinite(forward), axis=1)
            along += float(np.sum(bend[ok] * forward[ok]))
            total += float(np.sum(np.linalg.norm(bend[ok], axis=1)))
    return along / total if total > 0 else float("nan")


def unmirror(positions: np.ndarray) -> tuple[np.ndarray, dict]:
    """Un-mirror (T, 15, 3) z-up positions whose geometry is the mirror image of a real body.

    Decided by :func:`knee_bend_score`: below -0.3 the capture is a mirror image (as a NiTE
    recording with mirroring on is: the labels name the subject's true sides but the scene
    is flipped), and y is negated, which keeps every label and restores the scene as seen
    from the sensor; above +0.3 it is kept; in between (legs never bend) it is kept and
    reported undecided.
    """
    score = knee_bend_score(positions)
    if math.isfinite(score) and score < -_MIRROR_SCORE:
        fixed = np.array(positions)
        fixed[..., 1] *= -1.0
        return fixed, {"knee_bend_score": round(score, 3), "mirrored": True, "fix": "y negated (labels kept)"}
    decided = math.isfinite(score) and score > _MIRROR_SCORE
    return positions, {
        "knee_bend_score": round(score, 3) if math.isfinite(score) else None,
        "mirrored": False if decided else None,  # None: undecided, kept as read
    }
