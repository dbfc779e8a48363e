"""Turn a command-line source argument (a project motion or a capture) into a 50 Hz `Motion`."""

from __future__ import annotations

from pathlib import Path

from sim.errors import MotionError, WorkbenchError
from sim.motion import Motion


def _is_motion_file(path: Path) -> bool:
    if path.suffix.lower() != ".npz":
        return False
    try:
        import numpy as np

        with np.load(path, allow_pickle=False) as z:
            return "header" in z.files and "angles" in z.files
    except Exception:
        return False


def load_motion_source(source: str, *, start: float | None = None, end: float | None = None) -> Motion:
    """A project motion file (sliced by ``start``/``end``, s) or a capture mapped to the Nao."""
    path = Path(source)
    if not path.exists():
        raise WorkbenchError(f"{path}: no such file")
    if _is_motion_file(path):
        m = Motion.load(path)
        if start is None and end is None:
            return m
        t = m.times
        lo = 0.0 if start is None else start
        hi = t[-1] if end is None else end
        keep = (t >= lo - 1e-9) & (t <= hi + 1e-9)
        if keep.sum() < 2:
            raise MotionError(f"{path}: the segment {lo}..{hi} s holds fewer than 2 frames (motion is {m.duration:.2f} s)")
        sl = slice(int(keys[0]), int(keys[-1]) + 1) if (keys := keep.nonzero()[0]).size else slice(0, 0)
        return Motion(
            m.angles[sl], fps=m.fps, name=m.name, source=m.source,
            torso=None if m.torso is None else m.torso[sl], skeleton=None if m.skeleton is None else m.skeleton[sl],
            meta={**m.meta, "segment": {"start": lo, "end": hi}},
        )
    from mapping.retarget import map_capture

    return map_capture(path, start=start, end=end)
