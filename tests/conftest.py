"""Shared test fixtures: where ``../shared`` lives, and small helpers."""

from __future__ import annotations

import os
from importlib.metadata import PackageNotFoundError, files
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NAO_SHARED_DIR", REPO.parent / "shared"))
MOCAP = SHARED / "mocap"


@pytest.fixture(scope="session")
def mocap_dir() -> Path:
    """``../shared/mocap``: the real captures (never copied into the repo)."""
    if not MOCAP.is_dir():
        pytest.fail(f"real captures not found at {MOCAP}; put the shared folder beside the repo or set NAO_SHARED_DIR")
    return MOCAP


def sports2d_demo_video() -> Path:
    """The sports2d wheel's ``Sports2D/Demo/demo.mp4`` (BSD-3-Clause, a real test video; never copied
    into the repo); the calling test is skipped when the wheel is not installed."""
    try:
        found = [f for f in files("sports2d") or [] if f.name == "demo.mp4"]
    except PackageNotFoundError:
        pytest.skip("sports2d (the test video) is not installed: pip install --no-deps sports2d==0.8.34")
    if not found:
        pytest.skip("sports2d has no Demo/demo.mp4")
    return Path(str(found[0].locate()))
