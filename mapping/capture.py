"""`load_capture`: any supported capture file to a 50 Hz :class:`Skeleton` (m, z up, no NaN).

Formats (:data:`CAPTURE_FORMATS`), told apart by content first and extension second:

* BVH (``.bvh``, or any file starting with ``HIERARCHY``): :func:`mapping.bvh.read_bvh`;
* Cornell CAD-60 skeleton text (``.txt`` whose lines hold 171 comma-separated values):
  :func:`mapping.cad60.read_cad60`;
* CSV of 15 joint positions (``.csv``, or a ``time,...`` header): :func:`mapping.tabular.read_csv`;
* NPZ of 15 joint positions (``.npz``, a zip archive): :func:`mapping.tabular.read_npz`;
* Kinect SDK v1 / v2 or Azure Kinect joint positions by the SDK's joint names: CSV (a header with
  such names, any extension) :func:`mapping.kinect_sdk.read_kinect_csv`; JSON (``.json``, or text
  starting with ``{`` or ``[{``) :func:`mapping.kinect_sdk.read_kinect_json`;
* a video (``.mp4``, ``.mov``, ``.avi``, ``.webm``, ...) or a folder of frame images, by pose
  estimation (the ``video`` extra): :func:`mapping.video.read_video`, :func:`mapping.video.load_video`.

Then :func:`mapping.preprocess.preprocess`: trim to [start, end], fill short dropouts, optional
low-pass, PCHIP resampling to ``fps``.
"""

from __future__ import annotations

import copy
import hashlib
import os
import re
import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from nao_workbench.mapping.bvh import JointSource, read_bvh
from nao_workbench.mapping.cad60 import CAD60_FPS, CAD60_VALUES_PER_LINE, read_cad60
from nao_workbench.mapping.errors import CaptureError
from nao_workbench.mapping.kinect_sdk import looks_like_kinect_csv, read_kinect_csv, read_kinect_json
from nao_workbench.mapping.preprocess import MAX_GAP_S, PreprocessConfig, preprocess
from nao_workbench.mapping.skeleton import Skeleton, Units
from nao_workbench.mapping.tabular import read_csv, read_npz
from nao_workbench.mapping.video import VIDEO_EXTENSIONS, VIDEO_FORMATS, load_video, looks_like_video, read_video
from nao_workbench.sim.motion import CONTROL_FPS

__all__ = ["CAPTURE_FORMATS", "detect_format", "read_capture", "load_capture"]

CAPTURE_FORMATS: dict[str, str] = {
    "bvh": "BVH motion capture (.bvh)",
    "cad60": "Cornell CAD-60 skeleton text (.txt)",
    "csv": "CSV of 15 joint positions (.csv)",
    "npz": "NPZ of 15 joint positions (.npz)",
    "kinect-csv": "Kinect SDK v1/v2 or Azure Kinect joint positions by joint name (.csv)",
    "kinect-json": "Azure Kinect offline_processor or Kinect joint positions JSON (.json)",
    **VIDEO_FORMATS,
}
"""Supported capture formats: name -> description."""

_SUPPORTED = "; ".join(CAPTURE_FORMATS.values())


def detect_format(path: str | os.PathLike[str]) -> str:
    """The format name (a key of :data:`CAPTURE_FORMATS`) of a capture file, from its first bytes and extension."""
    origin = os.fspath(path)
    if Path(path).is_dir():
        return "images"
    try:
        with open(path, "rb") as f:
            head = f.read(8192)
    except OSError as e:
        raise CaptureError(f"{origin}: cannot read file: {e.strerror or e}") from None
    ext = Path(path).suffix.lower()
    if head.startswith(b"PK"):
        return "npz"
    if looks_like_video(head) or (ext in VIDEO_EXTENSIONS and not head.lstrip().startswith(b"HIERARCHY")):
        return "video"
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff")
    first = next((line.strip() for line in text.splitlines() if line.strip() and not line.startswith("#")), "")
    if first.upper().startswith("HIERARCHY"):
        return "bvh"
    if first.startswith("{") or re.match(r"\[\s*\{", text.lstrip()):
        return "kinect-json"
    if looks_like_kinect_csv(text):
        return "kinect-csv"
    if first.lower().startswith("time,"):
        return "csv"
    fields = first.split(",")
    if fields and not fields[-1].strip():
        fields.pop()
    if len(fields) == CAD60_VALUES_PER_LINE or (ext == ".txt" and first.upper() == "END"):
        return "cad60"
    by_extension = {".bvh": "bvh", ".csv": "csv", ".npz": "npz", ".txt": "cad60", ".json": "kinect-json"}
    if ext in by_extension:
        return by_extension[ext]
    raise CaptureError(
        f"{origin}: not a capture file this reader knows (extension {ext or 'none'!r}); supported: {_SUPPORTED}"
    )


