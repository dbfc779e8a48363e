"""Errors and warnings of the exporters."""

from __future__ import annotations

from nao_workbench.sim.errors import WorkbenchError

__all__ = ["ExportError", "ExportWarning"]


class ExportError(WorkbenchError):
    """An export (or the reading of an exported file) cannot be done; the message says why."""


class ExportWarning(UserWarning):
    """The export was written but something about it needs the user's attention (clamping, labels, ...)."""
