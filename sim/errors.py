"""Exceptions shared by the packages: each names the file or field and the problem."""

from __future__ import annotations


class WorkbenchError(ValueError):
    """Base class: a user-facing error whose message is complete on its own."""


class MotionError(WorkbenchError):
    """A motion (array, file or field) is invalid."""


class ModelError(WorkbenchError):
    """The robot model cannot be loaded or is inconsistent."""