def read_capture(
    path: str | os.PathLike[str],
    *,
    units: Units = None,
    joint_map: Mapping[str, JointSource] | None = None,
    source_fps: float | None = None,
) -> Skeleton:
    """Read a capture file at its own frame rate, unprocessed (NaN where it has dropouts).

    Args:
        path: the capture file.
        units: its length unit (name or metres per unit); None: detected (BVH) or the format's
            default (CAD-60: mm; CSV, NPZ: m or the NPZ's ``units``; Kinect: the SDK's, m or mm).
        joint_map: OpenNI joint -> BVH joint (or pair) for BVH files (see :func:`mapping.bvh.read_bvh`).
        source_fps: frame rate for formats that store none (CAD-60, Kinect exports without times;
            default 30 Hz).
    """
    fmt = detect_format(path)
    origin = os.fspath(path)
    if joint_map is not None and fmt != "bvh":
        raise CaptureError(f"{origin}: joint_map applies to BVH files only; this is {CAPTURE_FORMATS[fmt]}")
    if source_fps is not None and fmt not in ("cad60", "kinect-csv", "kinect-json", *VIDEO_FORMATS):
        raise CaptureError(
            f"{origin}: source_fps applies to CAD-60 files, videos and image folders only, and to Kinect SDK exports"
            " without times (the others store their frame rate)"
        )
    if fmt in VIDEO_FORMATS:
        if units is not None:
            raise CaptureError(f"{origin}: units do not apply to a video (its pose estimate is in metres)")
        return read_video(path, source_fps=source_fps)
    key = _cache_key(path, fmt, units, joint_map, source_fps)
    hit = None
    if key is not None:
        with _CACHE_LOCK:
            hit = _CACHE.get(key)
            if hit is not None:
                _CACHE.move_to_end(key)
    if hit is not None:
        return replace(hit, meta=copy.deepcopy(hit.meta))
    skeleton = _read_file(path, fmt, units, joint_map, source_fps)
    if key is not None:
        with _CACHE_LOCK:
            _CACHE[key] = skeleton
            while len(_CACHE) > CACHED_CAPTURES:
                _CACHE.popitem(last=False)
    return replace(skeleton, meta=copy.deepcopy(skeleton.meta))


def _cache_key(
    path: str | os.PathLike[str],
    fmt: str,
    units: Units,
    joint_map: Mapping[str, JointSource] | None,
    source_fps: float | None,
) -> tuple | None:
    """The file's path and content digest and the reading's arguments (None: the file cannot be read, or is a folder; the
    reader says why). A digest, not a modification time: a file rewritten within the clock's tick is read again."""
    if not os.path.isfile(path) or os.path.getsize(path) > MAX_CACHED_BYTES:
        return None
    h = hashlib.blake2b(digest_size=16)
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    except OSError:
        return None
    jm = None if joint_map is None else repr(sorted(joint_map.items()))
    return (os.path.realpath(path), os.fspath(path), h.hexdigest(), fmt, repr(units), jm, source_fps)


MAX_CACHED_BYTES = 64 << 20
"""Capture files larger than this (bytes) are not kept in :data:`CACHED_CAPTURES`."""
CACHED_CAPTURES = 4
"""Capture files read most recently whose raw skeletons are kept (a segment and its whole clip, which the torso
calibration reads, are one read; a file changed on disk is read again)."""
_CACHE: OrderedDict[tuple, Skeleton] = OrderedDict()
_CACHE_LOCK = threading.Lock()


def _read_file(
    path: str | os.PathLike[str],
    fmt: str,
    units: Units,
    joint_map: Mapping[str, JointSource] | None,
    source_fps: float | None,
) -> Skeleton:
    """The reader of format ``fmt`` on ``path`` (:func:`read_capture` checked the arguments)."""
    if fmt == "bvh":
        return read_bvh(path, units=units, joint_map=joint_map)
    if fmt == "cad60":
        return read_cad60(path, units=units, fps=CAD60_FPS if source_fps is None else source_fps)
    if fmt == "csv":
        return read_csv(path, units=units)
    if fmt == "kinect-csv":
        return read_kinect_csv(path, units=units, fps=source_fps)
    if fmt == "kinect-json":
        return read_kinect_json(path, units=units, fps=source_fps)
    return read_npz(path, units=units)


def load_capture(
    path: str | os.PathLike[str],
    *,
    units: Units = None,
    joint_map: Mapping[str, JointSource] | None = None,
    start: float | None = None,
    end: float | None = None,
    smooth_hz: float | None = None,
    fps: float = CONTROL_FPS,
    max_gap_s: float = MAX_GAP_S,
    source_fps: float | None = None,
) -> Skeleton:
    """Read a capture file and return it as a ``fps`` (50 Hz) skeleton: m, z up, no NaN.

    Args:
        path: BVH, CAD-60 text, CSV or NPZ file, Kinect SDK CSV or JSON export, video or image
            folder (:data:`CAPTURE_FORMATS`).
        units, joint_map, source_fps: as :func:`read_capture`.
        start, end: time window to keep, s in the file's clock (frame k at k frame periods).
        smooth_hz: low-pass cut-off, Hz (6 is the usual choice for Kinect data), or None
            (off; for a video: :data:`mapping.video.VIDEO_SMOOTH_HZ`).
        fps: output frame rate, Hz.
        max_gap_s: longest dropout filled by interpolation, s; longer ones are errors.

    Raises :class:`CaptureError` naming the file for anything it cannot read or use.
    """
    try:
        config = PreprocessConfig(start=start, end=end, smooth_hz=smooth_hz, fps=fps, max_gap_s=max_gap_s)
    except CaptureError as e:
        raise CaptureError(f"{os.fspath(path)}: {e}") from None
    if units is None and joint_map is None and detect_format(path) in VIDEO_FORMATS:  # video: its own pose pass
        return load_video(
            path, start=start, end=end, smooth_hz=smooth_hz, fps=fps, max_gap_s=max_gap_s, source_fps=source_fps
        )
    raw = read_capture(path, units=units, joint_map=joint_map, source_fps=source_fps)
    return preprocess(raw, config)
