"""Exceptions of the capture readers: each message names the file, the line where one applies, and the problem."""

from __future__ import annotations

import os

from nao_workbench.sim.errors import WorkbenchError

__all__ = ["CaptureError", "where"]


class CaptureError(WorkbenchError):
    """A capture file (BVH, CAD-60 text, CSV, NPZ) or a skeleton built from it is invalid."""


def where(path: str | os.PathLike[str], line: int | None = None) -> str:
    """``"path"`` or ``"path:line"`` (line 1-based), the prefix of every :class:`CaptureError` message."""
    return f"{os.fspath(path)}:{line}" if line is not None else os.fspath(path)
