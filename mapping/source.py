"""A motion source named by a path: a project motion file, or a capture mapped to the Nao."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.errors import MotionError, WorkbenchError
from sim.motion import Motion

__all__ = ["is_motion_file", "load_motion_source"]


def is_motion_file(path: Path) -> bool:
    """Whether ``path`` is a project motion file (``.npz`` with a motion header), not a capture."""
    if path.suffix.lower() != ".npz":
        return False
    try:
        with np.load(path, allow_pickle=False) as z:
            return "header" in z.files and "angles" in z.files
    except Exception:
        return False


def load_motion_source(
    source: str | Path, *, start: float | None = None, end: float | None = None, sole_parallel: bool = False
) -> Motion:
    """A project motion file (its segment ``start``..``end``, s) or a capture mapped at 50 Hz
    (``sole_parallel``: :attr:`mapping.retarget.MappingOptions.sole_parallel`; motion files keep theirs)."""
    path = Path(source)
    if not path.exists():
        raise WorkbenchError(f"{path}: no such file")
    if is_motion_file(path):
        m = Motion.load(path)
        if start is None and end is None:
            return m
        try:
            return m.segment(start, end)
        except MotionError as e:
            raise MotionError(f"{path}: {e}") from None
    from mapping.retarget import MappingOptions, map_capture

    return map_capture(path, start=start, end=end, options=MappingOptions(sole_parallel=sole_parallel))
